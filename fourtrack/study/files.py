"""A study's files: netCDF, CSV, and the staged output folder that replaces an earlier run
whole (never half-written)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from fourtrack._version import __version__


def write_netcdf(ds: xr.Dataset, path: Path) -> None:
    """netCDF-3 through scipy (no HDF5 library needed); everything in ``ds`` is real.

    Empty variables (no fixed points, no snapshots) are left out: netCDF-3 readers reject
    zero-length dimensions.
    """
    empty = [name for name, var in ds.variables.items() if 0 in var.shape]
    ds.drop_vars(empty).to_netcdf(path, engine="scipy")


def save_csv(path: Path, cols: list, names: list[str]) -> Path:
    """Columns under a one-line header of their names, 10 significant digits."""
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=",".join(names),
               comments="", fmt="%.9e")
    return path


def _wheel_columns(d: xr.Dataset, variables) -> tuple[list, list[str]]:
    """One column per ``(variable, unit)`` and wheel, named ``<variable>_<unit>_wheel<i>``."""
    cols, names = [], []
    for var, unit in variables:
        for i in d.wheel.values:
            cols.append(d[var].sel(wheel=i).values)
            names.append(f"{var}_{unit}_wheel{i}")
    return cols, names


def write_csv(ds: xr.Dataset, folder: Path) -> list[Path]:
    """Quick-look CSV files: per speed for the passage and the stationary response, one for
    the receptance."""
    written = []
    if "contact_force" in ds:
        for v in ds.speed.values:
            d = ds.sel(speed=v)
            cols, names = _wheel_columns(d, (("contact_force", "N"), ("wheel_displacement", "m"),
                                             ("rail_displacement", "m"), ("irregularity", "m")))
            cols, names = [d.time.values, *cols], ["time_s", *names]
            for x in d.point.values:
                cols.append(d.point_displacement.sel(point=x).values)
                names.append(f"rail_displacement_m_x{x:g}")
                cols.append(d.point_dead_load.sel(point=x).values)
                names.append(f"rail_dead_load_m_x{x:g}")
            written.append(save_csv(folder / f"passage_v{v:g}.csv", cols, names))
    if "rms_contact_force" in ds:
        for v in ds.speed.values:
            d = ds.sel(speed=v)
            cols, names = _wheel_columns(d, (("psd_contact_force", "N2_per_Hz"),
                                             ("psd_wheel_displacement", "m2_per_Hz"),
                                             ("psd_rail_displacement", "m2_per_Hz")))
            written.append(save_csv(folder / f"stationary_v{v:g}.csv",
                                     [d.psd_frequency.values, *cols], ["frequency_Hz", *names]))
    if "receptance_real" in ds:
        cols, names = [ds.frequency.values], ["frequency_Hz"]
        for v in ds.speed.values:
            for part in ("real", "imag"):
                cols.append(ds[f"receptance_{part}"].sel(speed=v).values)
                names.append(f"receptance_{part}_m_per_N_v{v:g}")
        written.append(save_csv(folder / "receptance.csv", cols, names))
    return written


@contextlib.contextmanager
def staged_output(out: Path, command: str = ""):
    """Write into a temporary folder beside ``out``; it becomes ``out`` only on success.

    A failure while computing or writing leaves ``out`` untouched (nothing half-written).
    The folder gets a manifest (``fourtrack-manifest.json``: the files, the command, the
    version); an existing ``out`` (the command line allows only an earlier fourtrack output,
    with ``--force``) is replaced as a whole, so no file of an earlier run stays mixed in.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    old = None
    try:
        yield stage
        files = sorted(p.name for p in stage.iterdir())
        (stage / "fourtrack-manifest.json").write_text(json.dumps(
            {"files": files, "command": command, "fourtrack_version": __version__},
            indent=1) + "\n")
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}-old-", dir=out.parent))
            os.replace(out, old / out.name)
        os.replace(stage, out)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
