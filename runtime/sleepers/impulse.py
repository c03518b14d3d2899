"""The rail on sleepers under moving contacts as discrete, periodically modulated impulse responses.

A force ``exp(i Omega t)`` of wheel ``j`` moves the rail under wheel ``i`` by ``sum_n
A_ij^(n)(Omega) exp(i (Omega + n Omega_d) t)`` (``Omega_d = 2 pi v / d``; the Floquet
harmonics of :func:`~fourtrack.runtime.sleepers.moving.harmonic_transfer`, ``A^(n) =
M delta_n0 + exp(-i 2 pi n l_i / d) S_n``), so for any force history::

    u_i(t) = sum_n exp(i n Omega_d t) sum_j (g_ij^n * N_j)(t),    g^n = F^-1 A^(n):

the track is linear and periodic in time (a wheel meets the same rail one bay later), not
time-invariant.  With the forces linear between the steps ``t_s = s dt`` (the hat of
:mod:`~fourtrack.runtime.hat`) the rail at the steps is exactly

    u_i[s] = Re sum_{n >= 0} c_n exp(i n Omega_d t_s) sum_j sum_k h_ij^n[k] N_j[s - k],

``c_0 = 1``, ``c_n = 2`` (``A^(-n)(Omega) = conj A^(n)(-Omega)``: ``h^-n = conj h^n``),
``h^n[k] = (1 / 2 pi) ∫ A^(n)(Omega) dt sinc^2(Omega dt / 2) exp(i Omega k dt) dOmega``, by
an inverse FFT of period ``n_p dt`` over the whole band ``|Omega| < pi / dt`` (``h^n`` is
complex), the images beyond it folded in for ``n = 0`` (``M``, on every ``IMAGE_STRIDE``-th
frequency), over a period of twice the responses' ``memory``.

Approximations, each reported (:class:`PeriodicImpulses`): the harmonics above ``n_max``
are left out (``truncation``: the last kept harmonic's ``sum |h^n|`` relative to the point
response's; the harmonics were measured to fall about 3-4x per order on the catalog track
at 80 m/s: 5.6e-2, 1.7e-2, 4.1e-3, 9.1e-4 for ``n = 1 .. 4``), the sidebands' images (above
``pi / dt``, weighed by the hat's spectrum below 0.41 there) are left out, and the
wavenumber integrals carry their tolerance ``epsrel`` of the band's largest point
receptance (at every frequency: the transform sums absolute errors), and the
responses are cut after ``memory`` (``cut``: the ``sum |h|`` beyond it, within the period,
relative to the point response's; see :data:`MEMORY`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.hat import IMAGES, hat_weights
from fourtrack.runtime.sleepers.moving import harmonic_transfer
from fourtrack.runtime.sleepers.track import SleeperTrack

#: Default number of Floquet harmonics kept (each side).
HARMONICS = 4
#: Default tolerance of the wavenumber integrals, relative to the band's largest point
#: receptance: on a bogie over a dip 1e-3 moved the forces by 7e-6 of their swing against
#: 1e-5, far below what the harmonics and the memory leave (about 1.5e-3 each).
EPSREL_IMPULSES = 1e-3
IMAGE_STRIDE = 16     # the images are smooth and small: every 16th band frequency
#: Default memory (s) of the responses.  The catalog track's rail has no damping of its own,
#: and at the pinned-pinned frequency (about 1 kHz) the rail between the sleepers hardly moves
#: them: that wave rings for long (its ``sum |h|`` grows like the square root of time), so
#: the response is cut here and what the cut leaves is reported (``cut``).
MEMORY = 0.1
#: Measured cost of the wavenumber integrals (s per frequency, 2 cores, 3 wheel offsets, 8
#: harmonics, at the default tolerance): 2.9 ms, the band's and the images' together (a bogie's
#: 1251 frequencies 2.9-3.6 s; 63 offsets 8.5 s, 135 11.8 s).
SECONDS_PER_FREQUENCY = 2.9e-3
#: How that cost grows with the wheel offsets beyond a bogie's three: like their power 0.4
#: (measured 0.35 and 0.37 at 63 and 135 offsets: the Filon panels are shared by all of them).
OFFSET_EXPONENT = 0.4


@dataclass(frozen=True)
class PeriodicImpulses:
    """``h[n, k, s]`` (m/N per force sample), harmonics ``n = 0 .. n_max`` at the wheel
    separations ``s`` (``pairs[i, j]``, as :class:`~fourtrack.runtime.contact.impulse.
    ContactImpulses`); ``phase[n, i] = exp(-i 2 pi n l_i / d)``; ``sleeper_frequency``
    ``v / d`` (Hz); ``wrap``, ``cut`` as for the continuous track; ``truncation`` the last
    harmonic's size (module docstring); ``quadrature_error`` the integrals' largest estimated
    error relative to the band's largest point receptance."""

    h: np.ndarray
    pairs: np.ndarray
    phase: np.ndarray
    dt: float
    sleeper_frequency: float
    wrap: float
    cut: float
    truncation: float
    quadrature_error: float

    @property
    def memory(self) -> int:
        return self.h.shape[1]

    @property
    def n_max(self) -> int:
        return self.h.shape[0] - 1

    def kernels(self, k: int | slice) -> np.ndarray:
        """``H^n_ij[k] = phase[n, i] h^n_ij[k]``: ``(n_max + 1, [len,] m, m)`` complex."""
        H = self.h[:, k][..., self.pairs]
        shape = (self.phase.shape[0],) + (1,) * (H.ndim - 3) + (self.phase.shape[1], 1)
        return H * self.phase.reshape(shape)

    def modulation(self, t: np.ndarray) -> np.ndarray:
        """``c_n exp(i n Omega_d t)`` at the times ``t`` (s): ``(len(t), n_max + 1)``."""
        n = np.arange(self.n_max + 1)
        c = np.where(n == 0, 1.0, 2.0)
        return c * np.exp(2j * np.pi * self.sleeper_frequency * np.outer(t, n))


def impulses_seconds(n_p: int, offsets: int) -> float:
    """Rough time (s) of one period's wavenumber integrals: the band's ``n_p`` frequencies
    (both signs from ``n_p / 2``) and the images, growing like ``OFFSET_EXPONENT`` of the
    wheel offsets beyond a bogie's three (measured: 13-15 % above at 63 and 135 offsets)."""
    frequencies = n_p // 2 + 1 + 2 * IMAGES * (n_p // 2) // IMAGE_STRIDE
    return SECONDS_PER_FREQUENCY * frequencies * max(1.0, offsets / 3) ** OFFSET_EXPONENT


def periodic_impulses(track: SleeperTrack, v: float, positions: np.ndarray, dt: float,
                      memory: float = MEMORY, n_max: int = HARMONICS,
                      epsrel: float = EPSREL_IMPULSES) -> PeriodicImpulses:
    """The impulse responses of the rail under the moving contacts ``positions`` (``l_i``,
    m) at ``v`` (m/s), step ``dt`` (s), kept for ``memory`` (s) (module docstring)."""
    positions = np.asarray(positions, dtype=float)
    sep = np.round(positions[None, :] - positions[:, None], 9)
    uniq, inverse = np.unique(sep.reshape(-1), return_inverse=True)
    pairs = inverse.reshape(sep.shape)
    zero = int(np.searchsorted(uniq, 0.0))
    d = track.spacing
    L = max(int(np.ceil(memory / dt)), 16)
    n_p = 2 * L                      # the period's second half takes what it folds back
    resources.check(
        "the sleeper track's impulse responses at the contacts",
        resources.BASELINE + 16.0 * 6 * n_p * (n_max + 1) * uniq.size
        + 16.0 * 15 * 40 * 20_000,
        {"FFT period": f"{n_p} samples ({n_p * dt:.3g} s at dt = {dt:.3g} s)",
         "wheel separations": str(uniq.size), "harmonics": str(n_max)},
        "Use a longer time step, a shorter memory, fewer vehicles or fewer harmonics.")
    resources.check_time("the sleeper track's impulse responses",
                         impulses_seconds(n_p, uniq.size),
                         {"FFT period": f"{n_p} samples ({n_p * dt:.3g} s)",
                          "wheel separations": str(uniq.size)},
                         "Use a longer time step, a shorter memory, fewer vehicles or fewer "
                         "harmonics.")
    h, err = _responses(track, v, uniq, n_max, n_p, dt, epsrel)
    point = np.abs(h[0, :, zero]).sum()
    causal = np.abs(h[:, :3 * n_p // 4]).sum(axis=0)                      # (k, sep)
    tail = (np.cumsum(causal[::-1], axis=0)[::-1] / point).max(axis=1)
    truncation = float(np.abs(h[n_max, :, zero]).sum() / point) if n_max else 0.0
    phase = np.exp(-2j * np.pi * np.outer(np.arange(n_max + 1), positions) / d)
    return PeriodicImpulses(h=np.ascontiguousarray(h[:, :L]), pairs=pairs, phase=phase,
                            dt=float(dt), sleeper_frequency=v / d, wrap=float(tail[n_p // 2]),
                            cut=float(tail[L]), truncation=truncation, quadrature_error=err)


def _responses(track, v, xis, n_max, n_p, dt, epsrel):
    """``h[n, k, s]`` over one period ``n_p`` and the quadrature's relative error."""
    dOmega = 2 * np.pi / (n_p * dt)
    half = np.arange(n_p // 2 + 1)
    qc = np.unique(np.append(half[::IMAGE_STRIDE], half[-1]))
    # the images' frequencies, both signs folded onto |Omega| (the conjugates give the rest)
    images = np.unique(np.concatenate([np.abs(sgn * qc + p * n_p) for sgn in (1, -1)
                                       for p in range(-IMAGES, IMAGES + 1) if p]))
    orders = [n for n in range(-n_max, n_max + 1) if n]
    col = {0: 0, **{n: 1 + i for i, n in enumerate(orders)}}
    # the inverse transform sums absolute errors: every frequency's tolerance is measured
    # against the largest point receptance of the band (at rest, exact: close to the moving
    # one), not its own, which is 20-100x smaller at the band's top and beyond
    peak = float(np.abs(track.receptance(half[1:] * dOmega, 0.0)).max())
    band = harmonic_transfer(track.module, track.params, half * dOmega, v, xis, orders,
                             epsrel=epsrel, scale=peak)
    far = harmonic_transfer(track.module, track.params, images * dOmega, v, xis, (),
                            epsrel=epsrel, scale=peak)
    err = float(max(band.error.max(), far.error.max()) / peak)

    def spectrum(q, n, table, where):
        """``A^(n)`` at signed indices ``q`` from the values at ``|q|`` (negative ones:
        ``conj A^(-n)``)."""
        idx = np.searchsorted(where, np.abs(q))
        pos, neg = table[idx][..., col[n]], np.conj(table[idx][..., col[-n]])
        return np.where((q >= 0)[:, None], pos, neg)

    q = np.fft.fftfreq(n_p, 1.0 / n_p).round().astype(int)          # 0 .. n/2-1, -n/2 .. -1
    h = np.empty((n_max + 1, n_p, xis.size), dtype=complex)
    for n in range(n_max + 1):
        folded = spectrum(q, n, band.values, half) * hat_weights(q, n_p, 0)[:, None]
        if n == 0:
            for sgn in (1, -1):
                sel = q >= 0 if sgn > 0 else q < 0
                acc = sum(spectrum(sgn * qc + p * n_p, 0, far.values, images)
                          * hat_weights(sgn * qc + p * n_p, n_p, p)[:, None]
                          for p in range(-IMAGES, IMAGES + 1) if p)
                at = np.abs(q[sel])
                folded[sel] += np.stack([np.interp(at, qc, a.real) + 1j * np.interp(at, qc, a.imag)
                                         for a in acc.T], axis=-1)
        h[n] = np.fft.ifft(folded, axis=0)
    h[0] = h[0].real        # M(-Omega) = conj M(Omega): a real response
    return h, err
