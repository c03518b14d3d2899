"""``fourtrack sweep``: parameter studies, in this process or on Dask."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from fourtrack.cli.common import InputError, progress, writable_place


def sweep(args: argparse.Namespace) -> int:
    from fourtrack.study import datasets
    from fourtrack.sweeps import file as sweep_file
    from fourtrack.sweeps import output
    from fourtrack.sweeps import run as sweep_run

    if args.workers is not None and args.workers < 0:
        raise InputError(f"--workers {args.workers}: give 0 (no Dask, in this process) or a "
                         "number of worker processes")
    cores = os.cpu_count() or 1
    if args.oversubscribe and args.workers is None:
        raise InputError("--oversubscribe allows more --workers than cores; give --workers N")
    limit = 4 * cores if args.oversubscribe else cores
    if args.workers is not None and args.scheduler is None and args.workers > limit:
        more = (f"; up to {4 * cores} with --oversubscribe" if not args.oversubscribe else
                " with --oversubscribe")
        raise InputError(f"--workers {args.workers}: at most {limit} local worker processes "
                         f"on this machine ({cores} cores{more}): more only compete for the "
                         "cores and the memory (give --scheduler ADDRESS for a cluster)")
    if args.resume and not args.out:
        raise InputError("--resume continues the store given by --out; give --out STORE")
    if args.out:
        if Path(args.out).exists() and not Path(args.out).is_dir():
            raise InputError(f"--out {args.out}: exists and is not a folder (a sweep's store "
                             "is a folder)")
        writable_place(args.out)
    sw = sweep_file.load_sweep(args.sweep)
    with progress(sw.n_points, "points", "point") as bar:
        ds = sweep_run.run_sweep(sw, args.out, args.workers, args.scheduler, args.resume,
                                 progress=lambda n: bar.step(n=n))
    failed = int(sum(bool(m) for m in ds.failure.values.reshape(-1)))
    if args.out and not args.no_plots:
        output.sweep_figures(ds, sw, Path(args.out) / "figures")
    if args.format == "json":
        print(datasets.dumps(output.sweep_json(ds, sw)))
        return 0
    print(f"sweep {sw.source}: {sw.n_points} points over {', '.join(sw.dims)} "
          f"{'x'.join(map(str, sw.shape))}; {failed} failed")
    for n in sw.metrics:
        v = ds[n].values
        if np.isfinite(v).any():
            print(f"  {n:28s} {np.nanmin(v):12.5g} .. {np.nanmax(v):12.5g} "
                  f"{ds[n].attrs.get('units', '')}")
    if args.out:
        print(f"store: {args.out} (sweep.nc; chunks/ for --resume)")
    return 0
