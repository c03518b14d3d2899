"""A sweep's store: one folder that fills chunk by chunk and survives being killed.

Layout::

    STORE/fourtrack-sweep.json    the sweep's digest, version, shape, dimensions, batch
    STORE/sweep.toml              the sweep file as given
    STORE/chunks/chunk-000012.nc  the metrics of points 12 B .. 13 B - 1 (B: the batch)
    STORE/histories/point-0000042.nc   keep = "histories": each point's results.nc
    STORE/sweep.nc                the whole sweep, written when every chunk is in

Every file is written beside its final name and moved in when complete, so a chunk is
either whole or absent: a sweep killed half-way resumes (``resume=True``) by computing the
absent chunks only.  A store answers only for the sweep it was made for (same digest).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import xarray as xr

from fourtrack._version import __version__
from fourtrack.study.datasets import CONVENTIONS
from fourtrack.sweeps import metrics as _metrics
from fourtrack.sweeps.file import Sweep
from fourtrack.sweeps.keys import SweepError, dimension_name

MANIFEST = "fourtrack-sweep.json"
_CHUNK = re.compile(r"^chunk-(\d{6})\.nc$")


#: The largest manifest and chunk file a store is trusted to hold (bytes).
_MAX_MANIFEST_BYTES = 1 << 20
_MAX_CHUNK_BYTES = 1 << 30


def _read_manifest(manifest: Path, sweep: Sweep) -> dict:
    """The store's manifest, checked: a regular file of at most 1 MB holding a JSON object
    whose ``batch`` is a whole number of points 1 .. ``n_points`` (a manifest cut or edited
    by hand is refused, and the store left as it is)."""
    store = manifest.parent
    fix = ("the store cannot be resumed as it is; give a new --out folder (the chunks "
           "computed there are left untouched)")
    if not manifest.is_file() or manifest.stat().st_size > _MAX_MANIFEST_BYTES:
        raise SweepError(f"--out {store}: {MANIFEST} is not a regular file of at most "
                         f"{_MAX_MANIFEST_BYTES >> 20} MB; {fix}")
    try:
        info = json.loads(manifest.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise SweepError(f"--out {store}: {MANIFEST} is damaged (not JSON: {exc}); {fix}") \
            from None
    batch = info.get("batch") if isinstance(info, dict) else None
    if not (isinstance(batch, int) and not isinstance(batch, bool)
            and 1 <= batch <= max(sweep.n_points, 1)):
        raise SweepError(f"--out {store}: {MANIFEST} is damaged (batch = {batch!r}; a store's "
                         f"batch is a whole number of points 1 .. {sweep.n_points}); {fix}")
    return info


def default_batch(n_points: int, workers: int) -> int:
    """Points per task: about 16 tasks per worker (load balance, little lost on a kill), at
    most 64 points (a cheap point costs ~20 ms, so a task stays far above Dask's overhead)."""
    return max(1, min(64, -(-n_points // (16 * max(workers, 1)))))


def _atomic_netcdf(ds: xr.Dataset, path: Path) -> None:
    tmp = path.with_name(path.name + ".part")
    ds.to_netcdf(tmp, engine="scipy")
    os.replace(tmp, path)


class SweepStore:
    """The folder of one sweep (see the module docstring)."""

    def __init__(self, path: str | Path, sweep: Sweep, batch: int, resume: bool = False):
        self.path, self.sweep = Path(path), sweep
        manifest = self.path / MANIFEST
        if self.path.exists() and not self.path.is_dir():
            raise SweepError(f"--out {self.path}: is a file; give a folder for the store")
        if self.path.is_dir() and any(self.path.iterdir()):
            if not manifest.is_file():
                raise SweepError(f"--out {self.path}: a non-empty folder that is not a sweep "
                                 "store; give a new or empty folder")
            if not resume:
                raise SweepError(f"--out {self.path}: holds a sweep already; resume it with "
                                 "--resume, or give a new folder")
            info = _read_manifest(manifest, sweep)
            if info.get("digest") != sweep.digest:
                raise SweepError(f"--out {self.path}: holds a different sweep (another sweep "
                                 "file or base scenario); --resume continues only the same one")
            self.batch = info["batch"]
            (self.path / "chunks").mkdir(exist_ok=True)
            self._set_aside_damaged()
        else:
            self.batch = batch
            (self.path / "chunks").mkdir(parents=True, exist_ok=True)
            (self.path / "sweep.toml").write_text(sweep.text)
            info = {"digest": sweep.digest, "fourtrack_version": __version__,
                    "n_points": sweep.n_points, "batch": batch, "dims": list(sweep.dims),
                    "shape": list(sweep.shape), "metrics": list(sweep.metrics)}
            tmp = manifest.with_name(MANIFEST + ".part")
            tmp.write_text(json.dumps(info, indent=2) + "\n")
            os.replace(tmp, manifest)
        if sweep.keep == "histories":
            (self.path / "histories").mkdir(exist_ok=True)

    def _set_aside_damaged(self) -> None:
        """On resume: every chunk file that does not load, or does not hold its points, is
        renamed ``*.damaged`` (kept, never deleted) and so computed again, with a warning."""
        import warnings

        damaged = []
        for c in sorted(self.done()):
            path = self.chunk_path(c)
            try:
                if not path.is_file() or path.stat().st_size > _MAX_CHUNK_BYTES:
                    raise ValueError("not a regular file of a chunk's size")
                with xr.load_dataset(path, engine="scipy") as ds:
                    ok = (np.array_equal(ds.point.values, np.asarray(self.points(c)))
                          and set(self.sweep.metrics) <= set(ds.data_vars))
            except Exception:   # cut, empty or foreign: unreadable whatever the reason
                ok = False
            if not ok:
                os.replace(path, path.with_name(path.name + ".damaged"))
                damaged.append(path.name)
        if damaged:
            warnings.warn(f"--resume {self.path}: {len(damaged)} chunk file(s) damaged "
                          f"({', '.join(damaged[:5])}{', ...' if len(damaged) > 5 else ''}): "
                          "kept as *.damaged and computed again", stacklevel=3)

    @property
    def n_chunks(self) -> int:
        return -(-self.sweep.n_points // self.batch)

    def points(self, chunk: int) -> range:
        return range(chunk * self.batch, min(self.sweep.n_points, (chunk + 1) * self.batch))

    def chunk_path(self, chunk: int) -> Path:
        return self.path / "chunks" / f"chunk-{chunk:06d}.nc"

    def history_path(self, index: int) -> Path:
        return self.path / "histories" / f"point-{index:07d}.nc"

    def done(self) -> set[int]:
        """The chunks already in the store."""
        return {int(m.group(1)) for p in (self.path / "chunks").iterdir()
                if (m := _CHUNK.match(p.name))}

    def write(self, chunk: int, result: dict) -> None:
        """Store the result of one chunk (the dict of :func:`fourtrack.sweeps.run.compute`)."""
        data = {}
        for name, (dims, _) in self.sweep.metric_shapes.items():
            data[name] = (("point", *dims), result["metrics"][name],
                          {"units": _metrics.METRICS[name].unit})
        data["failure"] = ("point", np.array(result["failure"], dtype=object))
        data["warning"] = ("point", np.array(result["warning"], dtype=object))
        ds = xr.Dataset(data, coords={"point": np.asarray(result["index"], dtype=np.int64)})
        _atomic_netcdf(ds, self.chunk_path(chunk))

    def dataset(self, lazy: bool = False) -> xr.Dataset:
        """The whole sweep over its dimensions (raises if a chunk is missing).

        ``lazy``: dask-backed, read from the chunk files on demand (big stores).
        """
        missing = sorted(set(range(self.n_chunks)) - self.done())
        if missing:
            raise SweepError(f"{self.path}: {len(missing)} of {self.n_chunks} chunks are not "
                             f"computed yet (first: {missing[0]}); run the sweep with --resume")
        files = [self.chunk_path(c) for c in range(self.n_chunks)]
        if lazy:
            parts = xr.open_mfdataset(files, combine="nested", concat_dim="point",
                                      engine="scipy", data_vars="all", coords="different",
                                      compat="equals", join="outer")
        else:
            parts = xr.concat([xr.load_dataset(f, engine="scipy") for f in files], "point")
        return assemble(self.sweep, parts)

    def finish(self) -> xr.Dataset:
        """Write ``sweep.nc`` (the whole sweep, eagerly) and return it."""
        ds = self.dataset()
        _atomic_netcdf(ds, self.path / "sweep.nc")
        return ds


def assemble(sweep: Sweep, parts: xr.Dataset) -> xr.Dataset:
    """The chunks' ``point`` dimension (C order) reshaped to the sweep's dimensions, with the
    varied values as coordinates."""
    shape, dims = sweep.shape, sweep.dims
    if not np.array_equal(np.asarray(parts.point.values), np.arange(sweep.n_points)):
        raise SweepError("the store's chunks do not hold the points 0 .. n - 1 in order")
    data = {}
    for name, var in parts.data_vars.items():
        arr = var.data
        data[name] = (dims + var.dims[1:], arr.reshape(shape + arr.shape[1:]), var.attrs)
    coords = {}
    for d in sweep.dimensions:
        for key, values in zip(d.keys, d.values, strict=True):
            cname = d.name if len(d.keys) == 1 else dimension_name(key)
            # list values (a time range, points) label their coordinate as their JSON text
            coords[cname] = (d.name, [json.dumps(v) if isinstance(v, list) else v
                                      for v in values], {"key": key})
    for dims_, shape_ in sweep.metric_shapes.values():
        for d, n in zip(dims_, shape_, strict=True):
            if d == "wheel":
                coords["wheel"] = ("wheel", np.arange(1, n + 1),
                                   {"long_name": "wheel number, front to back"})
            elif d == "speed":
                coords["speed"] = ("speed", list(sweep.speeds), {"units": "m/s"})
    if sweep.design:
        values = sweep._design_values
        for i, p in enumerate(sweep.design.parameters):
            coords[dimension_name(p.key)] = ("sample", values[:, i],
                                             {"key": p.key, "distribution": p.distribution})
        coords["sample"] = ("sample", np.arange(sweep.design.n_points))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(title="fourtrack sweep", sweep=sweep.text, sweep_file=sweep.source,
                    fourtrack_version=__version__,
                    keys=json.dumps({d.name: list(d.keys) for d in sweep.dimensions}),
                    design=(json.dumps({"method": sweep.design.method,
                                        "samples": sweep.design.samples,
                                        "seed": sweep.design.seed}) if sweep.design else ""),
                    conventions=CONVENTIONS)
    return ds
