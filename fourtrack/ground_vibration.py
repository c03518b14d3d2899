"""The ground's vibration beside the track as a train's static loads pass (quasi-static).

The study of ``fourtrack ground-vibration SCENARIO``: a scenario with ``[soil]`` and ``[output]
ground_points``; at every speed and point the surface's vertical displacement and velocity
while the train passes, the velocity's one-third-octave levels (dB re 1e-9 m/s) and its
``KB_Fmax`` (DIN 4150-2); JSON and figures.  Only the static wheel loads move: the ground
vibration of the dynamic forces an irregularity causes is not built yet (the README says
so; ``fourtrack run`` computes those forces and the track under them), so a scenario with an
``[irregularity]`` is refused here.  Computations: ``runtime/track_on_ground.py``,
``runtime/vibration_levels.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fourtrack.runtime import track_on_ground as tog
from fourtrack.runtime import vibration_levels as levels

from .datasets import CONVENTIONS
from .scenario import Scenario

#: Samples per metre the train travels, and the least sampling rate (Hz): levels to 80 Hz.
SAMPLES_PER_M, MIN_RATE = 10.0, 400.0


@dataclass(frozen=True)
class GroundVibration:
    """One speed's histories and levels at every ground point (SI units)."""

    speed: float
    histories: tog.GroundHistories
    band_centre_hz: np.ndarray
    velocity_level_db: np.ndarray      # (points, bands) dB re 1e-9 m/s
    kb_f_max: np.ndarray               # (points,) m/s


def window(scenario: Scenario, v: float) -> np.ndarray:
    """Times (s) from when the leading wheel is a margin before the nearest ground point to
    when the last is a margin past the farthest; margin ``max(60 m, 4 |y|)`` (the field of a
    load falls off about as one over the distance)."""
    pts = np.array(scenario.output.ground_points)
    margin = max(60.0, 4.0 * float(np.max(np.abs(pts[:, 1]))))
    last = float(np.max(scenario.train.wheel_positions))
    t0 = (pts[:, 0].min() - margin) / v
    t1 = (pts[:, 0].max() + last + margin) / v
    dt = min(1.0 / (SAMPLES_PER_M * v), 1.0 / MIN_RATE)
    return t0 + dt * np.arange(int(np.ceil((t1 - t0) / dt)) + 1)


def study(scenario: Scenario) -> list[GroundVibration]:
    """The quasi-static ground vibration of the scenario at each of its speeds."""
    if scenario.soil is None or not scenario.output.ground_points:
        raise tog.GroundError(f"{scenario.source}: ground-vibration needs [soil] and [output] "
                              "ground_points = [[x, y], ...]")
    if scenario.passage:
        raise tog.GroundError(
            f"{scenario.source}: ground-vibration moves the train's static loads only; the "
            "ground vibration of the dynamic forces over an irregularity is not built yet. "
            "Remove [irregularity] (and wheel irregularities) here; `fourtrack run` computes "
            "the passage's contact forces and the track on the soil")
    tg = tog.TrackOnGround(scenario.track, scenario.soil, scenario.contact_width)
    loads = scenario.train.static_wheel_loads(scenario.output.gravity)
    out = []
    for v in scenario.speeds:       # one speed grid each (a few speeds)
        if not v > 0:
            raise tog.GroundError(f"{scenario.source}: speed {v!r} m/s must be > 0")
        t = window(scenario, v)
        h = tog.ground_histories(tg, v, loads, scenario.train.wheel_positions,
                                 scenario.output.ground_points, t)
        dt = float(t[1] - t[0])
        centres, L = levels.third_octave_levels(h.velocity, dt)
        out.append(GroundVibration(float(v), h, centres, L,
                                   levels.kb_f(h.velocity, dt).max(axis=-1)))
    return out


def study_json(scenario: Scenario, results: list[GroundVibration]) -> dict:
    """``speeds_m_s``, ``ground_points_m``, per speed and point the histories
    (``time_s``, ``displacement_m``, ``velocity_m_s``), ``band_centre_hz``,
    ``velocity_level_db`` (re 1e-9 m/s; null for an empty band), ``kb_f_max_m_s``,
    ``peak_velocity_m_s``, ``peak_displacement_m``."""
    def nulled(a):
        a = np.asarray(a, float)
        return np.where(np.isfinite(a), a, None).tolist()

    return {
        "conventions": CONVENTIONS, "scenario": scenario.source,
        "track": scenario.track.module.NAME, "track_parameters": scenario.track.parameters.label,
        "soil": scenario.soil.name, "contact_width_m": scenario.contact_width,
        "excitation": "static wheel loads (quasi-static)",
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
        } for r in results],
    }


def study_figure(r: GroundVibration, path: Path, title: str = "") -> Path:
    """Displacement and velocity histories at every point, and their velocity levels."""
    from .plots import plt, save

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
