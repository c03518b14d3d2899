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
their number in the box equals the count no zero is missing (:func:`all_found`).  The poles
themselves are found here too: :func:`settle` (Newton's method on the fixed-point map of the
at-rest roots, :func:`at_rest_roots`) and :func:`reseed` (a sequence restarted where it
landed on a pole already found).
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime.sleepers.green import off_rest, rail_waves
from fourtrack.runtime.sleepers.rest import propagation_constants

#: Height of the box's top, in zones: ``exp(Y d)`` must dwarf ``sigma`` there.
TOP = 6.0
#: Points a side (geometric in ``Im k`` from ``1e-9`` zone to the top).
SIDE_POINTS = 48
#: The frequency grid of the bottom's crossings: points a zone's frequency span.
GRID_PER_ZONE = 64
#: The most points of that grid (slow loads over a wide band: coarser, their paths are short).
MAX_GRID = 400_000
#: Newton steps allowed; a pole has settled when a step is below ``SETTLED`` of a zone (the
#: error left is then of the order of its square).
NEWTON_STEPS = 12
SETTLED = 1e-8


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


def all_found(module, params, Omega: np.ndarray, v: float, found: np.ndarray,
              d: float) -> np.ndarray:
    """Per frequency: whether the poles ``found`` (``(n, P)``, NaN-padded) are distinct and
    are all the zeros in a box reaching from between the two leftmost to between the two
    rightmost (:func:`count_zeros`)."""
    zone = 2 * np.pi / d
    if not Omega.size:
        return np.zeros(0, dtype=bool)
    order = np.argsort(found.real, axis=1)                # NaN last
    k = np.take_along_axis(found, order, axis=1)
    n_found = np.sum(np.isfinite(k.real), axis=1)
    distinct = np.ones(Omega.size, dtype=bool)
    for lag in (1, 2, 3):
        distinct &= ~np.any(np.abs(k[:, lag:] - k[:, :-lag]) < 1e-7 * zone, axis=1)
    x = k.real
    rows = np.arange(Omega.size)[:, None]
    # the box's sides in the widest of the gaps between the outermost five poles a side
    left = x[:, :5]
    gap = np.argmax(np.diff(left, axis=1), axis=1)
    a = (left[rows[:, 0], gap] + left[rows[:, 0], gap + 1]) / 2
    right = x[rows, np.maximum(n_found[:, None] - 5, 0) + np.arange(5)]
    gap = np.argmax(np.diff(right, axis=1), axis=1)
    b = (right[rows[:, 0], gap] + right[rows[:, 0], gap + 1]) / 2
    inside = np.sum((x > a[:, None]) & (x < b[:, None]), axis=1)
    lo, hi = float(np.min(Omega - v * b)), float(np.max(Omega - v * a))
    step = max(v * zone / GRID_PER_ZONE, (hi - lo) / MAX_GRID)
    crossings = Crossings(module, params, lo - step, hi + step, step)
    count, sure = count_zeros(module, params, Omega, v, a, b, crossings)
    return distinct & sure & (count == inside) & (n_found >= 6)


def _P(module, params, Omega, v, k, d, crossings):
    """``P(k)`` at the loads' frequencies ``Omega``."""
    omega = off_rest(Omega - v * k, crossings.omega)
    u = 2 * np.cos(k * d)
    s1, s2 = sigmas(module, params, omega)
    return u * u - s1 * u + s2


def _fixed_map(module, params, Omega, v, k, d):
    """``K(k)``: the at-rest Floquet root, at the frequency ``Omega - v k``, nearest ``k`` (of
    the two, in the copy of the Brillouin zone nearest ``k``).  Its fixed points are the
    poles, and only those above the axis (``|r| < 1``): Newton's method on ``k - K(k)`` cannot
    end on the mirror roots below it, as on ``h~`` it does near a band edge."""
    zone = 2 * np.pi / d
    kappa = at_rest_roots(module, params, Omega - v * k, Omega, d)
    kappa = kappa + np.round((k.real - kappa.real) / zone) * zone
    pick = np.argmin(np.abs(kappa - k), axis=0)
    return np.take_along_axis(kappa, pick[None], axis=0)[0]


def at_rest_roots(module, params, omega, Omega, d):
    """The two at-rest Floquet wavenumbers (``Im > 0``) at ``omega``, shape ``(2, ...)``."""
    omega = off_rest(omega, Omega)
    return 1j * propagation_constants(rail_waves(module, params, omega))


def settle(module, params, Om, v, k, d):
    """Newton's method on ``F(k) = k - K(k)`` from ``k`` (any shape), ``F'`` by a forward
    difference: the poles and whether each settled (a step below ``SETTLED`` of a zone: the
    step after it would be below ``SETTLED^2``)."""
    zone = 2 * np.pi / d
    k = np.array(k, dtype=complex)
    active = np.ones(k.shape, dtype=bool)
    eps = 1e-7 * zone
    with np.errstate(all="ignore"):
        for _ in range(NEWTON_STEPS):
            ka, Oa = k[active], Om[active]
            f0 = ka - _fixed_map(module, params, Oa, v, ka, d)
            f1 = ka + eps - _fixed_map(module, params, Oa, v, ka + eps, d)
            dk = f0 * eps / (f1 - f0)
            k[active] = ka - dk
            active[active] = ~(np.abs(dk) <= SETTLED * zone)
            if not active.any():
                break
    return k, ~active & np.isfinite(k)


def reseed(module, params, Om, v, guess, k, settled, found, d):
    """Where a branch ended on a pole found just before (``found``, ``(p, P)``) or on the other
    branch's (a wave changing its nature between zones: its straight continuation fell
    nearer another pole), it starts again from the at-rest roots a quarter zone either side
    of its guess and takes the settled pole nearest its guess that is none of those;
    ``(side, branch, p)`` arrays."""
    zone = 2 * np.pi / d
    other = k[:, ::-1]
    seen = np.nanmin(np.abs(k[..., None] - found[None, None]), axis=-1, initial=np.inf)
    # on the other branch's pole: the one whose guess was farther from it starts again
    farther = np.abs(guess - k) > np.abs(guess[:, ::-1] - k)
    twin = ((np.abs(k - other) < 1e-7 * zone) & farther) | (seen < 1e-7 * zone)
    if not twin.any():
        return k, settled
    s, b, p = np.nonzero(twin)
    g, Ot = guess[s, b, p], Om[s, b, p]
    line = g.real[:, None] + zone * np.array([-0.25, 0.25])            # (t, 2)
    kappa = at_rest_roots(module, params, Ot[:, None] - v * line + 0j, Ot[:, None], d)
    seeds = kappa + np.round((line - kappa.real) / zone) * zone
    seeds = np.moveaxis(seeds, 0, -1).reshape(g.size, 4)
    cand, ok = settle(module, params, np.broadcast_to(Ot[:, None], seeds.shape), v, seeds, d)
    taken = np.concatenate([other[s, b, p][:, None], found[p]], axis=1)   # (t, 1 + P)
    ok &= np.nanmin(np.abs(cand[:, :, None] - taken[:, None]), axis=-1,
                    initial=np.inf) >= 1e-7 * zone
    dist = np.where(ok, np.abs(cand - g[:, None]), np.inf)
    best = np.argmin(dist, axis=1)
    hit = np.isfinite(dist[np.arange(g.size), best])
    k, settled = k.copy(), settled.copy()
    k[s[hit], b[hit], p[hit]] = cand[np.arange(g.size), best][hit]
    settled[s[hit], b[hit], p[hit]] = True
    return k, settled
