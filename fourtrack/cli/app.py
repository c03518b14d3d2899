"""The ``fourtrack`` command line: the parser and the entry point.

Exit codes: 0 success, 2 bad input (the message names the file, key and value), 1 failure.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from fourtrack.cli import catalog, ground, passages, sleepers, sweep, track_at_rest
from fourtrack.cli.common import input_errors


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
    g.set_defaults(func=catalog.generate)

    p = sub.add_parser("paper", help="reproduce the paper's Figs. 5-7: PNG, data, summary")
    p.add_argument("--out", default="paper-figures", help="output folder (default: %(default)s)")
    p.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    p.set_defaults(func=passages.paper)

    r = sub.add_parser("run", help="run a scenario file: figures and data")
    r.add_argument("scenario", help="scenario file (TOML)")
    r.add_argument("--out", help="folder for netCDF, CSV and PNG results (nothing written "
                                 "without it)")
    r.add_argument("--format", choices=("table", "json"), default="table",
                   help="stdout: a summary table, or the whole result as JSON")
    r.add_argument("--no-plots", action="store_true", help="write data only")
    r.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    r.set_defaults(func=passages.run)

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
    c.add_argument("--position", type=float, metavar="X",
                   help="a rail on sleepers: the load X m past a sleeper (default 0; d/2 is "
                        "mid-span)")
    c.add_argument("--format", choices=("table", "json"), default="table")
    c.add_argument("--out", help="folder for netCDF, CSV and PNG")
    c.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    c.set_defaults(func=passages.receptance)

    ml = sub.add_parser("moving-load", help="the rail's steady deflection under a moving "
                        "constant unit load, across a sleeper bay (m/N)")
    ml.add_argument("track", help="catalog track, or a track declaration (.toml)")
    ml.add_argument("--parameters", required=True, help="preset name or parameter file")
    ml.add_argument("--override", action="append", metavar="NAME=VALUE",
                    help="replace one parameter (SI units); repeatable")
    ml.add_argument("--speeds", required=True, help="comma-separated speeds > 0, m/s")
    ml.add_argument("--positions", type=int, default=32,
                    help="positions k d / N across the bay (default %(default)s)")
    ml.add_argument("--format", choices=("table", "json"), default="table")
    ml.add_argument("--out", help="folder for JSON and PNG")
    ml.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    ml.set_defaults(func=sleepers.moving_load)

    def track_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("track", help="catalog track, or a track declaration (.toml)")
        p.add_argument("--parameters", required=True, help="preset name or parameter file")
        p.add_argument("--override", action="append", metavar="NAME=VALUE",
                       help="replace one parameter (SI units); repeatable")
        p.add_argument("--format", choices=("table", "json"), default="table")
        p.add_argument("--out", help="folder for JSON and PNG")
        p.add_argument("--force", action="store_true", help="replace an earlier output")

    sp = sub.add_parser("sleeper-passing", help="steady contact forces of a train on a smooth "
                        "or corrugated rail over sleepers: the sleeper-passing harmonics (N)")
    track_options(sp)
    sp.add_argument("--train", help="train preset or train file (fourtrack list --trains)")
    sp.add_argument("--vehicle", help="one vehicle: catalog vehicle model or declaration")
    sp.add_argument("--vehicle-parameters", help="the vehicle's preset or parameter file")
    sp.add_argument("--speeds", required=True, help="comma-separated speeds > 0, m/s")
    sp.add_argument("--f-max", type=float, default=None,
                    help="highest harmonic kept, Hz (default 2500)")
    sp.add_argument("--wavelength", type=float,
                    help="a corrugation on the rail: its wavelength, m (with --amplitude)")
    sp.add_argument("--amplitude", type=float, help="the corrugation's amplitude, m")
    sp.add_argument("--phase", type=float, default=0.0,
                    help="the corrugation's phase at x = 0, rad (default 0)")
    sp.set_defaults(func=sleepers.sleeper_passing)

    d = sub.add_parser("decay", help="track decay rate per EN 15461, and the exact decay")
    track_options(d)
    d.add_argument("--bay", type=float, default=0.6, help="sleeper bay, m (default 0.6)")
    d.add_argument("--position", type=float, metavar="X",
                   help="a rail on sleepers: excite X m past a sleeper (default 0)")
    d.add_argument("--limits", metavar="FILE",
                   help="CSV band_centre_hz,limit_db_per_m with a '# source:' line (e.g. "
                        "ISO 3095's lower limits from your copy): fills the limit and passes")
    d.set_defaults(func=track_at_rest.decay)

    q = sub.add_parser("dispersion", help="free wavenumbers of the track at rest")
    track_options(q)
    q.add_argument("--frequency-range", nargs=3, type=float, required=True,
                   metavar=("FMIN", "FMAX", "N"), help="N frequencies from FMIN to FMAX (Hz)")
    q.add_argument("--undamped", action="store_true", help="every viscous damping set to 0")
    q.add_argument("--speed", type=float, help="draw the moving-load line omega = v k (m/s)")
    q.set_defaults(func=track_at_rest.dispersion)

    cs = sub.add_parser("critical-speed", help="critical speeds of a moving load, on a soil or "
                        "the track's own foundation")
    track_options(cs)
    cs.add_argument("--soil", help="soil preset or soil file (TOML) under the track")
    cs.add_argument("--contact-width", type=float,
                    help="full width of the track's contact with the soil, m")
    cs.add_argument("--speed-range", nargs=2, type=float, metavar=("VMIN", "VMAX"),
                    help="scan these speeds only, m/s (default 1 m/s to 1.5 x the fastest "
                         "wave of the soil, or of the undamped track)")
    cs.set_defaults(func=ground.critical_speed)

    gv = sub.add_parser("ground-vibration", help="the ground beside the track as a train "
                        "passes: its static loads, and with an [irregularity] its dynamic "
                        "forces (a scenario with [soil])")
    gv.add_argument("scenario", help="scenario file (TOML) with [soil] and ground_points")
    gv.add_argument("--format", choices=("table", "json"), default="table")
    gv.add_argument("--out", help="folder for JSON and PNG")
    gv.add_argument("--force", action="store_true", help="replace an earlier output")
    gv.set_defaults(func=ground.ground_vibration)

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
    t.set_defaults(func=track_at_rest.fit)

    w = sub.add_parser("sweep", help="a parameter study: a sweep file in, one Dataset out")
    w.add_argument("sweep", help="sweep file (TOML)")
    w.add_argument("--out", help="the store folder (new, or with --resume the same sweep's)")
    engine = w.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, help="local Dask worker processes (default: "
                        "one per core; 0: no Dask, in this process)")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on an existing Dask scheduler (tcp://host:port)")
    w.add_argument("--oversubscribe", action="store_true",
                   help="allow more --workers than cores (at most 4 a core)")
    w.add_argument("--resume", action="store_true",
                   help="continue a store killed half-way: compute only the missing chunks")
    w.add_argument("--format", choices=("table", "json"), default="table")
    w.add_argument("--no-plots", action="store_true", help="write data only")
    w.set_defaults(func=sweep.sweep)

    lst = sub.add_parser("list", help="catalog tracks, vehicles, parameter sets, trains, spectra, soils")
    lst.add_argument("--parameters", metavar="SET", help="list the parameters of one set")
    lst.add_argument("--train", metavar="NAME",
                     help="a train preset or file: every wheel's position and static load")
    lst.add_argument("--trains", action="store_true", help="list the train presets")
    lst.set_defaults(func=catalog.list_catalog)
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
        if isinstance(exc, input_errors()):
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
