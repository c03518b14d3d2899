"""The rail at fixed points during a passage on the sleepers, in the fixed frame.

Seen from a fixed point ``x_p`` the track is time-invariant: the rail there answers a force
at ``x'`` through the receptance at rest ``alpha(x_p, x', omega)``, exact by the Floquet
residues (:func:`~fourtrack.runtime.sleepers.rest.transfer_at_rest`; reciprocity gives every
source position from one call).  Its impulse response ``g(x_p, x', t)`` (the hat of the
forces linear between steps folded in, as in :mod:`~fourtrack.runtime.contact.impulse`) is
taken at every position a wheel passes at a time step, so that::

    w(x_p, t_s) = sum_j sum_k g(x_p, x_j(t_s - k dt), k dt) F_j(t_s - k dt),

``F_j = P_j + N_j`` the total forces (the static loads' part is the moving dead load, kept
apart: ``point_dead_load``).  Before the passage's first step the forces are the steady
sleeper-passing ones.  Approximations: a force acts at the position its wheel has at its
step for the whole step (``v dt``, 8 mm at 80 m/s and 1e-4 s: second order, like the rest
of the stepping), and the responses are cut after the track's ``memory`` (as at the
contacts).  Computed while the train is within ``margin`` of the point (NaN elsewhere, as in
the linear model).
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.hat import IMAGES, hat_weights
from fourtrack.runtime.sleepers.green import rail_waves
from fourtrack.runtime.sleepers.rest import transfer_at_rest
from fourtrack.runtime.sleepers.track import SleeperTrack

#: Frequencies computed at a time: the transfer's arrays are (frequencies, sources), about
#: 8 MB a thousand sources.
CHUNK = 512
#: The hat's images beyond the band on every 16th frequency (every 4th at the contacts;
#: measured here: the dead load at a point moved by 1e-6 of its peak between the two).
POINT_IMAGE_STRIDE = 16
#: Measured cost (s) per source step and frequency, 2 cores: two points of a bogie's passage
#: (2 x 2 x 2937 source steps, 1253 frequencies) took 2.4 s.
SECONDS_PER_SOURCE = 1.8e-7


def point_histories(track: SleeperTrack, v: float, positions: np.ndarray, time: np.ndarray,
                    force, static_load: np.ndarray, points: np.ndarray, memory: float,
                    margin: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """``(dynamic, dead)``: the rail at ``points`` (m), ``(n_t, n_points)`` each (m).

    ``force(t)`` gives the dynamic forces ``(len(t), m)`` (N) at any step time, those before
    ``time[0]`` included (the steady state); ``static_load`` ``(m,)`` (N)."""
    points = np.atleast_1d(np.asarray(points, dtype=float))
    n_t, m = time.size, positions.size
    dyn = np.full((n_t, points.size), np.nan)
    dead = np.full((n_t, points.size), np.nan)
    if not points.size:
        return dyn, dead
    dt = float(time[1] - time[0])
    L = max(int(np.ceil(memory / dt)), 16)
    n_p = 2 * L
    last = positions[-1]
    spans = [np.nonzero(((xp - margin) / v <= time) & (time <= (xp + last + margin) / v))[0]
             for xp in points]
    n_freq = n_p // 2 + 1 + 2 * IMAGES * (n_p // 2 // POINT_IMAGE_STRIDE + 1)
    resources.check_time("the rail at fixed points on the sleepers", SECONDS_PER_SOURCE
                         * n_freq * m * sum(s.size + L for s in spans if s.size),
                         {"points": str(points.size), "wheels": str(m),
                          "memory": f"{L} steps"},
                         "Use fewer fixed points, a smaller margin or a shorter memory.")
    for p_i, (xp, span) in enumerate(zip(points, spans, strict=True)):
        if not span.size:
            continue
        s0, s1 = span[0], span[-1] + 1
        src = np.arange(s0 - L + 1, s1)                 # the steps whose forces reach the span
        ts = time[0] + dt * src
        resources.check("the rail at a fixed point on the sleepers", resources.BASELINE
                        + 16.0 * CHUNK * src.size * 3 + 8.0 * src.size * L * 2,
                        {"source steps": str(src.size), "memory": f"{L} steps"},
                        "Use fewer fixed points, a smaller margin or a shorter memory.")
        F = force(ts)                                                   # (n_src, m)
        out_dyn = np.zeros(src.size + L)
        out_dead = np.zeros(src.size + L)
        for j in range(m):
            g = _responses(track, xp, v * ts - positions[j], n_p, dt)[:, :L]   # (n_src, L)
            # source step i reaches the point at steps i .. i + L - 1
            idx = np.arange(src.size)[:, None] + np.arange(L)[None, :]
            np.add.at(out_dyn, idx, g * F[:, j, None])
            np.add.at(out_dead, idx, g * static_load[j])
        # output step s is source index (s - s0) + L - 1
        keep = np.arange(s0, s1) - s0 + L - 1
        dyn[s0:s1, p_i] = out_dyn[keep]
        dead[s0:s1, p_i] = out_dead[keep]
    return dyn, dead


def _responses(track: SleeperTrack, xp: float, sources: np.ndarray, n_p: int,
               dt: float) -> np.ndarray:
    """``g(x_p, x', k dt)`` for every source position ``x'`` (m), ``(n_src, n_p)`` (m/N per
    force sample): the folded spectrum of the receptance at rest, by reciprocity the rail at
    the sources under a force at ``x_p``."""
    d = track.spacing
    base = np.floor(xp / d) * d                          # shift by whole bays: identical
    x0, field = xp - base, sources - base
    dOmega = 2 * np.pi / (n_p * dt)
    q = np.arange(n_p // 2 + 1)
    qc = np.unique(np.append(q[::POINT_IMAGE_STRIDE], q[-1]))
    band = _transfer(track, x0, field, np.maximum(q, 1e-6) * dOmega) * hat_weights(q, n_p, 0)[:, None]
    images = np.zeros((qc.size, field.size), dtype=complex)
    for p in range(-IMAGES, IMAGES + 1):
        if p:
            idx = qc + p * n_p
            A = _transfer(track, x0, field, np.abs(idx) * dOmega)
            images += np.where((idx < 0)[:, None], np.conj(A), A) * hat_weights(idx, n_p, p)[:, None]
    i0 = np.minimum(np.searchsorted(qc, q, side="right") - 1, qc.size - 2)
    frac = ((q - qc[i0]) / (qc[i0 + 1] - qc[i0]))[:, None]
    band += (1 - frac) * images[i0] + frac * images[i0 + 1]
    return np.fft.irfft(band, n=n_p, axis=0).T


def _transfer(track, x0, field, Omega):
    """``alpha(x0 -> field)`` at ``Omega`` (rad/s, positive), ``(n_Omega, n_field)``."""
    out = np.empty((Omega.size, field.size), dtype=complex)
    for c in range(0, Omega.size, CHUNK):
        w = rail_waves(track.module, track.params, Omega[c:c + CHUNK])
        out[c:c + CHUNK] = transfer_at_rest(w, x0, field)
    return out
