"""Deflection fields: the blocked line sums against the direct sum; the harmonic steady state."""

from __future__ import annotations

import numpy as np
import pytest

from fourtrack.runtime.excitation.irregularity import CosineDip, Harmonic
from fourtrack.runtime.passage.interaction import contact_response
from fourtrack.runtime.passage.simulation import (
    choose_grid,
    deflection,
    irregularity_spectrum,
    line_deflection,
    steady_state,
)
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle


@pytest.fixture(scope="module")
def passage():
    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    irr = CosineDip(-1.0, 2.0, 1e-3)
    g = choose_grid(train, 80.0, irr, 1e-3)
    resp = contact_response(track, train, 80.0, g.Omega, irregularity_spectrum(irr, g.Omega, 80.0))
    return resp, g


@pytest.mark.parametrize("layer", [0, 1])
def test_fixed_point_line_sum_is_the_direct_sum(passage, layer):
    resp, g = passage
    first = int(np.ceil((-0.05 - g.t0) / g.dt))   # the passage: -0.05 s < t < 0.1 s
    t = g.t0 + g.dt * np.arange(first, first + int(0.15 / g.dt))
    direct = deflection(resp, g, 0.3, t, layer)
    fast = line_deflection(resp, g, 0.3, t[0], 0.0, g.dt, t.size, layer)
    assert np.abs(fast - direct).max() <= 1e-12 * np.abs(direct).max()


def test_snapshot_line_sum_is_the_direct_sum(passage):
    resp, g = passage
    x = np.linspace(-12.0, 9.0, 301)   # both sides of both wheels at t = 0.01 s
    direct = deflection(resp, g, x, 0.01, 0)
    fast = line_deflection(resp, g, x[0], 0.01, x[1] - x[0], 0.0, x.size, 0)
    assert np.abs(fast - direct).max() <= 1e-12 * np.abs(direct).max()


def test_steady_state_restriction_and_fixed_points():
    track = Track.from_catalog("rail_timoshenko", "rail_timoshenko_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    irr = Harmonic(wavelength=0.7, amplitude=2e-5, phase=0.4)
    v = 50.0
    s = steady_state(track, train, v, irr, points=[0.0, 1.0])
    # eq. 23 in time, with the profile written out by hand
    x = v * s.time[:, None] - s.positions[None, :]
    dw = 2e-5 * np.cos(2 * np.pi * x / 0.7 + 0.4)
    np.testing.assert_allclose(s.irregularity, dw, rtol=0, atol=1e-18)
    gap = s.wheel_displacement - s.rail_displacement - dw
    assert np.abs(gap).max() < 1e-12 * 2e-5
    # a fixed point sees what the contact sees when the wheel is over it (greens at xi = 0
    # against the track matrix): interpolate the history at the passage time
    for p, xp in enumerate(s.points):
        for j, l in enumerate(s.positions):
            tp = (xp + l) / v
            at_point = np.interp(tp, s.time, s.point_displacement[:, p])
            at_contact = np.interp(tp, s.time, s.rail_displacement[:, j])
            # linear interpolation of a sinusoid at 32 samples per period: (pi/32)^2/8 ~ 1e-3
            assert abs(at_point - at_contact) < 2e-3 * np.abs(s.rail_displacement).max()
    # the contact DOFs of the vehicle history are the wheels
    np.testing.assert_allclose(s.vehicle_dofs[0][:, -2:], s.wheel_displacement, atol=1e-20)
    assert s.grid is None
