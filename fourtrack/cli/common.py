"""What every command shares: bad input (exit 2), numbers and overrides from the
command line, the output folder, the progress bar, the track of TRACK --parameters SET."""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path


class InputError(ValueError):
    """Bad user input: reported without a traceback, exit code 2."""


def input_errors() -> tuple[type[BaseException], ...]:
    """Every exception that means bad input (exit 2), without importing sympy for it."""
    from fourtrack.runtime.catalog.models import ModelError
    from fourtrack.runtime.catalog.parameters import ParameterError
    from fourtrack.runtime.checks import InputTypeError, InputValueError
    from fourtrack.runtime.excitation.irregularity import IrregularityError
    from fourtrack.runtime.excitation.spectra import SpectrumError
    from fourtrack.runtime.excitation.wheel import WheelIrregularityError
    from fourtrack.runtime.ground.soil import SoilError
    from fourtrack.runtime.inputs import InputFileError
    from fourtrack.runtime.inverse.fitting import MeasurementError
    from fourtrack.runtime.passage.interaction import InteractionError
    from fourtrack.runtime.passage.simulation import WindowError
    from fourtrack.runtime.resources import ResourceError
    from fourtrack.runtime.track.receptance import TrackIntegralError
    from fourtrack.runtime.vehicle.train import TrainError

    errors = [InputError, InputFileError, InputTypeError, InputValueError, InteractionError,
              IrregularityError,
              MeasurementError,
              ModelError, ParameterError, ResourceError, SoilError, TrackIntegralError,
              WindowError, TrainError, SpectrumError, WheelIrregularityError]
    if "fourtrack.study.scenario" in sys.modules:
        errors.append(sys.modules["fourtrack.study.scenario"].ScenarioError)
    if "fourtrack.sweeps.keys" in sys.modules:
        errors.append(sys.modules["fourtrack.sweeps.keys"].SweepError)
    if "fourtrack.derive.declarations" in sys.modules:
        errors.append(sys.modules["fourtrack.derive.declarations"].DeclarationError)
    return tuple(errors)


def numbers(text: str, what: str) -> list[float]:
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


def overrides(items: list[str]) -> dict[str, float]:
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


def writable_place(text: str) -> None:
    """Refuse (exit 2) an ``--out`` where no folder can be made: below a file, in a read-only
    or virtual file system (``/proc``, ``/sys``), without the rights."""
    out = Path(text)
    parent = out if out.exists() else out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"--out {text}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"--out {text}: {parent} is not writable")
    try:    # what os.access cannot tell (/proc, a read-only mount, root's rights): try it
        probe = tempfile.mkdtemp(prefix=".fourtrack-probe-", dir=parent)
    except OSError as exc:
        raise InputError(f"--out {text}: a folder cannot be created in {parent} "
                         f"({exc.strerror}); choose a writable place") from None
    os.rmdir(probe)


def output_folder(text: str | None, force: bool) -> Path | None:
    """Check ``--out`` before anything is computed: a folder that can be created or written,
    empty, or (with ``--force``) an earlier fourtrack output (it has our manifest)."""
    if text is None:
        return None
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {text}: exists and is not a folder")
    writable_place(text)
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


def progress(total: int, label: str, unit: str):
    from fourtrack.progress import Progress

    return Progress(total, label, unit)


def check_frequency_count(n: int, n_speeds: int) -> None:
    """The memory plan of a receptance sweep: poles, residues and outputs per frequency."""
    from fourtrack.runtime import resources

    resources.check(f"--frequency-range with N = {n:g}",
                    n_speeds * resources.frequency_bytes(n, 16, 4, per_frequency=4),
                    {"frequencies": f"{n:g} at {n_speeds} speed(s)"},
                    "Use fewer frequencies (N) or split the range.")


#: The commands that take a discretely supported track (a rail on sleepers).
SLEEPER_COMMANDS = ("receptance", "moving-load", "sleeper-passing", "dispersion", "decay")


def track_of(args: argparse.Namespace, sleepers: bool = False, ground: bool = False):
    """The track of ``TRACK --parameters SET [--override ...]``: a catalog name, or a
    declaration ``.toml`` derived once into the cache.  A discretely supported track comes
    back as a ``SleeperTrack`` where ``sleepers`` allows it, a track resting on a soil (its
    foundation a run-time impedance) where ``ground`` does; else they are refused."""
    from fourtrack.runtime.catalog.models import load_track
    from fourtrack.runtime.track.track import Track

    model = args.track
    if model.endswith(".toml"):
        from fourtrack import declared  # derives once into the cache (sympy only here)

        model = declared.module_path(Path(model))
    module = load_track(model)
    if getattr(module, "FOUNDATION", "") == "impedance" and not ground:
        raise InputError(
            f"{args.track}: this track rests on a soil (its foundation is the soil's impedance, "
            "given at run time), which this command does not take; use critical-speed "
            "--soil, ground-vibration, or run with a [soil] table")
    if getattr(module, "PERIODIC", False):
        if not sleepers:
            raise InputError(
                f"{args.track}: a discretely supported track (a rail on sleepers); the commands "
                f"that take it are {', '.join(SLEEPER_COMMANDS)}; give a continuous track "
                "(e.g. ballasted_track) to this one")
        from fourtrack.runtime.sleepers.track import SleeperTrack

        return SleeperTrack.from_catalog(module, args.parameters, overrides(args.override))
    return Track.from_catalog(module, args.parameters, overrides(args.override))


def staged(args: argparse.Namespace, out: Path | None, what: str, write) -> None:
    if out is not None:
        from fourtrack.study import results

        with results.staged_output(out, f"fourtrack {what} {args.track}") as stage:
            write(stage)
