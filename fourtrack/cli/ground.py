"""``fourtrack critical-speed`` and ``fourtrack ground-vibration``: the track on its ground."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from fourtrack.cli.common import InputError, output_folder, staged, track_of
from fourtrack.runtime.ground.soil import CONTACT_WIDTH_RANGE


def critical_speed(args: argparse.Namespace) -> int:
    import json

    from fourtrack.study import critical_speed, results
    from fourtrack.study.critical_speed import MAX_SPEED

    out = output_folder(args.out, args.force)
    if (args.soil is None) != (args.contact_width is None):
        raise InputError("--soil and --contact-width go together: the soil under the track and "
                         "the width (m) of the track's contact with it")
    soil = None
    if args.soil is not None:
        from fourtrack.runtime.ground.soil import load_soil

        soil = load_soil(args.soil)
        lo, hi = CONTACT_WIDTH_RANGE
        if not (math.isfinite(args.contact_width) and lo <= args.contact_width <= hi):
            raise InputError(f"--contact-width {args.contact_width:g}: the full width of the "
                             f"track's contact with the soil must be {lo:g} to {hi:g} m")
    speed_range = None
    if args.speed_range is not None:
        lo, hi = args.speed_range
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi <= MAX_SPEED):
            raise InputError(f"--speed-range {lo:g} {hi:g}: need 0 < VMIN < VMAX <= "
                             f"{MAX_SPEED:g} m/s (trains run below 150 m/s; the fastest "
                             "soils' waves are below 2000 m/s)")
        speed_range = (lo, hi)
    track = track_of(args, ground=True)
    s = critical_speed.study(track, soil, args.contact_width, speed_range)
    doc = critical_speed.study_json(s)
    staged(args, out, "critical-speed", lambda stage: (
        (stage / "critical_speed.json").write_text(json.dumps(doc, indent=1) + "\n"),
        critical_speed.study_figure(s, stage / "critical_speed.png", track.parameters.label)))
    if args.format == "json":
        print(results.dumps(doc))
        return 0
    speeds = ", ".join(f"{v:.4g}" for v in s.critical_speeds) or "none"
    print(f"critical speeds (peaks of the amplification, {s.speed_range[0]:g} to "
          f"{s.speed_range[1]:.4g} m/s): {speeds} m/s")
    if soil is None:
        top = "" if speed_range is None else f" (scanned to {speed_range[1]:g} m/s)"
        print(f"undamped track{top}: real free waves appear at "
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


def ground_vibration(args: argparse.Namespace) -> int:
    import json

    from fourtrack.study import ground_vibration, results
    from fourtrack.study.scenario import load_scenario

    out = output_folder(args.out, args.force)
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
