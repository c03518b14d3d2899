"""A passage's outputs as named numpy arrays with their dimensions and attributes.

They are the one source of the passage's Dataset (:func:`fourtrack.study.datasets.
passage_dataset`, the variables listed in :mod:`fourtrack.study.results`) and of the command
line's summary table, which so needs neither xarray nor pandas nor dask (0.6 s of a 3 s
``fourtrack run``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fourtrack.runtime.passage.simulation import Simulation
from fourtrack.study.scenario import Scenario

#: name -> (dimensions, values, attributes), the form of an xarray Variable's parts
Arrays = dict[str, tuple[tuple[str, ...], np.ndarray, dict]]


def dof_names(scenario: Scenario) -> tuple[list[str], list[str]]:
    """The vehicles' DOF names (``vehicle_<i>.<dof>``) and their units (m or rad)."""
    names, units = [], []
    for i, veh in enumerate(scenario.train.vehicles):
        for dof in veh.module.DOFS:
            names.append(f"vehicle_{i + 1}.{dof}")
            units.append("rad" if dof.endswith(".pitch") else "m")
    return names, units


def _entry(dims: str | tuple[str, ...], values, attrs: dict) -> tuple:
    return ((dims,) if isinstance(dims, str) else tuple(dims)), np.asarray(values), attrs


def passage_arrays(scenario: Scenario, sims: Sequence[Simulation],
                   window: tuple[float, float] | None = None) -> tuple[Arrays, Arrays]:
    """The data variables and the coordinates of one :class:`Simulation` per speed (all on
    one time axis), in SI units with the project's conventions; every time axis cut to the
    output ``window`` (s) if given."""
    s0 = sims[0]
    m = len(s0.positions)
    names, units = dof_names(scenario)

    def stack(attr: str) -> np.ndarray:
        return np.stack([getattr(s, attr) for s in sims])

    def var(dims, data, unit, long_name):
        return _entry(dims, data, {"units": unit, "long_name": long_name})

    T, W, L, P, S = "time", "wheel", "layer", "point", "speed"
    losses = [s.contact_loss() for s in sims]
    data = {
        "wheel_position": var(W, s0.positions, "m", "l_i: distance behind the leading wheel"),
        "static_load": var(W, s0.static_load, "N", "static wheel load on a rigid rail"),
        "contact_force": var((S, T, W), stack("contact_force"), "N",
                             "dynamic contact force, positive downward on the rail"),
        "wheel_displacement": var((S, T, W), stack("wheel_displacement"), "m",
                                  "dynamic wheel displacement, positive downward"),
        "rail_displacement": var((S, T, W), stack("rail_displacement"), "m",
                                 "dynamic rail displacement at the moving contact"),
        "irregularity": var((S, T, W), stack("irregularity"), "m",
                            "rail irregularity dw under the wheel, positive = depression"),
        "layer_displacement": var((S, T, L, W), stack("layer_displacement"), "m",
                                  "dynamic displacement of every layer under the contacts"),
        "vehicle_displacement": var(
            (S, T, "dof"), np.stack([np.concatenate(s.vehicle_dofs, axis=1) for s in sims]),
            "m or rad (see dof_unit)",
            "vehicle DOFs: heave positive downward; pitch moves a point ahead of the centre down"),
        "rail_dead_load": var((S, W), stack("rail_dead_load"), "m",
                              "rail under each wheel from the moving dead load"),
        "min_total_contact_force": var(
            (S, W), np.stack([low for low, _ in losses]), "N",
            "smallest static + dynamic contact force; below zero the wheel would lift off "
            "(the model assumes permanent contact)"),
        "max_total_contact_force": var(
            (S, W), np.stack([s.total_contact_force.max(axis=0) for s in sims]), "N",
            "largest static + dynamic contact force"),
        "contact_loss_duration": var(
            (S, W), np.stack([lost for _, lost in losses]), "s",
            "time with a total contact force below zero (0: contact kept)"),
        "contact_residual": var(S, [s.contact_residual for s in sims], "m",
                                "max |w_wheel - w_rail - dw| over time (eq. 23 check)"),
        "point_displacement": var((S, T, P), stack("point_displacement"), "m",
                                  "dynamic rail displacement at fixed x (NaN: not computed)"),
        "point_dead_load": var((S, T, P), stack("point_dead_load"), "m",
                               "rail displacement at fixed x from the moving dead load"),
        "snapshot": var((S, "snapshot_time", L, "x"), stack("snapshots"), "m",
                        "dynamic deflection of every layer along the track"),
        "snapshot_dead_load": var((S, "snapshot_time", L, "x"), stack("snapshot_dead_load"),
                                  "m", "deflection of every layer from the moving dead load"),
    }
    if scenario.contact is not None:
        data["min_total_contact_force"][2]["long_name"] = "smallest total contact force"
        data["contact_loss_duration"][2]["long_name"] = "time without contact"
    coords = {
        S: _entry(S, scenario.speeds, {"units": "m/s"}),
        T: _entry(T, s0.time, {"units": "s", "long_name": "t; leading wheel at x = 0 at t = 0"}),
        W: _entry(W, np.arange(1, m + 1), {"long_name": "wheel number, front to back"}),
        L: _entry(L, list(scenario.track.layers), {"long_name": "track layer, top first"}),
        P: _entry(P, s0.points, {"units": "m", "long_name": "fixed position x"}),
        "snapshot_time": _entry("snapshot_time", s0.snapshot_times, {"units": "s"}),
        "x": _entry("x", s0.snapshot_x, {"units": "m", "long_name": "position along the track"}),
        "dof": _entry("dof", names, {}),
        "dof_unit": _entry("dof", units, {}),
    }
    if window is not None:
        time = coords[T][1]
        data, coords = in_window(data, time, window), in_window(coords, time, window)
    return data, coords


def in_window(arrays: Arrays, time: np.ndarray, window: tuple[float, float]) -> Arrays:
    """``arrays`` with every ``time`` axis cut to the samples within ``window`` (s)."""
    keep = np.nonzero((time >= window[0]) & (time <= window[1]))[0]
    return {name: (dims, values.take(keep, axis=dims.index("time")) if "time" in dims
                   else values, attrs)
            for name, (dims, values, attrs) in arrays.items()}
