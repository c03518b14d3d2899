"""Whole trains: the wave sweep against the dense solve, the grid's accuracy, the memory plan."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.passage.interaction import contact_response
from fourtrack.runtime.passage.simulation import DEFAULT_TOL, simulate
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle

V = 80.0
ROOT = Path(__file__).resolve().parents[1]


def mixed_train() -> Train:
    """Vehicles of four kinds (one with an override), one of them touching the next (two
    wheels at the same place: the offset 0 between vehicles)."""
    car = ("car_10dof", "car_10dof_paper_table3")
    return Train((
        Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper", 0.0),
        Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper", 4.0),
        Vehicle.from_catalog(*car, 10.0),
        Vehicle.from_catalog(*car, 36.4, overrides={"k1": 2.0e6}),
        Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper", 57.9),
    ))


@pytest.mark.parametrize("model, preset", [("slab_track", "slab_track_paper"),
                                           ("rail_timoshenko", "rail_timoshenko_paper"),
                                           ("slab_track_hbl", "slab_track_hbl_german")])
@pytest.mark.parametrize("shift", [0.0, 0.7])
def test_sweep_equals_dense_solve(model, preset, shift):
    """The O(m) sweep and the dense m x m solve (independent: the full track matrix from the
    Green's function at every offset) give the same wheels, forces and layers."""
    track = Track.from_catalog(model, preset)
    train = mixed_train()
    assert train.wheel_positions[10] == train.wheel_positions[11] == 57.9
    Om = 2 * np.pi * np.linspace(0.0, 2000.0, 160) - 1j * shift
    dw = CosineDip(-1.0, 2.0, 1e-3).spectrum(Om / V) / V
    sweep = contact_response(track, train, V, Om, dw)
    dense = contact_response(track, train, V, Om, dw, method="dense")
    for name in ("wheel", "force", "layers"):
        a, b = getattr(sweep, name), getattr(dense, name)
        scale = np.abs(b).max(axis=-1, keepdims=True)      # per frequency (and layer)
        assert np.all(np.abs(a - b) <= 1e-9 * scale), name


def test_sweep_chunks_do_not_change_the_result():
    from fourtrack.runtime.passage import coupling
    from fourtrack.runtime.passage.interaction import excitation

    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = mixed_train()
    Om = 2 * np.pi * np.linspace(1.0, 500.0, 100)
    poles = track.poles(Om, V)
    pos = train.wheel_positions
    args = (poles.roots, poles.residues, pos, train.vehicle_kinds(),
            lambda kind, i: train.kind_impedance(kind, Om[i]),
            lambda i: excitation(Om[i], pos, V, np.ones(i.size)))
    whole, parts = coupling.solve(*args), coupling.solve(*args, chunk=7)
    for a, b in zip(whole, parts, strict=True):
        np.testing.assert_array_equal(a, b)


def at_times(sim, t: np.ndarray, track, train, dip) -> tuple[np.ndarray, np.ndarray]:
    """Contact force and rail under the wheels of ``sim`` at arbitrary times ``t``: the
    trigonometric interpolant that the inverse FFT samples, written out as a direct sum."""
    from fourtrack.runtime.passage.simulation import irregularity_spectrum

    g = sim.grid
    r = contact_response(track, train, V, g.Omega, irregularity_spectrum(dip, g.Omega, V))
    c = np.full(r.Omega.size, 2.0)
    c[0] = 1.0
    if g.n % 2 == 0:
        c[-1] = 1.0
    out = []
    for X in (r.force, r.layers[:, 0]):
        Y = np.empty((t.size, X.shape[1]))
        for i in range(0, t.size, 50):
            E = np.exp(1j * np.outer(t[i:i + 50], r.Omega.real))
            Y[i:i + 50] = ((E @ (c[:, None] * X)).real
                           * np.exp(g.decay * t[i:i + 50])[:, None] / g.duration)
        out.append(Y)
    return out[0], out[1]


def test_default_tolerance_delivers_the_stated_accuracy():
    """The accuracy stated in ``runtime/passage/simulation.py`` at the default tolerance: the bogie
    over a 2 m dip, against the same passage at tol = 1e-6 (itself within 1.1e-4 of the
    force's peak), compared at the default grid's own samples."""
    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    dip = CosineDip(-1.0, 2.0, 1e-3)
    ref = simulate(track, train, V, dip, tol=1e-6)
    sim = simulate(track, train, V, dip)
    inside = (sim.time >= ref.time[0]) & (sim.time <= ref.time[-1])
    pick = np.nonzero(inside)[0][::4]
    force, rail = at_times(ref, sim.time[pick], track, train, dip)
    err_f = np.abs(sim.contact_force[pick] - force).max() / np.abs(force).max()
    err_r = np.abs(sim.rail_displacement[pick] - rail).max() / np.abs(rail).max()
    assert err_f < 3e-3            # measured 2.1e-3 (20 sqrt(tol) = 2e-3)
    assert err_r < DEFAULT_TOL     # measured 5e-6
    # and the test can see an error: a grid that is too coarse fails it
    coarse = simulate(track, train, V, dip, tol=1e-2)
    pick = np.nonzero((coarse.time >= ref.time[0]) & (coarse.time <= ref.time[-1]))[0]
    force, _ = at_times(ref, coarse.time[pick], track, train, dip)
    assert np.abs(coarse.contact_force[pick] - force).max() > 3e-3 * np.abs(force).max()



def test_period_shortened_by_the_vehicles_own_decay():
    """The exponential window's period counts on the response decaying by itself after the
    last wheel leaves the irregularity (rate >= the least damped vehicle mode's): four cars,
    the chosen period against the period of the window alone, on the same samples and band
    (so only the wrap-around differs); within tol / 2 of the peak, and a period that counts
    on a far faster decay is seen."""
    from dataclasses import replace

    from fourtrack.runtime.passage.simulation import (
        choose_grid,
        irregularity_spectrum,
        next_fast_len,
    )

    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train(tuple(Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", 26.4 * i)
                        for i in range(4)))
    dip = CosineDip(1.0, 2.0, 1e-3)
    grid = choose_grid(train, V, dip)
    T_out = grid.n_out * grid.dt
    window_only = np.log(2 / DEFAULT_TOL) / grid.decay
    assert grid.duration < 0.8 * window_only           # what the vehicles' decay buys

    def forces(n):
        g = replace(grid, n=n)
        resp = contact_response(track, train, V, g.Omega, irregularity_spectrum(dip, g.Omega, V))
        return g.to_time(resp.force)

    ref = forces(next_fast_len(int(window_only / grid.dt)))
    peak = np.abs(ref).max()
    assert np.abs(forces(grid.n) - ref).max() < 0.5 * DEFAULT_TOL * peak
    # a period that assumes the response dies out within 20 ms of the last wheel's passage
    short = next_fast_len(int((T_out + 0.02) / grid.dt))
    assert np.abs(forces(short) - ref).max() > 0.5 * DEFAULT_TOL * peak

MEASURE = textwrap.dedent("""
    import json, resource, sys
    from fourtrack.runtime.excitation.irregularity import CosineDip
    from fourtrack.runtime.passage.simulation import choose_grid, passage_memory, simulate
    from fourtrack.runtime.track.track import Track
    from fourtrack.runtime.vehicle.train import Train, Vehicle
    cars, tol = int(sys.argv[1]), float(sys.argv[2])
    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train(tuple(Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", 26.4 * i)
                        for i in range(cars)))
    dip = CosineDip(1.0, 2.0, 1e-3)
    estimate = passage_memory(track, train, choose_grid(train, 80.0, dip, tol), 1, 0)
    simulate(track, train, 80.0, dip, tol=tol, points=[10.0])
    try:   # the high-water mark of this process image (ru_maxrss may be the parent's after fork)
        peak = [int(l.split()[1]) * 1024 for l in open("/proc/self/status")
                if l.startswith("VmHWM")][0]
    except OSError:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"estimate": estimate, "peak": peak}))
""")


@pytest.mark.parametrize("cars, tol", [(1, 1e-6), (2, 1e-4), (8, 1e-4)])
def test_memory_estimate_within_a_factor_two(cars, tol):
    """The memory plan's estimate against the measured peak resident memory of the same
    passage in a fresh process (ru_maxrss)."""
    out = subprocess.run([sys.executable, "-c", MEASURE, str(cars), str(tol)],
                         capture_output=True, text=True, check=True, timeout=300)
    got = json.loads(out.stdout)
    assert 0.5 < got["estimate"] / got["peak"] < 2.0, got


LIMITED = textwrap.dedent("""
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, 4 * 2**30))
    from fourtrack.cli import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("edit, driver", [
    ("points = [1.0e6]", "to cover the fixed points at x = 1e+06"),
    ("points = [0.0]\ntime_range = [-1000.0, 1000.0]", "time_range = [-1000, 1000] s"),
    ("points = [0.0]\ntolerance = 1.0e-12", "tolerance 1e-12"),
])
def test_huge_studies_are_refused_before_allocating(tmp_path, edit, driver):
    """Under a 4 GiB address-space limit and a 2 GiB budget, studies that would need
    hundreds of GiB end with exit 2 and the memory plan's message, not a MemoryError or the
    system's out-of-memory killer, and write nothing."""
    text = (ROOT / "examples" / "bogie_dip.toml").read_text()
    text = text.replace("tolerance = 1.0e-5\n", "").replace("points = [0.0]", edit)
    (tmp_path / "s.toml").write_text(text)
    env = dict(os.environ, FOURTRACK_MEMORY_GB="2")
    out = subprocess.run([sys.executable, "-c", LIMITED, "run", str(tmp_path / "s.toml"),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 2, out.stderr
    assert "over the memory budget of 2 GiB" in out.stderr and driver in out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "out").exists()


def test_track_and_vehicle_equations_hold_for_a_train():
    """What the contact residual cannot see: the rail under every wheel of a train of two
    vehicles (the sweep carries the coupling between them) is the sum of all contact forces times the Green's function computed by the second
    method (adaptive quadrature, no poles), and every vehicle's DOFs satisfy its own
    equations of motion, ``Z(Omega) u = [0; -N]``."""
    from fourtrack.runtime.track.quadrature import greens_function_quad

    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),
                   Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper", 7.0)))
    Om = 2 * np.pi * np.array([3.0, 47.0, 310.0])
    resp = contact_response(track, train, V, Om, np.ones(Om.size))
    l = train.wheel_positions
    offsets = np.unique(np.round(l[None, :] - l[:, None], 9))
    G = {xi: greens_function_quad(track.module, track.params, float(xi), Om, V)
         for xi in offsets}
    rail = np.stack([sum(G[np.round(l[j] - l[i], 9)] * resp.force[:, j] for j in range(l.size))
                     for i in range(l.size)], axis=1)
    assert np.abs(rail - resp.rail).max() <= 1e-7 * np.abs(resp.rail).max()
    for veh, s, dofs in zip(train.vehicles, train.wheel_slices,
                            train.vehicle_dofs(Om, resp.wheel), strict=True):
        Z = veh.module.impedance(Om, veh.params)
        lhs = (Z @ dofs[..., None])[..., 0]
        rhs = np.zeros_like(lhs)
        rhs[:, veh.n_free:] = -resp.force[:, s]
        assert np.abs(lhs - rhs).max() <= 1e-9 * np.abs(resp.force).max()


def test_small_solves_pivot():
    """The sweep's vectorised small solves against LAPACK, on matrices that need row swaps
    (zeros on the diagonal) and on random ones."""
    from fourtrack.runtime.passage.coupling import _lin_solve, _mm

    rng = np.random.default_rng(1)
    M = rng.normal(size=(64, 5, 5)) + 1j * rng.normal(size=(64, 5, 5))
    M[:32, np.arange(5), np.arange(5)] = 0.0
    B = rng.normal(size=(64, 5, 3)) + 1j * rng.normal(size=(64, 5, 3))
    X = _lin_solve(np.moveaxis(M, 0, -1).copy(), np.moveaxis(B, 0, -1).copy())
    np.testing.assert_allclose(np.moveaxis(X, -1, 0), np.linalg.solve(M, B), rtol=0,
                               atol=1e-10 * np.abs(np.linalg.solve(M, B)).max())
    np.testing.assert_allclose(np.moveaxis(_mm(np.moveaxis(M, 0, -1), np.moveaxis(B, 0, -1)),
                                           -1, 0), M @ B, rtol=1e-13, atol=1e-13)
