"""Fitting track parameters to a measured point receptance (a hammer test at rest).

The residual at each frequency is the complex logarithm of model over measurement,
``log(alpha_model / alpha_measured)``: its real part is the level difference in nepers
(1 Np = 8.686 dB), its imaginary part the phase difference in radians, wrapped to
``(-pi, pi]``; both enter the least squares with equal weight (so 0.5 dB weighs as much as
3.3 degrees, about the ratio of a good hammer test's level and phase scatter).  Positive
parameters are fitted as logarithms (they stay positive, and a factor of two is one step
whatever the parameter's size); the Jacobian is exact, from the receptance's parameter
derivatives (:mod:`~fourtrack.runtime.track.sensitivities`).  ``scipy.optimize.least_squares``
(trust region reflective) does the rest; the standard errors come from the Jacobian at the
optimum, ``cov = s^2 (J^T J)^-1`` with ``s^2`` the residual variance (a linearisation: valid
when the residuals are small and independent).

Measured receptance files are CSV text (never executed) with a one-line header, either
``frequency_hz,receptance_real,receptance_imag`` (m/N, the ``alpha / (2 pi)`` of
``fourtrack receptance`` at v = 0) or ``frequency_hz,magnitude_m_per_N,phase_deg``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.inputs import MAX_CSV_BYTES, InputFileError, read_text
from fourtrack.runtime.track.decay import check_band_centres, read_band_table
from fourtrack.runtime.track.sensitivities import receptance_gradient
from fourtrack.runtime.track.track import Track

HEADERS = {
    ("frequency_hz", "receptance_real", "receptance_imag"): "complex",
    ("frequency_hz", "magnitude_m_per_N", "phase_deg"): "polar",
}


class MeasurementError(ValueError):
    """A measured receptance file or array is not usable; the message says why."""


def read_receptance_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(frequency_hz, receptance)`` (Hz, complex m/N) from a measured receptance file."""
    path = Path(path)
    try:
        lines = read_text(path, "measured receptance", MAX_CSV_BYTES).splitlines()
    except InputFileError as exc:
        raise MeasurementError(str(exc)) from None
    if not lines:
        raise MeasurementError(f"{path}: empty file")
    header = tuple(h.strip() for h in lines[0].split(","))
    if header not in HEADERS:
        allowed = " or ".join(",".join(h) for h in HEADERS)
        raise MeasurementError(f"{path}: header {lines[0]!r}: expected {allowed} (units in "
                               "the names: Hz, m/N, degrees)")
    rows = []
    for n, line in enumerate(lines[1:], 2):
        if not line.strip():
            continue
        try:
            row = [float(x) for x in line.split(",")]
        except ValueError:
            raise MeasurementError(f"{path}:{n}: {line!r} is not three numbers") from None
        if len(row) != 3:
            raise MeasurementError(f"{path}:{n}: {line!r} has {len(row)} columns, not 3")
        rows.append(row)
    if len(rows) < 2:
        raise MeasurementError(f"{path}: fewer than two frequencies")
    data = np.array(rows)
    if HEADERS[header] == "polar":
        if np.any(data[:, 1] <= 0):
            raise MeasurementError(f"{path}: magnitude_m_per_N must be > 0")
        value = data[:, 1] * np.exp(1j * np.deg2rad(data[:, 2]))
    else:
        value = data[:, 1] + 1j * data[:, 2]
    return check_measurement(data[:, 0], value, str(path))


def check_measurement(f_hz, value, where: str = "measurement") -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(f_hz, dtype=float)
    value = np.asarray(value, dtype=complex)
    if f.ndim != 1 or f.shape != value.shape or f.size < 2:
        raise MeasurementError(f"{where}: frequencies and receptances must be 1-D, of equal "
                               "length (at least two)")
    bad = ~(np.isfinite(f) & np.isfinite(value))
    if bad.any():
        raise MeasurementError(f"{where}: not finite (NaN or inf) at frequency rows "
                               f"{np.flatnonzero(bad)[:5].tolist()}")
    if np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise MeasurementError(f"{where}: frequencies must be > 0 Hz and strictly increasing")
    if np.any(value == 0):
        raise MeasurementError(f"{where}: a receptance of zero cannot be fitted in level")
    return f, value


@dataclass(frozen=True)
class FitResult:
    parameters: dict[str, float]          # the free parameters at the optimum (SI)
    standard_errors: dict[str, float]     # linearised, SI
    cost: float                           # half the sum of squared residuals
    n_evaluations: int                    # receptance evaluations
    n_jacobians: int                      # Jacobian evaluations (0: finite differences)
    converged: bool
    message: str
    frequency_hz: np.ndarray
    measured: np.ndarray
    fitted: np.ndarray                    # the model's receptance at the optimum (m/N)


def _least_squares(track: Track, free: Sequence[str], residual, jacobian_per_unit,
                   jacobian: str):
    """The driver both fits share: ``residual(t)`` of a track ``t``, its exact derivatives
    ``jacobian_per_unit(t)`` (n_free, n_residuals) per SI unit of each free parameter;
    positive parameters fitted as logarithms, the others scaled by their start.  Returns
    the optimum track, its parameter values and standard errors, the solution and counts."""
    from scipy.optimize import least_squares  # here: scipy.optimize costs import time

    table = track.module.PARAMETERS
    free = list(free)
    if not free or len(set(free)) != len(free) or any(n not in table for n in free):
        raise checks.InputValueError(
            f"fit: free parameters {free!r}: give distinct names of {track.module.NAME}'s "
            f"parameters ({', '.join(table)})")
    if jacobian not in ("exact", "2-point"):
        raise checks.InputValueError(f"fit: jacobian = {jacobian!r}: 'exact' or '2-point'")
    logged = np.array([table[n][2] != "any" for n in free])
    start = np.array([track.params[n] for n in free], dtype=float)
    if np.any(start[logged] <= 0):
        raise checks.InputValueError("fit: a positive parameter starts at 0; give it a start "
                                     "value > 0 (an override)")
    scale = np.where(logged, 1.0, np.where(start != 0, np.abs(start), 1.0))
    count = {"f": 0, "j": 0}

    def values(x):
        p = np.where(logged, start * np.exp(x), x * scale)
        return Track(track.module, track.parameters.with_overrides(
            dict(zip(free, p.tolist(), strict=True)))), p

    def fun(x):
        count["f"] += 1
        return residual(values(x)[0])

    def jac(x):
        count["j"] += 1
        t, p = values(x)
        return (jacobian_per_unit(t) * np.where(logged, p, scale)[:, None]).T

    sol = least_squares(fun, np.where(logged, 0.0, start / scale),
                        jac=jac if jacobian == "exact" else "2-point",
                        method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    t, p = values(sol.x)
    J = sol.jac
    s2 = 2 * sol.cost / max(sol.fun.size - len(free), 1)
    try:
        err_x = np.sqrt(np.clip(np.diag(s2 * np.linalg.inv(J.T @ J)), 0, None))
    except np.linalg.LinAlgError:
        err_x = np.full(len(free), np.nan)
    err = np.where(logged, p * err_x, scale * err_x)
    return t, dict(zip(free, p.tolist(), strict=True)), \
        dict(zip(free, err.tolist(), strict=True)), sol, count


def fit_receptance(track: Track, f_hz, measured, free: Sequence[str],
                   jacobian: str = "exact") -> FitResult:
    """Fit the parameters ``free`` of ``track`` (starting from its values) to ``measured``
    (complex m/N at ``f_hz``, the track at rest).  ``jacobian="2-point"`` uses finite
    differences instead of the exact derivatives (for comparison)."""
    f, meas = check_measurement(f_hz, measured)
    Omega = 2 * np.pi * f

    def residual(t):
        r = np.log(t.receptance(Omega, 0.0) / meas)
        return np.concatenate([r.real, np.angle(np.exp(1j * r.imag))])

    def per_unit(t):
        g = receptance_gradient(t, Omega, 0.0, tuple(free))
        dlog = g.gradient / g.values                   # d log(alpha) / dp, (n_free, n)
        return np.concatenate([dlog.real, dlog.imag], axis=1)

    t, values, errors, sol, count = _least_squares(track, free, residual, per_unit, jacobian)
    return FitResult(parameters=values, standard_errors=errors, cost=float(sol.cost),
                     n_evaluations=count["f"], n_jacobians=count["j"],
                     converged=bool(sol.success), message=str(sol.message), frequency_hz=f,
                     measured=meas, fitted=t.receptance(Omega, 0.0))


DECAY_HEADER = ("band_centre_hz", "decay_rate_db_per_m")


def read_decay_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(band_centre_hz, decay_rate_db_per_m)`` from a measured decay-rate file: CSV with the
    header ``band_centre_hz,decay_rate_db_per_m`` (one-third-octave centres, dB/m > 0;
    :func:`~fourtrack.runtime.track.decay.read_band_table`)."""
    f, rate, _ = read_band_table(path, "measured decay-rate file", DECAY_HEADER,
                                 "decay rates", MeasurementError, min_rows=2)
    return f, rate


def fit_decay(track: Track, band_hz, measured_db_per_m, free: Sequence[str], bay: float = 0.6,
              jacobian: str = "exact") -> FitResult:
    """Fit ``free`` parameters to measured decay rates (dB/m per one-third-octave band): least
    squares on ``log(DR_model / DR_measured)`` with EN 15461's sum as the model
    (:func:`~fourtrack.runtime.track.decay.decay_sum_gradient`, exact Jacobian).  ``fitted`` in the
    result holds the model's decay rates at the optimum."""
    from fourtrack.runtime.track.decay import decay_sum_gradient

    f = np.asarray(band_hz, dtype=float)
    meas = np.asarray(measured_db_per_m, dtype=float)
    check_band_centres(f, "fit_decay: band_hz", MeasurementError)

    def residual(t):
        return np.log(decay_sum_gradient(t, (), bay=bay, bands_hz=f)[0] / meas)

    def per_unit(t):
        rate, grad, _ = decay_sum_gradient(t, tuple(free), bay=bay, bands_hz=f)
        return grad / rate

    t, values, errors, sol, count = _least_squares(track, free, residual, per_unit, jacobian)
    rate = decay_sum_gradient(t, (), bay=bay, bands_hz=f)[0]
    return FitResult(parameters=values, standard_errors=errors, cost=float(sol.cost),
                     n_evaluations=count["f"], n_jacobians=count["j"],
                     converged=bool(sol.success), message=str(sol.message), frequency_hz=f,
                     measured=meas.astype(complex), fitted=rate.astype(complex))
