"""The rail at fixed points during a nonlinear passage.

The track is linear: once the contact forces' histories are known (zero before the first
step, the static state), the rail at a fixed ``x_p`` is the moving-frame Green's function
summed over the forces' spectrum, exactly as for the linear model
(:func:`~fourtrack.runtime.passage.fields.line_deflection`).  The forces are linear between
the steps, so their transform is ``dt sinc^2(Omega dt / 2)`` times the DFT of the samples;
the history is padded by the track's memory so that the periodic inverse transform does not
fold the response's end onto its start, and summed over the band below the step's Nyquist
frequency (what lies above it is the hat's ``Omega^-2`` tail times the receptance: below
the time step's own error).
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime.passage.fields import line_deflection
from fourtrack.runtime.passage.interaction import ContactResponse
from fourtrack.runtime.track.track import Track


def fixed_point_history(track: Track, v: float, positions: np.ndarray, time: np.ndarray,
                        force: np.ndarray, memory: float, points: np.ndarray,
                        margin: float = 10.0, layer: int = 0) -> np.ndarray:
    """``w_layer(x_p, t)`` (m) at ``points`` for the forces ``(n_t, m)`` at the uniform
    ``time`` (s), ``(n_t, n_points)``; NaN where the train is farther than ``margin`` (m)
    from the point (as in the linear model)."""
    from scipy.fft import next_fast_len  # here: scipy.fft's import costs at import time

    points = np.atleast_1d(np.asarray(points, dtype=float))
    n_t = time.size
    out = np.full((n_t, points.size), np.nan)
    if not points.size:
        return out
    dt = float(time[1] - time[0])
    n = 2 * next_fast_len(int(np.ceil((n_t + memory / dt) / 2)), real=True)
    Omega = 2 * np.pi * np.fft.rfftfreq(n, dt)
    spectrum = (np.fft.rfft(force, n=n, axis=0) * dt
                * (np.sinc(Omega * dt / (2 * np.pi)) ** 2
                   * np.exp(-1j * Omega * time[0]))[:, None])
    T = n * dt
    weights = np.full(Omega.size, 2.0 / T)
    weights[0] = 1.0 / T
    weights[-1] = 1.0 / T                  # n is even: the last bin is Nyquist's
    resp = ContactResponse(Omega=Omega, speed=float(v), positions=np.asarray(positions),
                           wheel=None, force=spectrum, layers=None, poles=track.poles(Omega, v))
    last = positions[-1]
    for p_i, xp in enumerate(points):
        span = np.nonzero(((xp - margin) / v <= time) & (time <= (xp + last + margin) / v))[0]
        if span.size:
            out[span, p_i] = line_deflection(resp, None, xp, time[span[0]], 0.0, dt, span.size,
                                             layer, weights=weights)
    return out
