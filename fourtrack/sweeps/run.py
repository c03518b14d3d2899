"""Running a sweep: chunks of points as tasks, on Dask or in this process.

Local by default: a ``dask.distributed.LocalCluster`` of ``workers`` processes with one
thread each (numpy's own threads limited to one by Dask, so that two workers on two cores
do not fight over them); ``scheduler="tcp://host:8786"`` runs on an existing cluster (its
workers as they were started); ``workers=0`` runs every chunk here, one after the other
(no Dask).  Whatever runs them, every point is computed by :func:`compute` the same way, so
the results are the same bit for bit.  The client alone writes the store, chunk by chunk as tasks finish.

Each worker's memory is bounded twice: fourtrack's memory plan (every passage refuses above
its share, ``FOURTRACK_MEMORY_GB`` divided among the workers) and Dask's ``memory_limit``.
A point that fails is recorded with its message (``failure``), NaN metrics, and the sweep
goes on; a task whose worker dies records its points as failed likewise.
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fourtrack.sweeps import metrics as _metrics
from fourtrack.sweeps.file import Sweep
from fourtrack.sweeps.keys import SweepError
from fourtrack.sweeps.store import SweepStore

#: Seconds to reach a scheduler given by address before the sweep is refused.
CONNECT_SECONDS = 5.0
_ADDRESS = re.compile(r"(tcp|tls|ucx|ws|wss)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})")


def check_scheduler_address(address: str) -> str:
    """The address of a Dask scheduler, ``PROTOCOL://HOST:PORT``, checked before any
    connection is tried (Dask itself spends 30-60 s on a malformed one before it fails)."""
    m = _ADDRESS.fullmatch(address.strip())
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise SweepError(f"--scheduler {address!r}: not a Dask scheduler address; give "
                         "PROTOCOL://HOST:PORT with the protocol tcp, tls, ucx, ws or wss and a "
                         "port 1-65535 (e.g. tcp://10.0.0.5:8786, as `dask scheduler` prints)")
    return address.strip()


def _connect(address: str):
    """A client of the scheduler at ``address``, or a :class:`SweepError` within
    :data:`CONNECT_SECONDS`: a bare connection (with Dask's handshake) is tried first, so
    that no half-made client is left to time out again when it is collected."""
    import asyncio

    from dask.distributed import Client
    from distributed.comm import connect

    address = check_scheduler_address(address)

    async def probe() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=CONNECT_SECONDS),
                                      CONNECT_SECONDS + 1)
        comm.abort()

    try:
        asyncio.run(probe())
    except Exception as exc:   # nothing there (OSError, TimeoutError), or not Dask (garbage)
        raise SweepError(f"--scheduler {address}: no Dask scheduler answered within "
                         f"{CONNECT_SECONDS:g} s ({type(exc).__name__}); start one there "
                         "(`dask scheduler`), check the address and the network, or run "
                         "locally (--workers N)") from None
    return Client(address, set_as_default=False, timeout=CONNECT_SECONDS)


def compute(tables: list[dict], index: list[int], base_dir: str, names: tuple[str, ...],
            shapes: dict, histories: str | None = None,
            memory_gb: float | None = None) -> dict:
    """Compute the points ``index`` (their scenario tables ``tables``).

    Returns ``{"index", "metrics": {name: (n, *shape)}, "failure": [str], "warning": [str]}``
    (``""`` where there is none).  Never raises for a point: its exception becomes its
    ``failure``.  ``histories``: a folder for each point's ``results.nc``.
    """
    import resource

    from fourtrack.study import results
    from fourtrack.study.scenario import scenario_from_dict

    if memory_gb is not None:
        os.environ["FOURTRACK_MEMORY_GB"] = repr(memory_gb)
    out = {n: np.full((len(index), *shapes[n][1]), np.nan) for n in names}
    failure, warned = [], []
    for j, (i, t) in enumerate(zip(index, tables, strict=True)):
        message = ""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                sc = scenario_from_dict(t, source=f"point {i}", base=Path(base_dir))
                ds = results.run(sc)
                values = _metrics.evaluate(ds, sc, names)
                for n in names:
                    if values[n].shape != shapes[n][1]:
                        raise ValueError(f"{n} has shape {values[n].shape} here, "
                                         f"{shapes[n][1]} at the first point (a key changed "
                                         "the number of wheels or speeds)")
                for n in names:
                    out[n][j] = values[n]
                if histories:
                    from fourtrack.study.files import write_netcdf

                    path = Path(histories) / f"point-{i:07d}.nc"
                    tmp = path.with_name(path.name + ".part")
                    write_netcdf(ds, tmp)
                    os.replace(tmp, path)
            except Exception as exc:   # recorded, the sweep goes on
                message = f"{type(exc).__name__}: {exc}"
                for n in names:
                    out[n][j] = np.nan
        failure.append(message)
        warned.append("; ".join(dict.fromkeys(str(w.message) for w in caught)))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # Linux: KiB
    return {"index": list(index), "metrics": out, "failure": failure, "warning": warned,
            "process": (os.getpid(), peak)}


def _task_args(sweep: Sweep, store: SweepStore, chunk: int, memory_gb: float | None) -> tuple:
    index = list(store.points(chunk))
    hist = str(store.path / "histories") if sweep.keep == "histories" else None
    return ([sweep.point_tables(i) for i in index], index, str(sweep.base_dir),
            sweep.metrics, sweep.metric_shapes, hist, memory_gb)


def plan_time(sweep: Sweep, left: int, points: int, elapsed: float, parallel: int) -> None:
    """The sweep's time, measured: a round of chunks (one on each of ``parallel`` workers,
    ``points`` points each) took ``elapsed`` seconds, so the ``left`` chunks take about
    ``elapsed left / parallel``; said over two minutes, refused over
    ``FOURTRACK_MAX_MINUTES`` (the chunks computed are kept: raise the limit and
    ``--resume``).  A sweep's points differ in cost: a rough estimate."""
    from fourtrack.runtime import resources

    resources.check_time(
        f"{sweep.source}: the rest of the sweep", elapsed * left / parallel,
        {"points": str(sweep.n_points), "chunks left": str(left),
         "one round": f"{elapsed:.3g} s for {points} point(s) a worker", "workers": str(parallel)},
        "Use fewer points or more workers; what is computed is kept in the store (raise "
        "FOURTRACK_MAX_MINUTES and --resume to go on)")


def run(sweep: Sweep, store: SweepStore, workers: int | None = None,
        scheduler: str | None = None, progress: Callable[[int], None] | None = None
        ) -> dict[int, int]:
    """Compute every chunk the store does not hold yet; ``progress(n)`` after each chunk
    with its number of points.  Returns the peak resident memory (bytes) of every process
    that computed points, by process id."""
    import time

    from fourtrack.runtime import resources

    todo = sorted(set(range(store.n_chunks)) - store.done())
    peaks: dict[int, int] = {}
    start, parallel = time.perf_counter(), 1 if workers == 0 else (workers or os.cpu_count() or 1)
    finished: list[int] = []

    def record(c: int, result: dict) -> None:
        store.write(c, result)
        if "process" in result:
            pid, peak = result["process"]
            peaks[pid] = max(peak, peaks.get(pid, 0))
        if progress:
            progress(len(store.points(c)))
        finished.append(c)
        # after the first chunk, and again after a round of every worker: each then took
        # about one round's time, and (chunks left) / workers rounds remain
        if len(finished) in (1, parallel) and len(finished) < len(todo):
            plan_time(sweep, len(todo) - len(finished), len(store.points(c)),
                      time.perf_counter() - start, parallel)

    if not todo:
        return peaks
    if workers == 0:
        for c in todo:
            record(c, compute(*_task_args(sweep, store, c, None)))
        return peaks
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("running a sweep on Dask needs dask and distributed, which fourtrack "
                         "depends on but cannot import here: reinstall fourtrack (or run the "
                         "sweep in this process: --workers 0)") from None

    n_workers = workers or os.cpu_count() or 1
    share = resources.budget() / n_workers
    cluster = None
    if scheduler:
        client = _connect(scheduler)
        memory_gb = None   # the remote workers' own budget
    else:
        import dask

        # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536 (memory back to the
        # system at every free): with the many short-lived arrays of a point that doubled
        # the time of a receptance point (measured: 3.4 s against 1.6 s for 40 points, most
        # of it in the kernel), so the workers keep glibc's own default.  Dask already gives
        # every worker one numpy thread.
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_":
                              None}):
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, memory_limit=int(1.5 * share),
                                   silence_logs=40)
        # not the default scheduler: xarray would then take a distributed lock through the
        # scheduler for every file access of the store (42 ms per chunk written, measured)
        client = Client(cluster, set_as_default=False)
        memory_gb = share / resources.GIB
    try:
        # a bounded window of tasks in flight: the client never holds every point's tables
        # (a sweep of a million points would otherwise be a million dicts before it starts)
        window = 4 * n_workers
        pending = iter(todo)
        futures: dict = {}

        def submit() -> None:
            c = next(pending, None)
            if c is not None:
                fut = client.submit(compute, *_task_args(sweep, store, c, memory_gb),
                                    key=f"fourtrack-{sweep.digest[:12]}-{c}", pure=False)
                futures[fut] = c
                running.add(fut)

        running = as_completed([], loop=client.loop)
        for _ in range(window):
            submit()
        for fut in running:
            c = futures.pop(fut)
            try:
                result = fut.result()
            except Exception as exc:   # the worker died (memory), or the task could not run
                index = list(store.points(c))
                result = {"index": index,
                          "metrics": {n: np.full((len(index), *sweep.metric_shapes[n][1]),
                                                 np.nan) for n in sweep.metrics},
                          "failure": [f"task failed: {type(exc).__name__}: {exc}"] * len(index),
                          "warning": [""] * len(index)}
            record(c, result)
            fut.release()
            submit()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return peaks



def run_sweep(sweep: str | Path | Sweep, out: str | Path | None = None,
              workers: int | None = None, scheduler: str | None = None, resume: bool = False,
              lazy: bool = False, progress: Callable[[int], None] | None = None):
    """Run a sweep (a file, or a loaded :class:`~fourtrack.sweeps.file.Sweep`): one Dataset
    over its dimensions, the metrics as variables (``failure``/``warning``: a message per
    point, ``""`` where there is none).

    ``out``: the store folder (a new one, or with ``resume=True`` the store of the same
    sweep killed half-way: only what is missing is computed); without it a temporary store
    is used and removed.  ``lazy``: the Dataset dask-backed, read from the store on demand
    (needs ``out``).  ``workers``/``scheduler``: see the module docstring.
    """
    import tempfile

    from fourtrack.runtime import resources
    from fourtrack.sweeps.file import load_sweep
    from fourtrack.sweeps.store import SweepStore, default_batch

    sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    per_point = sum(int(np.prod(shape)) for _, shape in sw.metric_shapes.values()) + 2
    if not lazy:
        # the chunks concatenated, then reshaped: about three copies of the metrics
        resources.check(f"{sw.source}: the sweep's Dataset",
                        resources.BASELINE + 3 * 8.0 * sw.n_points * (per_point + 16),
                        {"points": f"{sw.n_points}", "values per point": f"{per_point}"},
                        "Use fewer points, fewer metrics, or lazy=True (read from the store).")
    if scheduler:
        # reached once before any store is made: a wrong address leaves nothing behind
        _connect(scheduler).close()
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    batch = sw.batch or default_batch(sw.n_points, n_workers)
    if out is None:
        if lazy:
            raise ValueError("run_sweep: lazy=True reads from the store; give out=FOLDER")
        with tempfile.TemporaryDirectory(prefix="fourtrack-sweep-") as tmp:
            store = SweepStore(Path(tmp) / "store", sw, batch)
            run(sw, store, workers, scheduler, progress)
            return store.dataset()
    store = SweepStore(out, sw, batch, resume=resume)
    run(sw, store, workers, scheduler, progress)
    ds = store.finish()
    return store.dataset(lazy=True) if lazy else ds
