"""Passages on the ground: the tabulated ground stiffness against the strip integral, the
moving harmonic load's Green's functions against an independent quadrature, the moving
constant load and the receptance at rest, the interpolation over frequency against direct
values, and the whole passage against the residue method on a Kelvin–Voigt foundation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.ground import moving_green
from fourtrack.runtime.ground import passage as ground_passage
from fourtrack.runtime.ground import stiffness as ground
from fourtrack.runtime.ground import track_on_ground as tog
from fourtrack.runtime.ground.soil import load_soil
from fourtrack.runtime.passage import simulation
from fourtrack.runtime.resources import ResourceError
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle


@pytest.fixture(scope="module")
def mezher():
    """The ballasted track of Mezher et al. (2016) on soil profile 3 and its stiffness table."""
    track = Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher")
    tg = tog.TrackOnGround(track, load_soil("mezher_profile_3"), 3.0)
    return tg, moving_green.stiffness_table(tg)


@pytest.fixture(scope="module")
def bogie():
    return Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))


def test_stiffness_table_against_the_strip_integral(mezher):
    """The table against :func:`ground.equivalent_stiffness` (itself within 1e-5 of
    QUADPACK) at random points over the table's range, both signs of ``omega``: within
    1e-3 below 300 rad/s and 5e-3 above (the strip's edge waves), as its docstring states
    (seen 5e-4 and 3.5e-3)."""
    tg, table = mezher
    rng = np.random.default_rng(7)
    n = 600
    k = np.exp(rng.uniform(np.log(1e-4), np.log(moving_green.GROUND_REACH), n))
    w = np.exp(rng.uniform(np.log(1e-2), np.log(moving_green.OMEGA_TABLE), n))
    w = w * rng.choice([-1.0, 1.0], n)
    err = np.abs(table(k, w) / ground.equivalent_stiffness(tg.soil.layers, k, w, 3.0) - 1)
    low = np.abs(w) < 300
    assert err[low].max() < 1e-3
    assert err[~low].max() < 5e-3


def _reference(tg, v, Omega, xi, layer=0):
    """``G(xi, Omega, v)`` by a rule of its own, the ground's stiffness computed afresh at
    every node (no table): Gauss–Legendre 8 on one panel to 1e-3 rad/m and geometric panels
    (ratio 1.03) to 40 rad/m, an edge at ``k = Omega / v`` (where ``omega`` changes sign),
    the ``k^-4`` tail beyond.  (Checked once against QUADPACK over ``k``: the package's
    values agreed with both to 3e-5 of the point receptance at 30 and 300 rad/s, 70 m/s.)"""
    edges = np.unique(np.concatenate([[0.0], np.geomspace(1e-3, 40.0, 360), [Omega / v]]))
    t, wt = np.polynomial.legendre.leggauss(8)
    half = 0.5 * np.diff(edges)[:, None]
    k = (0.5 * (edges[1:] + edges[:-1])[:, None] + half * t).ravel()
    wk = (half * wt).ravel()
    total = 0.0
    for sign in (1.0, -1.0):
        f = tg.kernel(k, Omega - sign * v * k, layer)
        total = total + (f * wk) @ np.exp(1j * sign * np.outer(k, xi))
        f_end = tg.kernel(np.array([40.0]), np.array([Omega - sign * v * 40.0]), layer)
        total = total + 40.0 * f_end * tog._e4(sign * 40.0 * np.asarray(xi))
    return total / (2 * np.pi)


def test_moving_receptance_against_an_independent_quadrature(mezher):
    """Rail under the load and 2.5 m ahead and behind at 70 m/s (near the soil's critical
    speed), 300 rad/s: within 1e-4 of the point receptance (the table's accuracy; seen
    3e-5)."""
    tg, table = mezher
    Omega = 300.0
    xi = np.array([0.0, 2.5, -2.5])
    G = moving_green.moving_receptance(tg, 70.0, [Omega], xi, table)[0, 0]
    ref = _reference(tg, 70.0, Omega, xi)
    assert np.abs(G - ref).max() < 1e-4 * abs(ref[0])


def test_zero_frequency_is_the_moving_constant_load(mezher):
    """At ``Omega = 0`` the Green's functions are the moving load's, which
    :func:`track_on_ground.moving_load` computes on its own rule and tables: rail and
    ballast within 1e-5 (seen 2e-6 and 5e-6), and real."""
    tg, table = mezher
    xi = np.array([0.0, 2.5, -2.5, 10.0])
    G = moving_green.moving_receptance(tg, 70.0, [0.0], xi, table)[0]
    for layer in (0, 2):
        ref = tog.moving_load(tg, [70.0], xi, layer=layer)[0]
        assert np.abs(G[layer] - ref).max() < 1e-5 * np.abs(ref).max()
    assert np.abs(G.imag).max() < 1e-12 * np.abs(G).max()


def test_slow_load_is_the_receptance_at_rest(mezher):
    """As ``v -> 0`` the moving harmonic load stands still: at 1 mm/s, 30 and 300 rad/s,
    within 1e-4 of :func:`track_on_ground.receptance_at_rest` (its own rule, tables at the
    exact frequencies)."""
    tg, table = mezher
    Omega = np.array([30.0, 300.0])
    xi = np.array([0.0, 1.5])
    G = moving_green.moving_receptance(tg, 1e-3, Omega, xi, table)[:, 0]
    ref = tog.receptance_at_rest(tg, Omega, xi)
    assert np.abs(G - ref).max() < 1e-4 * np.abs(ref).max()


def test_interpolation_over_frequency_meets_its_tolerance(mezher, bogie):
    """The spline through the adaptive nodes against values computed directly at FFT
    frequencies between nodes, at 100 m/s (above the top layer's shear wave speed, where the
    Green's functions are sharpest near Omega = 0): within 1e-5 of the peak."""
    tg, table = mezher
    dip = CosineDip(start=10.0, length=2.0, depth=1e-3)
    grid = ground_passage.passage_grid(bogie, 100.0, dip)
    Omega = grid.Omega[:grid.Omega.size // 4]
    xi = np.array([0.0, 2.5, -2.5])
    spline = moving_green.receptance_spline(tg, 100.0, Omega, xi, table)
    x = spline.x
    at = np.searchsorted(Omega, x)                     # the nodes' indices in Omega
    gaps = np.nonzero(np.diff(at) > 1)[0]
    picks = gaps[np.linspace(0, gaps.size - 1, 40).astype(int)]
    between = Omega[(at[picks] + at[picks + 1]) // 2]
    assert not np.any(np.isin(between, x))
    direct = moving_green.moving_receptance(tg, 100.0, between, xi, table)
    peak = np.abs(spline(x)).max(axis=(0, 2))
    err = (np.abs(spline(between) - direct).max(axis=-1) / peak).max()
    assert err < 1e-5


@pytest.mark.parametrize("v", [40.0, 100.0])
def test_passage_on_a_kelvin_voigt_foundation_is_the_residue_methods(bogie, v):
    """The whole passage (adaptive quadrature, interpolation over frequency, dense contact
    solve, plain window) with the ground replaced by the Kelvin–Voigt foundation of
    ``rail_euler`` (a rational kernel, whose Green's functions the residue method takes
    exactly) against :func:`simulation.simulate` on the same grid: forces, wheels, rail,
    every vehicle DOF and the dead load under the wheels within 1e-7 of their peaks (seen
    3e-9)."""
    kv = Track.from_catalog("rail_euler", "rail_euler_paper")
    p = kv.params
    beam = Track.from_catalog("rail_euler_ground",
                              {"EI_rail": p["EI_rail"], "rhoA_rail": p["rhoA_rail"]})
    tg = tog.TrackOnGround(beam, load_soil("soft_half_space"), 1.0)

    def support(k, omega):       # the whole strip's stiffness: twice the half track's
        return 2.0 * (p["k_support"] + 1j * np.asarray(omega) * p["c_support"]) + 0 * k

    dip = CosineDip(start=10.0, length=2.0, depth=1e-3)
    grid = ground_passage.passage_grid(bogie, v, dip)
    with pytest.warns() if v > 90 else _nothing():
        a = ground_passage.simulate(tg, bogie, v, dip, grid=grid, table=support)
        b = simulation.simulate(kv, bogie, v, dip, grid=grid)
    np.testing.assert_allclose(a.time, b.time, rtol=0, atol=1e-12)
    for name in ("contact_force", "wheel_displacement", "rail_displacement"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() < 1e-7 * np.abs(y).max(), name
    for x, y in zip(a.vehicle_dofs, b.vehicle_dofs, strict=True):
        assert np.abs(x - y).max() < 1e-7 * np.abs(y).max()
    np.testing.assert_allclose(a.rail_dead_load, b.rail_dead_load, rtol=1e-7)


def test_steady_state_on_a_kelvin_voigt_foundation_is_the_residue_methods(bogie):
    """The harmonic profile's steady state, the ground replaced by ``rail_euler``'s
    Kelvin–Voigt foundation, against :func:`simulation.steady_state` (residues): forces,
    wheels, rail and dead load within 1e-7 (one frequency: the quadrature's own error)."""
    from fourtrack.runtime.excitation.irregularity import Harmonic

    kv = Track.from_catalog("rail_euler", "rail_euler_paper")
    p = kv.params
    beam = Track.from_catalog("rail_euler_ground",
                              {"EI_rail": p["EI_rail"], "rhoA_rail": p["rhoA_rail"]})
    tg = tog.TrackOnGround(beam, load_soil("soft_half_space"), 1.0)

    def support(k, omega):
        return 2.0 * (p["k_support"] + 1j * np.asarray(omega) * p["c_support"]) + 0 * k

    wave = Harmonic(wavelength=0.8, amplitude=2e-5)
    a = ground_passage.steady_state(tg, bogie, 60.0, wave, table=support)
    b = simulation.steady_state(kv, bogie, 60.0, wave, time=a.time)
    for name in ("contact_force", "wheel_displacement", "rail_displacement"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() < 1e-7 * np.abs(y).max(), name
    np.testing.assert_allclose(a.rail_dead_load, b.rail_dead_load, rtol=1e-7)


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_ground_passage_refuses_what_it_cannot_compute(mezher, bogie, monkeypatch):
    tg, table = mezher
    dip = CosineDip(start=10.0, length=2.0, depth=1e-3)
    expo = simulation.choose_grid(bogie, 70.0, dip)
    with pytest.raises(tog.GroundError, match="plain window"):
        ground_passage.simulate(tg, bogie, 70.0, dip, grid=expo, table=table)
    stiff = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper",
                                        overrides={"c1": 0.0, "c2": 0.0}),))
    with pytest.raises(tog.GroundError, match="undamped.*give the suspension some damping"):
        ground_passage.passage_grid(stiff, 70.0, dip)
    monkeypatch.setenv("FOURTRACK_MEMORY_GB", "0.01")
    with pytest.raises(ResourceError, match="on the ground"):
        ground_passage.simulate(tg, bogie, 70.0, dip, table=table)


DIP_ON_SOIL = """
[track]
model = "ballasted_track_ground"
parameters = "ballasted_track_ground_mezher"
[soil]
parameters = "mezher_profile_3"
contact_width = 3.0
[[vehicles]]
model = "bogie_5dof"
parameters = "bogie_5dof_paper"
[motion]
speed = 40.0
[irregularity]
{irregularity}
{output}
"""
DIP = 'type = "cosine_dip"\nstart = 10.0\nlength = 2.0\ndepth = 1.0e-3'


def test_run_on_a_soil(tmp_path, capsys):
    """``fourtrack run`` on a soil: the passage's JSON; nothing moves before the leading
    wheel reaches the dip (causality, which the plain window does not impose); the wheel
    follows the dip (contact residual below 1e-4 of its depth); the static loads are the
    weight of the car body share, bogie frame and wheelsets on the two wheels.  At a fixed
    point, at the instant each wheel passes it, the rail's dynamic deflection is the rail's
    under that wheel (the fixed frame's aligned sums against the moving frame's quadrature:
    2e-3 of its peak) and its dead load is the wheel's (the moving constant loads' rule
    against the Green's functions at ``Omega = 0``: 1e-4)."""
    from scipy.interpolate import CubicSpline

    from fourtrack.cli import main

    path = tmp_path / "s.toml"
    path.write_text(DIP_ON_SOIL.format(irregularity=DIP, output="[output]\npoints = [11.0]"))
    assert main(["run", str(path), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    t = np.array(doc["time_s"])
    force = np.array([w["contact_force_N"] for w in doc["wheels"]]).T    # (time, wheel)
    before = t < 10.0 / 40.0 - 0.005
    assert before.sum() > 100
    assert np.abs(force[before]).max() < 1e-3 * np.abs(force).max()
    assert doc["contact_residual_m"] < 1e-4 * 1e-3
    p = Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper").params
    weight = (p["m_c"] + p["m_b"] + 2 * p["m_w"]) * 9.81     # a quarter car on a bogie
    assert sum(w["static_load_N"] for w in doc["wheels"]) == pytest.approx(weight, rel=1e-9)
    point = doc["points"][0]
    at_point = CubicSpline(t, point["rail_displacement_m"])
    dead = CubicSpline(t, point["rail_dead_load_m"])
    peak = max(np.abs(w["rail_displacement_m"]).max() for w in doc["wheels"])
    for w in doc["wheels"]:
        passing = (11.0 + w["position_m"]) / 40.0
        under = CubicSpline(t, w["rail_displacement_m"])(passing)
        assert abs(at_point(passing) - under) <= 2e-3 * peak
        assert dead(passing) == pytest.approx(w["rail_dead_load_m"], rel=1e-4)


def test_snapshots_on_a_soil_are_the_layers_under_the_wheels(mezher, bogie):
    """A snapshot of every layer at an instant of the passage (the fixed frame's aligned
    sums, summed over frequency first) at the wheels' positions against the passage's own
    layers under the wheels (the moving frame's quadrature): within 2e-3 of each layer's
    peak; the dead load's snapshot of the rail there against the wheels' (1e-4)."""
    tg, table = mezher
    v, dip = 70.0, CosineDip(10.0, 2.0, 1e-3)
    grid = ground_passage.passage_grid(bogie, v, dip)
    t0 = np.floor(grid.t0 / grid.dt + 1e-9) * grid.dt          # as simulate places it
    n = int(round((0.2 - t0) / grid.dt))
    ts = t0 + n * grid.dt
    pos = bogie.wheel_positions
    sim = ground_passage.simulate(tg, bogie, v, dip, grid=grid, table=table,
                                  snapshot_times=[ts], snapshot_x=v * ts - pos)
    assert sim.time[n] == pytest.approx(ts, abs=1e-12)
    for layer in range(sim.layer_displacement.shape[1]):
        peak = np.abs(sim.layer_displacement[:, layer]).max()
        np.testing.assert_allclose(sim.snapshots[0, layer], sim.layer_displacement[n, layer],
                                   rtol=0, atol=2e-3 * peak)
    np.testing.assert_allclose(sim.snapshot_dead_load[0, 0], sim.rail_dead_load, rtol=1e-4)


@pytest.mark.parametrize(("irregularity", "output", "named"), [
    ('type = "harmonic"\nwavelength = 2.0\namplitude = 1e-4', "[output]\npoints = [0.0]",
     "fixed points"),
    ('type = "harmonic"\nwavelength = 2.0\namplitude = 1e-4',
     "[output]\nsnapshot_times = [0.1]\nsnapshot_x = [0.0, 10.0, 11]", "snapshots"),
    (DIP, "[output]\nground_points = [[0.0, 10.0]]", "ground points"),
])
def test_a_soil_study_refuses_what_it_does_not_compute(tmp_path, irregularity, output, named):
    from fourtrack.study.plan import plan_passages
    from fourtrack.study.scenario import load_scenario

    path = tmp_path / "s.toml"
    path.write_text(DIP_ON_SOIL.format(irregularity=irregularity, output=output))
    with pytest.raises(tog.GroundError, match=named):
        plan_passages(load_scenario(path))


def test_ground_vibration_of_a_dip_passage(tmp_path, capsys):
    """``fourtrack ground-vibration`` with a dip: the dynamic forces' part is reported and
    included; the ground 8 m out is still (to 2e-3 of its peak) until the leading wheel
    reaches the dip and the fastest wave has crossed; the contact force exceeds the static
    load.  Refused: points on the strip, a harmonic profile, wheel irregularities."""
    from fourtrack.cli import main
    from fourtrack.study import ground_vibration
    from fourtrack.study.scenario import load_scenario

    path = tmp_path / "s.toml"
    path.write_text(DIP_ON_SOIL.format(irregularity=DIP,
                                       output="[output]\nground_points = [[11.0, 8.0]]"))
    assert main(["ground-vibration", str(path), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["excitation"].startswith("static wheel loads and the dynamic contact forces")
    r = doc["results"][0]
    t, dyn = np.array(r["time_s"]), np.array(r["dynamic_displacement_m"][0])
    c_p = max(layer.pressure_wave_speed for layer in load_soil("mezher_profile_3").layers)
    quiet = t < 10.0 / 40.0 + np.hypot(1.0, 8.0 - 1.5) / c_p - 0.02
    assert np.abs(dyn[quiet]).max() <= 2e-3 * np.abs(dyn).max()
    assert np.abs(dyn).max() > 0
    static = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),)
                   ).static_wheel_loads()
    assert np.all(np.array(r["max_contact_force_n"]) > static)
    for output, named in (("[output]\nground_points = [[11.0, 2.0]]", "contact strip"),):
        path.write_text(DIP_ON_SOIL.format(irregularity=DIP, output=output))
        with pytest.raises(tog.GroundError, match=named):
            ground_vibration.study(load_scenario(path))
    harmonic = 'type = "harmonic"\nwavelength = 2.0\namplitude = 1e-4'
    path.write_text(DIP_ON_SOIL.format(irregularity=harmonic,
                                       output="[output]\nground_points = [[0.0, 8.0]]"))
    with pytest.raises(tog.GroundError, match="never ends"):
        ground_vibration.study(load_scenario(path))
    flat = ("[output]\nground_points = [[0.0, 8.0]]\n[[wheel_irregularities]]\nwheel = 1\n"
            'type = "flat"\nlength = 0.05\nradius = 0.46\n')
    path.write_text(DIP_ON_SOIL.format(irregularity=DIP, output=flat))
    with pytest.raises(tog.GroundError, match="wheel irregularities"):
        ground_vibration.study(load_scenario(path))


MEASURE = """
import json, resource
from fourtrack.runtime.ground import passage as ground_passage, track_on_ground
from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.ground.soil import load_soil
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle
tg = track_on_ground.TrackOnGround(
    Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher"),
    load_soil("mezher_profile_3"), 3.0)
train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
dip = CosineDip(10.0, 2.0, 1e-3)
estimate = ground_passage.passage_memory(tg, train, ground_passage.passage_grid(train, 70.0, dip))
ground_passage.simulate(tg, train, 70.0, dip)
peak = [int(l.split()[1]) * 1024 for l in open("/proc/self/status") if l.startswith("VmHWM")][0]
print(json.dumps({"estimate": estimate, "peak": peak}))
"""


def test_memory_estimate_of_a_passage_on_the_ground():
    """The memory plan's estimate against the measured peak resident memory of the passage
    in a fresh process: not below it by more than 10 %, not above twice it (measured: 287 MB
    against 221-250 MB on one thread, 354 MB against 320-336 MB on two)."""
    import os
    import subprocess
    import sys

    # a fresh process: not one limited to a thread by what an earlier test (Dask) left in
    # this one's environment (measured: 1 thread peaks at 221-250 MB, 2 threads at 330 MB)
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", MEASURE], capture_output=True, text=True,
                         check=True, timeout=300, env=env)
    got = json.loads(out.stdout)
    assert 0.9 < got["estimate"] / got["peak"] < 2.0, got


def test_sweep_metrics_that_need_poles_are_refused_on_a_soil(tmp_path):
    from fourtrack.study.scenario import load_scenario
    from fourtrack.sweeps import metrics

    path = tmp_path / "s.toml"
    path.write_text(DIP_ON_SOIL.format(irregularity=DIP, output=""))
    sc = load_scenario(path)
    assert set(metrics.shapes(sc, ["peak_contact_force"], "sweep")) == {"peak_contact_force"}
    for name in ("max_slab_displacement", "critical_speed"):
        with pytest.raises(ValueError, match=f"{name} is not computed on a soil"):
            metrics.shapes(sc, [name], "sweep")
