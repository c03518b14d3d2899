"""The reference paper's examples (Figs. 5, 6, 7) on their embedded defaults.

``fourtrack paper --out DIR`` writes, for each figure, a PNG, the data behind it (netCDF and
CSV) and, for Figs. 6 and 7, the scenario file that reproduces it with ``fourtrack run``;
it prints a summary table (receptance peaks, peak contact forces, contact residual).

- Fig. 5: moving-contact receptance of the slab track (Table 1) at v = 0, 40, 80, 160 m/s,
  pad damping x1, x10, x100, 1-400 Hz.
- Fig. 6: quarter car (Table 2) at 80 m/s over a 1 mm cosine dip, 20 m long, from x = -10 m.
- Fig. 7: bogie (Table 3) at 80 m/s over a 1 mm cosine dip, 2 m long, from x = -1 m (the
  second wheelset reaches it at t = 0.01875 s, as in the paper's text).
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from fourtrack import plots
from fourtrack.runtime.track.track import Track
from fourtrack.study import results
from fourtrack.study.scenario import scenario_from_dict

FIG5_SPEEDS = (0.0, 40.0, 80.0, 160.0)
FIG5_FACTORS = (1.0, 10.0, 100.0)
FIG5_FREQUENCIES = np.linspace(1.0, 400.0, 1200)

_SCENARIO = """\
# The reference paper's Fig. {fig}: {what}.
# Run it with `fourtrack run fig{fig}.toml --out fig{fig}`.
[track]
model = "slab_track"
parameters = "slab_track_paper"

[[vehicles]]
model = "{vehicle}"
parameters = "{vehicle}_paper"
position = 0.0

[motion]
speed = 80.0

[irregularity]
type = "cosine_dip"
start = {start}
length = {length}
depth = 1.0e-3

[output]
points = [0.0]
snapshot_times = [0.0]
snapshot_x = [-20.0, 20.0, 161]
"""

TITLES = {6: "quarter car (Table 2) over a 20 m cosine dip",
          7: "bogie (Table 3) over a 2 m cosine dip"}
SCENARIOS = {
    6: _SCENARIO.format(fig=6, what=TITLES[6], vehicle="quarter_car_3dof", start=-10.0,
                        length=20.0),
    7: _SCENARIO.format(fig=7, what=TITLES[7], vehicle="bogie_5dof", start=-1.0, length=2.0),
}


def fig5() -> xr.Dataset:
    """Receptance at the Fig. 5 speeds for each pad-damping factor."""
    base = Track.from_catalog("slab_track", "slab_track_paper")
    parts = []
    for factor in FIG5_FACTORS:
        track = Track(base.module, base.parameters.with_overrides(
            {"c_pad": factor * base.params["c_pad"]}))
        parts.append(results.receptance_dataset(track, FIG5_SPEEDS, FIG5_FREQUENCIES))
    ds = xr.concat(parts, dim="pad_damping_factor")
    return ds.assign_coords(pad_damping_factor=("pad_damping_factor", list(FIG5_FACTORS)))


def peaks(f: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Frequencies of the local maxima of ``a(f)``."""
    i = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] > a[2:]))[0] + 1
    return f[i]


def run(out: Path, step: Callable[[str], None] | None = None) -> str:
    """Compute and write everything into ``out``; returns the summary table."""
    step = step or (lambda text: None)
    r5 = fig5()
    step("Fig. 5")
    passages = {}
    for fig, text in SCENARIOS.items():
        scenario = scenario_from_dict(tomllib.loads(text), source=f"fig{fig}.toml", text=text)
        passages[fig] = results.run(scenario)
        step(f"Fig. {fig}")

    lines = ["Fig. 5  receptance peaks (Hz), slab track (Table 1), v = 0 / 160 m/s"]
    for factor in FIG5_FACTORS:
        d = r5.sel(pad_damping_factor=factor)
        mag = np.hypot(d.receptance_real, d.receptance_imag).values
        p0, p1 = (np.round(peaks(FIG5_FREQUENCIES, mag[i]), 1).tolist()
                  for i in (0, FIG5_SPEEDS.index(160.0)))
        lines.append(f"  pad damping x{factor:<4g} {p0} / {p1}")
    lines.append(f"{'':8}{'peak |N_i| (kN)':<22}{'static load (kN)':<18}contact residual (m)")
    for fig, ds in passages.items():
        peak = np.abs(ds.contact_force.isel(speed=0)).max("time").values / 1e3
        lines.append(f"Fig. {fig}  {str(np.round(peak, 2).tolist()):<22}"
                     f"{ds.static_load.values[0] / 1e3:<18.2f}"
                     f"{float(ds.contact_residual[0]):.2e}")
    summary = "\n".join(lines)

    with results.staged_output(out) as stage:
        plots.pad_damping_figure(r5, stage / "fig5_receptance.png")
        results.write_netcdf(r5, stage / "fig5_receptance.nc")
        _fig5_csv(r5, stage / "fig5_receptance.csv")
        for fig, ds in passages.items():
            (stage / f"fig{fig}.toml").write_text(SCENARIOS[fig])
            results.write_netcdf(ds, stage / f"fig{fig}.nc")
            csv = results.write_csv(ds, stage)
            for path in csv:
                path.rename(stage / f"fig{fig}_{path.name}")
            v = float(ds.speed[0])
            plots.passage_figure(ds, v, stage / f"fig{fig}_passage.png",
                                 title=f"Fig. {fig}: {TITLES[fig]}, v = {v:g} m/s")
            plots.snapshot_figure(ds, v, stage / f"fig{fig}_snapshot.png")
        (stage / "summary.txt").write_text(summary + "\n")
    return summary


def _fig5_csv(ds: xr.Dataset, path: Path) -> None:
    cols, names = [ds.frequency.values], ["frequency_Hz"]
    for factor in ds.pad_damping_factor.values:
        for v in ds.speed.values:
            d = ds.sel(pad_damping_factor=factor, speed=v)
            cols += [d.receptance_real.values, d.receptance_imag.values]
            names += [f"receptance_{p}_m_per_N_pad_x{factor:g}_v{v:g}" for p in ("real", "imag")]
    results.save_csv(path, cols, names)
