"""The ground's vibration beside the track as a train passes.

The study of ``fourtrack ground-vibration SCENARIO``: a scenario with ``[soil]`` and ``[output]
ground_points``; at every speed and point the surface's vertical displacement and velocity
while the train passes, the velocity's one-third-octave levels (dB re 1e-9 m/s) and its
``KB_Fmax`` (DIN 4150-2); JSON and figures.  The static wheel loads moving along give the
quasi-static part (``runtime/ground/track_on_ground.py``); with an ``[irregularity]`` (a dip or a
sampled profile) the passage's dynamic contact forces are computed on the soil
(``runtime/ground/passage.py``) and their vibration added (``runtime/ground/dynamic.py``,
frequencies to 120 Hz, points at least 1 m beyond the contact strip).  Levels:
``runtime/ground/levels.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fourtrack.runtime.excitation.irregularity import Harmonic
from fourtrack.runtime.ground import dynamic as ground_dynamic
from fourtrack.runtime.ground import levels as levels
from fourtrack.runtime.ground import moving_green, static_loads
from fourtrack.runtime.ground import passage as ground_passage
from fourtrack.runtime.ground import track_on_ground as tog
from fourtrack.study.datasets import CONVENTIONS
from fourtrack.study.scenario import Scenario

#: Samples per metre the train travels, and the least sampling rate (Hz): levels to 80 Hz.
SAMPLES_PER_M, MIN_RATE = 10.0, 400.0
#: Measured on the 2-core reference machine: seconds per ground point and time sample of
#: the histories (2.4 to 2.8 ms, with or without a passage), and per speed for a passage on
#: the soil (its grid, table and contact solve, about 30 s).
SECONDS_PER_POINT_SAMPLE, SECONDS_PER_PASSAGE = 2.6e-3, 30.0


@dataclass(frozen=True)
class GroundVibration:
    """One speed's histories and levels at every ground point (SI units)."""

    speed: float
    histories: static_loads.GroundHistories     # the whole: static loads and dynamic forces
    band_centre_hz: np.ndarray
    velocity_level_db: np.ndarray      # (points, bands) dB re 1e-9 m/s
    kb_f_max: np.ndarray               # (points,) m/s
    dynamic: static_loads.GroundHistories | None = None    # the dynamic forces' part (irregularity)
    max_contact_force: np.ndarray | None = None   # (wheels,) N, static + dynamic


def window(scenario: Scenario, v: float) -> np.ndarray:
    """Times (s) from when the leading wheel is a margin before the nearest ground point (or
    the irregularity) to when the last is a margin past the farthest (or the irregularity's
    end); margin ``max(60 m, 4 |y|)`` (the field of a load falls off about as one over the
    distance)."""
    pts = np.array(scenario.output.ground_points)
    margin = max(60.0, 4.0 * float(np.max(np.abs(pts[:, 1]))))
    last = float(np.max(scenario.train.wheel_positions))
    x_a, x_b = pts[:, 0].min(), pts[:, 0].max()
    if scenario.passage:
        x_a, x_b = min(x_a, scenario.irregularity.extent[0]), max(
            x_b, scenario.irregularity.extent[1])
    t0 = (x_a - margin) / v
    t1 = (x_b + last + margin) / v
    dt = min(1.0 / (SAMPLES_PER_M * v), 1.0 / MIN_RATE)
    return t0 + dt * np.arange(int(np.ceil((t1 - t0) / dt)) + 1)


def _check(scenario: Scenario) -> None:
    if scenario.soil is None or not scenario.output.ground_points:
        raise tog.GroundError(f"{scenario.source}: ground-vibration needs [soil] and [output] "
                              "ground_points = [[x, y], ...]")
    for v in scenario.speeds:
        if not v > 0:
            raise tog.GroundError(f"{scenario.source}: speed {v!r} m/s must be > 0")
    for what, given in (("[spectrum] (a stationary random response)", scenario.spectrum),
                        ("[output] receptance", scenario.output.receptance_hz),
                        ("[contact] model = \"hertz\"", scenario.contact),
                        ("[output] points or snapshots (the rail: use `fourtrack run`)",
                         scenario.output.points or scenario.output.snapshot_times)):
        if given:
            raise tog.GroundError(f"{scenario.source}: ground-vibration does not compute "
                                  f"{what}; remove it, or use `fourtrack run`")
    if not scenario.passage:
        return
    if scenario.wheel_irregularities:
        raise tog.GroundError(
            f"{scenario.source}: ground-vibration runs passages over a rail irregularity; "
            "wheel irregularities are not computed on a soil")
    if isinstance(scenario.irregularity, Harmonic):
        raise tog.GroundError(
            f"{scenario.source}: a harmonic rail profile never ends, so its passage has no "
            "ground vibration history here; give a cosine dip or a sampled profile")


def estimate_time(scenario: Scenario) -> float:
    """The study's estimated time (s), refused over ``FOURTRACK_MAX_MINUTES`` and said when
    over two minutes (:func:`~fourtrack.runtime.resources.check_time`)."""
    from fourtrack.runtime import resources

    n_points = len(scenario.output.ground_points)
    samples = [window(scenario, v).size for v in scenario.speeds]
    seconds = (SECONDS_PER_POINT_SAMPLE * n_points * sum(samples)
               + SECONDS_PER_PASSAGE * len(samples) * scenario.passage)
    resources.check_time(
        f"{scenario.source}: the ground vibration", seconds,
        {"ground points": str(n_points),
         "time samples": f"{max(samples)} per speed (the window grows with the points' span "
                         "along the track and four times their distance from it)",
         "speeds": str(len(samples))},
        "Use fewer ground points, nearer the track and to each other, or fewer speeds.")
    return seconds


def study(scenario: Scenario) -> list[GroundVibration]:
    """The ground vibration of the scenario at each of its speeds: the static loads', and
    with an irregularity its passage's dynamic forces' added.  Every passage's grid is
    chosen and its memory checked before anything runs."""
    _check(scenario)
    estimate_time(scenario)
    tg = tog.TrackOnGround(scenario.track, scenario.soil, scenario.contact_width)
    o, train = scenario.output, scenario.train
    loads = train.static_wheel_loads(o.gravity)
    grids = {}
    if scenario.passage:
        for v in scenario.speeds:
            grids[v] = ground_passage.passage_grid(train, v, scenario.irregularity,
                                                   o.tolerance, o.f_max)
            ground_passage.check_passage(
                tg, train, grids[v], f"{scenario.source}: the passage at v = {v:g} m/s")
            ground_dynamic.check_points(tg, v, grids[v], o.ground_points,
                                        where=f"{scenario.source}: ")
    table = moving_green.stiffness_table(tg) if scenario.passage else None
    out = []
    for v in scenario.speeds:       # one speed grid each (a few speeds)
        t = window(scenario, v)
        h = static_loads.ground_histories(tg, v, loads, train.wheel_positions, o.ground_points, t)
        dynamic = peak = None
        if scenario.passage:
            sim = ground_passage.simulate(tg, train, v, scenario.irregularity, o.tolerance,
                                          o.gravity, grids[v], table)
            dynamic = ground_dynamic.force_histories(
                tg, v, train.wheel_positions, ground_passage.force_spectrum(sim), sim.grid,
                o.ground_points, t, table)
            h = static_loads.GroundHistories(t, h.points, h.displacement + dynamic.displacement,
                                    h.velocity + dynamic.velocity)
            peak = sim.total_contact_force.max(axis=0)
        dt = float(t[1] - t[0])
        centres, L = levels.third_octave_levels(h.velocity, dt)
        out.append(GroundVibration(float(v), h, centres, L,
                                   levels.kb_f(h.velocity, dt).max(axis=-1), dynamic, peak))
    return out


def study_json(scenario: Scenario, results: list[GroundVibration]) -> dict:
    """``speeds_m_s``, ``ground_points_m``, per speed and point the histories
    (``time_s``, ``displacement_m``, ``velocity_m_s``), ``band_centre_hz``,
    ``velocity_level_db`` (re 1e-9 m/s; null for an empty band), ``kb_f_max_m_s``,
    ``peak_velocity_m_s``, ``peak_displacement_m``; with an irregularity also the dynamic
    forces' part (``dynamic_displacement_m``, ``dynamic_velocity_m_s``, included in the
    totals) and ``max_contact_force_n`` per wheel."""
    def nulled(a):
        a = np.asarray(a, float)
        return np.where(np.isfinite(a), a, None).tolist()

    return {
        "conventions": CONVENTIONS, "scenario": scenario.source,
        "track": scenario.track.module.NAME, "track_parameters": scenario.track.parameters.label,
        "soil": scenario.soil.name, "contact_width_m": scenario.contact_width,
        "excitation": ("static wheel loads and the dynamic contact forces over the "
                       "irregularity" if scenario.passage else
                       "static wheel loads (quasi-static)"),
        "ground_points_m": [list(p) for p in scenario.output.ground_points],
        "speeds_m_s": [r.speed for r in results],
        "results": [{
            "speed_m_s": r.speed,
            "time_s": r.histories.t.tolist(),
            "displacement_m": r.histories.displacement.tolist(),
            "velocity_m_s": r.histories.velocity.tolist(),
            "band_centre_hz": r.band_centre_hz.tolist(),
            "velocity_level_db": [nulled(row) for row in r.velocity_level_db],
            "kb_f_max_m_s": r.kb_f_max.tolist(),
            "peak_velocity_m_s": np.abs(r.histories.velocity).max(axis=-1).tolist(),
            "peak_displacement_m": np.abs(r.histories.displacement).max(axis=-1).tolist(),
            **({} if r.dynamic is None else {
                "dynamic_displacement_m": r.dynamic.displacement.tolist(),
                "dynamic_velocity_m_s": r.dynamic.velocity.tolist(),
                "max_contact_force_n": r.max_contact_force.tolist()}),
        } for r in results],
    }


def study_figure(r: GroundVibration, path: Path, title: str = "") -> Path:
    """Displacement and velocity histories at every point, and their velocity levels."""
    from fourtrack.plots import plt, save

    fig, (a, b, c) = plt.subplots(3, 1, figsize=(8, 9))
    h = r.histories
    for j, (x, y) in enumerate(h.points):
        label = f"x = {x:g} m, y = {y:g} m"
        a.plot(h.t, h.displacement[j] * 1e3, label=label)
        b.plot(h.t, h.velocity[j] * 1e3, label=label)
        c.semilogx(r.band_centre_hz, r.velocity_level_db[j], "o-", ms=3, label=label)
    a.set(ylabel="displacement (mm, down +)", title=f"{title}  v = {r.speed:g} m/s")
    b.set(xlabel="time (s)", ylabel="velocity (mm/s)")
    c.set(xlabel="one-third-octave band (Hz)", ylabel="L_v (dB re 1e-9 m/s)")
    for ax in (a, b, c):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    return save(fig, path, tight=True)
