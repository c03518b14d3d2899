"""What ``fourtrack sweep`` prints and draws: its JSON and one figure per metric."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from fourtrack.plots import plt
from fourtrack.study.datasets import CONVENTIONS, nulled
from fourtrack.sweeps import metrics as _metrics
from fourtrack.sweeps import sensitivity
from fourtrack.sweeps.keys import dimension_name


def sweep_json(ds: xr.Dataset, sweep) -> dict:
    """The JSON of ``fourtrack sweep``: ``axes``, ``samples``, ``metrics`` (nested lists
    ``[dimension 1]...[wheel]``, ``null`` where a point failed), ``failures``, ``warnings``,
    and for a Morris or Saltelli design ``sensitivity``."""
    out: dict = {"conventions": CONVENTIONS, "dims": list(sweep.dims),
                 "axes": [{"key": k, "values": list(v)} for d in sweep.dimensions
                          for k, v in zip(d.keys, d.values, strict=True)]}
    if sweep.design:
        out["samples"] = {p.key: ds[dimension_name(p.key)].values.tolist()
                          for p in sweep.design.parameters}
        out["design"] = {"method": sweep.design.method, "samples": sweep.design.samples,
                         "seed": sweep.design.seed}
    if "speed" in ds.coords:
        out["speed_m_s"] = ds.speed.values.tolist()
    out["metrics"] = {_metrics.variable_name(n): nulled(ds[n].values) for n in sweep.metrics}
    flat_fail = ds.failure.values.reshape(-1)
    flat_warn = ds.warning.values.reshape(-1)
    out["failures"] = [{"point": int(i), "values": sweep.assignments(int(i)),
                        "message": str(flat_fail[i])}
                       for i in np.flatnonzero([bool(m) for m in flat_fail])]
    out["warnings"] = [{"point": int(i), "message": str(flat_warn[i])}
                       for i in np.flatnonzero([bool(m) for m in flat_warn])]
    if sweep.design and sweep.design.method in ("morris", "saltelli"):
        sens = {}
        for n in sweep.metrics:
            var = ds[n].transpose("sample", ...)
            result = sensitivity.indices(sweep.design, var.values)
            sens[_metrics.variable_name(n)] = {
                p.key: {k: nulled(v[i]) for k, v in result.items()}
                for i, p in enumerate(sweep.design.parameters)}
        out["sensitivity"] = sens
    return out


def _worst_wheel(var: xr.DataArray) -> xr.DataArray:
    """The metric at the wheel (and speed) where it is largest in magnitude."""
    for d in ("wheel", "speed"):
        if d in var.dims:
            var = var.isel({d: abs(var).fillna(-np.inf).argmax(d)})
    return var


def sweep_figures(ds: xr.Dataset, sweep, folder: Path) -> list[Path]:
    """One figure per metric of a sweep: the metric against the first dimension (one line
    per value of the second, the others at their first value; a scatter against every random
    parameter for a random design), a heat map over the first two dimensions, and for a
    Morris or Saltelli design the sensitivity bars.  The worst wheel (and speed) is shown."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    grid_dims = [d.name for d in sweep.dimensions]
    for name in sweep.metrics:
        unit = _metrics.METRICS[name].unit
        var = _worst_wheel(ds[name])
        panels = (1 if grid_dims or sweep.design else 0) + (len(grid_dims) >= 2) + bool(
            sweep.design and sweep.design.method in ("morris", "saltelli"))
        fig, axes = plt.subplots(1, max(panels, 1), figsize=(5.5 * max(panels, 1), 4.2),
                                 squeeze=False)
        axes = list(axes[0])
        if grid_dims:
            ax = axes.pop(0)
            x = grid_dims[0]
            rest = {d: 0 for d in var.dims if d not in (x, grid_dims[1:2] and grid_dims[1])}
            line = var.isel(rest)
            if len(grid_dims) >= 2:
                for j, y in enumerate(ds[grid_dims[1]].values):
                    ax.plot(ds[x].values, line.isel({grid_dims[1]: j}).values, "o-",
                            label=f"{ds[grid_dims[1]].attrs.get('key', grid_dims[1])} = {y:.4g}")
                ax.legend(fontsize=8)
            else:
                ax.plot(ds[x].values, line.values, "o-")
            ax.set(xlabel=ds[x].attrs.get("key", x), ylabel=f"{name} ({unit})")
            ax.grid(True, alpha=0.3)
            if len(grid_dims) >= 2:
                ax = axes.pop(0)
                rest = {d: 0 for d in var.dims if d not in grid_dims[:2]}
                m = var.isel(rest).transpose(grid_dims[1], grid_dims[0]).values
                im = ax.imshow(m, origin="lower", aspect="auto", cmap="viridis")
                ax.set_xticks(range(m.shape[1]), [f"{v:.3g}" for v in ds[grid_dims[0]].values],
                              fontsize=7)
                ax.set_yticks(range(m.shape[0]), [f"{v:.3g}" for v in ds[grid_dims[1]].values],
                              fontsize=7)
                ax.set(xlabel=ds[grid_dims[0]].attrs.get("key", grid_dims[0]),
                       ylabel=ds[grid_dims[1]].attrs.get("key", grid_dims[1]))
                fig.colorbar(im, ax=ax, label=f"{name} ({unit})")
        elif sweep.design:
            ax = axes.pop(0)
            for p in sweep.design.parameters:
                c = ds[dimension_name(p.key)]
                ax.plot((c - c.min()) / (c.max() - c.min()), var.transpose("sample", ...)
                        .values.reshape(c.size, -1)[:, 0], ".", ms=3, label=p.key)
            ax.set(xlabel="parameter, scaled to its design range", ylabel=f"{name} ({unit})")
            ax.legend(fontsize=8)
            ax.grid(True, alpha=0.3)
        if sweep.design and sweep.design.method in ("morris", "saltelli") and axes:
            ax = axes.pop(0)
            f = var.transpose("sample", ...).values.reshape(sweep.design.n_points, -1)[:, 0]
            idx = sensitivity.indices(sweep.design, f)
            keys = [p.key for p in sweep.design.parameters]
            pos = np.arange(len(keys))
            if sweep.design.method == "morris":
                order = np.argsort(idx["mu_star"])
                ax.barh(pos - 0.2, idx["mu_star"][order], height=0.4, label="mu* (importance)")
                ax.barh(pos + 0.2, idx["sigma"][order], height=0.4,
                        label="sigma (interaction, non-linearity)")
                ax.set(xlabel=f"Morris elementary effects ({unit} per range)")
                ax.legend(fontsize=8)
            else:
                order = np.argsort(idx["ST"])
                ax.barh(pos - 0.2, idx["S1"][order], height=0.4, label="first order S1")
                ax.barh(pos + 0.2, idx["ST"][order], height=0.4, label="total ST")
                ax.set(xlabel="Sobol index")
                ax.legend(fontsize=8)
            ax.set_yticks(pos, [keys[i] for i in order], fontsize=8)
        fig.suptitle(f"{name}: {sweep.source}", fontsize=9)
        fig.tight_layout()
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
