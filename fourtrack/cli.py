"""The ``fourtrack`` command line.

Exit codes: 0 success, 2 bad input (the message names the file, key and value), 1 failure.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np


class InputError(ValueError):
    """Bad user input: reported without a traceback, exit code 2."""


def _input_errors() -> tuple[type[BaseException], ...]:
    """Every exception that means bad input (exit 2), without importing sympy for it."""
    from fourtrack.runtime.checks import InputTypeError, InputValueError
    from fourtrack.runtime.fitting import MeasurementError
    from fourtrack.runtime.interaction import InteractionError
    from fourtrack.runtime.irregularity import IrregularityError
    from fourtrack.runtime.models import ModelError
    from fourtrack.runtime.parameters import ParameterError
    from fourtrack.runtime.receptance import TrackIntegralError
    from fourtrack.runtime.resources import ResourceError
    from fourtrack.runtime.simulation import WindowError
    from fourtrack.runtime.soil import SoilError
    from fourtrack.runtime.spectra import SpectrumError
    from fourtrack.runtime.train import TrainError
    from fourtrack.runtime.wheel_irregularity import WheelIrregularityError

    errors = [InputError, InputTypeError, InputValueError, InteractionError, IrregularityError,
              MeasurementError,
              ModelError, ParameterError, ResourceError, SoilError, TrackIntegralError,
              WindowError, TrainError, SpectrumError, WheelIrregularityError]
    if "fourtrack.scenario" in sys.modules:
        errors.append(sys.modules["fourtrack.scenario"].ScenarioError)
    if "fourtrack.sweep_file" in sys.modules:
        errors.append(sys.modules["fourtrack.sweep_file"].SweepError)
    if "fourtrack.derive.declarations" in sys.modules:
        errors.append(sys.modules["fourtrack.derive.declarations"].DeclarationError)
    return tuple(errors)


def _numbers(text: str, what: str) -> list[float]:
    items = text.split(",")
    try:
        if any(not x.strip() for x in items):
            raise ValueError
        values = [float(x) for x in items]
    except ValueError:
        raise InputError(f"{what} = {text!r}: expected comma-separated numbers (no empty "
                         "items)") from None
    if not all(math.isfinite(x) for x in values):
        raise InputError(f"{what} = {text!r}: expected finite comma-separated numbers")
    if len(set(values)) != len(values):
        raise InputError(f"{what} = {text!r}: a value is repeated")
    return values


def _overrides(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            raise InputError(f"--override {item!r}: expected NAME=VALUE with VALUE a number (SI)")
        if name.strip() in out:
            raise InputError(f"--override {name.strip()} is given twice")
        out[name.strip()] = number
    return out


MANIFEST = "fourtrack-manifest.json"


def _output_folder(text: str | None, force: bool) -> Path | None:
    """Check ``--out`` before anything is computed: a folder that can be created or written,
    empty, or (with ``--force``) an earlier fourtrack output (it has our manifest)."""
    if text is None:
        return None
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {text}: exists and is not a folder")
    parent = out if out.exists() else out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"--out {text}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"--out {text}: {parent} is not writable")
    if out.exists():
        entries = sorted(p.name for p in out.iterdir())
        if entries and not force:
            raise InputError(
                f"--out {text}: the folder is not empty ({len(entries)} entries, e.g. "
                f"{entries[0]!r}); choose a new folder, or pass --force to replace an earlier "
                "fourtrack output")
        if entries and not (out / MANIFEST).is_file():
            raise InputError(
                f"--out {text}: --force replaces only an earlier fourtrack output (with "
                f"{MANIFEST}); this folder has none")
    return out


def _progress(total: int, label: str, unit: str):
    from fourtrack.progress import Progress

    return Progress(total, label, unit)


def _check_frequency_count(n: int, n_speeds: int) -> None:
    """The memory plan of a receptance sweep: poles, residues and outputs per frequency."""
    from fourtrack.runtime import resources

    resources.check(f"--frequency-range with N = {n:g}",
                    n_speeds * resources.frequency_bytes(n, 16, 4, per_frequency=4),
                    {"frequencies": f"{n:g} at {n_speeds} speed(s)"},
                    "Use fewer frequencies (N) or split the range.")


def _paper(args: argparse.Namespace) -> int:
    from fourtrack import paper

    out = _output_folder(args.out, args.force)
    with _progress(3, "paper", "figure") as bar:
        summary = paper.run(out, bar.step)
    print(summary)
    print(f"figures and data in {out}/")
    return 0


def _run(args: argparse.Namespace) -> int:
    from fourtrack import results, scenario

    out = _output_folder(args.out, args.force)
    sc = scenario.load_scenario(args.scenario)
    # refuses an insufficient window or memory before any solve; the run uses the plan as is
    plan = results.plan_passages(sc) if sc.passage else None
    with _progress(len(sc.speeds), "speeds", "speed") as bar:
        ds = results.run(sc, bar.step, plan=plan)
    if args.out:
        from fourtrack import plots

        with results.staged_output(out, f"fourtrack run {args.scenario}") as stage:
            (stage / "scenario.toml").write_text(sc.text)
            results.write_netcdf(ds, stage / "results.nc")
            results.write_csv(ds, stage)
            if not args.no_plots:
                for v in sc.speeds if "contact_force" in ds else ():
                    plots.passage_figure(ds, v, stage / f"passage_v{v:g}.png")
                    if ds.sizes["snapshot_time"]:
                        plots.snapshot_figure(ds, v, stage / f"snapshot_v{v:g}.png")
                if "rms_contact_force" in ds:
                    plots.stationary_figure(ds, stage / "stationary.png")
                if "receptance_real" in ds:
                    plots.receptance_figure(ds, stage / "receptance.png")
    if args.format == "json":
        print(results.dumps(results.passage_json(ds, sc.scalar_speed)))
        return 0
    if "rms_contact_force" in ds:
        print(f"stationary response to {ds.attrs['spectrum']} (RMS over the band):")
        print(f"{'speed (m/s)':>12}  {'wheel':>5}  {'force (kN)':>10}  {'wheel (mm)':>10}  "
              f"{'rail (mm)':>10}")
        for v in sc.speeds:
            d = ds.sel(speed=v)
            for i in range(d.sizes["wheel"]):
                print(f"{v:12g}  {i + 1:5d}  {float(d.rms_contact_force[i]) / 1e3:10.4g}  "
                      f"{1e3 * float(d.rms_wheel_displacement[i]):10.4g}  "
                      f"{1e3 * float(d.rms_rail_displacement[i]):10.4g}")
    if "contact_force" not in ds:
        return 0
    print(f"{'speed (m/s)':>12}  {'wheel':>5}  {'l_i (m)':>8}  {'static (kN)':>11}  "
          f"{'peak |N| (kN)':>13}  {'residual (m)':>12}")
    for v in sc.speeds:
        d = ds.sel(speed=v)
        peak = np.abs(d.contact_force).max("time").values
        for i in range(d.sizes["wheel"]):
            print(f"{v:12g}  {i + 1:5d}  {float(d.wheel_position[i]):8.3f}  "
                  f"{float(d.static_load[i]) / 1e3:11.2f}  {peak[i] / 1e3:13.3f}  "
                  f"{float(d.contact_residual):12.2e}")
    if args.out:
        print(f"results in {args.out}/")
    return 0


def _receptance(args: argparse.Namespace) -> int:

    out = _output_folder(args.out, args.force)
    speeds = _numbers(args.speeds, "--speeds")
    if any(v < 0 for v in speeds):
        raise InputError(f"--speeds {args.speeds}: speeds are magnitudes, >= 0 m/s (the load "
                         "moves towards +x)")
    if args.log and args.frequencies is not None:
        raise InputError("receptance: --log spaces --frequency-range; it does not apply to "
                         "--frequencies")
    if (args.frequencies is None) == (args.frequency_range is None):
        raise InputError("receptance: give exactly one of --frequencies F1,F2,... or "
                         "--frequency-range FMIN FMAX N (Hz)")
    if args.frequencies is not None:
        f = np.array(_numbers(args.frequencies, "--frequencies"))
    else:
        f0, f1, n = args.frequency_range
        if not (0 <= f0 < f1) or not float(n).is_integer() or n < 2:
            raise InputError(f"--frequency-range {f0:g} {f1:g} {n:g}: need 0 <= FMIN < FMAX (Hz) "
                             "and an integer N >= 2")
        if args.log and f0 <= 0:
            raise InputError(f"--frequency-range FMIN = {f0:g} Hz: --log needs FMIN > 0")
        _check_frequency_count(int(n), len(speeds))
        f = (np.geomspace if args.log else np.linspace)(f0, f1, int(n))
    if np.any(f < 0):
        raise InputError(f"--frequencies {f[f < 0].tolist()} Hz: frequencies must be >= 0")
    track = _track(args)
    from fourtrack import results

    with _progress(len(speeds), "speeds", "speed") as bar:
        ds = results.receptance_dataset(track, speeds, f, bar.step)
    if args.out:
        from fourtrack import plots

        with results.staged_output(out, f"fourtrack receptance {args.track}") as stage:
            results.write_netcdf(ds, stage / "receptance.nc")
            results.write_csv(ds, stage)
            plots.receptance_figure(ds, stage / "receptance.png")
    if args.format == "json":
        print(results.dumps(results.receptance_json(ds)))
        return 0
    rec = ds.receptance_real.values + 1j * ds.receptance_imag.values
    print(f"{'f (Hz)':>10}" + "".join(f"  {'|a| (m/N) v=' + f'{v:g}':>18}" for v in speeds))
    for q, fq in enumerate(f):
        print(f"{fq:10.4g}" + "".join(f"  {abs(rec[s, q]):18.6e}" for s in range(len(speeds))))
    return 0


def _track(args: argparse.Namespace):
    """The track of ``TRACK --parameters SET [--override ...]``: a catalog name, or a
    declaration ``.toml`` derived once into the cache."""
    from fourtrack.runtime.track import Track

    model = args.track
    if model.endswith(".toml"):
        from fourtrack import declared  # derives once into the cache (sympy only here)

        model = declared.module_path(Path(model))
    return Track.from_catalog(model, args.parameters, _overrides(args.override))


def _staged(args: argparse.Namespace, out: Path | None, what: str, write) -> None:
    if out is not None:
        from fourtrack import results

        with results.staged_output(out, f"fourtrack {what} {args.track}") as stage:
            write(stage)


def _decay(args: argparse.Namespace) -> int:
    import json

    from fourtrack import results, track_at_rest
    from fourtrack.runtime.decay import decay_rate

    out = _output_folder(args.out, args.force)
    if not (math.isfinite(args.bay) and args.bay > 0):
        raise InputError(f"--bay {args.bay:g}: the sleeper bay must be > 0 (m)")
    track = _track(args)
    d = decay_rate(track, bay=args.bay)
    doc = track_at_rest.decay_json(d, track, args.bay)
    _staged(args, out, "decay", lambda stage: (
        (stage / "decay.json").write_text(json.dumps(doc, indent=1) + "\n"),
        track_at_rest.decay_figure(d, stage / "decay.png", track.parameters.label)))
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    print(f"{'band (Hz)':>10} {'EN 15461 (dB/m)':>16} {'exact (dB/m)':>13} {'far (dB)':>9}")
    for fc, r, e, far in zip(d.band_centre_hz, d.decay_rate_db_per_m, d.exact_decay_db_per_m,
                             d.far_level_db, strict=True):
        shown = f"{r:16.3f}" if np.isfinite(r) else f"{'not valid':>16}"
        print(f"{fc:10g} {shown} {e:13.3f} {far:9.1f}")
    print(f"positions 0 .. {d.positions_m[-1]:g} m (bay {args.bay:g} m); least decay they can "
          f"show {d.minimum_db_per_m:.3f} dB/m; 'not valid': the farthest response is less "
          "than 10 dB below the direct one")
    return 0


def _dispersion(args: argparse.Namespace) -> int:
    import json

    from fourtrack import results, track_at_rest
    from fourtrack.runtime.dispersion import dispersion

    out = _output_folder(args.out, args.force)
    f0, f1, n = args.frequency_range
    if not (0 < f0 < f1) or not float(n).is_integer() or n < 2:
        raise InputError(f"--frequency-range {f0:g} {f1:g} {n:g}: need 0 < FMIN < FMAX (Hz) "
                         "and an integer N >= 2")
    _check_frequency_count(int(n), 1)
    if args.speed is not None and not (math.isfinite(args.speed) and args.speed > 0):
        raise InputError(f"--speed {args.speed:g}: the moving load's speed must be > 0 (m/s)")
    track = _track(args)
    d = dispersion(track, 2 * np.pi * np.linspace(f0, f1, int(n)), undamped=args.undamped)
    doc = track_at_rest.dispersion_json(d, track, args.undamped)
    _staged(args, out, "dispersion", lambda stage: (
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


def _critical_speed(args: argparse.Namespace) -> int:
    import json

    from fourtrack import critical_speed, results

    out = _output_folder(args.out, args.force)
    if (args.soil is None) != (args.contact_width is None):
        raise InputError("--soil and --contact-width go together: the soil under the track and "
                         "the width (m) of the track's contact with it")
    soil = None
    if args.soil is not None:
        from fourtrack.runtime.soil import load_soil

        soil = load_soil(args.soil)
        if not (math.isfinite(args.contact_width) and args.contact_width > 0):
            raise InputError(f"--contact-width {args.contact_width:g}: the contact width must "
                             "be > 0 (m)")
    speed_range = None
    if args.speed_range is not None:
        lo, hi = args.speed_range
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise InputError(f"--speed-range {lo:g} {hi:g}: need 0 < VMIN < VMAX (m/s)")
        speed_range = (lo, hi)
    track = _track(args)
    s = critical_speed.study(track, soil, args.contact_width, speed_range)
    doc = critical_speed.study_json(s)
    _staged(args, out, "critical-speed", lambda stage: (
        (stage / "critical_speed.json").write_text(json.dumps(doc, indent=1) + "\n"),
        critical_speed.study_figure(s, stage / "critical_speed.png", track.parameters.label)))
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    speeds = ", ".join(f"{v:.4g}" for v in s.critical_speeds) or "none"
    print(f"critical speeds (peaks of the amplification, {s.speed_range[0]:g} to "
          f"{s.speed_range[1]:.4g} m/s): {speeds} m/s")
    if soil is None:
        print("undamped track: real free waves appear at "
              + (", ".join(f"{v:.4g}" for v in s.undamped_critical_speeds) or "no speed")
              + " m/s")
    else:
        c_top, c_half = soil.rayleigh_wave_speeds()
        meet = ("do not meet" if s.dispersion_critical_speed is None else
                f"meet at {s.dispersion_critical_speed:.4g} m/s "
                f"({s.dispersion_critical_frequency / (2 * np.pi):.3g} Hz)")
        print(f"dispersion: the track's slowest free wave and the soil's fundamental mode {meet}")
        print(f"Rayleigh wave speed: top layer {c_top:.4g} m/s, half-space {c_half:.4g} m/s")
    return 0


def _ground_vibration(args: argparse.Namespace) -> int:
    import json

    from fourtrack import ground_vibration, results
    from fourtrack.scenario import load_scenario

    out = _output_folder(args.out, args.force)
    scenario = load_scenario(args.scenario)
    found = ground_vibration.study(scenario)
    doc = ground_vibration.study_json(scenario, found)

    def write(stage):
        (stage / "ground_vibration.json").write_text(json.dumps(doc) + "\n")
        for r in found:
            ground_vibration.study_figure(r, stage / f"ground_vibration_v{r.speed:g}.png",
                                          Path(args.scenario).stem)

    if out is not None:
        with results.staged_output(out, f"fourtrack ground-vibration {args.scenario}") as stage:
            write(stage)
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    print(f"{'v (m/s)':>8} {'x (m)':>7} {'y (m)':>7} {'peak w (mm)':>12} {'peak v (mm/s)':>14} "
          f"{'KB_Fmax (mm/s)':>15}  {doc['excitation']}")
    for r in found:
        for j, (x, y) in enumerate(r.histories.points):
            print(f"{r.speed:8g} {x:7g} {y:7g} {np.abs(r.histories.displacement[j]).max() * 1e3:12.4g}"
                  f" {np.abs(r.histories.velocity[j]).max() * 1e3:14.4g} {r.kb_f_max[j] * 1e3:15.4g}")
    return 0


def _fit(args: argparse.Namespace) -> int:
    import json

    from fourtrack import results, track_at_rest
    from fourtrack.runtime import fitting

    out = _output_folder(args.out, args.force)
    free = [n.strip() for n in args.free.split(",")]
    if any(not n for n in free):
        raise InputError(f"--free {args.free!r}: comma-separated parameter names")
    if not (math.isfinite(args.bay) and args.bay > 0):
        raise InputError(f"--bay {args.bay:g}: the sleeper bay must be > 0 (m)")
    track = _track(args)
    if args.receptance:
        f, measured = fitting.read_receptance_csv(args.receptance)
        fit = fitting.fit_receptance(track, f, measured, free)
        figure = track_at_rest.fit_figure
    else:
        f, measured = fitting.read_decay_csv(args.decay)
        fit = fitting.fit_decay(track, f, measured, free, bay=args.bay)
        figure = track_at_rest.fit_decay_figure
    doc = track_at_rest.fit_json(fit, track)
    _staged(args, out, "fit", lambda stage: (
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


def _generate(args: argparse.Namespace) -> int:
    from fourtrack.derive import generate

    if args.declaration is not None:
        if args.check:
            raise InputError("generate: --check applies to the catalog, not to a user declaration")
        out = Path(args.out) if args.out else Path.cwd()
        if out.exists() and not out.is_dir():
            raise InputError(f"--out {out}: exists and is not a folder")
        _output_folder(str(out / "_"), force=False)   # the folder can be created or written
        target = generate.generate_user(Path(args.declaration), out)
        print(f"wrote {target}")
        return 0
    if args.out:
        raise InputError("generate: --out needs a declaration file (PATH.toml)")
    if args.check:
        problems = generate.check()
        if problems:
            print("generated/ is stale; run `fourtrack generate`:", file=sys.stderr)
            for p in problems:
                print(p, file=sys.stderr)
            return 1
        print("generated/ is up to date")
        return 0
    count, folder = generate.regenerate()
    print(f"wrote {count} files to {folder}")
    return 0


def _list(args: argparse.Namespace) -> int:
    from fourtrack.generated import registry
    from fourtrack.runtime import parameters

    if args.parameters:
        pset = parameters.load_parameter_set(args.parameters)
        meta = pset.metadata
        print(f"{pset.name}: {pset.description}  [model {pset.model}]")
        for name, value in pset.values.items():
            unit, meaning = meta[name]
            print(f"  {name:<22} {value:>14.6g} {unit:<9} {meaning}")
        return 0
    print("tracks:")
    for name, (_, desc) in registry.TRACKS.items():
        print(f"  {name:<20} {desc}")
    print("vehicles:")
    for name, (_, desc) in registry.VEHICLES.items():
        print(f"  {name:<20} {desc}")
    print("parameter sets:")
    for name, desc in parameters.list_presets().items():
        print(f"  {name:<26} {desc}")
    from fourtrack.runtime.soil import list_soils
    from fourtrack.runtime.spectra import BUILTIN

    print("irregularity spectra (scenario [spectrum] name):")
    for name, desc in BUILTIN.items():
        print(f"  {name:<20} {desc}")
    print("soils:")
    for name, desc in list_soils().items():
        print(f"  {name:<20} {desc}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from fourtrack import datasets, sweep_file, sweep_run

    if args.workers is not None and args.workers < 0:
        raise InputError(f"--workers {args.workers}: give 0 (no Dask, in this process) or a "
                         "number of worker processes")
    if args.resume and not args.out:
        raise InputError("--resume continues the store given by --out; give --out STORE")
    sw = sweep_file.load_sweep(args.sweep)
    with _progress(sw.n_points, "points", "point") as bar:
        ds = sweep_run.run_sweep(sw, args.out, args.workers, args.scheduler, args.resume,
                                 progress=lambda n: bar.step(n=n))
    failed = int(sum(bool(m) for m in ds.failure.values.reshape(-1)))
    if args.out and not args.no_plots:
        from fourtrack import plots

        plots.sweep_figures(ds, sw, Path(args.out) / "figures")
    if args.format == "json":
        print(datasets.dumps(datasets.sweep_json(ds, sw)))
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


def build_parser() -> argparse.ArgumentParser:
    from fourtrack import __version__

    parser = argparse.ArgumentParser(
        prog="fourtrack",
        description="Railway vehicle-track dynamic interaction in the wavenumber-frequency "
                    "domain. Exit codes: 0 success, 2 bad input, 1 failure.")
    parser.add_argument("--version", action="version", version=f"fourtrack {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an internal error")
    sub = parser.add_subparsers(dest="command", required=True)

    g = sub.add_parser("generate", help="regenerate generated/ (or a user declaration)")
    g.add_argument("declaration", nargs="?", help="a user's track or vehicle declaration (TOML)")
    g.add_argument("--out", help="folder for the user's generated module")
    g.add_argument("--check", action="store_true", help="fail with a diff if generated/ is stale")
    g.set_defaults(func=_generate)

    p = sub.add_parser("paper", help="reproduce the paper's Figs. 5-7: PNG, data, summary")
    p.add_argument("--out", default="paper-figures", help="output folder (default: %(default)s)")
    p.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    p.set_defaults(func=_paper)

    r = sub.add_parser("run", help="run a scenario file: figures and data")
    r.add_argument("scenario", help="scenario file (TOML)")
    r.add_argument("--out", help="folder for netCDF, CSV and PNG results (nothing written "
                                 "without it)")
    r.add_argument("--format", choices=("table", "json"), default="table",
                   help="stdout: a summary table, or the whole result as JSON")
    r.add_argument("--no-plots", action="store_true", help="write data only")
    r.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    r.set_defaults(func=_run)

    c = sub.add_parser("receptance", help="moving-contact rail receptance alpha/2pi (m/N)")
    c.add_argument("track", help="catalog track, or a track declaration (.toml: derived once "
                                 "into the cache)")
    c.add_argument("--parameters", required=True, help="preset name or parameter file")
    c.add_argument("--override", action="append", metavar="NAME=VALUE",
                   help="replace one parameter (SI units); repeatable")
    c.add_argument("--speeds", default="0", help="comma-separated speeds, m/s (default 0)")
    c.add_argument("--frequencies", help="comma-separated frequencies, Hz")
    c.add_argument("--frequency-range", nargs=3, type=float, metavar=("FMIN", "FMAX", "N"),
                   help="N frequencies from FMIN to FMAX (Hz), evenly spaced")
    c.add_argument("--log", action="store_true", help="log-spaced --frequency-range")
    c.add_argument("--format", choices=("table", "json"), default="table")
    c.add_argument("--out", help="folder for netCDF, CSV and PNG")
    c.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    c.set_defaults(func=_receptance)

    def track_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("track", help="catalog track, or a track declaration (.toml)")
        p.add_argument("--parameters", required=True, help="preset name or parameter file")
        p.add_argument("--override", action="append", metavar="NAME=VALUE",
                       help="replace one parameter (SI units); repeatable")
        p.add_argument("--format", choices=("table", "json"), default="table")
        p.add_argument("--out", help="folder for JSON and PNG")
        p.add_argument("--force", action="store_true", help="replace an earlier output")

    d = sub.add_parser("decay", help="track decay rate per EN 15461, and the exact decay")
    track_options(d)
    d.add_argument("--bay", type=float, default=0.6, help="sleeper bay, m (default 0.6)")
    d.set_defaults(func=_decay)

    q = sub.add_parser("dispersion", help="free wavenumbers of the track at rest")
    track_options(q)
    q.add_argument("--frequency-range", nargs=3, type=float, required=True,
                   metavar=("FMIN", "FMAX", "N"), help="N frequencies from FMIN to FMAX (Hz)")
    q.add_argument("--undamped", action="store_true", help="every viscous damping set to 0")
    q.add_argument("--speed", type=float, help="draw the moving-load line omega = v k (m/s)")
    q.set_defaults(func=_dispersion)

    cs = sub.add_parser("critical-speed", help="critical speeds of a moving load, on a soil or "
                        "the track's own foundation")
    track_options(cs)
    cs.add_argument("--soil", help="soil preset or soil file (TOML) under the track")
    cs.add_argument("--contact-width", type=float,
                    help="full width of the track's contact with the soil, m")
    cs.add_argument("--speed-range", nargs=2, type=float, metavar=("VMIN", "VMAX"),
                    help="scan these speeds only, m/s (default 1 m/s to 1.5 x the fastest "
                         "wave of the soil, or of the undamped track)")
    cs.set_defaults(func=_critical_speed)

    gv = sub.add_parser("ground-vibration", help="the ground beside the track as a train "
                        "passes: its static loads, and with an [irregularity] its dynamic "
                        "forces (a scenario with [soil])")
    gv.add_argument("scenario", help="scenario file (TOML) with [soil] and ground_points")
    gv.add_argument("--format", choices=("table", "json"), default="table")
    gv.add_argument("--out", help="folder for JSON and PNG")
    gv.add_argument("--force", action="store_true", help="replace an earlier output")
    gv.set_defaults(func=_ground_vibration)

    t = sub.add_parser("fit", help="fit track parameters to a measured receptance or decay rates")
    track_options(t)
    measured = t.add_mutually_exclusive_group(required=True)
    measured.add_argument("--receptance", metavar="FILE",
                          help="CSV: frequency_hz,receptance_real,receptance_imag (m/N) or "
                               "frequency_hz,magnitude_m_per_N,phase_deg")
    measured.add_argument("--decay", metavar="FILE",
                          help="CSV: band_centre_hz,decay_rate_db_per_m (EN 15461 rates)")
    t.add_argument("--bay", type=float, default=0.6, help="sleeper bay for --decay, m")
    t.add_argument("--free", required=True, metavar="NAME,NAME",
                   help="the parameters to fit (the others keep their values)")
    t.set_defaults(func=_fit)

    w = sub.add_parser("sweep", help="a parameter study: a sweep file in, one Dataset out")
    w.add_argument("sweep", help="sweep file (TOML)")
    w.add_argument("--out", help="the store folder (new, or with --resume the same sweep's)")
    engine = w.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, help="local Dask worker processes (default: "
                        "one per core; 0: no Dask, in this process)")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on an existing Dask scheduler (tcp://host:port)")
    w.add_argument("--resume", action="store_true",
                   help="continue a store killed half-way: compute only the missing chunks")
    w.add_argument("--format", choices=("table", "json"), default="table")
    w.add_argument("--no-plots", action="store_true", help="write data only")
    w.set_defaults(func=_sweep)

    lst = sub.add_parser("list", help="catalog tracks, vehicles, parameter sets, spectra, soils")
    lst.add_argument("--parameters", metavar="SET", help="list the parameters of one set")
    lst.set_defaults(func=_list)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings in words on stderr, once each, without Python's source line."""
    text = str(message)
    if text not in _WARNED:
        _WARNED.add(text)
        print(f"fourtrack: warning: {text}", file=sys.stderr)


_WARNED: set[str] = set()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    previous = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        return args.func(args)
    except BrokenPipeError:
        # the reader went away (`fourtrack list | head`): stop quietly
        sys.stdout = open(os.devnull, "w")   # noqa: SIM115 - python flushes stdout at exit
        return 0
    except KeyboardInterrupt:
        print("fourtrack: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if isinstance(exc, _input_errors()):
            where = getattr(args, "scenario", None)
            prefix = f"{where}: " if where and where not in str(exc) else ""
            print(f"fourtrack: error: {prefix}{exc}", file=sys.stderr)
            return 2
        if args.debug:
            raise
        first = str(exc).splitlines()[0] if str(exc) else ""
        print(f"fourtrack: internal error: {type(exc).__name__}: {first} (this is a bug; rerun "
              "with --debug for the traceback)", file=sys.stderr)
        return 1
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":
    sys.exit(main())
