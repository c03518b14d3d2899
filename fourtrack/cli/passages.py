"""``fourtrack paper``, ``fourtrack run`` and ``fourtrack receptance``: passages, the paper's
figures and the moving-contact receptance."""

from __future__ import annotations

import argparse
import math

import numpy as np

from fourtrack.cli.common import (
    InputError,
    check_frequency_count,
    numbers,
    output_folder,
    progress,
    track_of,
)


def paper(args: argparse.Namespace) -> int:
    from fourtrack.study import paper

    out = output_folder(args.out, args.force)
    with progress(3, "paper", "figure") as bar:
        summary = paper.run(out, bar.step)
    print(summary)
    print(f"figures and data in {out}/")
    return 0


def run(args: argparse.Namespace) -> int:
    from fourtrack.study import plan as study
    from fourtrack.study import scenario

    out = output_folder(args.out, args.force)
    sc = scenario.load_scenario(args.scenario)
    # refuses an insufficient window or memory before any solve; the run uses the plan as is
    plan = study.plan_passages(sc) if sc.passage else None
    # a passage whose only output is the table below is summarised from its arrays: the
    # Dataset (xarray, pandas and the dask they import) is 0.6 s of a 3 s run
    table_only = (sc.passage and not args.out and args.format != "json"
                  and sc.spectrum is None and not sc.output.receptance_hz)
    with progress(len(sc.speeds), "speeds", "speed") as bar:
        if table_only:
            from fourtrack.study.passage_arrays import passage_arrays

            data, _ = passage_arrays(sc, study.simulations(sc, bar.step, plan), plan.window)
            values = {n: a for n, (_, a, _) in data.items()}
        else:
            from fourtrack.study import results

            ds = results.run(sc, bar.step, plan=plan)
            values = {n: ds[n].values for n in ds.data_vars}
    if table_only:
        _print_passage(values, sc.speeds, hertz=sc.contact is not None)
        return 0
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
        force, wheel, rail = (values[f"rms_{n}"] for n in
                              ("contact_force", "wheel_displacement", "rail_displacement"))
        for s, v in enumerate(sc.speeds):
            for i in range(ds.sizes["wheel"]):
                print(f"{v:12g}  {i + 1:5d}  {force[s, i] / 1e3:10.4g}  "
                      f"{1e3 * wheel[s, i]:10.4g}  {1e3 * rail[s, i]:10.4g}")
    if "contact_force" in ds:
        _print_passage(values, sc.speeds, hertz=ds.attrs.get("contact_model", "")
                       .startswith("hertz"))
    if args.out:
        print(f"results in {args.out}/")
    return 0


def _print_passage(values: dict[str, np.ndarray], speeds, hertz: bool) -> None:
    """The passage's table: each wheel's position, static load, peak dynamic force and the
    contact residual; with a Hertz contact the smallest and largest total force and the time
    without contact.  ``values``: the arrays of the passage's variables, by name."""
    print(f"{'speed (m/s)':>12}  {'wheel':>5}  {'l_i (m)':>8}  {'static (kN)':>11}  "
          f"{'peak |N| (kN)':>13}  {'residual (m)':>12}")
    peak = np.abs(values["contact_force"]).max(axis=1)
    position, static, residual = (values[n] for n in
                                  ("wheel_position", "static_load", "contact_residual"))
    for s, v in enumerate(speeds):
        for i in range(len(position)):
            print(f"{v:12g}  {i + 1:5d}  {position[i]:8.3f}  {static[i] / 1e3:11.2f}  "
                  f"{peak[s, i] / 1e3:13.3f}  {residual[s]:12.2e}")
    if not hertz:
        return
    print("Hertz contact, loss of contact allowed: smallest and largest total force, time "
          "without contact")
    low, high, lost = (values[n] for n in ("min_total_contact_force", "max_total_contact_force",
                                           "contact_loss_duration"))
    for s, v in enumerate(speeds):
        for i in range(len(position)):
            print(f"{v:12g}  {i + 1:5d}  {low[s, i] / 1e3:9.3f} kN  {high[s, i] / 1e3:9.3f} kN"
                  f"  {1e3 * lost[s, i]:8.3f} ms")


def receptance(args: argparse.Namespace) -> int:

    out = output_folder(args.out, args.force)
    speeds = numbers(args.speeds, "--speeds")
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
        f = np.array(numbers(args.frequencies, "--frequencies"))
    else:
        f0, f1, n = args.frequency_range
        if not (0 <= f0 < f1 < math.inf) or not float(n).is_integer() or n < 2:
            raise InputError(f"--frequency-range {f0:g} {f1:g} {n:g}: need 0 <= FMIN < FMAX (Hz) "
                             "and an integer N >= 2")
        if args.log and f0 <= 0:
            raise InputError(f"--frequency-range FMIN = {f0:g} Hz: --log needs FMIN > 0")
        check_frequency_count(int(n), len(speeds))
        f = (np.geomspace if args.log else np.linspace)(f0, f1, int(n))
    if np.any(f < 0):
        raise InputError(f"--frequencies {f[f < 0].tolist()} Hz: frequencies must be >= 0")
    track = track_of(args, sleepers=True)
    if hasattr(track, "spacing"):
        from fourtrack.cli import sleepers

        return sleepers.receptance(args, track, speeds, f)
    if args.position is not None:
        raise InputError(f"--position {args.position:g}: the load's position in a sleeper bay "
                         f"applies to a discretely supported track; {args.track} is continuous")
    from fourtrack.study import results

    with progress(len(speeds), "speeds", "speed") as bar:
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
