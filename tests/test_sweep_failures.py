"""A sweep's engine and store fail clearly and leave the store no worse (issue 31, point 6):
a malformed or silent scheduler is refused before a store is made, more workers than cores
need a flag, and ``--resume`` on a damaged store refuses (manifest) or recomputes (chunks)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

from fourtrack.sweeps.keys import SweepError
from fourtrack.sweeps.run import check_scheduler_address, run_sweep

ROOT = Path(__file__).resolve().parents[1]
SWEEP = """[base.track]
model = "slab_track"
parameters = "slab_track_paper"
[[base.vehicles]]
model = "quarter_car_3dof"
parameters = "quarter_car_3dof_paper"
[base.motion]
speed = 80.0
[base.irregularity]
type = "cosine_dip"
start = -1.0
length = 2.0
depth = 1.0e-3
[[axes]]
key = "motion.speed"
values = [40.0, 60.0, 80.0]
[output]
metrics = ["peak_contact_force"]
batch = 1
"""


def run_cli(*args):
    # the timeout guards against a hang; the refusals take a few seconds
    return subprocess.run([sys.executable, "-m", "fourtrack.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("address", ["not an address", "localhost:8786", "tcp://host:port",
                                     "tcp://host:70000", "tcp://host:0", "http://host:8786"])
def test_a_malformed_scheduler_address_is_refused_before_connecting(address):
    with pytest.raises(SweepError, match="not a Dask scheduler address; give PROTOCOL://HOST"):
        check_scheduler_address(address)


def test_well_formed_addresses_pass():
    for a in ("tcp://10.0.0.5:8786", "tls://sched.example.org:8786", "tcp://[::1]:8786"):
        assert check_scheduler_address(a) == a


def test_a_silent_scheduler_is_refused_and_no_store_is_made(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    store = tmp_path / "store"
    # port 1 on this machine: nothing listens there (connection refused at once)
    out = run_cli("sweep", str(path), "--out", str(store), "--scheduler", "tcp://127.0.0.1:1")
    assert out.returncode == 2, out.stderr
    assert "no Dask scheduler answered within 5 s" in out.stderr
    assert "Traceback" not in out.stderr
    assert not store.exists()


def test_more_workers_than_cores_need_the_flag(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    cores = os.cpu_count() or 1
    out = run_cli("sweep", str(path), "--workers", str(cores + 1))
    assert out.returncode == 2
    assert f"--workers {cores + 1}: at most {cores} local worker processes" in out.stderr
    assert "--oversubscribe" in out.stderr
    out = run_cli("sweep", str(path), "--workers", str(4 * cores + 1), "--oversubscribe")
    assert out.returncode == 2 and f"at most {4 * cores} local" in out.stderr, out.stderr
    out = run_cli("sweep", str(path), "--oversubscribe")
    assert out.returncode == 2 and "give --workers N" in out.stderr


@pytest.fixture(scope="module")
def fresh_store(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("store")
    path = tmp / "s.toml"
    path.write_text(SWEEP)
    ds = run_sweep(path, out=tmp / "store", workers=0)
    return path, tmp / "store", ds


@pytest.mark.parametrize("damage, words", [
    (lambda text: text[:40], "is damaged (not JSON"),
    (lambda text: json.dumps({**json.loads(text), "batch": 0}), "batch = 0"),
    (lambda text: json.dumps({**json.loads(text), "batch": "3"}), "batch = '3'"),
    (lambda text: "[1, 2]", "batch = None"),
])
def test_resume_refuses_a_damaged_manifest_and_changes_nothing(fresh_store, tmp_path, damage,
                                                               words):
    import shutil

    path, original, _ = fresh_store
    store = tmp_path / "store"
    shutil.copytree(original, store)
    manifest = store / "fourtrack-sweep.json"
    manifest.write_text(damage(manifest.read_text()))
    before = snapshot(store)
    with pytest.raises(SweepError, match=re.escape(words)):
        run_sweep(path, out=store, workers=0, resume=True)
    assert snapshot(store) == before


def test_resume_recomputes_damaged_chunks_and_keeps_them(fresh_store, tmp_path):
    import shutil

    path, original, ds = fresh_store
    store = tmp_path / "store"
    shutil.copytree(original, store)
    (store / "sweep.nc").unlink()
    cut = store / "chunks" / "chunk-000000.nc"
    cut.write_bytes(cut.read_bytes()[:100])                 # a chunk cut short
    (store / "chunks" / "chunk-000002.nc").write_text("not netCDF")
    foreign = xr.load_dataset(store / "chunks" / "chunk-000001.nc", engine="scipy")
    with pytest.warns(UserWarning, match=r"2 chunk file\(s\) damaged .*computed again"):
        resumed = run_sweep(path, out=store, workers=0, resume=True)
    xr.testing.assert_identical(resumed, ds)
    assert sorted(p.name for p in (store / "chunks").glob("*.damaged")) == [
        "chunk-000000.nc.damaged", "chunk-000002.nc.damaged"]
    # the sound chunk was not computed again
    xr.testing.assert_identical(
        xr.load_dataset(store / "chunks" / "chunk-000001.nc", engine="scipy"), foreign)


def test_a_sweep_over_the_time_limit_stops_after_its_first_chunk_and_resumes(
        fresh_store, tmp_path, monkeypatch):
    """The sweep's time is measured on its first chunk and refused over
    FOURTRACK_MAX_MINUTES (here 1e-6 minute: any chunk takes longer); the chunk is kept,
    and --resume under the default limit completes the same sweep.  Each point's own
    passage plan (and its critical-speed check's) is set to zero seconds, so that the limit
    stops the sweep, not its points (they would be recorded as failed)."""
    from fourtrack.runtime import resources
    from fourtrack.runtime.resources import ResourceError
    from fourtrack.runtime.track import critical

    path, _, ds = fresh_store
    store = tmp_path / "store"
    monkeypatch.setattr(resources, "passage_seconds", lambda *args: 0.0)
    monkeypatch.setattr(critical, "critical_speeds_seconds", lambda *args: 0.0)
    monkeypatch.setenv("FOURTRACK_MAX_MINUTES", "1e-6")
    with pytest.raises(ResourceError, match=r"the rest of the sweep would take about .*"
                                            r"chunks left: 2"):
        run_sweep(path, out=store, workers=0)
    assert sorted(p.name for p in (store / "chunks").iterdir()) == ["chunk-000000.nc"]
    monkeypatch.delenv("FOURTRACK_MAX_MINUTES")
    xr.testing.assert_identical(run_sweep(path, out=store, workers=0, resume=True), ds)
