"""The free rail's Green's function as two exponential waves, and its lattice sums.

The free rail (no support) has the transformed dynamic stiffness ``B = N(k^2) / D(k^2)`` with
``N`` quadratic and ``D`` linear in ``s = k^2`` (Timoshenko; Euler–Bernoulli has ``D = 1``).
Its two roots ``s_j`` give the waves of the rail: with ``beta_j = sqrt(-s_j)``
(``Re beta_j >= 0``)::

    G(x, omega) = (1 / 2 pi) int D / N exp(i k x) dk = sum_j a_j exp(-beta_j |x|),
    a_j = D(s_j) / (2 beta_j (2 N_4 s_j + N_2)),

by the residues in the upper half plane.  A propagating wave (``s_j > 0``) is taken outgoing,
``beta_j = i sign(omega) sqrt(s_j)`` for the time factor ``exp(i omega t)``: the limit of a
vanishing rail damping.  Over the supports at ``x = n d`` every lattice sum of ``G`` is then a
pair of geometric series with ratio ``q_j = exp(-beta_j d)``, summed in closed form here
(``z = exp(i kappa d)``; for ``0 <= x0 <= d``)::

    S(z; x0) = sum_n G(n d - x0) z^-n
             = sum_j a_j [exp(-beta_j x0) / (1 - q_j z) + exp(-beta_j (d - x0)) / (z - q_j)],
    G_hat(z) = S(z; 0) = sum_j a_j (1 - q_j^2) / ((1 - q_j z)(1 - q_j / z)).

These are exact: no sum over harmonics is truncated.  Where the free rail is nearly static
(``omega -> 0``, ``beta_j d -> 0``) both sums grow like the free rail's receptance
``H(k) / d``; their *regular parts* ``G_hat - H / d`` and ``sum_m G(x + m d) exp(-i k m d) -
H exp(i k x) / d`` are then computed from Bernoulli's generating function
(:func:`phi`) instead of by a difference of large numbers.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from math import comb
from types import ModuleType

import numpy as np

#: Terms of the series of :func:`phi` (used for ``|u| < 1``: error below 1e-15).
_TERMS = 20


def _bernoulli_numbers(n: int) -> list[float]:
    """``B_0 .. B_n`` (``B_1 = -1/2``) exactly, by ``sum_{j<=m} C(m+1, j) B_j = 0``: 21
    fractions, so the runtime does not import scipy.special (0.2 s) for them."""
    B = [Fraction(1)]
    for m in range(1, n + 1):
        B.append(-sum(comb(m + 1, j) * B[j] for j in range(m)) / (m + 1))
    return [float(b) for b in B]


_B = _bernoulli_numbers(_TERMS)
_FACT = np.cumprod(np.concatenate([[1.0], np.arange(1, _TERMS + 1)]))


def _bernoulli_poly(n: int, x: np.ndarray) -> np.ndarray:
    return sum(comb(n, j) * _B[j] * x ** (n - j) for j in range(n + 1))


def phi(u: np.ndarray, t: float, exp_u: np.ndarray | None = None) -> np.ndarray:
    """``exp(-u t) / (1 - exp(-u)) - 1 / u`` for ``0 <= t <= 1``: analytic at ``u = 0``, where
    it is ``sum_n B_n(1 - t) u^(n-1) / n!`` (Bernoulli polynomials), the form used for
    ``|u| < 1``.  ``exp_u`` may pass ``exp(-u)`` when it is known."""
    u = np.asarray(u, dtype=complex)
    E = np.exp(-u) if exp_u is None else exp_u
    with np.errstate(all="ignore"):
        top = 1.0 if t == 0 else E if t == 1 else np.exp(-u * t)
        out = top / (1 - E) - 1 / u
    small = np.abs(u) < 1.0
    if not small.any():
        return out
    us = u[small]
    acc = np.zeros_like(us)
    for c in _series(float(t)):
        acc = acc * us + c
    out[small] = acc
    return out


@functools.lru_cache(maxsize=256)
def _series(t: float) -> tuple[float, ...]:
    """``B_n(1 - t) / n!`` for ``n = TERMS .. 1`` (the series of :func:`phi`, highest first)."""
    return tuple(float(_bernoulli_poly(n, 1.0 - t) / _FACT[n]) for n in range(_TERMS, 0, -1))


@dataclass(frozen=True)
class RailWaves:
    """``a`` (m/N) and ``beta`` (1/m) of the free rail's two waves, shape ``(2, ...)``, with
    the support impedance ``K_s`` (N/m) at the same frequencies, the spacing ``d`` (m) and
    the free rail's polynomial coefficients ``N``, ``D`` (:func:`free_rail`)."""

    a: np.ndarray
    beta: np.ndarray
    K_s: np.ndarray
    d: float
    N: np.ndarray | None = None
    D: np.ndarray | None = None

    @functools.cached_property
    def q(self) -> np.ndarray:
        """``exp(-beta d)``, computed once."""
        return np.exp(-self.beta * self.d)

    def at(self, x: float | np.ndarray) -> np.ndarray:
        """``G(x)`` (m/N), ``x`` broadcast against the frequencies."""
        return np.sum(self.a * np.exp(-self.beta * np.abs(x)), axis=0)

    def lattice(self, z: np.ndarray, x0: float) -> np.ndarray:
        """``S(z; x0)`` for ``0 <= x0 <= d`` (m/N)."""
        q = self.q
        return np.sum(self.a * (np.exp(-self.beta * x0) / (1 - q * z)
                                + np.exp(-self.beta * (self.d - x0)) / (z - q)), axis=0)

    def lattice_hat_regular(self, k: np.ndarray) -> np.ndarray:
        """``G_hat - H / d`` (m/N) at ``z = exp(i k d)``, ``k`` real (rad/m)."""
        u, u2 = (self.beta + 1j * k) * self.d, (self.beta - 1j * k) * self.d
        q, z = self.q, np.exp(1j * k * self.d)
        return np.sum(self.a * (phi(u, 0.0, q / z) + phi(u2, 1.0, q * z)), axis=0)

    def lattice_regular(self, k: np.ndarray, ts) -> list[np.ndarray]:
        """``exp(-i k x) (sum_m G(x + m d) exp(-i k m d) - H exp(i k x) / d)`` (m/N) for
        each place ``t = x / d - floor(x / d)`` in ``ts`` (``0 <= t < 1``): it depends on
        ``x`` only through ``t``; the phase ``exp(i k x)`` is left to the caller."""
        u, u2 = (self.beta + 1j * k) * self.d, (self.beta - 1j * k) * self.d
        E, E2 = np.exp(-u), np.exp(-u2)
        return [np.sum(self.a * (phi(u, t, E) + phi(u2, 1.0 - t, E2)), axis=0)
                for t in map(float, ts)]

    def lattice_hat(self, z: np.ndarray) -> np.ndarray:
        """``G_hat(z) = sum_n G(n d) z^-n`` (m/N)."""
        q = self.q
        return np.sum(self.a * (1 - q**2) / ((1 - q * z) * (1 - q / z)), axis=0)


def off_rest(omega: np.ndarray, Omega: np.ndarray) -> np.ndarray:
    """``omega`` with the values within ``1e-9`` of the largest ``|Omega|`` (at least 1 rad/s)
    of zero moved to that distance: the free rail at rest has no static stiffness of its own
    (its waves' ``a_j`` are infinite there), and what uses it is smooth across."""
    tiny = 1e-9 * max(1.0, float(np.max(np.abs(Omega), initial=0.0)))
    return np.where(np.abs(omega) < tiny, tiny, omega)


def free_rail(module: ModuleType, params: Mapping[str, float], omega: np.ndarray):
    """``(N, D, K_s)`` of the generated module at ``omega`` (rad/s)."""
    return module.operators(np.asarray(omega, dtype=complex), params)


def rail_receptance(N: np.ndarray, D: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The free rail's ``D / N`` at wavenumbers ``k`` (rad/m; m/N per m)."""
    s = k * k
    return (D[0] * s + D[1]) / ((N[0] * s + N[1]) * s + N[2])


def rail_waves(module: ModuleType, params: Mapping[str, float], omega: np.ndarray) -> RailWaves:
    """The waves of the free rail and the support impedance at ``omega`` (rad/s, nonzero)."""
    omega = np.asarray(omega)
    N, D, K_s = free_rail(module, params, omega)
    disc = np.sqrt(N[1] ** 2 - 4 * N[0] * N[2])
    # the root of larger modulus first, the other from the product: no cancellation
    big = -(N[1] + np.where(np.real(np.conj(N[1]) * disc) >= 0, disc, -disc)) / 2
    s = np.stack([big / N[0], N[2] / big])
    beta = np.sqrt(-s)
    propagating = np.abs(beta.real) <= 1e-12 * np.abs(beta)
    beta = np.where(propagating, 1j * np.sign(np.real(omega)) * np.abs(beta.imag), beta)
    a = (D[0] * s + D[1]) / (2 * beta * (2 * N[0] * s + N[1]))
    return RailWaves(a=a, beta=beta, K_s=K_s, d=float(params[module.SPACING]), N=N, D=D)
