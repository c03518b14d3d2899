"""The track at the moving contacts as discrete impulse responses.

The rail under wheel ``i`` moves ``u_i(Omega) = sum_j A_ij(Omega) N_j(Omega)`` (eq. 40: the
moving-frame receptances, from the residues of :class:`~fourtrack.runtime.track.track.
Track`), so in time ``u_i(t) = sum_j (a_ij * N_j)(t)``.  With the forces linear between the
time steps ``t_n = n dt`` (``N(t) = sum_n N[n] hat((t - t_n) / dt)``) the rail at the steps is
exactly a discrete convolution

    u_i[n] = sum_j sum_k h_ij[k] N_j[n - k],
    h_ij[k] = (1 / 2 pi) ∫ A_ij(Omega) dt sinc^2(Omega dt / 2) exp(i Omega k dt) dOmega,

(``sinc x = sin x / x``: the transform of the hat).  ``h`` is computed by an inverse FFT of
period ``n_period dt`` with the spectrum folded into the band ``|Omega| < pi / dt`` (five
images, the outermost tapered: the hat's spectrum falls like ``Omega^-2`` and the receptance
with it); the period
is doubled until the third quarter of it holds less than ``tol`` of the response (what it
wraps onto the early samples), and the response is cut at its memory ``L``, beyond which
every pair's remaining ``sum |h|`` is below ``tol`` of the point response's.

Why not a rational (state-space) fit: the rail above the pad resonance carries lightly damped
waves far along the train (on the paper's slab track the receptance 50 m away is still 2 % of
the point receptance's peak, at delays of tens of milliseconds), which a fit with a few poles
cannot follow (measured: 40 pole pairs leave 60 % error at 10 m).  The convolution is exact
for every pair; :mod:`~fourtrack.runtime.contact.stepping` makes its cost per step independent
of the passage's length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.hat import IMAGES, hat_weights
from fourtrack.runtime.track.track import Track

MAX_MEMORY = 10.0          # s: a track that rings longer is refused (too lightly damped)


@dataclass(frozen=True)
class ContactImpulses:
    """``h[layer, k, s]``: the discrete impulse response of every layer at separation ``s``
    (m/N per N sample).

    Attributes
    ----------
    h : ndarray (n_layers, L, n_separations)
        Displacement of the layer under a contact at step ``n + k`` per unit force sample at
        step ``n``; layer 0 is the rail.
    pairs : ndarray (m, m) of int
        ``pairs[i, j]``: the column of ``h`` for the layer under wheel ``i`` loaded at ``j``
        (``l_j - l_i``: pairs at equal separations share a column, the track being uniform).
    dt : float
        Time step (s).
    wrap, cut : float
        What the FFT period's third quarter holds (an upper bound of the aliasing left in
        ``h``) and the
        ``sum |h|`` cut off beyond ``L``, both relative to the point response's ``sum |h|``
        (largest over the layers).
    """

    h: np.ndarray
    pairs: np.ndarray
    dt: float
    wrap: float
    cut: float

    @property
    def memory(self) -> int:
        return self.h.shape[1]

    def matrix(self, k: int | slice, layer: int = 0) -> np.ndarray:
        """``h_ij[k]`` as ``(m, m)`` (or ``(len, m, m)`` for a slice)."""
        return self.h[layer, k][..., self.pairs]

    def layer_response(self, force: np.ndarray) -> np.ndarray:
        """Every layer under the contacts, ``(n_t, n_layers, m)``, for forces ``(n_t, m)`` at
        the steps (zero before the first): the convolutions, by FFT."""
        n_t, m = force.shape
        F = int(2 ** np.ceil(np.log2(n_t + self.memory)))
        X = np.fft.rfft(force, n=F, axis=0)
        out = np.empty((n_t, self.h.shape[0], m))
        for layer in range(self.h.shape[0]):
            H = np.fft.rfft(self.h[layer], n=F, axis=0)            # (F/2+1, n_sep)
            for i in range(m):
                Y = (H[:, self.pairs[i]] * X).sum(axis=1)
                out[:, layer, i] = np.fft.irfft(Y, n=F)[:n_t]
        return out


def contact_impulses(track: Track, v: float, positions: np.ndarray, dt: float,
                     tol: float = 1e-6, period: float = 0.25,
                     layers: int = 1) -> ContactImpulses:
    """The discrete impulse responses of the first ``layers`` layers between the moving
    contacts ``positions`` (``l_i``, m) at speed ``v`` (m/s) and time step ``dt`` (s), to
    ``tol`` (module docstring).  ``period`` (s) is the first FFT period tried."""
    positions = np.asarray(positions, dtype=float)
    sep = np.round(positions[None, :] - positions[:, None], 9)
    uniq, inverse = np.unique(sep.reshape(-1), return_inverse=True)
    pairs = inverse.reshape(sep.shape)
    zero = int(np.searchsorted(uniq, 0.0))
    n_p = int(2 ** np.ceil(np.log2(max(period / dt, 64))))
    max_period = _fast_period(2 * MAX_MEMORY / dt)
    while True:
        # the folded spectra, the responses and their tails; the Green's functions' chunk
        resources.check(
            "the track's impulse responses at the contacts",
            resources.BASELINE + 48.0 * n_p * layers * (uniq.size + 1)
            + 16.0 * 16 * CHUNK * layers * (uniq.size + 1),
            {"FFT period": f"{n_p} samples ({n_p * dt:.3g} s at dt = {dt:.3g} s)",
             "wheel separations": str(uniq.size), "layers": str(layers)},
            "Use a longer time step, fewer vehicles, or a better damped track.")
        folded = _folded(track, v, uniq, layers, n_p, dt)      # (layers, n_band + 1, n_sep)
        h = np.fft.irfft(folded, n=n_p, axis=1)              # (layers, n_p, n_sep)
        point = np.abs(h[:, :, zero]).sum(axis=1)[:, None]   # (layers, 1)
        # sum_{k' >= k} |h[k']| relative to the point response, largest over layers and pairs
        # (over the first three quarters: the last holds the small acausal spill of the
        # images left out, at negative times)
        causal = np.abs(h[:, :3 * n_p // 4])
        tail = (np.cumsum(causal[:, ::-1], axis=1)[:, ::-1]
                / point[:, :, None]).max(axis=(0, 2))
        below = np.nonzero(tail <= tol)[0]
        # accepted when the response is below tol by half the period: what the period's end
        # folds onto the kept samples is then below tol too
        if below.size and below[0] <= n_p // 2:
            break
        if n_p >= max_period:
            raise resources.ResourceError(
                f"the track's impulse responses at v = {v:g} m/s ring longer than "
                f"{MAX_MEMORY:g} s (what is left after it: "
                f"{tail[n_p // 2]:.2g} of the point response): the track is too lightly "
                "damped for a passage in time; give its layers more damping, or a looser "
                "tolerance")
        # the crossing seen is early (the period folds the tail back): extrapolate the decay
        n_p = max(_longer_period(tail, n_p, tol, max_period),
                  _fast_period(min(max_period, 2.2 * below[0])) if below.size else 0)
    L = max(int(below[0]), 1)
    wrap = float(tail[n_p // 2])
    cut = float(tail[L])
    return ContactImpulses(h=np.ascontiguousarray(h[:, :L]), pairs=pairs, dt=float(dt),
                           wrap=wrap, cut=cut)


IMAGE_STRIDE = 4    # the images (beyond the band) are smooth and small: every 4th frequency
CHUNK = 4096        # frequencies at a time (the Green's functions' memory)


def _greens(track: Track, v: float, xi: np.ndarray, layers: int, idx: np.ndarray,
            dOmega: float) -> np.ndarray:
    """``G_layer(xi, idx dOmega)`` for integer ``idx`` of either sign (negative frequencies
    by conjugation), ``(layers, idx.size, xi.size)``, ``CHUNK`` frequencies at a time."""
    out = np.empty((layers, idx.size, xi.size), dtype=complex)
    for c0 in range(0, idx.size, CHUNK):
        part = idx[c0:c0 + CHUNK]
        G = track.poles(np.abs(part) * dOmega, v).greens(xi, slice(0, layers))
        out[:, c0:c0 + CHUNK] = np.where((part < 0)[:, None], np.conj(G), G)
    return out


def _folded(track: Track, v: float, xi: np.ndarray, layers: int, n_p: int,
            dt: float) -> np.ndarray:
    """``sum_p G(Omega_q + p Omega_s) sinc^2(...)`` on the band ``q = 0 .. n_p / 2``,
    ``(layers, n_p / 2 + 1, xi.size)``: the band itself on every grid frequency, the images'
    sum on every ``IMAGE_STRIDE``-th and interpolated linearly between (there the hat weighs
    them by at most 0.41 and the receptance is a small fraction of its peak)."""
    dOmega = 2 * np.pi / (n_p * dt)
    q = np.arange(n_p // 2 + 1)
    out = _greens(track, v, xi, layers, q, dOmega) * hat_weights(q, n_p, 0)[None, :, None]
    qc = np.unique(np.append(q[::IMAGE_STRIDE], q[-1]))
    images = np.zeros((layers, qc.size, xi.size), dtype=complex)
    for p in range(-IMAGES, IMAGES + 1):
        if p:
            idx = qc + p * n_p
            images += _greens(track, v, xi, layers, idx, dOmega) \
                * hat_weights(idx, n_p, p)[None, :, None]
    i0 = np.minimum(np.searchsorted(qc, q, side="right") - 1, qc.size - 2)
    frac = ((q - qc[i0]) / (qc[i0 + 1] - qc[i0]))[None, :, None]
    out += (1 - frac) * images[:, i0] + frac * images[:, i0 + 1]
    return out


def _longer_period(tail: np.ndarray, n_p: int, tol: float, max_period: int) -> int:
    """The next FFT period: the decay of the tail between the period's first and second
    quarter, extrapolated to ``tol`` (at least twice the period, at most ``max_period``)."""
    k1, k2 = n_p // 4, n_p // 2
    rate = np.log(max(tail[k1], 1e-300) / max(tail[k2], 1e-300)) / (k2 - k1)
    need = k2 + np.log(max(tail[k2], 1e-300) / tol) / rate if rate > 0 else 4 * n_p
    return _fast_period(min(max_period, max(2 * n_p, 2.2 * need)))


def _fast_period(n: float) -> int:
    """An even FFT length of at least ``n`` with small prime factors."""
    from scipy.fft import next_fast_len  # here: scipy.fft's import costs at import time

    return 2 * next_fast_len(int(np.ceil(n / 2)), real=True)
