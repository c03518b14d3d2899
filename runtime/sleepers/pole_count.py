"""How many moving Floquet poles lie in a strip: the argument principle, exact on the real axis.

The poles of :mod:`fourtrack.runtime.sleepers.residues` are the zeros above the real axis of

    P(k) = u^2 - sigma_1(omega) u + sigma_2(omega),   u = 2 cos(k d),  omega = Omega - v k,

the numerator of ``1 + K_s G_hat`` written over ``(C_1 - u)(C_2 - u)``: with ``C_j = q_j +
1/q_j`` and ``S_j = a_j (1/q_j - q_j)`` of the free rail's waves, ``G_hat = sum_j S_j / (C_j -
u)``, ``sigma_1 = C_1 + C_2 + K_s (S_1 + S_2)`` and ``sigma_2 = C_1 C_2 + K_s (S_1 C_2 + S_2
C_1)``.  Both are even in each ``beta_j`` and symmetric in the two waves, so ``P`` is analytic
above the axis (for ``v > 0``: ``K_s``'s poles lie below).  The number of its zeros in the box
``a < Re k < b``, ``0 < Im k < Y`` is its winding along the box's edge over ``2 pi``:

- the bottom, the real axis, where ``P = (u - u_1)(u - u_2)`` with the at-rest Floquet roots
  ``u_r(omega)`` at real ``omega``.  ``u`` is real in ``[-2, 2]`` and ``u_r = r + 1/r``, ``|r| <
  1`` (damped), is real only where ``arg r`` is 0 or ``pi``; only at ``arg r = 0`` (``Re u_r >
  2 >= u``) can ``u - u_r`` cross the negative real axis.  So the winding is the difference
  of the principal arguments at the ends plus ``2 pi`` for each such crossing on the way,
  found on one grid of real frequencies shared by all loads: exact, however sharp the
  peaks near the axis (nothing is sampled in ``k``);
- the sides, followed upwards in ``k`` on a geometric grid (the phase step is checked);
- the top, high enough that ``|sigma_1 u - sigma_2| < |u|^2 / 2`` (checked on a grid): it
  winds as ``u^2`` does (Rouche).

The count is what makes the residue sum trustworthy: every pole found is a zero, and when
their number in the box equals the count no zero is missing.
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime.sleepers.green import off_rest, rail_waves

#: Height of the box's top, in zones: ``exp(Y d)`` must dwarf ``sigma`` there.
TOP = 6.0
#: Points a side (geometric in ``Im k`` from ``1e-9`` zone to the top).
SIDE_POINTS = 48
#: The frequency grid of the bottom's crossings: points a zone's frequency span.
GRID_PER_ZONE = 64
#: The most points of that grid (slow loads over a wide band: coarser, their paths are short).
MAX_GRID = 400_000


def sigmas(module, params, omega):
    """``(sigma_1, sigma_2)`` at ``omega`` (rad/s, any shape, complex allowed)."""
    w = rail_waves(module, params, omega)
    q = w.q
    C, S = q + 1 / q, w.a * (1 / q - q)
    s1 = C[0] + C[1] + w.K_s * (S[0] + S[1])
    s2 = C[0] * C[1] + w.K_s * (S[0] * C[1] + S[1] * C[0])
    return s1, s2


def u_roots(s1, s2):
    """The two roots ``u_r`` of ``u^2 - sigma_1 u + sigma_2``, shape ``(2, ...)``."""
    disc = np.sqrt(s1 * s1 - 4 * s2)
    big = (s1 + np.where(np.real(np.conj(s1) * disc) >= 0, disc, -disc)) / 2
    return np.stack([big, s2 / big])


class Crossings:
    """The signed crossings of ``arg r = 0`` by the at-rest Floquet roots on a real frequency
    grid ``omega`` (increasing), each root followed by continuity: :meth:`count` is their
    signed number between two frequencies."""

    def __init__(self, module, params, lo: float, hi: float, step: float):
        n = int(np.ceil((hi - lo) / step)) + 2
        self.omega = np.linspace(lo, hi, n)
        self.module, self.params = module, params
        u = _follow(self.roots(self.omega))                            # (2, n)
        self.u = u
        self.steps = np.concatenate([[0], np.cumsum(_signed(u[:, :-1], u[:, 1:]))])

    def roots(self, omega):
        """The two at-rest roots ``u_r`` at the real frequencies ``omega``."""
        return u_roots(*sigmas(self.module, self.params, off_rest(omega, self.omega) + 0j))

    def count(self, w_from, w_to, u_from, u_to):
        """Signed crossings from ``w_from`` to ``w_to`` (arrays, either order), with the roots
        ``u_from``, ``u_to`` (``(2, n)``) at the ends, as seen going from ``w_from``."""
        lo, hi = np.minimum(w_from, w_to), np.maximum(w_from, w_to)
        i = np.searchsorted(self.omega, lo, side="right")            # first grid point > lo
        j = np.searchsorted(self.omega, hi, side="left") - 1         # last grid point < hi
        rising = w_to >= w_from
        u_lo = np.where(rising, u_from, u_to)
        u_hi = np.where(rising, u_to, u_from)
        inner = j >= i
        ii, jj = np.clip(i, 0, self.omega.size - 1), np.clip(j, 0, self.omega.size - 1)
        g_i, g_j = self.u[:, ii], self.u[:, jj]
        total = np.where(inner, self.steps[jj] - self.steps[ii]
                         + _signed(_match(u_lo, g_i), g_i) + _signed(g_j, _match(u_hi, g_j)),
                         _signed(u_lo, _match(u_hi, u_lo)))
        return np.where(rising, total, -total)


def _crossed(a, b):
    """Whether the pair ``a`` (``(2, ...)``) matches the pair ``b`` better swapped."""
    return np.abs(a[0] - b[0]) + np.abs(a[1] - b[1]) > np.abs(a[1] - b[0]) + np.abs(a[0] - b[1])


def _follow(u):
    """Order the two roots at each sample by continuity with the sample before: the swaps
    between neighbours, accumulated along the grid."""
    odd = np.concatenate([[False], np.cumsum(_crossed(u[:, 1:], u[:, :-1])) % 2 == 1])
    return np.where(odd, u[::-1], u)


def _match(a, b):
    """``a`` (``(2, ...)``) reordered to follow ``b``."""
    return np.where(_crossed(a, b), a[::-1], a)


def _signed(u0, u1):
    """Signed crossings of the positive real axis (where ``Re u_r >= 2``) between ``u0`` and
    ``u1`` (each root, summed): ``+1`` where ``Im u`` goes from negative to positive (``u - u_r`` then turns
    counter-clockwise through ``pi``).  Going in increasing frequency."""
    a, b = u0.imag, u1.imag
    cross = (a < 0) != (b < 0)
    t = np.where(cross, a / np.where(cross, a - b, 1.0), 0.0)
    re = u0.real + t * (u1.real - u0.real)
    return np.sum(np.where(cross & (re > 0), np.where(b >= 0, 1, -1), 0), axis=0)


def count_zeros(module, params, Omega: np.ndarray, v: float, a: np.ndarray, b: np.ndarray,
                crossings: Crossings) -> tuple[np.ndarray, np.ndarray]:
    """The number of zeros of ``P`` in the boxes ``a < Re k < b``, ``0 < Im k < TOP`` zones
    (one box per frequency ``Omega``; ``a``, ``b`` in rad/m), and whether the count is sure:
    the sides' phase steps below ``pi / 2`` and the top far enough up."""
    d = float(params[module.SPACING])
    zone = 2 * np.pi / d
    Y = TOP * zone
    with np.errstate(all="ignore"):
        # the bottom: exact, from the ends and the crossings between
        ends = []
        for x in (a, b):
            w = Omega - v * x
            ends.append((w, 2 * np.cos(x * d), crossings.roots(w)))
        (wa, ua, ra), (wb, ub, rb) = ends
        bottom = (np.angle(ub - rb).sum(axis=0) - np.angle(ua - ra).sum(axis=0)
                  + 2 * np.pi * crossings.count(wa, wb, ra, rb))
        # the sides, upwards
        ys = np.concatenate([[0.0], Y * np.logspace(-9, 0, SIDE_POINTS)])
        sure = np.ones(Omega.shape, dtype=bool)
        side = []
        for x in (a, b):
            k = x[:, None] + 1j * ys[None, :]
            phase = np.unwrap(np.angle(_P(module, params, Omega[:, None], v, k, d, crossings)),
                              axis=1)
            sure &= np.max(np.abs(np.diff(phase, axis=1)), axis=1) < np.pi / 2
            side.append(phase[:, -1] - phase[:, 0])
        # the top, from b to a: P = u^2 (1 - rho) with |rho| small (Rouche)
        n_top = int(np.ceil(np.max((b - a) / zone, initial=1.0))) * 2 + 2
        t = np.linspace(0.0, 1.0, n_top)
        k = (b[:, None] + (a - b)[:, None] * t[None, :]) + 1j * Y
        u = 2 * np.cos(k * d)
        s1, s2 = sigmas(module, params, Omega[:, None] - v * k)
        rho = (s1 * u - s2) / u**2
        sure &= np.max(np.abs(rho), axis=1) < 0.25
        lead = 1 + np.exp(2j * k * d)                       # cos(k d) = e^{-ikd} lead / 2
        top = (2 * (b - a) * d + 2 * (np.angle(lead[:, -1]) - np.angle(lead[:, 0]))
               + np.angle(1 - rho[:, -1]) - np.angle(1 - rho[:, 0]))
        total = bottom + side[1] + top - side[0]
    count = total / (2 * np.pi)
    sure &= np.isfinite(count) & (np.abs(count - np.round(count)) < 0.1)
    return np.round(np.nan_to_num(count)).astype(int), sure


def _P(module, params, Omega, v, k, d, crossings):
    """``P(k)`` at the loads' frequencies ``Omega``."""
    omega = off_rest(Omega - v * k, crossings.omega)
    u = 2 * np.cos(k * d)
    s1, s2 = sigmas(module, params, omega)
    return u * u - s1 * u + s2
