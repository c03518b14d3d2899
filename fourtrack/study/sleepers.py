"""Results on a discretely supported track: the receptance with its Floquet harmonics, and the
deflection under a moving constant load across a bay, as datasets and JSON."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import xarray as xr

from fourtrack._version import __version__
from fourtrack.runtime.sleepers.track import SIDEBANDS, SleeperTrack
from fourtrack.study.datasets import CONVENTIONS, parameter_attrs, parameters_json

Step = Callable[[str], None]

#: What every result on a sleeper track says about its accuracy.
HARMONICS_NOTE = ("the lattice sums over the supports are in closed form: no Floquet harmonic "
                  "is truncated; a moving load's harmonics are sums of residues at the moving "
                  "Floquet poles of the Brillouin zones summed (residue_poles a frequency, "
                  "counted complete by the argument principle; the error bounds the zones "
                  "left out), or where residue_poles is 0 the wavenumber quadrature (the "
                  "error its estimate)")


def receptance_dataset(track: SleeperTrack, speeds: Sequence[float],
                       frequencies_hz: Sequence[float], position: float,
                       step: Step | None = None) -> xr.Dataset:
    """``receptance_real/imag`` ``(speed, frequency)``: ``W_0 / F``; the harmonics
    ``sideband_receptance_real/imag`` ``(speed, frequency, harmonic)`` for ``n = -2 .. 2``;
    ``quadrature_error`` ``(speed, frequency)`` (m/N, the estimated error) and
    ``residue_poles`` (the residues summed; 0 where the quadrature computed them)."""
    f = np.asarray(frequencies_hz, dtype=float)
    rows, errors, poles = [], [], []
    for v in speeds:
        out = track.moving_receptance(2 * np.pi * f, float(v), position, SIDEBANDS)
        rows.append(out.values)
        errors.append(out.error)
        poles.append(np.zeros(f.size, dtype=int) if out.poles is None else out.poles)
        if step:
            step(f"v = {v:g} m/s")
    side = np.array(rows).reshape(len(speeds), f.size, len(SIDEBANDS))
    rec = side[:, :, SIDEBANDS.index(0)]
    desc = "rail displacement under the load per unit harmonic load: the harmonic at Omega"
    sdesc = "rail displacement under the load at Omega + n 2 pi v / d per unit harmonic load"
    dims, sdims = ("speed", "frequency"), ("speed", "frequency", "harmonic")
    ds = xr.Dataset(
        {"receptance_real": (dims, rec.real, {"units": "m/N", "long_name": desc}),
         "receptance_imag": (dims, rec.imag, {"units": "m/N", "long_name": desc}),
         "sideband_receptance_real": (sdims, side.real, {"units": "m/N", "long_name": sdesc}),
         "sideband_receptance_imag": (sdims, side.imag, {"units": "m/N", "long_name": sdesc}),
         "quadrature_error": (dims, np.array(errors).reshape(rec.shape),
                              {"units": "m/N", "long_name": "estimated error (bound on the "
                               "zones left out, or the quadrature's estimate)"}),
         "residue_poles": (dims, np.array(poles).reshape(rec.shape),
                           {"long_name": "moving Floquet poles summed (0: by the quadrature; "
                            "at rest: exact, 0)"})},
        coords={"speed": ("speed", np.asarray(speeds, dtype=float), {"units": "m/s"}),
                "frequency": ("frequency", f, {"units": "Hz",
                                               "long_name": "frequency of the load"}),
                "harmonic": ("harmonic", np.array(SIDEBANDS))})
    ds.attrs.update(conventions=CONVENTIONS, fourtrack_version=__version__,
                    track_model=track.module.NAME, track_parameters=track.parameters.label,
                    position_m=float(position), sleeper_spacing_m=track.spacing,
                    accuracy=("at rest exact by residues; moving: " + HARMONICS_NOTE),
                    **parameter_attrs(track))
    return ds


def receptance_json(ds: xr.Dataset) -> dict:
    """The continuous track's keys, and ``sideband_receptance_real/imag``
    ``[speed][frequency][n]`` (``n`` in ``harmonics``), ``position_m``, the error."""
    out = {
        "frequency_hz": ds.frequency.values.tolist(),
        "speed_m_s": ds.speed.values.tolist(),
        "position_m": ds.attrs["position_m"],
        "receptance_real": ds.receptance_real.values.tolist(),
        "receptance_imag": ds.receptance_imag.values.tolist(),
        "harmonics": ds.harmonic.values.tolist(),
        "sideband_receptance_real": ds.sideband_receptance_real.values.tolist(),
        "sideband_receptance_imag": ds.sideband_receptance_imag.values.tolist(),
        "quadrature_error_m_per_n": ds.quadrature_error.values.tolist(),
        "residue_poles": ds.residue_poles.values.tolist(),
        "floquet_harmonics": HARMONICS_NOTE,
        "parameters": parameters_json(ds),
    }
    return out


def moving_load_json(track, speeds: Sequence[float], n_positions: int = 32,
                     xi: np.ndarray | None = None, step: Step | None = None) -> dict:
    """The steady deflection under a constant unit load moving at each speed: at ``N``
    positions ``k d / N`` across a bay, and the profile around the load over a sleeper and
    at mid-span.  On a continuous track: one position (the dead load's shape)."""
    xi = np.linspace(-3.0, 3.0, 61) if xi is None else np.asarray(xi, dtype=float)
    periodic = isinstance(track, SleeperTrack)
    out = {"speed_m_s": [float(v) for v in speeds], "xi_m": xi.tolist()}
    deflection, profile, errors = [], [], []
    if periodic:
        d = track.spacing
        positions = d * np.arange(n_positions) / n_positions
        out["position_in_bay_m"] = positions.tolist()
        out["sleeper_spacing_m"] = d
        for v in speeds:
            bay = track.moving_load(float(v), positions)
            shape = track.moving_load(float(v), (0.0, d / 2), xis=xi)
            deflection.append(bay.values[0].real.tolist())
            rows = shape.values[0].real.reshape(2, 1 + xi.size)[:, 1:]
            profile.append(rows.tolist())
            errors.append(float(max(bay.error[0], shape.error[0])))
            if step:
                step(f"v = {v:g} m/s")
        out["floquet_harmonics"] = HARMONICS_NOTE
    else:
        from fourtrack.runtime.track.receptance import greens_function

        out["position_in_bay_m"] = [0.0]
        for v in speeds:
            g = greens_function(track.module, track.params, np.concatenate([[0.0], xi]),
                                np.array([0.0]), float(v))[0].real
            deflection.append([float(g[0])])
            profile.append([g[1:].tolist()])
            errors.append(0.0)
            if step:
                step(f"v = {v:g} m/s")
    out.update(deflection_m_per_n=deflection, profile_m_per_n=profile,
               quadrature_error_m_per_n=errors,
               track_model=track.module.NAME, track_parameters=track.parameters.label,
               parameters={"track": track.parameters.provenance()})
    return out


def sleeper_passing_json(track: SleeperTrack, train, speeds: Sequence[float],
                         f_max: float | None = None, samples: int = 128,
                         step: Step | None = None, train_label: str = "",
                         irregularity=None) -> dict:
    """The steady contact forces of ``train`` on a rail on sleepers at each speed
    (:func:`~fourtrack.runtime.sleepers.passage.sleeper_passing`): their harmonics of the
    sleeper-passing frequency and their history over one bay (four with a harmonic
    ``irregularity``, ``samples`` a bay), per speed and wheel."""
    from fourtrack.runtime.sleepers.passage import F_MAX, sleeper_passing

    keys = ("frequency_hz", "force_harmonic_real_n", "force_harmonic_imag_n", "time_s",
            "contact_force_n", "rail_deflection_m", "truncation_n", "quadrature_error_n")
    if irregularity is not None:
        keys += ("irregularity_frequency_hz", "irregularity_order",
                 "irregularity_force_real_n", "irregularity_force_imag_n")
    bays = 1 if irregularity is None else 4
    out: dict = {"speed_m_s": [float(v) for v in speeds], **{k: [] for k in keys}}
    for v in speeds:
        r = sleeper_passing(track, train, float(v), F_MAX if f_max is None else f_max,
                            irregularity=irregularity)
        t, force, rail = r.history(samples * bays, bays * r.period)
        if irregularity is not None:
            # Re(A exp(i 2 pi (f_r + m v / d) t)) per wheel and m = -Q .. Q
            out["irregularity_frequency_hz"].append(r.irregularity_frequency)
            out["irregularity_order"].append(r.orders.tolist())
            out["irregularity_force_real_n"].append(r.irregularity_force.real.T.tolist())
            out["irregularity_force_imag_n"].append(r.irregularity_force.imag.T.tolist())
        pos = r.orders > 0
        out["frequency_hz"].append(r.frequency[pos].tolist())
        # one-sided amplitudes: N(t) = P + sum_m |2 N_m| cos(m Omega_d t + arg N_m)
        out["force_harmonic_real_n"].append((2 * r.force[pos]).real.T.tolist())
        out["force_harmonic_imag_n"].append((2 * r.force[pos]).imag.T.tolist())
        out["time_s"].append(t.tolist())
        out["contact_force_n"].append(force.T.tolist())
        out["rail_deflection_m"].append(rail.T.tolist())
        out["truncation_n"].append(r.truncation)
        out["quadrature_error_n"].append(r.quadrature_error)
        if step:
            step(f"v = {v:g} m/s")
    out.update(sleeper_spacing_m=track.spacing,
               wheel_position_m=train.wheel_positions.tolist(),
               static_load_n=train.static_wheel_loads().tolist(),
               f_max_hz=float(F_MAX if f_max is None else f_max),
               note=("steady state: on a smooth rail periodic in d / v (a harmonic "
                     "irregularity adds forces at its frequency +- m v / d); harmonics above "
                     "f_max left out (truncation_n bounds their effect); t = 0 with the "
                     "leading wheel over a sleeper; forces positive downward on the rail, the "
                     "mean is the static load"),
               track_model=track.module.NAME, track_parameters=track.parameters.label,
               train=train_label, parameters={"track": track.parameters.provenance()})
    return out
