"""Scenario files: one TOML file describes one study.

A scenario names the track and its parameter set, the train, the speed(s), the irregularity
and what to output.  SI units throughout, half track (one rail), the conventions of the
README's "Conventions".  Every key is listed below; unknown keys are errors::

    train = "ice3_8car"               # optional, before the first table: a train preset
                                      # (`fourtrack list --trains`) or a train file (.toml,
                                      # runtime/vehicle/formation.py), its vehicles placed
                                      # coupler to coupler, instead of [[vehicles]]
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
    type = "flat"                     # length, radius (m); depth (m, default l^2/16R); start;
                                      # shape = "rounded" (default) or "new" (the chord)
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

    [contact]                         # optional: the wheel-rail contact law
    model = "linear"                  # "linear" (default: permanent contact, the linearised
                                      # law of the vehicle) or "hertz": P = C_H delta^1.5,
                                      # loss of contact allowed, a passage in time from the
                                      # static state (runtime/contact/)
    coefficient = 9.38e10             # N/m^1.5, C_H of every wheel; default from the radii:
    wheel_radius = 0.46               # m, default 0.46   C_H = (4/3) E* sqrt(R_e),
    rail_radius = 0.30                # m, default 0.30   R_e = sqrt(R_wheel R_rail)
    E = 2.1e11                        # Pa and -, defaults; E* = E / (2 (1 - nu^2))
    nu = 0.3
    time_step = 2.0e-5                # s, default: 5e-5, or 40 steps over the shortest dip,
                                      # flat or polygon wavelength
    # with "hertz", [output] revolutions = 2 sets how many turns of the wheel the output
    # covers when a wheel carries an irregularity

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

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from fourtrack.runtime.catalog.models import load_track
from fourtrack.runtime.contact.hertz import hertz_coefficient
from fourtrack.runtime.excitation.irregularity import (
    CosineDip,
    Harmonic,
    SampledProfile,
)
from fourtrack.runtime.excitation.spectra import Spectrum
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.formation import list_trains, load_train
from fourtrack.runtime.vehicle.train import Train, TrainError, Vehicle
from fourtrack.study.scenario_tables import (
    MOTION_KEYS,
    TOP_KEYS,
    TRACK_KEYS,
    VEHICLE_KEYS,
    Output,
    Reader,
    ScenarioError,
    build,
    read_hertz,
    read_irregularity,
    read_model,
    read_output,
    read_overrides,
    read_soil,
    read_spectrum,
    read_wheel_irregularities,
)


@dataclass(frozen=True)
class Scenario:
    """A validated study: built track and train, speeds (m/s), irregularity, output.

    ``scalar_speed`` records whether the file gave ``speed`` (one value) or ``speeds`` (a
    list); the JSON output keeps that shape.
    """

    track: Track | SleeperTrack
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
    contact: HertzContact | None = None  # None: the linear model (permanent contact)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (see the module docstring)."""
    from fourtrack.runtime.inputs import InputFileError, read_toml

    path = Path(path)
    try:
        data, text = read_toml(path, "scenario")
    except InputFileError as exc:
        raise ScenarioError(str(exc)) from None
    return scenario_from_dict(data, source=str(path), base=path.parent, text=text)


def read_train(r: Reader, data: Mapping) -> Train:
    """``train = "NAME"`` (a train preset) or ``train = "file.toml"``, instead of vehicles."""
    if "vehicles" in data:
        raise r.fail("train", "give either train = NAME (a formation) or [[vehicles]], not both")
    name = data["train"]
    if not isinstance(name, str) or not name:
        raise r.fail("train", f"train = {name!r}: give a train preset name "
                     f"({', '.join(list_trains())}) or the path of a train file (.toml)")
    try:
        return load_train(r.path_or_name(name, "train", "train")).train
    except TrainError as exc:
        raise r.fail("train", str(exc)) from None


def read_vehicles(r: Reader, data: Mapping) -> Train:
    """``[[vehicles]]``: one table per vehicle, front to back."""
    raw_vehicles = data.get("vehicles")
    if not isinstance(raw_vehicles, list) or not raw_vehicles:
        raise ScenarioError(f"{r.source}: [[vehicles]] is missing: give at least one vehicle "
                            "table, or train = NAME (a formation, `fourtrack list --trains`)")
    vehicles = []
    for i, item in enumerate(raw_vehicles):
        where = f"vehicles.{i}"
        if not isinstance(item, Mapping):
            raise r.fail(where, f"must be a table, got {item!r}")
        vt = r.table({"v": item}, "v", VEHICLE_KEYS, label=where)
        position = r.number(vt, where, "position", default=0.0)
        vehicle = build(r, where, lambda vt=vt, where=where, position=position:
                         Vehicle.from_catalog(
                             read_model(r, vt.get("model"), where),
                             r.path_or_name(vt.get("parameters"), where, "parameters"),
                             position, read_overrides(r, vt, where)))
        if "hertz" in vt:
            vehicle = read_hertz(r, vt, where, vehicle)
        vehicles.append(vehicle)
    return build(r, "vehicles", lambda: Train(tuple(vehicles)))


def scenario_from_dict(data: Mapping, source: str = "<dict>", base: Path | None = None,
                       text: str = "") -> Scenario:
    """Validate parsed TOML; relative file names resolve against ``base`` (default: cwd)."""
    r = Reader(source, base or Path.cwd())
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise ScenarioError(f"{source}: unknown tables {unknown}; allowed: {', '.join(sorted(TOP_KEYS))}")

    t = r.table(data, "track", TRACK_KEYS)
    track = build(r, "track", lambda: _track(
        read_model(r, t.get("model"), "track"),
        r.path_or_name(t.get("parameters"), "track", "parameters"),
        read_overrides(r, t, "track")))

    if "train" in data:
        train = read_train(r, data)
    else:
        train = read_vehicles(r, data)

    m = r.table(data, "motion", MOTION_KEYS)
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

    output = read_output(r, data, track)
    _bound_ground_points(r, output.ground_points)
    spectrum, band = read_spectrum(r, data)
    wheels = read_wheel_irregularities(r, data, train)
    if "irregularity" in data or (spectrum is None and not wheels and not output.receptance_hz
                                  and not output.ground_points):
        irregularity = read_irregularity(r, data)
    else:
        # no rail irregularity: the passage of the train over x = 0 frames the output
        irregularity = CosineDip(start=0.0, length=1.0, depth=0.0)
    if wheels and isinstance(irregularity, Harmonic):
        raise r.fail("wheel_irregularities", "combine wheel irregularities with a cosine_dip "
                     "or sampled rail irregularity (or none), not with a harmonic one")
    if isinstance(irregularity, Harmonic) and output.f_max is not None:
        raise r.fail("output", "f_max does not apply to a harmonic irregularity (a steady "
                               "state at one frequency)")
    if isinstance(track, SleeperTrack):
        _check_on_sleepers(r, data, irregularity, output, spectrum, wheels)
    soil, width = read_soil(r, data, track, output)
    contact = read_contact(r, data, irregularity, "irregularity" in data, spectrum, soil,
                           output)
    if isinstance(track, SleeperTrack) and contact is None:
        rigid = [v.module.NAME for v in train.vehicles
                 if not all(getattr(v.module, "CONTACT_SPRINGS", ()) or (False,))]
        if rigid:
            raise r.fail("contact", f"vehicles {sorted(set(rigid))} have no contact springs: "
                         "on a rail on sleepers give [contact] model = \"hertz\" (their springs "
                         "from Hertz's law) or vehicles declared with contact springs")
    return Scenario(track=track, train=train, speeds=tuple(speeds), irregularity=irregularity,
                    output=output, source=source, text=text, scalar_speed="speed" in m,
                    spectrum=spectrum, spectrum_band=band, wheel_irregularities=wheels,
                    passage="irregularity" in data or bool(wheels), soil=soil,
                    contact_width=width, contact=contact)


def _track(model, parameters, overrides) -> Track | SleeperTrack:
    """A continuous track, or a rail on sleepers when the model is periodic."""
    module = load_track(model)
    cls = SleeperTrack if getattr(module, "PERIODIC", False) else Track
    return cls.from_catalog(module, parameters, overrides)


def _check_on_sleepers(r: Reader, data: Mapping, irregularity, output: Output, spectrum,
                       wheels) -> None:
    """What a study on a rail on sleepers computes: the contact, the wheels, the rail under
    them and at fixed points, in time over a dip or a sampled profile, and the bay-averaged
    PSDs over a [spectrum]; everything else is refused by name."""
    w = "track"
    if "irregularity" not in data and spectrum is None:
        raise r.fail("irregularity", "a rail on sleepers needs a cosine_dip or sampled "
                     "irregularity or a [spectrum] (on a smooth rail: `fourtrack "
                     "sleeper-passing`)")
    if isinstance(irregularity, Harmonic):
        raise r.fail("irregularity", "a harmonic irregularity on the sleepers is a steady "
                     "state: `fourtrack sleeper-passing ... --wavelength L --amplitude A`")
    for what, bad in (("[[wheel_irregularities]]", bool(wheels)),
                      ("[soil]", "soil" in data),
                      ("[output] snapshots", bool(output.snapshot_times)),
                      ("[output] receptance (use `fourtrack receptance rail_on_sleepers`)",
                       bool(output.receptance_hz))):
        if bad:
            raise r.fail(w, f"a rail on sleepers does not take {what} yet: its passage gives "
                            "the contact forces, the wheels, the rail under them and at fixed "
                            "points, and a [spectrum] their PSDs")


@dataclass(frozen=True)
class HertzContact:
    """``[contact] model = "hertz"``: ``C_H`` (N/m^1.5) of every wheel, the time step (s,
    None: the default), where ``C_H`` came from (for the output)."""

    coefficient: float
    time_step: float | None
    source: str
    rail: bool            # a rail irregularity is given (else only wheels carry them)


_CONTACT = {"model", "coefficient", "wheel_radius", "rail_radius", "E", "nu", "time_step"}


def read_contact(r: Reader, data: Mapping, irregularity, rail: bool, spectrum, soil,
                 output: Output) -> HertzContact | None:
    """``[contact]``: None for the linear model (the default), else Hertz's law."""
    c = r.table(data, "contact", _CONTACT, required=False)
    model = c.get("model", "linear")
    if model not in ("linear", "hertz"):
        raise r.fail("contact", f"model = {model!r} is not allowed; allowed: 'linear' (permanent "
                                "contact), 'hertz' (Hertz's law, loss of contact allowed)")
    if model == "linear":
        extra = sorted(set(c) - {"model"})
        if extra:
            raise r.fail("contact", f"{', '.join(extra)} apply to model = \"hertz\" only")
        return None
    for what, bad in (("a [spectrum] (a stationary random response, a linear result)",
                       spectrum is not None),
                      ("a [soil] (the ground's passages are linear)", soil is not None),
                      ("a harmonic irregularity (a steady state; the nonlinear passage starts "
                       "from rest: use a cosine_dip or sampled profile)",
                       isinstance(irregularity, Harmonic)),
                      ("[output] receptance (a property of the linear track; use `fourtrack "
                       "receptance`)", bool(output.receptance_hz)),
                      ("[output] snapshots (not computed for nonlinear passages)",
                       bool(output.snapshot_times))):
        if bad:
            raise r.fail("contact", f"model = \"hertz\" does not combine with {what}")
    if "coefficient" in c:
        if set(c) & {"wheel_radius", "rail_radius", "E", "nu"}:
            raise r.fail("contact", "give either coefficient or the radii (wheel_radius, "
                                    "rail_radius, E, nu), not both")
        C = r.number(c, "contact", "coefficient", positive=True)
        source = f"coefficient = {C:.6g} N/m^1.5 (given)"
    else:
        R_w = r.number(c, "contact", "wheel_radius", default=0.46, positive=True)
        R_r = r.number(c, "contact", "rail_radius", default=0.30, positive=True)
        E = r.number(c, "contact", "E", default=2.1e11, positive=True)
        nu = r.number(c, "contact", "nu", default=0.3, nonnegative=True)
        if not nu < 0.5:
            raise r.fail("contact", f"nu = {nu!r} must be in [0, 0.5)")
        C = hertz_coefficient(R_w, R_r, E, nu)
        source = (f"C_H = {C:.6g} N/m^1.5 from wheel radius {R_w:g} m, rail head radius "
                  f"{R_r:g} m, E = {E:g} Pa, nu = {nu:g}")
    dt = r.number(c, "contact", "time_step", auto=False, positive=True) if "time_step" in c \
        else None
    if dt is not None and not (1e-7 <= dt <= 1e-3):
        raise r.fail("contact", f"time_step = {dt!r} s must be in [1e-7, 1e-3] s")
    return HertzContact(coefficient=C, time_step=dt, source=source, rail=rail)


#: ground points: how many, how far from the track (|y|) and along it (|x|, the span)
MAX_GROUND_POINTS, MAX_GROUND_Y, MAX_GROUND_X, MAX_GROUND_SPAN = 100, 500.0, 1e4, 2000.0


def _bound_ground_points(r: Reader, gp: list) -> None:
    """Bounds before the work (the passage window grows with the points' span and
    distance): a few points near the track, not a map of the region."""
    if len(gp) > MAX_GROUND_POINTS:
        raise r.fail("output", f"ground_points: {len(gp)} points; at most {MAX_GROUND_POINTS}")
    for x, y in gp:
        if abs(y) > MAX_GROUND_Y or abs(x) > MAX_GROUND_X:
            raise r.fail("output", f"ground_points: [{x:g}, {y:g}] m is too far: |y| at most "
                                   f"{MAX_GROUND_Y:g} m from the track, |x| at most "
                                   f"{MAX_GROUND_X:g} m")
    if gp and max(p[0] for p in gp) - min(p[0] for p in gp) > MAX_GROUND_SPAN:
        raise r.fail("output", f"ground_points span more than {MAX_GROUND_SPAN:g} m along the "
                               "track: run the groups of points as separate scenarios")
