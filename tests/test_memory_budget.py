"""The memory budget is the smallest of what bounds the process (issue 31, point 2): half the
machine's memory (or ``FOURTRACK_MEMORY_GB``), what ``ulimit -v`` leaves, half the cgroup's
limit, a Dask worker's ``memory_limit``; a refusal names the one that applied."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

from fourtrack.runtime import resources

ROOT = Path(__file__).resolve().parents[1]
GIB = 2**30
LIMIT = int(1.4 * GIB)      # enough to import everything (about 0.35 GiB mapped), little else


def _limit_address_space():
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


def test_ulimit_v_bounds_the_budget_and_is_named_in_the_refusal():
    code = ("from fourtrack.runtime import resources; import json; "
            "print(json.dumps(resources.memory_limits()))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120, preexec_fn=_limit_address_space)
    import json

    limits = json.loads(out.stdout)
    left = limits["the address space left under ulimit -v"]
    assert 0 < left < 0.8 * LIMIT
    assert resources.budget() > left        # this process is not limited: a larger budget
    # 8 speeds x 1e5 frequencies: about 3.4 GiB, under half this machine's memory in CI
    # (>= 7 GiB) but over what the limit leaves
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "receptance", "slab_track",
                          "--parameters", "slab_track_paper", "--speeds", "0,10,20,30,40,50,60,70",
                          "--frequency-range", "1", "1000", "100000", "--format", "json"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120,
                         preexec_fn=_limit_address_space)
    assert out.returncode == 2, out.stderr
    assert "The budget is the address space left under ulimit -v" in out.stderr


def test_cgroup_limits_are_read_for_v1_and_v2_and_no_limit_is_none(tmp_path):
    proc = tmp_path / "cgroup"
    root = tmp_path / "sys"
    # v2: one line "0::/path", the limit in memory.max ("max": none)
    (root / "user.slice" / "job").mkdir(parents=True)
    proc.write_text("0::/user.slice/job\n")
    (root / "user.slice" / "job" / "memory.max").write_text(f"{3 * GIB}\n")
    assert resources._cgroup_limit(str(proc), str(root)) == 3 * GIB
    (root / "user.slice" / "job" / "memory.max").write_text("max\n")
    assert resources._cgroup_limit(str(proc), str(root)) is None
    # v1: the memory controller's line; cgroup v1 writes ~2^63 for "no limit"
    (root / "memory" / "docker" / "abc").mkdir(parents=True)
    proc.write_text("5:cpu,cpuacct:/docker/abc\n4:memory:/docker/abc\n0::/\n")
    (root / "memory" / "docker" / "abc" / "memory.limit_in_bytes").write_text(f"{2 * GIB}\n")
    assert resources._cgroup_limit(str(proc), str(root)) == 2 * GIB
    (root / "memory" / "docker" / "abc" / "memory.limit_in_bytes").write_text(
        "9223372036854771712\n")
    assert resources._cgroup_limit(str(proc), str(root)) is None
    assert resources._cgroup_limit(str(tmp_path / "missing"), str(root)) is None


def test_a_dask_workers_memory_limit_bounds_the_budget():
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                      memory_limit="1GiB", dashboard_address=None) as cluster, \
            Client(cluster, set_as_default=False) as client:
        limits = client.submit(resources.memory_limits, pure=False).result()
    assert limits["the Dask worker's memory_limit"] == GIB
    assert "the Dask worker's memory_limit" not in resources.memory_limits()


def test_fourtrack_memory_gb_replaces_half_the_machine_but_not_the_hard_limits(monkeypatch):
    monkeypatch.setenv("FOURTRACK_MEMORY_GB", "1000")
    monkeypatch.setattr(resources, "_address_space_left", lambda: 2.0 * GIB)
    limits = resources.memory_limits()
    assert limits["FOURTRACK_MEMORY_GB"] == 1000 * GIB
    assert "half the machine's memory" not in limits
    assert resources.budget() == 2.0 * GIB
