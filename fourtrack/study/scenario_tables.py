"""The tables of a scenario file, each read and validated with a message that names the file,
the key, the value and what is allowed (the format: :mod:`fourtrack.study.scenario`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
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
from fourtrack.runtime.excitation.spectra import SpectrumError, TableSpectrum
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
    revolutions: float = 2.0     # nonlinear contact: wheel turns the output covers


TOP_KEYS = {"track", "vehicles", "train", "motion", "irregularity", "output", "title", "description",
        "spectrum", "wheel_irregularities", "soil", "contact"}


_SOIL = {"parameters", "contact_width"}


TRACK_KEYS = {"model", "parameters", "overrides"}


VEHICLE_KEYS = {"model", "parameters", "position", "overrides", "hertz"}


_HERTZ = {"wheel_radius", "rail_radius", "E", "nu"}


_SPECTRUM = {"name", "file", "wavelength_range"}


_WHEEL_IRREGULARITY = {"flat": {"wheel", "type", "length", "radius", "depth", "start",
                                 "shape"},
                       "polygon": {"wheel", "type", "order", "amplitude", "radius", "phase"}}


MOTION_KEYS = {"speed", "speeds"}


_IRREGULARITY = {
    "cosine_dip": {"type", "start", "length", "depth"},
    "harmonic": {"type", "wavelength", "amplitude", "phase"},
    "sampled": {"type", "file"},
}


_OUTPUT = {"points", "point_margin", "snapshot_times", "snapshot_x", "receptance", "tolerance",
           "f_max", "gravity", "receptance_spacing", "time_range", "ground_points",
           "revolutions"}


class Reader:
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


def read_soil(r: Reader, data: Mapping, track: Track, output: Output):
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
    from fourtrack.runtime.ground.soil import CONTACT_WIDTH_RANGE

    width = r.number(st, "soil", "contact_width", positive=True)
    lo, hi = CONTACT_WIDTH_RANGE
    if not lo <= width <= hi:
        raise r.fail("soil", f"contact_width = {width!r} m: the full width of the track's "
                     f"contact with the soil must be {lo:g} to {hi:g} m")
    return soil, width


def read_hertz(r: Reader, vt: Mapping, where: str, vehicle: Vehicle) -> Vehicle:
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
    return build(r, where, lambda: Vehicle(module, vehicle.parameters.with_overrides(
        overrides, where=f"{r.source} [{w}]"), vehicle.position))


def read_spectrum(r: Reader, data: Mapping):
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


def read_wheel_irregularities(r: Reader, data: Mapping, train: Train) -> dict:
    raw = data.get("wheel_irregularities", [])
    if not isinstance(raw, list):
        raise r.fail("wheel_irregularities", "must be an array of tables [[wheel_irregularities]]")
    out = {}
    for i, item in enumerate(raw):
        w = f"wheel_irregularities.{i}"
        kind = item.get("type") if isinstance(item, Mapping) else None
        if not isinstance(kind, str) or kind not in _WHEEL_IRREGULARITY:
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
                    start=r.number(it, w, "start", default=0.0),
                    shape=it.get("shape", "rounded"))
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


def read_model(r: Reader, value: object, where: str) -> str:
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


def build(r: Reader, where: str, make):
    try:
        return make()
    except (ParameterError, ModelError, TrainError, IrregularityError) as exc:
        raise r.fail(where, str(exc)) from None


def read_overrides(r: Reader, table: Mapping, where: str) -> dict[str, float]:
    raw = table.get("overrides", {})
    if not isinstance(raw, Mapping):
        raise r.fail(f"{where}.overrides", f"must be a table of name = value, got {raw!r}")
    return dict(raw)


def read_irregularity(r: Reader, data: Mapping):
    raw = data.get("irregularity")
    if not isinstance(raw, Mapping):
        raise r.fail("irregularity", "is missing: a table with type = "
                                     f"{' | '.join(repr(k) for k in _IRREGULARITY)} (or, "
                                     "without one: [spectrum], [[wheel_irregularities]], "
                                     "[output] receptance or ground_points)")
    kind = raw.get("type")
    if not isinstance(kind, str) or kind not in _IRREGULARITY:
        raise r.fail("irregularity", f"type = {kind!r} is not allowed; allowed: "
                                     f"{', '.join(repr(k) for k in _IRREGULARITY)}")
    it = r.table(data, "irregularity", _IRREGULARITY[kind])
    w = "irregularity"
    if kind == "cosine_dip":
        return build(r, w, lambda: CosineDip(
            start=r.number(it, w, "start"), length=r.number(it, w, "length", positive=True),
            depth=r.number(it, w, "depth")))
    if kind == "harmonic":
        return build(r, w, lambda: Harmonic(
            wavelength=r.number(it, w, "wavelength", positive=True),
            amplitude=r.number(it, w, "amplitude"), phase=r.number(it, w, "phase", default=0.0)))
    file = r.path_or_name(it.get("file"), w, "file")
    if not file.endswith(".csv"):
        raise r.fail(w, f"file = {it.get('file')!r} must be a .csv file with columns x (m), dw (m)")
    return build(r, w, lambda: SampledProfile.from_csv(file))


def read_output(r: Reader, data: Mapping, track: Track) -> Output:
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
        revolutions=_revolutions(r, o),
    )


def _revolutions(r: Reader, o: Mapping) -> float:
    n = r.number(o, "output", "revolutions", default=2.0, positive=True)
    if not n <= 1000:
        raise r.fail("output", f"revolutions = {n!r}: at most 1000 turns of the wheel")
    return n
