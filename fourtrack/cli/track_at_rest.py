"""``fourtrack decay``, ``fourtrack dispersion`` and ``fourtrack fit``: the track at rest."""

from __future__ import annotations

import argparse
import math

import numpy as np

from fourtrack.cli.common import InputError, check_frequency_count, output_folder, staged, track_of

#: Sleeper bays a track is measured in (m): sleepers and fasteners lie 0.5 to 0.75 m apart.
BAY_RANGE = (0.1, 2.0)


def check_bay(bay: float) -> None:
    if not (math.isfinite(bay) and BAY_RANGE[0] <= bay <= BAY_RANGE[1]):
        raise InputError(f"--bay {bay:g}: the sleeper bay must be {BAY_RANGE[0]:g} to "
                         f"{BAY_RANGE[1]:g} m (sleepers and fasteners lie 0.5 to 0.75 m apart)")


def decay(args: argparse.Namespace) -> int:
    import json

    from fourtrack.runtime.track.decay import decay_rate
    from fourtrack.study import results, track_at_rest

    out = output_folder(args.out, args.force)
    check_bay(args.bay)
    limits = track_at_rest.read_decay_limits(args.limits) if args.limits else None
    track = track_of(args, sleepers=True)
    if hasattr(track, "spacing"):
        from fourtrack.runtime.sleepers.decay import decay_rate as sleeper_decay

        if args.bay != 0.6 and args.bay != track.spacing:
            raise InputError(f"--bay {args.bay:g}: a rail on sleepers is measured in bays of "
                             f"its own spacing ({track.spacing:g} m); leave --bay out")
        args.bay = track.spacing
        d = sleeper_decay(track, position=args.position or 0.0)
    else:
        if args.position is not None:
            raise InputError(f"--position {args.position:g}: the excitation's position in a "
                             f"sleeper bay applies to a rail on sleepers; {args.track} is "
                             "continuous")
        d = decay_rate(track, bay=args.bay)
    doc = track_at_rest.decay_json(d, track, args.bay, limits)
    if hasattr(track, "spacing"):
        doc["position_m"] = float(args.position or 0.0)
    staged(args, out, "decay", lambda stage: (
        (stage / "decay.json").write_text(json.dumps(doc, indent=1) + "\n"),
        track_at_rest.decay_figure(d, stage / "decay.png", track.parameters.label, limits)))
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    print(f"{'band (Hz)':>10} {'EN 15461 (dB/m)':>16} {'exact (dB/m)':>13} {'far (dB)':>9}"
          + (f" {'limit (dB/m)':>13} {'passes':>7}" if limits else ""))
    for j, (fc, r, e, far) in enumerate(zip(d.band_centre_hz, d.decay_rate_db_per_m,
                                            d.exact_decay_db_per_m, d.far_level_db,
                                            strict=True)):
        shown = f"{r:16.3f}" if np.isfinite(r) else f"{'not valid':>16}"
        row = f"{fc:10g} {shown} {e:13.3f} {far:9.1f}"
        if limits:
            lim, ok = doc["iso3095_limit_db_per_m"][j], doc["passes"][j]
            row += (f" {lim:13.3f}" if lim is not None else f" {'-':>13}") + \
                f" {'-' if ok is None else ('yes' if ok else 'NO'):>7}"
        print(row)
    print(f"positions 0 .. {d.positions_m[-1]:g} m (bay {args.bay:g} m); least decay they can "
          f"show {d.minimum_db_per_m:.3f} dB/m; 'not valid': the farthest response is less "
          "than 10 dB below the direct one")
    if limits:
        print(f"limits from {limits.path} (source: {limits.source})")
    return 0


def dispersion(args: argparse.Namespace) -> int:
    import json

    from fourtrack.runtime.track.dispersion import dispersion
    from fourtrack.study import results, track_at_rest

    out = output_folder(args.out, args.force)
    f0, f1, n = args.frequency_range
    if not (0 < f0 < f1 < math.inf) or not float(n).is_integer() or n < 2:
        raise InputError(f"--frequency-range {f0:g} {f1:g} {n:g}: need 0 < FMIN < FMAX (Hz) "
                         "and an integer N >= 2")
    check_frequency_count(int(n), 1)
    if args.speed is not None and not (math.isfinite(args.speed) and args.speed > 0):
        raise InputError(f"--speed {args.speed:g}: the moving load's speed must be > 0 (m/s)")
    track = track_of(args, sleepers=True)
    if hasattr(track, "spacing"):
        return _floquet(args, out, track, np.linspace(f0, f1, int(n)))
    d = dispersion(track, 2 * np.pi * np.linspace(f0, f1, int(n)), undamped=args.undamped)
    doc = track_at_rest.dispersion_json(d, track, args.undamped)
    staged(args, out, "dispersion", lambda stage: (
        (stage / "dispersion.json").write_text(json.dumps(doc) + "\n"),
        track_at_rest.dispersion_figure(d, stage / "dispersion.png", args.speed,
                                        track.parameters.label)))
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    step = max(1, d.Omega.size // 12)
    print(f"{'f (Hz)':>10}  wavenumbers |Re k| + i |Im k| (rad/m), one per +-k pair")
    for i in range(0, d.Omega.size, step):
        ks = "  ".join(f"{k.real:.4g}+{k.imag:.3g}i" for k in d.wavenumbers[i])
        print(f"{d.Omega[i] / (2 * np.pi):10.4g}  {ks}")
    return 0


def _floquet(args, out, track, f) -> int:
    """``dispersion`` of a rail on sleepers: the two Floquet waves' decay and wavenumber."""
    import json

    from fourtrack.study import results

    if args.speed is not None:
        raise InputError("--speed: the moving-load line is drawn for continuous tracks only")
    t = track.undamped() if args.undamped else track
    g = t.propagation_constants(2 * np.pi * f)
    order = np.argsort(g.real, axis=0)
    g = np.take_along_axis(g, order, axis=0)
    doc = {"frequency_hz": f.tolist(), "sleeper_spacing_m": track.spacing,
           "undamped": bool(args.undamped),
           "floquet_decay_db_per_m": (20 / np.log(10) * np.abs(g.real)).tolist(),
           "floquet_wavenumber_rad_per_m": np.abs(g.imag).tolist(),
           "parameters": {"track": t.parameters.provenance()}}
    def write(stage):
        from fourtrack import plots

        (stage / "dispersion.json").write_text(json.dumps(doc) + "\n")
        plots.floquet_dispersion_figure(doc, stage / "dispersion.png")

    staged(args, out, "dispersion", write)
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    print(f"{'f (Hz)':>10}  Floquet waves: decay (dB/m), wavenumber (rad/m, within pi/d)")
    for i in range(0, f.size, max(1, f.size // 12)):
        print(f"{f[i]:10.4g}  " + "  ".join(
            f"{doc['floquet_decay_db_per_m'][j][i]:8.3f} {doc['floquet_wavenumber_rad_per_m'][j][i]:7.3f}"
            for j in range(2)))
    return 0


def fit(args: argparse.Namespace) -> int:
    import json

    from fourtrack.runtime.inverse import fitting
    from fourtrack.study import results, track_at_rest

    out = output_folder(args.out, args.force)
    free = [n.strip() for n in args.free.split(",")]
    if any(not n for n in free):
        raise InputError(f"--free {args.free!r}: comma-separated parameter names")
    check_bay(args.bay)
    track = track_of(args)
    if args.receptance:
        f, measured = fitting.read_receptance_csv(args.receptance)
        fit = fitting.fit_receptance(track, f, measured, free)
        figure = track_at_rest.fit_figure
    else:
        f, measured = fitting.read_decay_csv(args.decay)
        fit = fitting.fit_decay(track, f, measured, free, bay=args.bay)
        figure = track_at_rest.fit_decay_figure
    doc = track_at_rest.fit_json(fit, track)
    staged(args, out, "fit", lambda stage: (
        (stage / "fit.json").write_text(json.dumps(doc, indent=1) + "\n"),
        figure(fit, stage / "fit.png", f"{track.module.NAME}: fitted {', '.join(free)}")))
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    units = {n: track.module.PARAMETERS[n][0] for n in free}
    for n in free:
        print(f"{n:>14} = {fit.parameters[n]:.6g} +- {fit.standard_errors[n]:.2g} {units[n]}")
    print(f"cost {fit.cost:.4g} (half the sum of squared log residuals), "
          f"{fit.n_evaluations} evaluations, {fit.n_jacobians} Jacobians, "
          f"{'converged' if fit.converged else 'NOT converged: ' + fit.message}")
    return 0
