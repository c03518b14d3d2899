"""The Datasets of a study and their machine-readable (JSON) form; the variables are listed
in :mod:`fourtrack.study.results`."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence

import numpy as np
import xarray as xr

from fourtrack._version import __version__
from fourtrack.runtime.excitation.irregularity import Harmonic
from fourtrack.runtime.passage.simulation import (
    Simulation,
)
from fourtrack.runtime.passage.stationary import stationary_response
from fourtrack.runtime.sleepers.stationary import sleeper_stationary_response
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train
from fourtrack.study.passage_arrays import dof_names, passage_arrays
from fourtrack.study.scenario import Scenario

CONVENTIONS = ("SI units; half track (one rail); displacements positive downward; contact "
               "forces positive downward on the rail; dw > 0 is a depression; wheel i at "
               "x = v t - l_i, leading wheel at x = 0 at t = 0; transform kernel "
               "exp(-i k x - i omega t); dynamic parts unless named *_dead_load")

Step = Callable[[str], None]


def _variable(dims, data, attrs: dict) -> xr.Variable:
    """A Variable of a numpy array, made without xarray's conversion of arbitrary data: that
    looks for dask arrays and so imports dask.array (0.4 s, a third of a short run)."""
    return xr.Variable(dims, np.asarray(data), attrs, fastpath=True)


def passage_dataset(scenario: Scenario, sims: Sequence[Simulation],
                    window: tuple[float, float] | None = None) -> xr.Dataset:
    """The Dataset of :func:`run` from one :class:`Simulation` per speed (same time axis),
    cut to the output ``window`` (s) if given."""
    data, coords = passage_arrays(scenario, sims, window)
    track, train = scenario.track, scenario.train
    ds = xr.Dataset({n: _variable(*v) for n, v in data.items()},
                    coords={n: _variable(*v) for n, v in coords.items()})
    # every interval without contact, per speed and wheel: ragged, so JSON in an attribute
    ds.attrs["contact_losses"] = json.dumps([s.contact_losses() for s in sims])
    hertz = scenario.contact is not None
    ds.attrs["contact_model"] = (f"hertz: P = C_H delta^1.5, loss of contact allowed; "
                                 f"{scenario.contact.source}" if hertz else
                                 "linear: permanent contact (the vehicle's contact springs, or "
                                 "rigid)")
    if isinstance(scenario.irregularity, Harmonic):
        ds.attrs["steady_state_wavelength_m"] = scenario.irregularity.wavelength
    ds.attrs.update(
        title="fourtrack passage",
        conventions=CONVENTIONS,
        fourtrack_version=__version__,
        track_model=track.module.NAME, track_parameters=track.parameters.label,
        vehicles=", ".join(f"{v.module.NAME} ({v.parameters.label}) at {v.position:g} m"
                           for v in train.vehicles),
        **parameter_attrs(track, train),
        irregularity=repr(scenario.irregularity) if not hasattr(
            scenario.irregularity, "values") else "sampled profile",
        accuracy=(sims[0].accuracy if hasattr(sims[0], "accuracy") else
                  "steady state, exact" if sims[0].grid is None else
                  f"grid chosen for tolerance {scenario.output.tolerance:g}: displacements "
                  "converge to about that fraction of their peak, contact forces to about "
                  f"{20 * scenario.output.tolerance ** 0.5:.2g} of theirs (like 20 sqrt(tol), "
                  "measured; Gibbs ringing where the profile's curvature jumps)")
        + ("" if scenario.soil is None else
           "; on the soil the track's Green's functions are within about 1e-4 of the point "
           "receptance of a quadrature with the exact ground stiffness (its table's error)"
           + ("" if sims[0].grid is None else "; plain window")
           + ("" if not (len(scenario.output.points) or len(scenario.output.snapshot_times))
              else "; fixed points and snapshots: the dynamic deflections from frequencies to "
              "250 Hz and wavenumbers to 20 rad/m (within about 2e-3 of their peaks), the "
              "dead load from the wheels within 60 m")),
    )
    if scenario.soil is not None:
        ds.attrs.update(soil=scenario.soil.name, contact_width_m=scenario.contact_width)
    return ds


def receptance_dataset(track: Track, speeds: Sequence[float],
                       frequencies_hz: Sequence[float], step: Step | None = None) -> xr.Dataset:
    """Moving-contact receptance ``alpha / (2 pi)`` (m/N, eq. 33) at speeds x frequencies."""
    f = np.asarray(frequencies_hz, dtype=float)
    rec = []
    for v in speeds:
        rec.append(track.receptance(2 * np.pi * f, float(v)))
        if step:
            step(f"v = {v:g} m/s")
    rec = np.array(rec).reshape(len(speeds), f.size)
    desc = "rail displacement at the moving contact per unit harmonic contact force"
    ds = xr.Dataset(
        {"receptance_real": (("speed", "frequency"), rec.real, {"units": "m/N",
                                                                 "long_name": desc}),
         "receptance_imag": (("speed", "frequency"), rec.imag, {"units": "m/N",
                                                                 "long_name": desc})},
        coords={"speed": ("speed", np.asarray(speeds, dtype=float), {"units": "m/s"}),
                "frequency": ("frequency", f, {"units": "Hz",
                                               "long_name": "moving-frame frequency"})})
    ds.attrs.update(conventions=CONVENTIONS, fourtrack_version=__version__,
                    track_model=track.module.NAME, track_parameters=track.parameters.label,
                    accuracy="exact by residues, about 1e-12 relative",
                    **parameter_attrs(track))
    return ds


def parameter_attrs(track: Track, train: Train | None = None) -> dict[str, str]:
    """Dataset attributes with every parameter value a result was computed with: its name,
    value, unit and origin (the parameter set's name, or ``override``), as JSON text
    (netCDF attributes hold no nested structures)."""
    out = {"track_parameter_values": json.dumps(track.parameters.provenance())}
    if train is not None and train.name:
        out["train"] = train.name
    if train is not None:
        out["vehicle_parameter_values"] = json.dumps(
            [veh.parameters.provenance() for veh in train.vehicles])
    return out


def parameters_json(ds: xr.Dataset) -> dict:
    """The ``parameters`` key of the JSON output, from :func:`parameter_attrs`."""
    out = {}
    if "track_parameter_values" in ds.attrs:
        out["track"] = json.loads(ds.attrs["track_parameter_values"])
    if "vehicle_parameter_values" in ds.attrs:
        out["vehicles"] = json.loads(ds.attrs["vehicle_parameter_values"])
    if "train" in ds.attrs:
        out["train"] = ds.attrs["train"]
    return out


def stationary_dataset(scenario: Scenario, n: int = 2001) -> xr.Dataset:
    """PSDs, RMS values and one-third-octave band levels of the stationary random response
    to ``scenario.spectrum`` at every speed, on one log frequency axis (NaN outside the band
    a speed's spectrum covers).  Band levels: contact force dB re 1 N, displacements dB re
    1 um (``10 log10`` of the band's mean square over the reference squared)."""
    sp, band = scenario.spectrum, scenario.spectrum_band or scenario.spectrum.valid
    # on the sleepers the response is cyclostationary: its PSDs are averaged over a bay
    respond = (sleeper_stationary_response if isinstance(scenario.track, SleeperTrack)
               else stationary_response)
    resps = [respond(scenario.track, scenario.train, v, sp, band) for v in scenario.speeds]
    f = np.geomspace(min(r.frequency[0] for r in resps), max(r.frequency[-1] for r in resps), n)

    def on_grid(r, S):
        S = S if S.ndim == 2 else S[:, None]
        inside = (f >= r.frequency[0]) & (f <= r.frequency[-1])
        out = np.full((f.size, S.shape[1]), np.nan)
        with np.errstate(divide="ignore"):
            logS = np.log(S)
        for j in range(S.shape[1]):
            out[inside, j] = np.exp(np.interp(np.log(f[inside]), np.log(r.frequency),
                                              logS[:, j]))
        return out

    names = (("contact_force", "contact_force", "N", 1.0, "dB re 1 N"),
             ("wheel", "wheel_displacement", "m", 1e-6, "dB re 1 um"),
             ("rail", "rail_displacement", "m", 1e-6, "dB re 1 um"))
    centres = sorted({float(np.round(c, 6)) for r in resps
                      for c in r.band_levels("contact_force", 1.0)[0]})
    data = {"psd_irregularity": (("speed", "psd_frequency"),
                                 np.stack([on_grid(r, r.psd_irregularity)[:, 0] for r in resps]),
                                 {"units": "m^2/Hz", "long_name": "rail profile seen by a "
                                  "wheel, one-sided PSD"}),
            "rms_irregularity": ("speed", [r.rms["irregularity"][0] for r in resps],
                                 {"units": "m"})}
    for key, name, unit, ref, ref_name in names:
        data[f"psd_{name}"] = (("speed", "psd_frequency", "wheel"),
                               np.stack([on_grid(r, getattr(r, f"psd_{key}")) for r in resps]),
                               {"units": f"{unit}^2/Hz", "long_name": f"one-sided PSD, {name}"})
        data[f"rms_{name}"] = (("speed", "wheel"), np.stack([r.rms[key] for r in resps]),
                               {"units": unit, "long_name": f"RMS over the band, {name}"})
        data[f"rms_{name}_error"] = (("speed", "wheel"),
                                     np.stack([r.rms_error[key] for r in resps]),
                                     {"units": unit, "long_name": "quadrature error estimate"})
        levels = np.full((len(resps), len(centres), len(scenario.train.wheel_positions)), np.nan)
        for s, r in enumerate(resps):
            fc, L = r.band_levels(key, ref)
            idx = np.searchsorted(centres, np.round(fc, 6))
            levels[s, idx] = L
        data[f"band_level_{name}"] = (("speed", "band_frequency", "wheel"), levels,
                                      {"units": ref_name, "long_name":
                                       f"one-third-octave band level, {name}"})
    names, units = dof_names(scenario)
    data["psd_vehicle_displacement"] = (
        ("speed", "psd_frequency", "dof"),
        np.stack([np.concatenate([on_grid(r, S) for S in r.vehicle_psd], axis=1)
                  for r in resps]),
        {"units": "m^2/Hz or rad^2/Hz (see dof_unit)", "long_name": "one-sided PSD, vehicle"})
    data["rms_vehicle_displacement"] = (
        ("speed", "dof"),
        np.stack([np.concatenate([r.rms[f"vehicle_{i + 1}"] for i in range(len(r.vehicle_psd))])
                  for r in resps]),
        {"units": "m or rad (see dof_unit)", "long_name": "RMS over the band, vehicle DOFs"})
    m = len(scenario.train.wheel_positions)
    ds = xr.Dataset(data, coords={
        "speed": ("speed", np.array(scenario.speeds), {"units": "m/s"}),
        "psd_frequency": ("psd_frequency", f, {"units": "Hz"}),
        "band_frequency": ("band_frequency", np.array(centres),
                           {"units": "Hz", "long_name": "one-third-octave band centre"}),
        "wheel": ("wheel", np.arange(1, m + 1)),
        "dof": ("dof", names), "dof_unit": ("dof", units)})
    ds.attrs.update(**parameter_attrs(scenario.track, scenario.train))
    ds.attrs.update(spectrum=sp.name or type(sp).__name__,
                    spectrum_band_rad_per_m=f"{band[0]:.6g} .. {band[1]:.6g}",
                    stationary_accuracy="RMS by the trapezoidal rule on a log grid; "
                                        "rms_*_error estimates its error")
    if resps[0].approximations is not None:
        a = [r.approximations for r in resps]
        ds.attrs.update(
            stationary_accuracy="on the sleepers: the PSDs averaged over a bay (the response "
            "is cyclostationary), without the smooth rail's sleeper-passing lines; RMS by the "
            "trapezoidal rule on an input grid refined to its error estimate rms_*_error",
            stationary_sidebands=a[0]["sidebands"],
            stationary_sideband_truncation=max(x["truncation"] for x in a),
            stationary_quadrature_error=max(x["quadrature_error"] for x in a),
            stationary_input_frequencies=", ".join(str(x["input_frequencies"]) for x in a))
    return ds


def stationary_json(ds: xr.Dataset) -> dict:
    """``stationary``: RMS values, PSDs and band levels, indexed ``[speed][wheel][...]``."""
    out = {"speed_m_s": _series(ds.speed), "psd_frequency_hz": _series(ds.psd_frequency),
           "band_frequency_hz": _series(ds.band_frequency),
           "rms_irregularity_m": _series(ds.rms_irregularity),
           "vehicle_dofs": [str(d) for d in ds.dof.values],
           "rms_vehicle_displacement": [_series(row) for row in ds.rms_vehicle_displacement.values]}
    for name, unit, ref in (("contact_force", "N", "dB_re_1N"),
                            ("wheel_displacement", "m", "dB_re_1um"),
                            ("rail_displacement", "m", "dB_re_1um")):
        out[f"rms_{name}_{unit}"] = [_series(row) for row in ds[f"rms_{name}"].values]
        out[f"psd_{name}_{unit}2_per_Hz"] = [[_series(ds[f"psd_{name}"].values[s, :, i])
                                              for i in range(ds.sizes["wheel"])]
                                             for s in range(ds.sizes["speed"])]
        out[f"band_level_{name}_{ref}"] = [[_series(ds[f"band_level_{name}"].values[s, :, i])
                                            for i in range(ds.sizes["wheel"])]
                                           for s in range(ds.sizes["speed"])]
    return out


def _series(a: np.ndarray) -> list:
    """A JSON list with NaN as null."""
    return [None if x != x else float(x) for x in np.asarray(a, dtype=float).ravel()]


def _nested(a: np.ndarray, scalar: bool) -> list:
    """``[time]`` for a scalar speed, ``[speed][time]`` for a list of speeds."""
    a = np.asarray(a)
    return _series(a[0]) if scalar else [_series(row) for row in a]


def passage_json(ds: xr.Dataset, scalar_speed: bool = True) -> dict:
    """The machine-readable form of :func:`run` (keys documented in docs/guide/json.md)."""
    extra = {}
    if "rms_contact_force" in ds:
        extra["stationary"] = stationary_json(ds)
    if "receptance_real" in ds:
        extra.update(receptance_json(ds[["receptance_real", "receptance_imag"]]))
    extra["parameters"] = parameters_json(ds)
    if "contact_force" not in ds:
        return {"conventions": CONVENTIONS, **extra}
    out: dict = {
        "conventions": CONVENTIONS,
        "speed_m_s": float(ds.speed[0]) if scalar_speed else _series(ds.speed),
        "time_s": _series(ds.time),
        "contact_residual_m": (float(ds.contact_residual[0]) if scalar_speed
                               else _series(ds.contact_residual)),
        "wheels": [],
        "points": [],
    }
    losses = [[[list(iv) for iv in wheel] for wheel in per_speed]
              for per_speed in json.loads(ds.attrs.get("contact_losses", "[]"))]
    out["contact_model"] = ds.attrs.get("contact_model", "linear")
    for i in range(ds.sizes["wheel"]):
        w = ds.isel(wheel=i)
        out["wheels"].append({
            "position_m": float(w.wheel_position),
            "static_load_N": float(w.static_load),
            "rail_dead_load_m": (float(w.rail_dead_load[0]) if scalar_speed
                                 else _series(w.rail_dead_load)),
            "min_total_contact_force_N": (float(w.min_total_contact_force[0]) if scalar_speed
                                          else _series(w.min_total_contact_force)),
            "max_total_contact_force_N": (float(w.max_total_contact_force[0]) if scalar_speed
                                          else _series(w.max_total_contact_force)),
            "contact_loss_s": (float(w.contact_loss_duration[0]) if scalar_speed
                               else _series(w.contact_loss_duration)),
            "contact_losses": (losses[0][i] if scalar_speed
                               else [per_speed[i] for per_speed in losses]),
            "contact_force_N": _nested(w.contact_force, scalar_speed),
            "displacement_m": _nested(w.wheel_displacement, scalar_speed),
            "rail_displacement_m": _nested(w.rail_displacement, scalar_speed),
            "irregularity_m": _nested(w.irregularity, scalar_speed),
        })
    for p in range(ds.sizes["point"]):
        pt = ds.isel(point=p)
        out["points"].append({
            "x_m": float(pt.point),
            "rail_displacement_m": _nested(pt.point_displacement, scalar_speed),
            "rail_dead_load_m": _nested(pt.point_dead_load, scalar_speed),
        })
    # the receptance's speeds are the passage's: keep the passage's form of speed_m_s
    out.update({k: val for k, val in extra.items() if k != "speed_m_s"})
    return out


def receptance_json(ds: xr.Dataset) -> dict:
    """``frequency_hz``, ``speed_m_s`` and ``receptance_real/imag`` as ``[speed][frequency]``."""
    out = {
        "frequency_hz": _series(ds.frequency),
        "speed_m_s": _series(ds.speed),
        "receptance_real": [_series(r) for r in ds.receptance_real.values],
        "receptance_imag": [_series(r) for r in ds.receptance_imag.values],
    }
    if "track_parameter_values" in ds.attrs:
        out["parameters"] = parameters_json(ds)
    return out


def dumps(obj: dict) -> str:
    return json.dumps(obj, allow_nan=False)


def nulled(values: np.ndarray) -> list:
    """A nested list with ``None`` for NaN (JSON has no NaN)."""
    arr = np.asarray(values, dtype=float)
    return np.where(np.isnan(arr), None, arr).tolist()
