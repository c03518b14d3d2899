"""Sweeps: every point equals its scenario run alone, Dask equals in-process, a killed sweep
resumes to the same Dataset, failures are recorded, validation refuses before running, and
the sensitivity indices match functions whose indices are known."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from fourtrack.study import results
from fourtrack.study.scenario import load_scenario
from fourtrack.sweeps.design import RandomDesign, RandomParameter
from fourtrack.sweeps.file import load_sweep
from fourtrack.sweeps.keys import SweepError
from fourtrack.sweeps.run import run_sweep
from fourtrack.sweeps.sensitivity import morris, sobol

BASE = """
[base.track]
model = "rail_euler"
parameters = "rail_euler_paper"
[[base.vehicles]]
model = "quarter_car_3dof"
parameters = "quarter_car_3dof_paper"
[base.motion]
speed = 40.0
[base.irregularity]
type = "cosine_dip"
start = -0.5
length = 1.0
depth = 2.0e-4
"""
AXES = """
[[axes]]
key = "motion.speed"
values = [40.0, 80.0]
[[axes]]
key = "track.overrides.k_support"
values = [5.0e7, 2.0e8]
"""
METRICS = """
[output]
metrics = ["peak_contact_force", "min_contact_force", "rms_contact_force",
           "max_rail_displacement", "dynamic_amplification"]
"""


def write(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_point_equals_its_scenario_run_alone(tmp_path):
    """Each point's metrics equal the scenario written out by hand and run alone, bit for
    bit (the metrics computed here with numpy from the study's Dataset)."""
    ds = run_sweep(write(tmp_path, BASE + AXES + METRICS), workers=0)
    assert ds.peak_contact_force.dims == ("motion_speed", "track_overrides_k_support", "wheel")
    for i, v in enumerate((40.0, 80.0)):
        for j, k in enumerate((5.0e7, 2.0e8)):
            text = (BASE.replace("[base.", "[").replace("[[base.", "[[")
                    .replace("speed = 40.0", f"speed = {v!r}")
                    + f"[track.overrides]\nk_support = {k!r}\n")
            sc = load_scenario(write(tmp_path, text, f"alone_{i}{j}.toml"))
            alone = results.run(sc)
            total = (alone.static_load + alone.contact_force).transpose(
                "speed", "time", "wheel").values[0]                         # (time, wheel)
            point = ds.isel(motion_speed=i, track_overrides_k_support=j)
            assert np.array_equal(point.peak_contact_force.values, total.max(axis=0))
            assert np.array_equal(point.min_contact_force.values, total.min(axis=0))
            dyn = alone.contact_force.values[0]
            assert np.array_equal(point.rms_contact_force.values,
                                  np.sqrt(np.mean(dyn ** 2, axis=0)))
            rail = (alone.rail_dead_load.values[0] + alone.rail_displacement.values[0])
            assert np.array_equal(point.max_rail_displacement.values, rail.max(axis=0))
            assert np.array_equal(point.dynamic_amplification.values,
                                  total.max(axis=0) / alone.static_load.values)
            assert point.failure.item() == ""
    # the stiffer support and the higher speed give the larger force (a physical sanity check)
    f = ds.peak_contact_force.values[..., 0]
    assert f[1, 1] > f[1, 0] and f[1, 1] > f[0, 1]


def test_local_cluster_equals_in_process(tmp_path):
    """The same sweep on a Dask LocalCluster of two workers and in this process: identical."""
    path = write(tmp_path, BASE + AXES + METRICS + "batch = 1\n")
    here = run_sweep(path, workers=0)
    dask = run_sweep(path, workers=2)
    xr.testing.assert_identical(here, dask)


def test_killed_sweep_resumes_to_the_same_dataset(tmp_path):
    """A sweep killed (SIGKILL) after some chunks resumes: finished chunks are not computed
    again (same bytes, same mtime) and the Dataset equals an uninterrupted run's."""
    text = (BASE + "[[axes]]\nkey = \"track.overrides.k_support\"\nvalues = ["
            + ", ".join(f"{k:.3e}" for k in np.geomspace(5e7, 2e8, 12)) + "]\n"
            + METRICS + "batch = 1\n")
    path = write(tmp_path, text)
    store = tmp_path / "store"
    proc = subprocess.Popen([sys.executable, "-m", "fourtrack.cli", "sweep", str(path),
                             "--out", str(store), "--workers", "0", "--no-plots"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    chunks = store / "chunks"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if chunks.is_dir() and len(list(chunks.glob("chunk-*.nc"))) >= 2:
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: (p.stat().st_mtime_ns, p.read_bytes())
              for p in chunks.glob("chunk-*.nc")}
    assert 2 <= len(before) < 12, "the kill must come half-way for this test to mean anything"
    with pytest.raises(SweepError, match="holds a sweep already"):
        run_sweep(path, out=store, workers=0)
    resumed = run_sweep(path, out=store, workers=0, resume=True)
    for name, (mtime, data) in before.items():
        p = chunks / name
        assert (p.stat().st_mtime_ns, p.read_bytes()) == (mtime, data)
    assert len(list(chunks.glob("chunk-*.nc"))) == 12
    fresh = run_sweep(path, out=tmp_path / "fresh", workers=0)
    xr.testing.assert_identical(resumed, fresh)
    xr.testing.assert_identical(xr.load_dataset(store / "sweep.nc", engine="scipy"), fresh)
    # a store answers only for its own sweep
    other = write(tmp_path, text.replace("depth = 2.0e-4", "depth = 3.0e-4"), "other.toml")
    with pytest.raises(SweepError, match="holds a different sweep"):
        run_sweep(other, out=store, workers=0, resume=True)


def test_a_failing_point_is_recorded_and_the_rest_completes(tmp_path):
    """At 10 m/s the given time window starts after the wheel has reached the dip (a
    WindowError only in combination with that speed): recorded, NaN metrics; the other
    points are computed."""
    text = (BASE + "[base.output]\ntime_range = [-0.04, 0.2]\n"
            + "[[axes]]\nkey = \"motion.speed\"\nvalues = [10.0, 40.0, 80.0]\n" + METRICS)
    ds = run_sweep(write(tmp_path, text), workers=0)
    assert "t_start" in ds.failure.values[0] and "WindowError" in ds.failure.values[0]
    assert np.isnan(ds.peak_contact_force.values[0]).all()
    assert list(ds.failure.values[1:]) == ["", ""]
    assert np.isfinite(ds.peak_contact_force.values[1:]).all()


def test_cli_json_contract(tmp_path):
    path = write(tmp_path, BASE + AXES + METRICS)
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "sweep", str(path),
                          "--workers", "0", "--format", "json"],
                         capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert data["axes"] == [{"key": "motion.speed", "values": [40.0, 80.0]},
                            {"key": "track.overrides.k_support", "values": [5.0e7, 2.0e8]}]
    assert set(data["metrics"]) == {"peak_contact_force_N", "min_contact_force_N",
                                    "rms_contact_force_N", "max_rail_displacement_m",
                                    "dynamic_amplification"}
    assert np.shape(data["metrics"]["peak_contact_force_N"]) == (2, 2, 1)   # [v][k][wheel]
    assert data["failures"] == []


@pytest.mark.parametrize("extra, message", [
    ("[[axes]]\nkey = \"track.overrides.k_nothing\"\nvalues = [1.0]\n", "k_nothing"),
    ("[[axes]]\nkey = \"track.overrides.k_support\"\nvalues = [-1.0, 1.0e8]\n",
     "k_support"),
    ("[[axes]]\nkey = \"vehicles[3].overrides.k1\"\nvalues = [1.0e6]\n",
     r"vehicles\[3\] does not exist"),
    ("[[axes]]\nkey = \"motion.speed\"\nvalues = [40.0, 40.0]\n", "repeated"),
    ("[[axes]]\nkey = \"motion.speed\"\nvalues = [40.0, 80.0]\nzip = \"g\"\n"
     "[[axes]]\nkey = \"irregularity.depth\"\nvalues = [1.0e-4]\nzip = \"g\"\n",
     "different lengths"),
    ("[random]\nsamples = 4\nmethod = \"morris\"\n[[random.parameters]]\n"
     "key = \"track.overrides.c_support\"\ndistribution = \"normal\"\nmean = 1e5\nstd = 1e4\n",
     "uniform"),
    ("[random]\nsamples = 64\nmethod = \"lhs\"\n[[random.parameters]]\n"
     "key = \"track.overrides.c_support\"\ndistribution = \"normal\"\nmean = 1e4\nstd = 1e4\n",
     "c_support"),    # the normal design reaches negative damping: refused at its extreme
    ("[[axes]]\nkey = \"speed\"\nvalues = [40.0]\n", "must start with one of"),
    ("[[axes]]\nkey = \"motion.speed\"\nvalues = [40.0]\n[output]\nmetrics = [\"peak\"]\n",
     "unknown"),
])
def test_validation_refuses_before_running(tmp_path, extra, message):
    with pytest.raises(SweepError, match=message):
        load_sweep(write(tmp_path, BASE + extra))


def test_receptance_only_sweep_and_passage_metric_refused(tmp_path):
    base = BASE.split("[base.irregularity]")[0].replace("speed = 40.0", "speed = 0.0")
    base += "[base.output]\nreceptance = [10.0, 1000.0, 64]\nreceptance_spacing = \"log\"\n"
    axes = "[[axes]]\nkey = \"track.overrides.k_support\"\nvalues = [5.0e7, 2.0e8]\n"
    with pytest.raises(SweepError, match="peak_contact_force needs a passage"):
        load_sweep(write(tmp_path, base + axes))
    ds = run_sweep(write(tmp_path, base + axes + "[output]\nmetrics = [\"peak_receptance\", "
                         "\"peak_receptance_frequency\"]\n"), workers=0)
    # a stiffer support: a smaller, higher resonance of the rail on its support
    r, f = ds.peak_receptance.values, ds.peak_receptance_frequency.values
    assert r[1] < r[0] and f[1] > f[0]


def _ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_sobol_indices_of_the_ishigami_function():
    """Ishigami (a = 7, b = 0.1) on [-pi, pi]^3: S1 = (0.3139, 0.4424, 0), ST = (0.5576,
    0.4424, 0.2437) in closed form (Ishigami & Homma 1990; Sobol' & Levitan 1999)."""
    a, b = 7.0, 0.1
    V1 = 0.5 * (1 + b * math.pi ** 4 / 5) ** 2
    V2 = a ** 2 / 8
    V13 = b ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    V = V1 + V2 + V13
    S1 = np.array([V1, V2, 0.0]) / V
    ST = np.array([V1 + V13, V2, V13]) / V
    params = tuple(RandomParameter(f"x.x{i}", "uniform", -math.pi, math.pi) for i in range(3))
    design = RandomDesign(samples=2 ** 13, method="saltelli", seed=3, parameters=params)
    idx = sobol(design, _ishigami(design.values()))
    np.testing.assert_allclose(idx["S1"], S1, atol=0.02)
    np.testing.assert_allclose(idx["ST"], ST, atol=0.02)
    # negative control: values in the wrong row order lose the structure
    f = _ishigami(design.values())
    bad = sobol(design, np.random.default_rng(0).permutation(f))
    assert np.max(np.abs(bad["ST"] - ST)) > 0.2


def test_morris_elementary_effects_of_a_linear_function():
    """f = sum a_i x_i: every elementary effect is a_i (hi_i - lo_i) per range, exactly, so
    mu* = |a_i| (hi_i - lo_i) and sigma = 0."""
    coef = np.array([3.0, -0.5, 0.0, 10.0])
    ranges = [(0.0, 1.0), (2.0, 6.0), (-1.0, 1.0), (1e3, 1e3 + 0.1)]
    params = tuple(RandomParameter(f"x.x{i}", "uniform", lo, hi)
                   for i, (lo, hi) in enumerate(ranges))
    design = RandomDesign(samples=12, method="morris", seed=5, parameters=params)
    x = design.values()
    idx = morris(design, x @ coef)
    width = np.array([hi - lo for lo, hi in ranges])
    np.testing.assert_allclose(idx["mu_star"], np.abs(coef) * width, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(idx["sigma"], 0.0, atol=1e-9)
    assert np.all((x >= np.array(ranges)[:, 0]) & (x <= np.array(ranges)[:, 1]))


def test_histories_kept_and_the_lazy_dataset(tmp_path):
    """keep = "histories" writes each point's results.nc (its forces give the point's
    metric); the lazy, dask-backed Dataset read from the store equals the eager one."""
    text = (BASE + "[[axes]]\nkey = \"motion.speed\"\nvalues = [40.0, 80.0]\n" + METRICS
            + "keep = \"histories\"\n")
    store = tmp_path / "store"
    eager = run_sweep(write(tmp_path, text), out=store, workers=0)
    for i in range(2):
        h = xr.load_dataset(store / "histories" / f"point-{i:07d}.nc", engine="scipy")
        total = (h.static_load + h.contact_force).max("time").values.reshape(-1)
        assert np.array_equal(total, eager.peak_contact_force.values[i])
    lazy = run_sweep(write(tmp_path, text), out=store, workers=0, resume=True, lazy=True)
    assert lazy.peak_contact_force.chunks is not None      # dask-backed
    xr.testing.assert_identical(lazy.load(), eager)


def test_sweep_on_an_existing_scheduler(tmp_path):
    """``scheduler=ADDRESS``: the sweep runs on a cluster started elsewhere (here a
    LocalCluster in this process, reached by its address) and gives the same Dataset."""
    from dask.distributed import LocalCluster

    path = write(tmp_path, BASE + AXES + METRICS)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        remote = run_sweep(path, scheduler=cluster.scheduler_address)
    xr.testing.assert_identical(remote, run_sweep(path, workers=0))


def test_a_sweep_over_the_memory_budget_is_refused_before_it_allocates(tmp_path, monkeypatch):
    """A random design of 10^6 samples (the most a sweep takes) is refused by the memory plan
    before its values are drawn when they do not fit (100 MB with a 0.05 GB budget), naming
    what to change; 10^9 samples are refused by the size bound before the plan."""
    from fourtrack.runtime.resources import ResourceError

    monkeypatch.setenv("FOURTRACK_MEMORY_GB", "0.05")
    design = ("[random]\nsamples = {}\nmethod = \"random\"\n"
              "[[random.parameters]]\nkey = \"track.overrides.c_support\"\n"
              "range = [1.0e4, 1.0e5]\n")
    with pytest.raises(ResourceError, match="fewer samples"):
        load_sweep(write(tmp_path, BASE + design.format(1000000)))
    with pytest.raises(SweepError, match="samples = 1000000000"):
        load_sweep(write(tmp_path, BASE + design.format(1000000000)))
