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
    from fourtrack.study import results, scenario

    out = output_folder(args.out, args.force)
    sc = scenario.load_scenario(args.scenario)
    # refuses an insufficient window or memory before any solve; the run uses the plan as is
    plan = results.plan_passages(sc) if sc.passage else None
    with progress(len(sc.speeds), "speeds", "speed") as bar:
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
    if "contact_model" in ds.attrs and ds.attrs["contact_model"].startswith("hertz"):
        print("Hertz contact, loss of contact allowed: smallest and largest total force, time "
              "without contact")
        for v in sc.speeds:
            d = ds.sel(speed=v)
            for i in range(d.sizes["wheel"]):
                print(f"{v:12g}  {i + 1:5d}  {float(d.min_total_contact_force[i]) / 1e3:9.3f} kN"
                      f"  {float(d.max_total_contact_force[i]) / 1e3:9.3f} kN"
                      f"  {1e3 * float(d.contact_loss_duration[i]):8.3f} ms")
    if args.out:
        print(f"results in {args.out}/")
    return 0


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
