"""Exact receptance sensitivities against fourth-order central differences, for every
parameter of every catalog track with a parameter set, at rest and at 80 m/s."""

from __future__ import annotations

import numpy as np
import pytest

from fourtrack.runtime.track.track import Track

# the ballasted track (two mass layers) has no preset: the test values of test_receptance
BALLASTED = {"EI_rail": 6.42e6, "GA_rail": 2.5e8, "rhoA_rail": 60.0, "rhoI_rail": 0.24,
             "k_pad": 5.8e8, "c_pad": 4.0e4, "rhoA_sleeper": 233.0, "k_ballast_bed": 2.0e8,
             "c_ballast_bed": 8.0e4, "rhoA_ballast": 500.0, "k_subgrade": 1.3e8,
             "c_subgrade": 6.0e4}
TRACKS = [("rail_euler", "rail_euler_paper"), ("rail_timoshenko", "rail_timoshenko_paper"),
          ("slab_track", "slab_track_paper"), ("ballasted_track", BALLASTED)]
OMEGA = 2 * np.pi * np.geomspace(1.0, 2000.0, 48)


def central(model, preset, name, value, Omega, v, rel=1e-3):
    """Fourth-order central difference (error ~ h^4, rounding ~ 1e-16 / h)."""
    h = rel * abs(value)

    def f(dp):
        return Track.from_catalog(model, preset, {name: value + dp}).receptance(Omega, v)

    return (8 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12 * h)


@pytest.mark.parametrize("model, preset", TRACKS, ids=[t[0] for t in TRACKS])
@pytest.mark.parametrize("v", [0.0, 80.0])
def test_receptance_derivatives_match_central_differences(model, preset, v):
    track = Track.from_catalog(model, preset)
    values, gradient = track.receptance(OMEGA, v, derivatives=True)
    np.testing.assert_allclose(values, track.receptance(OMEGA, v), rtol=0,
                               atol=1e-13 * np.max(np.abs(values)))
    names = list(track.module.PARAMETERS)
    assert gradient.shape == (len(names), OMEGA.size)
    for i, name in enumerate(names):
        # two steps: the truncation error (~h^4) dominates for the masses and stiffnesses
        # at the lightly damped resonances, rounding (~1e-16 / h) elsewhere; the exact
        # derivative must agree with the better difference
        errors = []
        for rel in (1e-3, 1e-4):
            fd = central(model, preset, name, track.params[name], OMEGA, v, rel)
            scale = np.max(np.abs(fd))
            assert scale > 0
            errors.append(np.max(np.abs(gradient[i] - fd)) / scale)
        assert min(errors) <= 1e-8, (name, errors)
    # negative control: the derivative of another parameter is not this one's
    assert np.max(np.abs(gradient[0] - gradient[1])) > 1e-3 * np.max(np.abs(gradient[0]))


@pytest.mark.parametrize("v", [0.0, 80.0])
def test_deep_stack_derivatives_match_central_differences(v):
    """The four-layer slab_track_hbl (degree 16 in k: roots on the continued fraction, the
    derivatives from the entries at the poles, no expanded coefficients).  Its receptance is
    accurate to ~1e-13, so central differences cannot resolve the derivatives of its weakest
    parameters to 1e-8 of their own size (c_slab_hbl moves the receptance by 3e-6 of its
    peak per 100 %); the check is on the effect: ``|dG/dp - FD| p <= 1e-8 max |G|`` for
    every parameter (seen at most 2.7e-9), and to 1e-7 of the derivative's own size for the
    parameters that matter (effect above 1 % of the peak; seen at most 3e-8)."""
    model, preset = "slab_track_hbl", "slab_track_hbl_german"
    track = Track.from_catalog(model, preset)
    values, gradient = track.receptance(OMEGA, v, derivatives=True)
    np.testing.assert_allclose(values, track.receptance(OMEGA, v), rtol=0,
                               atol=1e-12 * np.max(np.abs(values)))
    peak = np.max(np.abs(values))
    for i, name in enumerate(track.module.PARAMETERS):
        p = track.params[name]
        fds = [central(model, preset, name, p, OMEGA, v, rel) for rel in (1e-2, 1e-3, 1e-4)]
        errors = [np.max(np.abs(gradient[i] - fd)) for fd in fds]
        assert min(errors) * p <= 1e-8 * peak, (name, errors)
        if np.max(np.abs(gradient[i])) * p > 1e-2 * peak:
            assert min(errors) <= 1e-7 * np.max(np.abs(fds[1])), name


def test_contact_force_derivatives_match_central_differences_of_simulate():
    """The passage's contact forces and their derivatives through the contact solve: the
    forces equal simulate's on the same grid, and every track parameter's derivative equals
    fourth-order central differences of simulate (the best of three steps) to 1e-8 of its
    largest value (seen: 5e-12 .. 1.2e-9).  The forces' own accuracy is ~1e-3 at the default
    tolerance; what is checked is the derivative of the same discrete passage."""
    from fourtrack.runtime.excitation.irregularity import CosineDip
    from fourtrack.runtime.passage.sensitivities import contact_force_gradient
    from fourtrack.runtime.passage.simulation import simulate
    from fourtrack.runtime.vehicle.train import Train, Vehicle

    model, preset = "slab_track", "slab_track_paper"
    track = Track.from_catalog(model, preset)
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    dip = CosineDip(start=-1.0, length=2.0, depth=1e-3)
    g = contact_force_gradient(track, train, 80.0, dip)
    sim = simulate(track, train, 80.0, dip, grid=g.grid)
    np.testing.assert_allclose(g.contact_force, sim.contact_force, rtol=0,
                               atol=1e-12 * np.abs(sim.contact_force).max())
    for i, name in enumerate(g.names):
        value = track.params[name]
        errors = []
        for rel in (1e-3, 1e-4, 1e-5):
            h = rel * abs(value)

            def f(dp, name=name, value=value):
                t = Track.from_catalog(model, preset, {name: value + dp})
                return simulate(t, train, 80.0, dip, grid=g.grid).contact_force

            fd = (8 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12 * h)
            errors.append(np.max(np.abs(g.gradient[i] - fd)) / np.max(np.abs(fd)))
        assert min(errors) <= 1e-8, (name, errors)
