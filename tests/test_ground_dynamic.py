"""The ground's vibration from a passage's dynamic contact forces: the point-load Green's
function against Boussinesq, the points' spectra against the lateral integral (a second
method), the aligned assembly against the passage's own rail under the wheels, causality and
the velocity as the displacement's derivative, refusals."""

from __future__ import annotations

import numpy as np
import pytest

from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.ground import dynamic as ground_dynamic
from fourtrack.runtime.ground import green as ground_green
from fourtrack.runtime.ground import moving_green
from fourtrack.runtime.ground import passage as ground_passage
from fourtrack.runtime.ground import stiffness as ground
from fourtrack.runtime.ground import track_on_ground as tog
from fourtrack.runtime.ground.soil import load_soil
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle

POINTS = np.array([[10.0, 10.0], [-5.0, 20.0], [10.0, 50.0]])


@pytest.fixture(scope="module")
def bogie_on_soil():
    """The Mezher track on profile 3 (3 m contact), its stiffness table, a bogie."""
    track = Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher")
    tg = tog.TrackOnGround(track, load_soil("mezher_profile_3"), 3.0)
    return tg, moving_green.stiffness_table(tg), Train(
        (Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))


@pytest.fixture(scope="module")
def dip_passage(bogie_on_soil):
    """A bogie at 70 m/s over a 2 m, 1 mm dip on the Mezher track on profile 3, and the
    ground's spectra at three points."""
    tg, table, train = bogie_on_soil
    v = 70.0
    sim = ground_passage.simulate(tg, train, v, CosineDip(10.0, 2.0, 1e-3), table=table)
    P = ground_passage.force_spectrum(sim)
    spectra = ground_dynamic.point_spectra(tg, v, train.wheel_positions, P, sim.grid, POINTS,
                                           table)
    return tg, table, train, v, sim, P, spectra


def test_point_green_tends_to_boussinesq():
    """At 1e-3 rad/s (``omega r / c_s < 1e-3``) a half-space's point-load Green's function
    at 5 .. 30 m is Boussinesq's ``(1 - nu) / (2 pi mu r)`` with the hysteretic modulus
    ``mu (1 + 2 i xi)``, to 1e-3 (seen 5e-5 at 5 m, 3.8e-4 at 30 m: the radiation's
    first-order term ``-i omega A``, the same at every ``r``; at 0.05 rad/s it is 2 % at
    30 m)."""
    soil = load_soil("soft_half_space").layers
    half = soil[-1]
    plane = ground_green.FlexibilityPlane.build(soil, 1e-4, 1e-2)
    green = ground_green.point_green(plane, np.array([1e-3]), np.inf, half.shear_wave_speed)
    r = np.array([5.0, 10.0, 30.0])
    want = (1 - half.poisson_ratio) / (2 * np.pi * half.shear_modulus
                                       * (1 + 2j * half.damping_ratio) * r)
    np.testing.assert_allclose(green(np.array([0]), r[None, :])[0], want, rtol=1e-3)


def test_point_spectra_against_the_lateral_integral(dip_passage):
    """At four frequencies from 12 to 700 rad/s, each point's spectrum (the line's press
    times the strip's point-load Green's function, summed along the track) against the same
    press times :func:`ground.surface_response` (the lateral integral in the wavenumber
    domain, within 1 % of Lamb's closed form and 1e-6 of Boussinesq) summed over the
    wavenumbers: within 1e-3 of each point's peak (seen 1.6e-4)."""
    tg, table, train, v, sim, P, spectra = dip_passage
    plan = ground_dynamic._plan(tg, v, sim.grid, POINTS[:, 1], ground_dynamic.F_TOP,
                                tog.K_HI)
    peak = np.abs(spectra.displacement).max(axis=1)
    y = np.unique(np.abs(POINTS[:, 1]))
    for m in (30, 300, 1000, 1800):
        k, coef = ground_dynamic._press(tg, v, train.wheel_positions, P, plan, np.array([m]),
                                        table, None)
        kk, back = np.unique(np.abs(k), return_inverse=True)
        u = ground.surface_response(tg.soil.layers, kk, np.full(kk.size, plan.omega[m]), 3.0,
                                    y)[back]
        for p, (x, yp) in enumerate(POINTS):
            want = np.sum(coef[0] * u[:, np.searchsorted(y, abs(yp))] * np.exp(1j * k * x))
            assert abs(spectra.displacement[p, m] - want) <= 1e-3 * peak[p], (m, p)


def test_histories_are_causal_and_the_velocity_is_the_derivative(dip_passage):
    """Before the leading wheel reaches the dip and the fastest wave has crossed to the
    point, the ground is still (to 2e-3 of its peak: hysteretic damping is not causal, and
    the window's end wraps around); the velocity is the displacement's fourth-order
    difference at 0.5 ms (to 1e-3 of its peak)."""
    tg, table, train, v, sim, P, spectra = dip_passage
    dt = 5e-4
    t = np.arange(-0.5, 1.5, dt)
    h = ground_dynamic.histories(spectra, t)
    c_fast = max(layer.pressure_wave_speed for layer in tg.soil.layers)
    for p, (x, y) in enumerate(POINTS):
        arrival = 10.0 / v + np.hypot(x - 10.0, abs(y) - 1.5) / c_fast
        quiet = t < arrival - 0.02
        peak = np.abs(h.displacement[p]).max()
        assert np.abs(h.displacement[p, quiet]).max() <= 2e-3 * peak, p
        u = h.displacement[p]
        d1 = (u[3:-1] - u[1:-3]) / (2 * dt)
        d2 = (u[4:] - u[:-4]) / (4 * dt)
        fd = (4 * d1 - d2) / 3
        vel = h.velocity[p, 2:-2]
        assert np.abs(fd - vel).max() <= 1e-3 * np.abs(vel).max(), p


def test_the_assembly_gives_the_passages_rail_under_the_wheels(bogie_on_soil):
    """The same aligned sums with the rail's kernel: the rail at fixed points, at the
    instants a wheel passes them, against the passage's rail under that wheel (the moving
    frame's adaptive quadrature): within 2e-3 of the rail's peak (seen 1e-3; frequencies to
    250 Hz, wavenumbers to 10 rad/m)."""
    tg, table, train = bogie_on_soil
    v = 40.0
    sim = ground_passage.simulate(tg, train, v, CosineDip(5.0, 6.0, 1e-3), table=table)
    P = ground_passage.force_spectrum(sim)
    t, pos = sim.time, train.wheel_positions
    sel = np.nonzero((t > 0.05) & (t < 0.8))[0][::10]
    x = np.concatenate([v * t[sel] - p for p in pos])
    rail = ground_dynamic.rail_histories(tg, v, pos, P, sim.grid, x, t[sel], table, 0,
                                         f_top=250.0, k_cap=10.0)
    peak = np.abs(sim.layer_displacement[:, 0]).max()
    for i in range(pos.size):
        block = rail[i * sel.size:(i + 1) * sel.size]
        at_wheel = block[np.arange(sel.size), np.arange(sel.size)]
        assert np.abs(at_wheel - sim.layer_displacement[sel, 0, i]).max() <= 2e-3 * peak, i


def test_refusals(dip_passage):
    tg, table, train, v, sim, P, spectra = dip_passage
    with pytest.raises(tog.GroundError, match="within 1 m of the track's contact strip"):
        ground_dynamic.point_spectra(tg, v, train.wheel_positions, P, sim.grid,
                                     [[0.0, 2.0]], table)
    with pytest.raises(tog.GroundError, match="plain window"):
        from dataclasses import replace

        ground_dynamic.point_spectra(tg, v, train.wheel_positions, P,
                                     replace(sim.grid, decay=1.0), POINTS, table)
