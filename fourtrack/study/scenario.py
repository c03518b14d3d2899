"""Scenario files: one TOML file describes one study.

A scenario names the track and its parameter set, the train, the speed(s), the irregularity
and what to output.  SI units throughout, half track (one rail), the conventions of the
README's "Conventions".  Every key is listed below; unknown keys are errors::

    [track]
    model = "slab_track"              # catalog name, or a declaration .toml (derived once,
                                      # then taken from the per-user derivation cache)
    parameters = "slab_track_paper"   # preset name, or path to a parameter file (.toml)
    [track.overrides]                 # optional: any parameter of the set by name, SI units
    c_pad = 5.0e4

    [[vehicles]]                      # one table per vehicle, front to back
    model = "bogie_5dof"
    parameters = "bogie_5dof_paper"
    position = 0.0                    # m behind the leading wheel of the train
    [vehicles.overrides]              # optional
    [vehicles.hertz]                  # optional, for models with contact springs: k_H from
    wheel_radius = 0.46               # Hertz's law at each wheel's static load (m; E = 2.1e11,
    rail_radius = 0.30                # nu = 0.3 unless given)

    [motion]
    speed = 80.0                      # m/s; or speeds = [40.0, 80.0]; 0 only in a study of
                                      # the receptance alone (no irregularity or spectrum)

    [irregularity]                    # dw > 0 is a depression of the rail surface; optional
                                      # when a spectrum, wheel irregularities or (alone) a
                                      # receptance are asked for
    type = "cosine_dip"               # dw = depth (1 - cos(2 pi (x - start) / length)) / 2
    start = -1.0                      # m
    length = 2.0                      # m
    depth = 1.0e-3                    # m
    # type = "harmonic": wavelength (m), amplitude (m), phase (rad, default 0): steady state
    # type = "sampled": file = "profile.csv" (columns x m, dw m; relative to the scenario)

    [spectrum]                        # optional: stationary random response (PSD, RMS, bands)
    name = "german_high"              # fra_class_1 .. fra_class_6, german_low, german_high,
                                      # or file = "table.csv" (see runtime/excitation/spectra.py)
    wavelength_range = [1.0, 50.0]    # m, optional: the band (default: the spectrum's own)

    [[wheel_irregularities]]          # optional, one per wheel; moves with the wheel
    wheel = 1                         # wheel number, train order
    type = "flat"                     # length, radius (m); depth (m, default l^2/16R); start
    # type = "polygon": order, amplitude (m), radius (m), phase (rad)

    [output]                          # everything optional
    points = [0.0]                    # fixed x (m) for rail deflection histories
    point_margin = 10.0               # m: histories while the train is this close to a point
    snapshot_times = [0.0]            # s, deflection of every layer along the track
    snapshot_x = [-10.0, 10.0, 401]   # m: [start, stop, n] (or an explicit list of >3 values)
    receptance = [1.0, 2000.0, 400]   # Hz: [f_min, f_max, n] at the scenario speeds
    receptance_spacing = "log"        # "linear" (default) or "log"
    tolerance = 1.0e-4                # relative accuracy that sets the time window and grid
    f_max = "auto"                    # Hz, or "auto"
    gravity = 9.81                    # m/s^2, for the static wheel loads
    time_range = "passage"            # output times: "passage" (while the train is within
                                      # point_margin of the irregularity or a point) or
                                      # [t0, t1] in s, t0 before the first wheel reaches it
    ground_points = [[0.0, 10.0]]     # [x, y] (m, y from the track's centre line): the
                                      # ground's surface there, with [soil]: `fourtrack
                                      # ground-vibration` (with an irregularity, |y| at
                                      # least 1 m beyond the contact strip)

    [soil]                            # the ground under a track whose last support is an
    parameters = "mezher_profile_3"   # impedance: a soil preset or soil file (TOML)
    contact_width = 3.0               # m, the full width of the track's contact with it
                                      # (`fourtrack run` then computes passages on the
                                      # soil: plain window)

:func:`load_scenario` validates everything (models, parameter sets, train geometry, speeds,
irregularity, output grids) before any computation and raises :class:`ScenarioError` naming
the file, the key, the value and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fourtrack import declared
from fourtrack.runtime.catalog.models import ModelError
from fourtrack.runtime.catalog.parameters import ParameterError
from fourtrack.runtime.excitation.irregularity import (
    CosineDip,
    Harmonic,
    IrregularityError,
    SampledProfile,
)
from fourtrack.runtime.excitation.spectra import Spectrum, SpectrumError, TableSpectrum
from fourtrack.runtime.excitation.spectra import builtin as spectrum_builtin
from fourtrack.runtime.excitation.wheel import (
    PolygonalWheel,
    WheelFlat,
    WheelIrregularityError,
)
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.contact import hertz_stiffness
from fourtrack.runtime.vehicle.train import Train, TrainError, Vehicle


class ScenarioError(ValueError):
    """A scenario is invalid; the message names the file, the key, the value and what is allowed."""


@dataclass(frozen=True)
class Output:
    """What a run computes besides the contact histories (SI units, frequencies in Hz)."""

    points: tuple[float, ...] = ()
    point_margin: float = 10.0
    snapshot_times: tuple[float, ...] = ()
    snapshot_x: tuple[float, ...] = ()
    receptance_hz: tuple[float, ...] = ()
    tolerance: float = 1e-4
    f_max: float | None = None
    gravity: float = 9.81
    time_range: tuple[float, float] | None = None  # None: the passage window
    ground_points: tuple[tuple[float, float], ...] = ()   # (x, y) m, with a soil


@dataclass(frozen=True)
class Scenario:
    """A validated study: built track and train, speeds (m/s), irregularity, output.

    ``scalar_speed`` records whether the file gave ``speed`` (one value) or ``speeds`` (a
    list); the JSON output keeps that shape.
    """

    track: Track
    train: Train
    speeds: tuple[float, ...]
    irregularity: CosineDip | Harmonic | SampledProfile
    output: Output
    source: str = "<dict>"
    text: str = ""
    scalar_speed: bool = True
    spectrum: Spectrum | None = None
    spectrum_band: tuple[float, float] | None = None   # rad/m
    wheel_irregularities: dict = field(default_factory=dict)   # wheel index -> irregularity
    passage: bool = True          # a rail or wheel irregularity to run over (time histories)
    soil: object | None = None    # runtime.soil.SoilProfile under an impedance track
    contact_width: float | None = None   # m


_TOP = {"track", "vehicles", "motion", "irregularity", "output", "title", "description",
        "spectrum", "wheel_irregularities", "soil"}
_SOIL = {"parameters", "contact_width"}
_TRACK = {"model", "parameters", "overrides"}
_VEHICLE = {"model", "parameters", "position", "overrides", "hertz"}
_HERTZ = {"wheel_radius", "rail_radius", "E", "nu"}
_SPECTRUM = {"name", "file", "wavelength_range"}
_WHEEL_IRREGULARITY = {"flat": {"wheel", "type", "length", "radius", "depth", "start"},
                       "polygon": {"wheel", "type", "order", "amplitude", "radius", "phase"}}
_MOTION = {"speed", "speeds"}
_IRREGULARITY = {
    "cosine_dip": {"type", "start", "length", "depth"},
    "harmonic": {"type", "wavelength", "amplitude", "phase"},
    "sampled": {"type", "file"},
}
_OUTPUT = {"points", "point_margin", "snapshot_times", "snapshot_x", "receptance", "tolerance",
           "f_max", "gravity", "receptance_spacing", "time_range", "ground_points"}


class _Reader:
    """Typed access to one table of the file, with messages that say where."""

    def __init__(self, source: str, base: Path):
        self.source, self.base = source, base

    def fail(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: [{key}] {message}")

    def table(self, data: Mapping, key: str, allowed: set[str], required=True,
              label: str | None = None) -> dict:
        """``data[key]`` checked against ``allowed``; messages say ``[label]`` (default key)."""
        label = label or key
        value = data.get(key.split(".")[-1])
        if value is None:
            if required:
                raise self.fail(label, "is missing")
            return {}
        if not isinstance(value, Mapping):
            raise self.fail(label, f"must be a table, got {value!r}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise self.fail(label, f"unknown keys {unknown}; allowed: "
                                   f"{', '.join(sorted(allowed))}")
        return dict(value)

    def number(self, table: Mapping, where: str, key: str, default=None, positive=False,
               nonnegative=False, auto=False) -> float | None:
        if key not in table:
            if default is None and not auto:
                raise self.fail(where, f"missing key {key!r}")
            return default
        value = table[key]
        if auto and value == "auto":
            return None
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            allowed = "a finite number" + (' or "auto"' if auto else "")
            raise self.fail(where, f"{key} = {value!r} is not allowed: expected {allowed}")
        if positive and not value > 0:
            raise self.fail(where, f"{key} = {value!r} must be > 0")
        if nonnegative and not value >= 0:
            raise self.fail(where, f"{key} = {value!r} must be >= 0")
        return float(value)

    def numbers(self, table: Mapping, where: str, key: str) -> tuple[float, ...]:
        value = table.get(key, [])
        if isinstance(value, int | float) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, list) or not all(
                isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
                for x in value):
            raise self.fail(where, f"{key} = {value!r} must be a list of finite numbers")
        return tuple(float(x) for x in value)

    def path_or_name(self, value: object, where: str, key: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(where, f"{key} = {value!r} must be a catalog name or a file path")
        if value.endswith((".py", ".toml", ".csv")):
            path = Path(value)
            return str(path if path.is_absolute() else self.base / path)
        return value


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (see the module docstring)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the scenario: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file (byte {exc.start}); a scenario is "
                            "TOML text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return scenario_from_dict(data, source=str(path), base=path.parent, text=text)


def scenario_from_dict(data: Mapping, source: str = "<dict>", base: Path | None = None,
                       text: str = "") -> Scenario:
    """Validate parsed TOML; relative file names resolve against ``base`` (default: cwd)."""
    r = _Reader(source, base or Path.cwd())
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise ScenarioError(f"{source}: unknown tables {unknown}; allowed: {', '.join(sorted(_TOP))}")

    t = r.table(data, "track", _TRACK)
    track = _build(r, "track", lambda: Track.from_catalog(
        _model(r, t.get("model"), "track"),
        r.path_or_name(t.get("parameters"), "track", "parameters"),
        _overrides(r, t, "track")))

    raw_vehicles = data.get("vehicles")
    if not isinstance(raw_vehicles, list) or not raw_vehicles:
        raise ScenarioError(f"{source}: [[vehicles]] is missing: give at least one vehicle table")
    vehicles = []
    for i, item in enumerate(raw_vehicles):
        where = f"vehicles.{i}"
        if not isinstance(item, Mapping):
            raise r.fail(where, f"must be a table, got {item!r}")
        vt = r.table({"v": item}, "v", _VEHICLE, label=where)
        position = r.number(vt, where, "position", default=0.0)
        vehicle = _build(r, where, lambda vt=vt, where=where, position=position:
                         Vehicle.from_catalog(
                             _model(r, vt.get("model"), where),
                             r.path_or_name(vt.get("parameters"), where, "parameters"),
                             position, _overrides(r, vt, where)))
        if "hertz" in vt:
            vehicle = _hertz(r, vt, where, vehicle)
        vehicles.append(vehicle)
    train = _build(r, "vehicles", lambda: Train(tuple(vehicles)))

    m = r.table(data, "motion", _MOTION)
    if ("speed" in m) == ("speeds" in m):
        raise r.fail("motion", "give exactly one of speed = v (m/s) or speeds = [v1, v2, ...]")
    speeds = r.numbers(m, "motion", "speeds") if "speeds" in m else (r.number(m, "motion", "speed"),)
    if not speeds:
        raise r.fail("motion", "speeds = [] is empty")
    if len(set(speeds)) != len(speeds):
        raise r.fail("motion", f"speeds = {list(speeds)!r}: a speed is repeated")
    # a study of the receptance alone (no irregularity, spectrum or wheel defect) may ask for
    # the track at rest
    excited = bool({"irregularity", "spectrum", "wheel_irregularities"} & set(data))
    for v in speeds:
        if not (v > 0 or (v == 0 and not excited)):
            raise r.fail("motion", f"speed {v!r} m/s must be > 0: the train rolls over the "
                                   "irregularity (v = 0 only in a study of the receptance "
                                   "alone, or use `fourtrack receptance`)")

    output = _output(r, data, track)
    spectrum, band = _spectrum(r, data)
    wheels = _wheel_irregularities(r, data, train)
    if "irregularity" in data or (spectrum is None and not wheels and not output.receptance_hz
                                  and not output.ground_points):
        irregularity = _irregularity(r, data)
    else:
        # no rail irregularity: the passage of the train over x = 0 frames the output
        irregularity = CosineDip(start=0.0, length=1.0, depth=0.0)
    if wheels and isinstance(irregularity, Harmonic):
        raise r.fail("wheel_irregularities", "combine wheel irregularities with a cosine_dip "
                     "or sampled rail irregularity (or none), not with a harmonic one")
    if isinstance(irregularity, Harmonic) and output.f_max is not None:
        raise r.fail("output", "f_max does not apply to a harmonic irregularity (a steady "
                               "state at one frequency)")
    soil, width = _soil(r, data, track, output)
    return Scenario(track=track, train=train, speeds=tuple(speeds), irregularity=irregularity,
                    output=output, source=source, text=text, scalar_speed="speed" in m,
                    spectrum=spectrum, spectrum_band=band, wheel_irregularities=wheels,
                    passage="irregularity" in data or bool(wheels), soil=soil,
                    contact_width=width)


def _soil(r: _Reader, data: Mapping, track: Track, output: Output):
    """``[soil]``: only under a track whose last support is an impedance, and required there."""
    impedance = getattr(track.module, "FOUNDATION", None) == "impedance"
    if "soil" not in data:
        if impedance:
            raise r.fail("soil", f"track {track.module.NAME!r} rests on a run-time foundation "
                         f"(its last support {track.module.SUPPORTS[-1]!r} is an impedance): "
                         "give [soil] parameters = PRESET or file and contact_width (m)")
        if output.ground_points:
            raise r.fail("output", "ground_points needs a [soil] under the track")
        return None, None
    if not impedance:
        raise r.fail("soil", f"track {track.module.NAME!r} has a Kelvin-Voigt foundation "
                     f"({track.module.SUPPORTS[-1]!r}); a soil goes under a track whose last "
                     "support has kind = \"impedance\" (ballasted_track_ground, "
                     "rail_euler_ground)")
    from fourtrack.runtime.ground.soil import SoilError, load_soil

    st = r.table(data, "soil", _SOIL)
    name = r.path_or_name(st.get("parameters"), "soil", "parameters")
    try:
        soil = load_soil(name)
    except SoilError as exc:
        raise r.fail("soil", str(exc)) from None
    width = r.number(st, "soil", "contact_width", positive=True)
    return soil, width


def _hertz(r: _Reader, vt: Mapping, where: str, vehicle: Vehicle) -> Vehicle:
    """Contact springs from Hertz's law at each wheel's static load (runtime/vehicle/contact.py)."""
    h = r.table(vt, "hertz", _HERTZ, label=f"{where}.hertz")
    module = vehicle.module
    if not getattr(module, "CONTACT_SPRINGS", ()) or not all(module.CONTACT_SPRINGS):
        raise r.fail(f"{where}.hertz", f"model {module.NAME!r} has no contact springs; use a "
                     "vehicle declared with contact_spring = true (e.g. bogie_5dof_hertz)")
    w = f"{where}.hertz"
    radii = [r.number(h, w, k, positive=True) for k in ("wheel_radius", "rail_radius")]
    E = r.number(h, w, "E", default=2.1e11, positive=True)
    nu = r.number(h, w, "nu", default=0.3, nonnegative=True)
    if not nu < 0.5:
        raise r.fail(w, f"nu = {nu!r} must be < 0.5")
    loads = module.static_wheel_loads(vehicle.params)
    k = hertz_stiffness(loads, *radii, E=E, nu=nu)
    overrides = {f"k_H_{name}": float(kk) for name, kk in zip(module.WHEELS, k, strict=True)}
    return _build(r, where, lambda: Vehicle(module, vehicle.parameters.with_overrides(
        overrides, where=f"{r.source} [{w}]"), vehicle.position))


def _spectrum(r: _Reader, data: Mapping):
    if "spectrum" not in data:
        return None, None
    st = r.table(data, "spectrum", _SPECTRUM)
    if ("name" in st) == ("file" in st):
        raise r.fail("spectrum", "give exactly one of name = \"german_high\" (built-in: "
                                 "fra_class_1 .. fra_class_6, german_low, german_high) or "
                                 "file = \"table.csv\"")
    try:
        if "name" in st:
            sp = spectrum_builtin(str(st["name"]))
        else:
            sp = TableSpectrum.from_csv(r.path_or_name(st["file"], "spectrum", "file"))
    except SpectrumError as exc:
        raise r.fail("spectrum", str(exc)) from None
    band = None
    if "wavelength_range" in st:
        lam = r.numbers(st, "spectrum", "wavelength_range")
        if len(lam) != 2 or not 0 < lam[0] < lam[1]:
            raise r.fail("spectrum", f"wavelength_range = {list(lam)!r}: give [shortest, "
                                     "longest] wavelength in m, 0 < shortest < longest")
        band = (2 * math.pi / lam[1], 2 * math.pi / lam[0])
        try:
            sp._check_band(*band)
        except SpectrumError as exc:
            raise r.fail("spectrum", str(exc)) from None
    return sp, band


def _wheel_irregularities(r: _Reader, data: Mapping, train: Train) -> dict:
    raw = data.get("wheel_irregularities", [])
    if not isinstance(raw, list):
        raise r.fail("wheel_irregularities", "must be an array of tables [[wheel_irregularities]]")
    out = {}
    for i, item in enumerate(raw):
        w = f"wheel_irregularities.{i}"
        kind = item.get("type") if isinstance(item, Mapping) else None
        if kind not in _WHEEL_IRREGULARITY:
            raise r.fail(w, f"type = {kind!r} is not allowed; allowed: 'flat', 'polygon'")
        it = r.table({"x": item}, "x", _WHEEL_IRREGULARITY[kind], label=w)
        wheel = it.get("wheel")
        if not isinstance(wheel, int) or isinstance(wheel, bool) or not (
                1 <= wheel <= train.n_wheels):
            raise r.fail(w, f"wheel = {wheel!r}: a wheel number 1 .. {train.n_wheels} "
                            "(train order, front to back)")
        if wheel - 1 in out:
            raise r.fail(w, f"wheel {wheel} already has an irregularity")
        try:
            if kind == "flat":
                depth = it.get("depth")
                out[wheel - 1] = WheelFlat(
                    length=r.number(it, w, "length", positive=True),
                    radius=r.number(it, w, "radius", positive=True),
                    depth=None if depth is None else r.number(it, w, "depth", positive=True),
                    start=r.number(it, w, "start", default=0.0))
            else:
                order = it.get("order")
                if not isinstance(order, int) or isinstance(order, bool):
                    raise r.fail(w, f"order = {order!r} must be an integer >= 1")
                out[wheel - 1] = PolygonalWheel(
                    order=order, amplitude=r.number(it, w, "amplitude"),
                    radius=r.number(it, w, "radius", positive=True),
                    phase=r.number(it, w, "phase", default=0.0))
        except WheelIrregularityError as exc:
            raise r.fail(w, str(exc)) from None
    return out


def _model(r: _Reader, value: object, where: str) -> str:
    """A catalog name or a declaration ``.toml`` (derived once into the cache)."""
    name = r.path_or_name(value, where, "model")
    if name.endswith(".py"):
        raise r.fail(where, f"model = {value!r}: a scenario does not import .py modules (they "
                            "run code); give the declaration .toml the module came from, or a "
                            "catalog name")
    if not name.endswith(".toml"):
        return name
    try:
        return str(declared.module_path(Path(name)))
    except ModelError as exc:
        raise r.fail(where, f"model = {value!r}: {exc}") from None


def _build(r: _Reader, where: str, make):
    try:
        return make()
    except (ParameterError, ModelError, TrainError, IrregularityError) as exc:
        raise r.fail(where, str(exc)) from None


def _overrides(r: _Reader, table: Mapping, where: str) -> dict[str, float]:
    raw = table.get("overrides", {})
    if not isinstance(raw, Mapping):
        raise r.fail(f"{where}.overrides", f"must be a table of name = value, got {raw!r}")
    return dict(raw)


def _irregularity(r: _Reader, data: Mapping):
    raw = data.get("irregularity")
    if not isinstance(raw, Mapping):
        raise r.fail("irregularity", "is missing: a table with type = "
                                     f"{' | '.join(repr(k) for k in _IRREGULARITY)}")
    kind = raw.get("type")
    if kind not in _IRREGULARITY:
        raise r.fail("irregularity", f"type = {kind!r} is not allowed; allowed: "
                                     f"{', '.join(repr(k) for k in _IRREGULARITY)}")
    it = r.table(data, "irregularity", _IRREGULARITY[kind])
    w = "irregularity"
    if kind == "cosine_dip":
        return _build(r, w, lambda: CosineDip(
            start=r.number(it, w, "start"), length=r.number(it, w, "length", positive=True),
            depth=r.number(it, w, "depth")))
    if kind == "harmonic":
        return _build(r, w, lambda: Harmonic(
            wavelength=r.number(it, w, "wavelength", positive=True),
            amplitude=r.number(it, w, "amplitude"), phase=r.number(it, w, "phase", default=0.0)))
    file = r.path_or_name(it.get("file"), w, "file")
    if not file.endswith(".csv"):
        raise r.fail(w, f"file = {it.get('file')!r} must be a .csv file with columns x (m), dw (m)")
    return _build(r, w, lambda: SampledProfile.from_csv(file))


def _output(r: _Reader, data: Mapping, track: Track) -> Output:
    o = r.table(data, "output", _OUTPUT, required=False)
    w = "output"
    sx = r.numbers(o, w, "snapshot_x")
    if len(sx) == 3 and float(sx[2]).is_integer() and sx[2] >= 2 and sx[1] > sx[0]:
        sx = tuple(np.linspace(sx[0], sx[1], int(sx[2])).tolist())
    elif sx and (len(sx) <= 3 or np.any(np.diff(sx) <= 0)):
        raise r.fail(w, f"snapshot_x = {list(sx)!r}: give [start, stop, n] with stop > start and "
                        "integer n >= 2, or more than 3 increasing x values (m)")
    st = r.numbers(o, w, "snapshot_times")
    if st and not sx:
        raise r.fail(w, "snapshot_times needs snapshot_x (where along the track, m)")
    if sx and not st:
        raise r.fail(w, "snapshot_x needs snapshot_times (when, s)")
    rec = r.numbers(o, w, "receptance")
    spacing = o.get("receptance_spacing", "linear")
    if spacing not in ("linear", "log"):
        raise r.fail(w, f"receptance_spacing = {spacing!r} is not allowed; allowed: 'linear', "
                        "'log'")
    if rec:
        f0, f1, n = (rec + (0.0, 0.0, 0.0))[:3]
        low = 0 < f0 if spacing == "log" else 0 <= f0
        if len(rec) != 3 or not (low and f0 < f1) or not float(n).is_integer() or n < 2:
            raise r.fail(w, f"receptance = {list(rec)!r}: give [f_min, f_max, n] in Hz with "
                            f"{'0 <' if spacing == 'log' else '0 <='} f_min < f_max and integer "
                            f"n >= 2 ({spacing} spacing)")
        rec = tuple((np.geomspace if spacing == "log" else np.linspace)(f0, f1, int(n)).tolist())
    tol = r.number(o, w, "tolerance", default=1e-4, positive=True)
    if not tol < 0.1:
        raise r.fail(w, f"tolerance = {tol!r} must be < 0.1 (a relative accuracy)")
    tr = o.get("time_range", "passage")
    time_range = None
    if tr != "passage":
        t01 = r.numbers(o, w, "time_range") if isinstance(tr, list) else ()
        if len(t01) != 2 or not t01[0] < t01[1]:
            raise r.fail(w, f"time_range = {tr!r} is not allowed: \"passage\" or [t0, t1] "
                            "in s with t0 < t1")
        time_range = t01
    gp = o.get("ground_points", [])
    if not (isinstance(gp, list) and all(
            isinstance(p, list) and len(p) == 2 and all(
                isinstance(c, int | float) and not isinstance(c, bool) and np.isfinite(c)
                for c in p) for p in gp)):
        raise r.fail(w, f"ground_points = {gp!r}: give a list of [x, y] pairs (m)")
    return Output(
        ground_points=tuple((float(x), float(y)) for x, y in gp),
        time_range=time_range,
        points=r.numbers(o, w, "points"),
        point_margin=r.number(o, w, "point_margin", default=10.0, positive=True),
        snapshot_times=st, snapshot_x=sx, receptance_hz=rec, tolerance=tol,
        f_max=r.number(o, w, "f_max", auto=True, positive=True),
        gravity=r.number(o, w, "gravity", default=9.81, positive=True),
    )
