"""The critical speed of a track, on its Winkler foundation or on a layered soil.

The study of ``fourtrack critical-speed``: the amplification curve of a moving constant load
and its peaks, the dispersion view (the track's slowest free wave against the soil's
fundamental surface wave), the soil's Rayleigh wave speeds; its JSON and its figure.  The
computations are in ``runtime/track/critical.py`` (Winkler tracks, residues) and
``runtime/ground/track_on_ground.py`` (a track on the ground, quadrature).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fourtrack.runtime.ground import layers
from fourtrack.runtime.ground import track_on_ground as tog
from fourtrack.runtime.ground.soil import SoilProfile
from fourtrack.runtime.track import critical
from fourtrack.study.datasets import CONVENTIONS

#: The fastest speed a critical-speed scan reaches (m/s): trains run below 150 m/s, the
#: fastest soils' waves are below 2000 m/s, and near a beam layer's shear wave speed (some
#: 2000 m/s for concrete) the moving-load problem leaves the beam model's validity.
MAX_SPEED = 2000.0

#: Frequencies (rad/s) of the dispersion view.
DISPERSION_OMEGA = np.geomspace(0.5, 2000.0, 400)


@dataclass(frozen=True)
class CriticalSpeedStudy:
    """Everything ``fourtrack critical-speed`` reports (SI units)."""

    track: object
    soil: SoilProfile | None
    contact_width: float | None
    critical_speeds: np.ndarray           # m/s, amplification peaks, ascending
    scanned_speeds: np.ndarray            # m/s
    amplification: np.ndarray             # at scanned_speeds
    speed_range: tuple[float, float]      # m/s
    dispersion_critical_speed: float | None
    dispersion_critical_frequency: float | None    # rad/s
    undamped_critical_speeds: np.ndarray  # m/s; Winkler tracks only (else empty)
    omega: np.ndarray                     # rad/s, the dispersion view
    track_phase_velocity: np.ndarray      # m/s at omega (NaN: no free wave)
    soil_phase_velocity: np.ndarray       # m/s at omega, NaN without soil


def study(track, soil: SoilProfile | None = None, contact_width: float | None = None,
          speed_range: tuple[float, float] | None = None, n_scan: int = 48
          ) -> CriticalSpeedStudy:
    """The critical-speed study of ``track`` (on ``soil`` under a contact ``contact_width``
    m wide when given; the track's own foundation otherwise).  The amplification is scanned
    over ``speed_range`` (m/s; default 1 m/s to 1.5 x the fastest wave: the soil's P wave,
    or the undamped track's highest critical speed, at most ``MAX_SPEED``) at ``n_scan``
    speeds, its peaks refined to 1e-3."""
    omega = DISPERSION_OMEGA
    c_track = tog.track_dispersion(track, omega)
    if soil is None:
        if getattr(track.module, "FOUNDATION", None) == "impedance":
            raise tog.GroundError(
                f"track {track.module.NAME!r} rests on a run-time foundation (its last support "
                f"{track.module.SUPPORTS[-1]!r} is an impedance): give the soil under it "
                "(--soil SOIL --contact-width W)")
        # a given range bounds the undamped scan too (its time grows with its top speed)
        undamped = track.critical_speeds() if speed_range is None else critical.critical_speeds(
            track.module, track.params, v_max=speed_range[1])
        v_lo, v_hi = speed_range or (1.0, min(1.5 * float(undamped.max()), MAX_SPEED)
                                     if undamped.size else MAX_SPEED)
        peaks, v, a = critical.amplification_peaks(
            lambda s: critical.amplification(track, s), v_lo, v_hi, n_scan)
        return CriticalSpeedStudy(track, None, None, peaks, v, a, (v_lo, v_hi), None, None,
                                  undamped, omega, c_track, np.full(omega.size, np.nan))
    tg = tog.TrackOnGround(track, soil, contact_width)
    v_lo, v_hi = speed_range or (1.0, min(1.5 * tog.largest_wave_speed(tg), MAX_SPEED))
    peaks, v, a = tog.critical_speeds(tg, v_lo, v_hi, n_scan)
    c_soil = layers.fundamental_mode(soil.layers, omega)
    c_disp, w_disp = tog.dispersion_critical_speed(track, soil, omega, (c_track, c_soil))
    return CriticalSpeedStudy(track, soil, float(contact_width), peaks, v, a, (v_lo, v_hi),
                              c_disp, w_disp, np.zeros(0), omega, c_track, c_soil)


def _nulled(values) -> list:
    arr = np.asarray(values, dtype=float)
    return np.where(np.isfinite(arr), arr, None).tolist()


def study_json(s: CriticalSpeedStudy) -> dict:
    """The interface's keys ``critical_speeds_m_s``, ``dispersion_critical_speed_m_s``,
    ``rayleigh_wave_speed_m_s`` (top layer, half-space; null without soil),
    ``track_parameters``, ``soil``, and the curves behind them."""
    soil = None
    if s.soil is not None:
        soil = {"name": s.soil.name, "source": s.soil.source,
                "layers": [{"thickness_m": (None if not np.isfinite(layer.thickness)
                                            else layer.thickness),
                            "youngs_modulus_pa": layer.youngs_modulus,
                            "poisson_ratio": layer.poisson_ratio,
                            "density_kg_m3": layer.density,
                            "damping_ratio": layer.damping_ratio,
                            "shear_wave_speed_m_s": layer.shear_wave_speed,
                            "pressure_wave_speed_m_s": layer.pressure_wave_speed}
                           for layer in s.soil.layers]}
    return {
        "conventions": CONVENTIONS,
        "track": s.track.module.NAME,
        "track_parameters": s.track.parameters.label,
        "soil": soil,
        "contact_width_m": s.contact_width,
        "critical_speeds_m_s": s.critical_speeds.tolist(),
        "dispersion_critical_speed_m_s": s.dispersion_critical_speed,
        "dispersion_critical_frequency_rad_s": s.dispersion_critical_frequency,
        "rayleigh_wave_speed_m_s": (list(s.soil.rayleigh_wave_speeds())
                                    if s.soil is not None else None),
        "undamped_critical_speeds_m_s": s.undamped_critical_speeds.tolist(),
        "speed_range_m_s": list(s.speed_range),
        "scanned_speeds_m_s": s.scanned_speeds.tolist(),
        "amplification": s.amplification.tolist(),
        "dispersion_frequency_rad_s": s.omega.tolist(),
        "track_phase_velocity_m_s": _nulled(s.track_phase_velocity),
        "soil_phase_velocity_m_s": _nulled(s.soil_phase_velocity),
    }


def study_figure(s: CriticalSpeedStudy, path: Path, title: str = "") -> Path:
    """Left: the amplification curve with its peaks; right: the dispersion view (phase
    velocity against frequency), the curves' lowest meeting point marked."""
    from fourtrack.plots import plt, save

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    a.semilogx(s.scanned_speeds, s.amplification, ".-", ms=3, label="scanned")
    for v in s.critical_speeds:
        a.axvline(v, color="C3", ls="--", lw=1)
    if s.critical_speeds.size:
        a.plot([], [], "C3--", lw=1, label="peaks: " + ", ".join(
            f"{v:.4g}" for v in s.critical_speeds) + " m/s")
    a.set(xlabel="speed (m/s)", ylabel="max deflection / quasi-static", title=title)
    a.legend(fontsize=8)
    f = s.omega / (2 * np.pi)
    b.loglog(f, s.track_phase_velocity, "-", label="track alone (slowest free wave)")
    if s.soil is not None:
        b.loglog(f, s.soil_phase_velocity, "-", label="soil: fundamental surface wave")
        if s.dispersion_critical_speed is not None:
            b.plot(s.dispersion_critical_frequency / (2 * np.pi), s.dispersion_critical_speed,
                   "o", color="C3",
                   label=f"meet at {s.dispersion_critical_speed:.4g} m/s")
    b.set(xlabel="frequency (Hz)", ylabel="phase velocity (m/s)",
          ylim=(max(1.0, np.nanmin(s.track_phase_velocity) / 2), None))
    b.legend(fontsize=8)
    for ax in (a, b):
        ax.grid(True, which="both", alpha=0.3)
    return save(fig, path, tight=True)
