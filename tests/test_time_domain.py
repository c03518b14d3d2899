"""An independent route to a passage: the vehicle's own equations of motion integrated in
time (``scipy.integrate.solve_ivp``) on a track so stiff that the wheels follow the
irregularity, against the Fourier passage on that track.  Nothing of the frequency-domain
machinery is shared: not the impedance ``K*``, the delays, the irregularity's transform,
the window or the inverse FFT; only the mass, damping and stiffness matrices (themselves
checked against sympy in ``tests/test_vehicle_symbolic.py``)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.passage.simulation import simulate
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle

V = 80.0


def dip_and_derivatives(dip: CosineDip, x: np.ndarray):
    """``dw, dw/dx, d2w/dx2`` of the cosine dip, written out."""
    u = (np.asarray(x, dtype=float) - dip.start) / dip.length
    inside = (u >= 0) & (u <= 1)
    a = 2 * np.pi / dip.length
    half = dip.depth / 2
    return (np.where(inside, half * (1 - np.cos(2 * np.pi * u)), 0.0),
            np.where(inside, half * a * np.sin(2 * np.pi * u), 0.0),
            np.where(inside, half * a**2 * np.cos(2 * np.pi * u), 0.0))


def ode_contact_forces(vehicle: Vehicle, dip: CosineDip, t: np.ndarray) -> np.ndarray:
    """Contact forces (N, positive downward on the rail) of a vehicle whose wheels ride
    exactly on ``dw(v t - l_i)``: ``M u'' + C u' + K u = [0; -N]`` with the free DOFs
    integrated (DOP853, rtol 1e-12) piecewise between the instants where ``dw''`` jumps."""
    mod, p = vehicle.module, vehicle.params
    M, C, K = mod.mass_matrix(p), mod.damping_matrix(p), mod.stiffness_matrix(p)
    r = len(mod.DOFS) - mod.N_CONTACT
    l = vehicle.wheel_positions()

    def wheels(time):
        w, w1, w2 = dip_and_derivatives(dip, V * np.atleast_1d(time)[:, None] - l[None, :])
        return w, V * w1, V**2 * w2

    def free_accel(time, u, ud):
        w, wd, wdd = (q[0] for q in wheels(time))
        f = -(M[:r, r:] @ wdd + C[:r, r:] @ wd + K[:r, r:] @ w)
        return np.linalg.solve(M[:r, :r], f - C[:r, :r] @ ud - K[:r, :r] @ u)

    def rhs(time, y):
        return np.concatenate([y[r:], free_accel(time, y[:r], y[r:])])

    jumps = np.sort(np.concatenate([(np.array(dip.extent)[:, None] + l[None, :]).ravel() / V]))
    edges = np.unique(np.concatenate([[t[0]], jumps[(jumps > t[0]) & (jumps < t[-1])],
                                      [t[-1]]]))
    y = np.zeros(2 * r)
    states = np.zeros((t.size, 2 * r))
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (t >= a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-16,
                        t_eval=t[sel], max_step=(b - a) / 50)
        states[sel] = sol.y.T
        y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-16,
                      max_step=(b - a) / 50).y[:, -1]
    u, ud = states[:, :r], states[:, r:]
    udd = np.array([free_accel(ti, ui, vi) for ti, ui, vi in zip(t, u, ud, strict=True)])
    w, wd, wdd = wheels(t)
    return -(udd @ M[r:, :r].T + ud @ C[r:, :r].T + u @ K[r:, :r].T
             + wdd @ M[r:, r:].T + wd @ C[r:, r:].T + w @ K[r:, r:].T)


@pytest.fixture(scope="module")
def stiff_track():
    # the paper's rail on supports 3e7 times stiffer than its pads: the track's resonance
    # with a wheelset is near 27 kHz, so the rail moves 1e-5 of the dip or less
    return Track.from_catalog("rail_euler", "rail_euler_paper",
                              {"k_support": 1e15, "c_support": 1e8})


@pytest.mark.parametrize("model, preset, dip, overrides", [
    ("quarter_car_3dof", "quarter_car_3dof_paper", CosineDip(-10.0, 20.0, 1e-3), {}),
    ("bogie_5dof", "bogie_5dof_paper", CosineDip(-1.0, 2.0, 1e-3), {}),
    # an undamped suspension never comes to rest: the exponential window does not need it to
    ("quarter_car_3dof", "quarter_car_3dof_paper", CosineDip(-10.0, 20.0, 1e-3),
     {"c1": 0.0, "c2": 0.0}),
])
def test_fourier_passage_equals_time_integration(stiff_track, model, preset, dip, overrides):
    """The contact forces of both routes agree to 3e-3 of the peak at the default tolerance
    (1.7e-3 and 1.9e-3 seen), 50 samples or more away from the instants where the dip's
    curvature jumps.  On a rigid track the force jumps there (the wheel's acceleration
    does), which a truncated Fourier series can only ring around (Gibbs); finer grids also
    resolve the stiff track's own resonance with the wheel (27 kHz), which the rigid-track
    integration does not have, so the comparison is made at the default grid only."""
    vehicle = Vehicle.from_catalog(model, preset, overrides=overrides)
    sim = simulate(stiff_track, Train((vehicle,)), V, dip)
    step = max(1, sim.time.size // 2000)
    t, fourier = sim.time[::step], sim.contact_force[::step]
    ode = ode_contact_forces(vehicle, dip, t)
    jumps = (np.array(dip.extent)[:, None] + vehicle.wheel_positions()[None, :]).ravel() / V
    away = np.min(np.abs(t[:, None] - jumps[None, :]), axis=1) > 50 * sim.grid.dt
    peak = np.abs(ode).max()
    assert away.sum() > 0.4 * t.size
    assert np.abs(fourier - ode)[away].max() < 3e-3 * peak
    # and the check can fail: a 1 % error in the wheelset's mass is seen
    heavier = Vehicle.from_catalog(model, preset,
                                   overrides={**overrides, "m_w": 1.01 * vehicle.params["m_w"]})
    assert np.abs(ode_contact_forces(heavier, dip, t) - ode)[away].max() > 3e-3 * peak
