"""The memory plan: what a computation will allocate, estimated before it allocates.

Every entry point that sizes arrays from user input (a passage's frequency grid, fixed
points, snapshots, a receptance sweep) estimates its peak memory from the sizes alone and
refuses, with :class:`ResourceError`, a study above the budget: the message says how much is
needed, what drives it and what to change.  Nothing has been allocated at that point.

The budget is half the machine's physical memory unless ``FOURTRACK_MEMORY_GB`` (a number of
GiB) says otherwise, and never more than the process may have: what is left of its
address-space limit (``ulimit -v``), half its cgroup's memory limit (a container's), and the
limit of the Dask worker it runs in (:func:`memory_limits`).  The estimates count the large
arrays of each step (complex spectra, poles and residues, time histories, the sweep's
working set) plus a fixed allowance for the interpreter and libraries; they are checked
against measured peaks (within a factor of two, ``tests/test_trains.py`` and
``tests/test_ground_passage.py``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping

#: Resident memory of the interpreter with numpy, scipy and fourtrack imported (bytes).
BASELINE = 60 * 2**20
GIB = 2**30
#: The sweep's and the inverse transforms' bounds on their working sets (bytes), mirrored
#: from :mod:`~fourtrack.runtime.passage.coupling` and :mod:`~fourtrack.runtime.passage.simulation`.
SAVED_BYTES = 128 * 2**20
TO_TIME_BYTES = 64 * 2**20


class ResourceError(ValueError):
    """A requested computation would exceed the memory budget (nothing was allocated)."""


class LongRunWarning(UserWarning):
    """The plan estimates a run of more than a few minutes (said before it starts)."""


#: Estimated run times above this are said before the run starts (s).
SAY_LONGER_THAN = 120.0


def _positive_env(name: str, unit: str) -> float | None:
    """The positive number in the environment variable ``name``, or None when it is unset;
    anything else is refused naming the variable, its text and the ``unit``."""
    text = os.environ.get(name)
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0:
        raise ResourceError(f"{name} = {text!r}: expected a positive number of {unit}")
    return value


def max_minutes() -> float:
    """The time limit (minutes) of one run's estimate: ``FOURTRACK_MAX_MINUTES``, default 30."""
    value = _positive_env("FOURTRACK_MAX_MINUTES", "minutes")
    return 30.0 if value is None else value


def check_time(what: str, seconds: float, drivers: Mapping[str, str], advice: str) -> None:
    """Refuse (:class:`ResourceError`) a run whose estimated time is over
    :func:`max_minutes`; warn (:class:`LongRunWarning`) when it is over
    ``SAY_LONGER_THAN``.  The estimates are measured rates of this project's 2-core
    reference machine: a rough guide, not a promise."""
    import warnings

    detail = "; ".join(f"{k}: {v}" for k, v in drivers.items())
    limit = max_minutes()
    if seconds > 60 * limit:
        raise ResourceError(
            f"{what} would take about {seconds / 60:.3g} minutes ({detail}), over the limit "
            f"of {limit:g} minutes (FOURTRACK_MAX_MINUTES). {advice}")
    if seconds > SAY_LONGER_THAN:
        warnings.warn(LongRunWarning(f"{what}: about {seconds / 60:.2g} minutes ({detail})"),
                      stacklevel=2)


def budget() -> float:
    """The memory budget (bytes): the smallest of :func:`memory_limits`."""
    return min(memory_limits().values())


def memory_limits() -> dict[str, float]:
    """What bounds the memory this process may use (bytes), by name: ``FOURTRACK_MEMORY_GB``
    GiB or else half the physical memory; and, where they are set, what is left of the
    address-space limit (``ulimit -v``, less what the process has mapped already), half
    the memory limit of the process's cgroup (a container's), and the limit of the Dask
    worker the process runs in."""
    value = _positive_env("FOURTRACK_MEMORY_GB", "GiB")
    if value is not None:
        limits = {"FOURTRACK_MEMORY_GB": value * GIB}
    else:
        try:
            limits = {"half the machine's memory":
                      0.5 * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")}
        except (ValueError, OSError, AttributeError):   # not POSIX: assume a small machine
            limits = {"a small machine's (memory unknown)": 4.0 * GIB}
    address = _address_space_left()
    if address is not None:
        limits["the address space left under ulimit -v"] = address
    cgroup = _cgroup_limit()
    if cgroup is not None:
        limits["half the cgroup's memory limit"] = 0.5 * cgroup
    worker = _dask_worker_limit()
    if worker is not None:
        limits["the Dask worker's memory_limit"] = worker
    return limits


def _address_space_left() -> float | None:
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft == resource.RLIM_INFINITY or soft <= 0:
            return None
        mapped = 0.0
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    mapped = float(line.split()[1]) * 1024
        # numpy's temporaries come and go in the same space: a fifth kept free for them
        return max(0.0, 0.8 * (soft - mapped))
    except (ImportError, OSError, ValueError):
        return None


#: A cgroup limit this large means "no limit" (cgroup v1 writes ~2^63).
_NO_CGROUP_LIMIT = 2.0 ** 60


def _cgroup_limit(proc: str = "/proc/self/cgroup", root: str = "/sys/fs/cgroup"
                  ) -> float | None:
    """The memory limit of this process's cgroup (v2 ``memory.max``, v1
    ``memory.limit_in_bytes``; ``proc`` and ``root`` where the kernel shows them), or None
    when there is none or it cannot be read."""
    try:
        with open(proc) as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    candidates = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, path = parts
        path = path.lstrip("/")
        if controllers == "":                                        # v2
            candidates.append(os.path.join(root, path, "memory.max"))
        elif "memory" in controllers.split(","):                     # v1
            candidates += [os.path.join(root, "memory", path, "memory.limit_in_bytes"),
                           os.path.join(root, "memory", "memory.limit_in_bytes")]
    found = []
    for name in candidates:
        try:
            with open(name) as f:
                text = f.read().strip()
        except OSError:
            continue
        if text.isdigit() and 0 < float(text) < _NO_CGROUP_LIMIT:
            found.append(float(text))
    return min(found) if found else None


def _dask_worker_limit() -> float | None:
    import sys

    # asked of the module already loaded, never imported: a Dask worker has loaded it, and
    # the runtime does not depend on Dask
    distributed = sys.modules.get("distributed")
    if distributed is None:
        return None
    try:
        limit = distributed.get_worker().memory_manager.memory_limit
    except (ValueError, AttributeError):   # not in a worker, or another API
        return None
    return float(limit) if limit else None


def threads() -> int:
    """Threads a computation may run on: the cores this process may use, at most
    ``OMP_NUM_THREADS`` when that is set (Dask's workers set it to 1)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:              # not Linux
        cores = os.cpu_count() or 1
    text = os.environ.get("OMP_NUM_THREADS", "")
    if text.strip().isdigit() and int(text) > 0:
        cores = min(cores, int(text))
    return max(1, cores)


def in_threads(work, starts: range) -> None:
    """``work(s)`` for every start of ``starts``, independent chunks writing disjoint parts of
    their outputs: on one thread per core (:func:`threads`),
    since numpy's array arithmetic releases the GIL."""
    workers = threads()
    if workers > 1 and len(starts) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(work, starts))
    else:
        for s in starts:
            work(s)



def check(what: str, need: float, drivers: Mapping[str, str], advice: str) -> None:
    """Refuse ``what`` if its estimated peak ``need`` (bytes) is above :func:`budget`.

    ``drivers`` names the sizes behind the estimate (``{"frequencies": "1.2e6 (tolerance
    1e-9, window 40 s)"}``), ``advice`` what the user can change.
    """
    limits = memory_limits()
    reason, limit = min(limits.items(), key=lambda item: item[1])
    if need > limit:
        sizes = "; ".join(f"{k} {v}" for k, v in drivers.items())
        raise ResourceError(
            f"{what} needs about {need / GIB:.3g} GiB, over the memory budget of "
            f"{limit / GIB:.3g} GiB ({sizes}). {advice} (The budget is {reason}, the "
            "smallest of the machine's memory, ulimit -v, the cgroup's and a Dask worker's "
            "limits; FOURTRACK_MEMORY_GB replaces half the machine's memory.)")


def passage_seconds(n_fft: int, m: int, n_points: int = 0) -> float:
    """Rough time (s) of a linear passage on the reference 2-core machine: about 30 us a
    sample of its FFT grid, a little more with many wheels (measured without fixed points:
    the paper's bogie 15-23 us a sample, 92160 and 400000 samples; the ICE 3's 32 wheels
    26-39 us), and 0.32 us a sample and wheel for each fixed point (the ICE 3: 0.55 s for
    one point, 3.0 s for four on 73728 samples)."""
    return 3e-5 * n_fft * (1 + 0.01 * m) + 3.2e-7 * n_fft * m * n_points


def passage_bytes(n_fft: int, n_out: int, m: int, n_layers: int, n_poles: int,
                  n_vehicle_dofs: int, n_vehicles: int, n_points: int = 0,
                  n_snapshot_values: int = 0) -> float:
    """Peak bytes of :func:`~fourtrack.runtime.passage.simulation.simulate` on an FFT grid of
    ``n_fft`` samples (``n_out`` returned) for ``m`` wheels.

    Frequency domain (complex, 16 bytes): the poles and the residues of every layer (with the
    root finder's working copies, x 3, while they are found); the wheel, force and layer
    spectra; the excitation; one vehicle kind's DOF spectra.  Time domain (8 bytes): the
    force, wheel, profile and layer histories, every vehicle DOF, the fixed points.  The
    spectra are dropped as they become histories (wheels and DOFs first, then the layers;
    the forces' stay for the field sums), so the peak is the largest of four stages.  The
    sweep's working set (:data:`~fourtrack.runtime.passage.coupling.SAVED_BYTES`) and the inverse
    transforms' blocks are bounded by their own constants.
    """
    n_freq = n_fft // 2 + 1
    poles = 16.0 * n_freq * n_poles * (1 + n_layers)
    spectrum = 16.0 * n_freq * m            # one complex value per wheel and frequency
    history = 8.0 * n_out * m               # one real value per wheel and time sample
    dofs = 8.0 * n_out * n_vehicle_dofs
    kind_dofs = 16.0 * n_freq * (1 + n_vehicle_dofs / max(n_vehicles, 1))
    # the sweep keeps (wheels + poles / 2)(1 + poles / 2) numbers per vehicle and frequency of
    # a chunk for its back substitution (at most SAVED_BYTES), the inverse transforms a block
    # of columns (at most TO_TIME_BYTES)
    nw = m / max(n_vehicles, 1)
    per = 16.0 * n_vehicles * (nw + n_poles / 2 + 1) * (2 + n_poles / 2)
    saved = min(n_freq * per, max(SAVED_BYTES, 256 * per))
    stages = (
        2 * poles + (2 + n_layers) * spectrum + saved,                   # the contact solve
        (2 + n_layers) * spectrum + kind_dofs + history + dofs,          # wheels and DOFs
        (1 + n_layers) * spectrum + (1 + n_layers) * history + dofs,     # the layers
        spectrum + (3 + n_layers) * history + dofs + 16.0 * n_out * n_points,  # the rest
    )
    inverse = min(TO_TIME_BYTES, 24.0 * n_fft * m * n_layers)
    return BASELINE + poles + max(stages) + 8.0 * n_snapshot_values + inverse


def frequency_bytes(n_freq: int, n_poles: int, n_layers: int, per_frequency: int = 0) -> float:
    """Peak bytes of a pole expansion at ``n_freq`` frequencies (receptances, spectra), plus
    ``per_frequency`` complex outputs per frequency."""
    return BASELINE + 16.0 * n_freq * (n_poles * (1 + n_layers) * 3 + per_frequency)
