"""Named summary metrics of a study: what a sweep keeps of every point.

Each metric is computed from the study's Dataset (:func:`fourtrack.study.results.run`) over its
output window, per speed and, where it applies, per wheel; forces positive downward on the
rail, displacements positive downward.  ``total`` means static + dynamic (the moving dead
load included); the model assumes permanent contact, so a negative total force means the
wheel would have lifted off (``contact_loss`` says for how long).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from fourtrack.study.scenario import Scenario


@dataclass(frozen=True)
class Metric:
    unit: str
    long_name: str
    needs: str                  # "passage" or "receptance" or "track"
    dims: tuple[str, ...]       # besides the speed
    compute: Callable[[xr.Dataset, Scenario], xr.DataArray]


def _total_force(ds: xr.Dataset) -> xr.DataArray:
    return ds.static_load + ds.contact_force


def _slab(ds: xr.Dataset, sc: Scenario) -> xr.DataArray:
    """Total displacement of the second layer under each wheel: its dynamic part plus the
    moving dead load's (constant in the moving frame)."""
    from fourtrack.runtime.passage.simulation import dead_load

    train = sc.train
    dead = np.stack([dead_load(sc.track, train, v, -np.asarray(train.wheel_positions), 0.0,
                               layer=1, g=sc.output.gravity) for v in ds.speed.values])
    dyn = ds.layer_displacement.isel(layer=1)
    return (dyn + xr.DataArray(dead, dims=("speed", "wheel"))).max("time")


def _peak_receptance(ds: xr.Dataset) -> xr.DataArray:
    return np.hypot(ds.receptance_real, ds.receptance_imag)


METRICS: dict[str, Metric] = {
    "peak_contact_force": Metric(
        "N", "largest total (static + dynamic) contact force", "passage", ("wheel",),
        lambda ds, sc: _total_force(ds).max("time")),
    "min_contact_force": Metric(
        "N", "smallest total contact force (below 0: the wheel would lift off)", "passage",
        ("wheel",), lambda ds, sc: _total_force(ds).min("time")),
    "rms_contact_force": Metric(
        "N", "RMS of the dynamic contact force over the output window", "passage", ("wheel",),
        lambda ds, sc: np.sqrt((ds.contact_force ** 2).mean("time"))),
    "dynamic_amplification": Metric(
        "1", "peak total contact force / static wheel load", "passage", ("wheel",),
        lambda ds, sc: _total_force(ds).max("time") / ds.static_load),
    "max_rail_displacement": Metric(
        "m", "largest total rail displacement under the wheel (dead load + dynamic)",
        "passage", ("wheel",), lambda ds, sc: (ds.rail_dead_load + ds.rail_displacement)
        .max("time")),
    "max_slab_displacement": Metric(
        "m", "largest total displacement of the second layer under the wheel", "passage",
        ("wheel",), _slab),
    "contact_loss": Metric(
        "s", "time with a total contact force below zero (0: contact kept)", "passage",
        ("wheel",), lambda ds, sc: ds.contact_loss_duration),
    "peak_receptance": Metric(
        "m/N", "largest |alpha / (2 pi)| over the receptance band", "receptance", (),
        lambda ds, sc: _peak_receptance(ds).max("frequency")),
    "peak_receptance_frequency": Metric(
        "Hz", "frequency of the largest |alpha / (2 pi)|", "receptance", (),
        lambda ds, sc: ds.frequency[_peak_receptance(ds).argmax("frequency")]),
    "critical_speed": Metric(
        "m/s", "lowest critical speed of the undamped track (NaN: none below 2000 m/s)",
        "track", (), lambda ds, sc: _critical(sc)),
}
#: What a sweep keeps unless its [output] metrics say otherwise.
DEFAULT = ("peak_contact_force", "min_contact_force", "rms_contact_force",
           "max_rail_displacement")


def _critical(sc: Scenario) -> xr.DataArray:
    vc = sc.track.critical_speeds()
    return xr.DataArray(float(vc[0]) if vc.size else float("nan"))


def variable_name(name: str) -> str:
    """The JSON key of a metric, with its unit: ``peak_contact_force_N``."""
    unit = METRICS[name].unit
    suffix = {"1": "", "m/N": "_m_per_N", "m/s": "_m_s"}.get(unit, f"_{unit}")
    return name + suffix


def shapes(sc: Scenario, names: Sequence[str], where: str) -> dict[str, tuple]:
    """``name -> (dims, shape)`` of every metric of one point of a study like ``sc``;
    refuses a metric the study cannot give."""
    out = {}
    speeds = len(sc.speeds)
    for n in names:
        m = METRICS[n]
        if m.needs == "passage" and not sc.passage:
            raise ValueError(f"{where}: {n} needs a passage (an [irregularity] or wheel "
                             "irregularities in the base scenario)")
        if m.needs == "passage" and n == "max_slab_displacement" and len(sc.track.layers) < 2:
            raise ValueError(f"{where}: {n} needs a track of two layers or more "
                             f"({sc.track.module.NAME} has one)")
        if m.needs == "receptance" and not sc.output.receptance_hz:
            raise ValueError(f"{where}: {n} needs [output] receptance in the base scenario")
        if sc.soil is not None and n in ("max_slab_displacement", "critical_speed"):
            raise ValueError(f"{where}: {n} is not computed on a soil (its dead load and "
                             "critical speeds come from the track's poles, which a track on "
                             "the ground has not); `fourtrack critical-speed` gives the "
                             "critical speed on a soil")
        dims: tuple[str, ...] = () if m.needs == "track" else ("speed",) * (speeds > 1)
        size = {"speed": speeds, "wheel": sc.train.n_wheels}
        dims = dims + m.dims
        out[n] = (dims, tuple(size[d] for d in dims))
    return out


def evaluate(ds: xr.Dataset, sc: Scenario, names: Sequence[str]) -> dict[str, np.ndarray]:
    """Every metric of one point, as arrays over ``(speed,)`` (if several) ``(wheel,)``."""
    out = {}
    for n in names:
        m = METRICS[n]
        value = m.compute(ds, sc)
        if m.needs != "track" and len(sc.speeds) == 1:
            value = value.isel(speed=0)
        out[n] = np.asarray(value.transpose(*[d for d in ("speed", "wheel")
                                              if d in value.dims]).values, dtype=float)
    return out
