"""``fourtrack receptance`` on a rail on sleepers, ``fourtrack moving-load`` and
``fourtrack sleeper-passing``."""

from __future__ import annotations

import argparse
import json

import numpy as np

from fourtrack.cli.common import InputError, numbers, output_folder, progress, track_of


def receptance(args: argparse.Namespace, track, speeds, f) -> int:
    """The receptance with its Floquet harmonics (``passages.receptance`` hands over)."""
    from fourtrack.study import results, sleepers

    out = output_folder(args.out, args.force)
    position = 0.0 if args.position is None else args.position
    if not np.isfinite(position):
        raise InputError(f"--position {position}: give a finite distance past a sleeper (m)")
    if 0 in speeds and np.any(f <= 0):
        raise InputError(f"--frequencies {f[f <= 0][:3].tolist()} Hz at speed 0: a rail on "
                         "sleepers at rest needs frequencies > 0 Hz (the free rail between "
                         "the sleepers has no static stiffness); give FMIN > 0")
    with progress(len(speeds), "speeds", "speed") as bar:
        ds = sleepers.receptance_dataset(track, speeds, f, position, bar.step)
    if args.out:
        from fourtrack import plots

        with results.staged_output(out, f"fourtrack receptance {args.track}") as stage:
            results.write_netcdf(ds, stage / "receptance.nc")
            results.write_csv(ds, stage)
            fp = f[f > 0]
            if fp.size >= 2:
                d = track.spacing
                plots.sleeper_receptance_figure(
                    fp, {"over a sleeper": track.receptance(2 * np.pi * fp, 0.0),
                         "mid-span": track.receptance(2 * np.pi * fp, d / 2)},
                    stage / "receptance_sleeper_midspan.png", track.module.NAME)
            plots.receptance_figure(ds, stage / "receptance.png")
    if args.format == "json":
        print(results.dumps(sleepers.receptance_json(ds)))
        return 0
    rec = ds.receptance_real.values + 1j * ds.receptance_imag.values
    print(f"load at {position:g} m past a sleeper (spacing {track.spacing:g} m); {len(f)} "
          "frequencies")
    print(f"{'f (Hz)':>10}" + "".join(f"  {'|W0| (m/N) v=' + f'{v:g}':>19}" for v in speeds))
    for q, fq in enumerate(f):
        print(f"{fq:10.4g}" + "".join(f"  {abs(rec[s, q]):19.6e}" for s in range(len(speeds))))
    err, poles = ds.quadrature_error.values, ds.residue_poles.values
    moving = np.asarray(speeds)[:, None] != 0
    if np.any(moving):
        by_residues = poles[np.broadcast_to(moving, poles.shape)]
        print(f"largest estimated error {float(err.max()):.2e} m/N; harmonics of "
              f"{np.count_nonzero(by_residues)} of {by_residues.size} (speed, frequency) "
              f"pairs by residues ({int(by_residues.max(initial=0))} poles at most), the rest "
              f"by the quadrature; {sleepers.HARMONICS_NOTE}")
    return 0


def moving_load(args: argparse.Namespace) -> int:
    from fourtrack.study import sleepers

    out = output_folder(args.out, args.force)
    speeds = numbers(args.speeds, "--speeds")
    if any(not (v > 0) for v in speeds):
        raise InputError(f"--speeds {args.speeds}: speeds must be > 0 m/s (a load at rest on a "
                         "rail on sleepers: use a small speed for the static limit)")
    if not (1 <= args.positions <= 256):
        raise InputError(f"--positions {args.positions}: allowed 1 .. 256 positions in the bay")
    track = track_of(args, sleepers=True)
    with progress(len(speeds), "speeds", "speed") as bar:
        result = sleepers.moving_load_json(track, speeds, args.positions, step=bar.step)
    if args.out:
        from fourtrack import plots
        from fourtrack.study import results

        with results.staged_output(out, f"fourtrack moving-load {args.track}") as stage:
            (stage / "moving_load.json").write_text(json.dumps(result, allow_nan=False))
            plots.moving_load_figure(result, stage / "moving_load.png")
    if args.format == "json":
        print(json.dumps(result, allow_nan=False))
        return 0
    pos = result["position_in_bay_m"]
    print(f"deflection under a moving unit load (m/N), {track.module.NAME}")
    print(f"{'position (m)':>12}" + "".join(f"  {'v=' + f'{v:g}':>14}" for v in speeds))
    for j, x in enumerate(pos):
        print(f"{x:12.4g}" + "".join(f"  {row[j]:14.6e}" for row in result["deflection_m_per_n"]))
    return 0


def sleeper_passing(args: argparse.Namespace) -> int:
    from fourtrack.runtime.sleepers.track import SleeperTrack
    from fourtrack.runtime.vehicle.formation import load_train
    from fourtrack.runtime.vehicle.train import Train, Vehicle
    from fourtrack.study import sleepers

    out = output_folder(args.out, args.force)
    speeds = numbers(args.speeds, "--speeds")
    if any(not (v > 0) for v in speeds):
        raise InputError(f"--speeds {args.speeds}: speeds must be > 0 m/s (the steady state of "
                         "a train rolling over the sleepers)")
    if (args.train is None) == (args.vehicle is None):
        raise InputError("give the vehicles either by --train NAME (or a train file) or by "
                         "--vehicle MODEL with --vehicle-parameters SET, not both")
    if args.train is not None:
        train, label = load_train(args.train).train, args.train
    else:
        if args.vehicle_parameters is None:
            raise InputError(f"--vehicle {args.vehicle}: give --vehicle-parameters (a preset "
                             "name or a parameter file)")
        train = Train([Vehicle.from_catalog(args.vehicle, args.vehicle_parameters)])
        label = f"{args.vehicle} ({args.vehicle_parameters})"
    irregularity = None
    if (args.wavelength is None) != (args.amplitude is None):
        raise InputError("a corrugation needs both --wavelength and --amplitude (m)")
    if args.wavelength is not None:
        from fourtrack.runtime.excitation.irregularity import Harmonic

        if not (0.01 <= args.wavelength <= 100) or not (0 < abs(args.amplitude) <= 0.01):
            raise InputError(f"--wavelength {args.wavelength:g} --amplitude {args.amplitude:g}: "
                             "allowed a wavelength of 0.01 to 100 m and an amplitude of at "
                             "most 0.01 m (the model is linear)")
        irregularity = Harmonic(wavelength=args.wavelength, amplitude=args.amplitude,
                                phase=args.phase)
    track = track_of(args, sleepers=True)
    if not isinstance(track, SleeperTrack):
        raise InputError(f"{args.track}: a continuous track has no sleeper passing (its rail "
                         "is the same everywhere); give a rail on sleepers (fourtrack list), or "
                         "use fourtrack run for passages on this track")
    with progress(len(speeds), "speeds", "speed") as bar:
        result = sleepers.sleeper_passing_json(track, train, speeds, args.f_max,
                                               step=bar.step, train_label=label,
                                               irregularity=irregularity)
    if args.out:
        from fourtrack import plots
        from fourtrack.study import results

        with results.staged_output(out, f"fourtrack sleeper-passing {args.track}") as stage:
            (stage / "sleeper_passing.json").write_text(json.dumps(result, allow_nan=False))
            plots.sleeper_passing_figure(result, stage / "sleeper_passing.png")
    if args.format == "json":
        print(json.dumps(result, allow_nan=False))
        return 0
    rail = ("a smooth rail" if irregularity is None else
            f"a corrugated rail ({args.wavelength:g} m, {args.amplitude:g} m)")
    print(f"steady contact forces on {rail} over sleepers ({track.module.NAME}, "
          f"d = {track.spacing:g} m), {label}")
    print(f"{'v (m/s)':>8} {'wheel':>5} {'min (kN)':>9} {'max (kN)':>9} {'static':>8} "
          f"{'truncation (N)':>15}")
    for s, v in enumerate(speeds):
        for i, row in enumerate(result["contact_force_n"][s]):
            print(f"{v:8g} {i + 1:5d} {min(row) / 1e3:9.3f} {max(row) / 1e3:9.3f} "
                  f"{result['static_load_n'][i] / 1e3:8.3f} {result['truncation_n'][s]:15.3g}")
    return 0
