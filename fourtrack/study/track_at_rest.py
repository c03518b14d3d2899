"""The track at rest as a test site sees it: decay rate, dispersion curves, fitted parameters.

The JSON forms of ``fourtrack decay``, ``fourtrack dispersion`` and ``fourtrack fit`` and
their figures; the computations are in ``runtime/track/decay.py``, ``runtime/track/dispersion.py`` and
``runtime/inverse/fitting.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fourtrack.runtime.inverse.fitting import FitResult
from fourtrack.runtime.track.decay import DecayRate
from fourtrack.runtime.track.dispersion import Dispersion
from fourtrack.study.datasets import CONVENTIONS


def _nulled(values) -> list:
    arr = np.asarray(values, dtype=float)
    return np.where(np.isnan(arr), None, arr).tolist()


@dataclass(frozen=True)
class DecayLimits:
    """Lower limits of the decay rate per one-third-octave band (dB/m), from a user's file:
    ``band_centre_hz``, ``limit_db_per_m`` and the ``source`` its ``# source:`` line names."""

    band_centre_hz: np.ndarray
    limit_db_per_m: np.ndarray
    source: str
    path: str

    def at(self, bands_hz) -> np.ndarray:
        """The limit of each band in ``bands_hz`` (NaN where the file gives none), matched by
        band number, not by the exact number written."""
        own = dict(zip(_band_numbers(self.band_centre_hz).tolist(), self.limit_db_per_m,
                       strict=True))
        return np.array([own.get(n, np.nan) for n in _band_numbers(bands_hz).tolist()])


LIMITS_HEADER = ("band_centre_hz", "limit_db_per_m")


def _band_numbers(f) -> np.ndarray:
    return np.round(10 * np.log10(np.asarray(f, dtype=float) / 1000.0)).astype(int)


def read_decay_limits(path: str | Path) -> DecayLimits:
    """The decay-rate limits of a CSV file: header ``band_centre_hz,limit_db_per_m``, one
    row per one-third-octave band, and a comment line ``# source: ...`` saying where the
    numbers come from (for ISO 3095, the user's copy of the standard: its table is not
    shipped).  Refused, naming the file: a missing source, bands off the one-third-octave
    grid or given twice, limits that are not positive finite dB/m."""
    from fourtrack.runtime.checks import InputValueError
    from fourtrack.runtime.track.decay import read_band_table

    f, limit, comments = read_band_table(path, "decay-rate limits file", LIMITS_HEADER,
                                         "limits")
    sources = [c.split(":", 1)[1].strip() for c in comments
               if c.lower().startswith("source:")]
    if not sources or not sources[0]:
        raise InputValueError(f"{path}: no '# source: ...' line: say where the limits come from "
                              "(e.g. '# source: ISO 3095:2013, Table ..., my copy')")
    return DecayLimits(f, limit, sources[0], str(path))


def decay_json(d: DecayRate, track, bay: float, limits: DecayLimits | None = None) -> dict:
    """Keys ``band_centre_hz``, ``decay_rate_db_per_m`` (``null`` where the validity rule
    fails), ``exact_decay_db_per_m``, ``far_level_db``, ``iso3095_limit_db_per_m`` and
    ``passes`` (``null`` without ``limits`` and in the bands they do not give, or where the
    rate is not valid), ``limits_source`` and ``limits_file``, positions."""
    if limits is None:
        limit = np.full(d.band_centre_hz.size, np.nan)
    else:
        limit = limits.at(d.band_centre_hz)
    rate = d.decay_rate_db_per_m
    known = np.isfinite(limit) & np.isfinite(rate)
    return {
        "conventions": CONVENTIONS, "track": track.module.NAME,
        "track_parameters": track.parameters.label, "bay_m": bay,
        "positions_m": d.positions_m.tolist(),
        "band_centre_hz": d.band_centre_hz.tolist(),
        "decay_rate_db_per_m": _nulled(d.decay_rate_db_per_m),
        "exact_decay_db_per_m": d.exact_decay_db_per_m.tolist(),
        "far_level_db": d.far_level_db.tolist(),
        "minimum_db_per_m": d.minimum_db_per_m,
        "iso3095_limit_db_per_m": _nulled(limit),
        "passes": [bool(r >= lim) if k else None for r, lim, k in zip(rate, limit, known,
                                                                         strict=True)],
        "limits_source": limits.source if limits else None,
        "limits_file": limits.path if limits else None,
    }


def dispersion_json(d: Dispersion, track, undamped: bool) -> dict:
    """``frequency_hz`` and ``wavenumber_real_rad_per_m`` / ``wavenumber_imag_rad_per_m``
    indexed ``[frequency][branch]`` (each ``+-k`` pair once as ``|Re k| + i |Im k|``, sorted by
    the real part), and ``decay_db_per_m`` ``[frequency][branch]``."""
    return {
        "conventions": CONVENTIONS, "track": track.module.NAME,
        "track_parameters": track.parameters.label, "undamped": undamped,
        "frequency_hz": (d.Omega / (2 * np.pi)).tolist(),
        "wavenumber_real_rad_per_m": d.wavenumbers.real.tolist(),
        "wavenumber_imag_rad_per_m": d.wavenumbers.imag.tolist(),
        "decay_db_per_m": d.decay_db_per_m.tolist(),
    }


def fit_json(fit: FitResult, track) -> dict:
    """``parameters`` (the free ones at the optimum), ``standard_errors``, ``cost``,
    ``n_evaluations``, ``n_jacobians``, ``converged``, ``message``."""
    return {
        "track": track.module.NAME, "track_parameters": track.parameters.label,
        "parameters": fit.parameters, "standard_errors": fit.standard_errors,
        "cost": fit.cost, "n_evaluations": fit.n_evaluations, "n_jacobians": fit.n_jacobians,
        "converged": fit.converged, "message": fit.message,
    }


def decay_figure(d: DecayRate, path: Path, title: str = "",
                 limits: DecayLimits | None = None) -> Path:
    from fourtrack.plots import plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.semilogy(d.band_centre_hz, d.exact_decay_db_per_m, "-", color="0.5",
                label="least-decaying wave, 8.686 |Im k|")
    ax.semilogy(d.band_centre_hz, d.decay_rate_db_per_m, "o-", label="EN 15461 sum")
    ax.axhline(d.minimum_db_per_m, color="C3", ls=":", label="least the positions can show")
    if limits is not None:
        limit = limits.at(d.band_centre_hz)
        source = limits.source if len(limits.source) <= 50 else limits.source[:47] + "..."
        ax.semilogy(d.band_centre_hz, limit, "k--", drawstyle="steps-mid",
                    label=f"lower limit ({source})")
        fails = np.isfinite(limit) & (d.decay_rate_db_per_m < limit)
        if fails.any():
            ax.semilogy(d.band_centre_hz[fails], d.decay_rate_db_per_m[fails], "x", color="C3",
                        ms=9, mew=2, label="below the limit")
    ax.set_xscale("log")
    return _decay_axes(fig, ax, path, title)


def dispersion_figure(d: Dispersion, path: Path, speed: float | None = None,
                      title: str = "") -> Path:
    """Every branch's real wavenumber against frequency (colour: its decay), and the line
    ``omega = v k`` of a load moving at ``speed``: a tangency is a critical speed."""
    from fourtrack.plots import plt, save

    f = d.Omega / (2 * np.pi)
    fig, ax = plt.subplots(figsize=(7, 4.6))
    k = d.wavenumbers
    for b in range(k.shape[1]):
        prop = k[:, b].real > k[:, b].imag       # oscillates more than it decays
        sc = ax.scatter(k[prop, b].real, f[prop], c=d.decay_db_per_m[prop, b], s=4,
                        cmap="viridis_r", vmin=0, vmax=np.nanpercentile(d.decay_db_per_m, 90))
    if speed:
        kk = np.linspace(0, np.nanmax(k.real), 50)
        ax.plot(kk, speed * kk / (2 * np.pi), "C3-", label=f"moving load, v = {speed:g} m/s")
        ax.legend(fontsize=8)
    fig.colorbar(sc, ax=ax, label="decay (dB/m)")
    ax.set(xlabel="Re k (rad/m)", ylabel="frequency (Hz)", title=title, ylim=(0, f.max()))
    ax.grid(True, alpha=0.3)
    return save(fig, path, tight=True)


def fit_figure(fit: FitResult, path: Path, title: str = "") -> Path:
    from fourtrack.plots import plt, save

    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    f = fit.frequency_hz
    a.loglog(f, np.abs(fit.measured), ".", ms=3, label="measured")
    a.loglog(f, np.abs(fit.fitted), "-", label="fitted")
    a.set(ylabel="|receptance| (m/N)", title=title)
    a.legend(fontsize=8)
    b.semilogx(f, np.degrees(np.angle(fit.measured)), ".", ms=3)
    b.semilogx(f, np.degrees(np.angle(fit.fitted)), "-")
    b.set(xlabel="frequency (Hz)", ylabel="phase (deg)")
    for ax in (a, b):
        ax.grid(True, which="both", alpha=0.3)
    return save(fig, path, tight=True)


def fit_decay_figure(fit: FitResult, path: Path, title: str = "") -> Path:
    """Measured and fitted decay rates per band."""
    from fourtrack.plots import plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.loglog(fit.frequency_hz, fit.measured.real, "o", label="measured")
    ax.loglog(fit.frequency_hz, fit.fitted.real, "-", label="fitted (EN 15461 sum)")
    return _decay_axes(fig, ax, path, title)


def _decay_axes(fig, ax, path: Path, title: str) -> Path:
    """Labels, grid and legend of a decay-rate figure; written to ``path``."""
    from fourtrack.plots import save

    ax.set(xlabel="one-third-octave band (Hz)", ylabel="decay rate (dB/m)", title=title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path, tight=True)
