"""The Floquet harmonics of a moving harmonic load as sums of residues at the Floquet poles.

The harmonics ``W_n`` of :mod:`fourtrack.runtime.sleepers.moving` are integrals over the real
wavenumber line of functions meromorphic in ``k``: with ``omega = Omega - v k``,
``z = exp(i k d)`` and ``h(k) = 1 + K_s(omega) G_hat(z, omega)``::

    W_n / F = delta_n0 (1/2pi) int H dk
              - exp(i 2 pi n x0 / d) / (2 pi d) int K_s H(k) H(k + 2 pi n / d) / h(k) dk.

``G_hat`` is even in each free-rail wave's ``beta_j`` and symmetric in the two waves, so it has
no branch cut: its only poles are the free rail's, and there the two terms cancel (the
combined integrand is regular).  Above the real axis ``|z| < 1``, ``G_hat -> 0`` and the
integrands decay like the free rail's ``H ~ 1 / k^2``: for ``v > 0`` (``K_s``'s poles, damped
resonances, then lie below the axis) the contour closes upwards, and each harmonic is the sum
over the zeros ``k_p`` of ``h`` with ``Im k_p > 0``, the moving Floquet poles::

    W_n / F = i exp(i 2 pi n x0 / d) sum_p K_s^2 H(k_p) H(k_p + 2 pi n / d) / (d h~'(k_p)),

``h~ = K_s + 1 / G_hat`` (zero where ``h`` is, without ``G_hat``'s poles).  There are two poles
a Brillouin zone on average (the track's two Floquet waves at the frequency ``Omega - v k``
the zone sees). They are followed zone by zone outwards from zone 0, each by Newton's method on
``k = K(k)`` (the at-rest Floquet root at ``Omega - v k``, which lies above the axis by
construction) from the straight continuation of its sequence; a sequence that lands on a pole
already found (where a wave changes its nature between zones, at higher speeds) starts again
from the at-rest roots around its guess (:mod:`~fourtrack.runtime.sleepers.pole_count` finds
and counts the poles). ``h~'`` comes from the Floquet quadratic: ``h~ = P~ / D~`` exactly, with
``P~ = A u^2 + B u + C`` (``u = 2 cos k d``; the bounded coefficients of
:func:`~fourtrack.runtime.sleepers.rest.floquet_quadratic`) and ``D~ = b_1 (c_2 - q_2 u) + b_2
(c_1 - q_1 u)``, so at a pole ``h~' = P~' / D~``, ``P~'`` by the chain rule with the
coefficients' ``omega``-derivatives by central differences at two steps (Richardson's value;
their gap, the error, is added). Where that is not clean (the free rail nearly static, ``|beta
d| < 1e-2``, or a check fails) ``h~'`` is taken on a four-point circle
(error ``O(DELTA^4)``; its real and imaginary pairs compared).  The terms
fall like ``|m|^-4`` with the zone ``m`` (Timoshenko rail): zones are added until the bound on
the rest, ``|c_M| (M / 2 + 1)`` a side for terms falling at least like ``|m|^-3``, is below the
tolerance.  Then the argument principle (:mod:`fourtrack.runtime.sleepers.pole_count`)
counts the zeros in a box spanning the poles found: a frequency where the count differs (a
sequence has jumped over a pole: at speeds where the zones' frequencies sweep the track's
resonances), or a pole did not settle, is computed by the wavenumber quadrature of
:func:`~fourtrack.runtime.sleepers.moving.moving_response` instead.  ``v < 0`` is the mirror
image: ``W_n(v, x0) = W_-n(-v, d - x0)``.  It is not computed directly because for ``v < 0``
the support's own resonances (``K_s``'s poles, at ``Omega - v k = omega_r``, ``Im omega_r >
0``) lie above the axis, with poles of the integrand beside them that no Floquet sequence
follows (measured at ``Omega = 0``, ``v = -30`` m/s: a zero of ``h`` at ``(-3.791 + 0.521 i)
2 pi / d`` beside ``K_s``'s pole at ``(-3.793 + 0.465 i) 2 pi / d``; over 0-5 kHz the sums
without such poles were off by 6e-5 to 9e-2 of the largest harmonic), and the count's ``P``
has ``K_s``'s poles in its box.  The same holds below the axis for a point behind the load
(``exp(i k xi)``, ``xi < 0``, closes the contour below), which is why the transfers between
wheels stay with the quadrature.

Accuracy (``tests/test_sleeper_residues.py``, against the quadrature at 1e-10, 10 to 120 m/s,
0 to 5 kHz): the true error is below ``epsrel`` of the largest harmonic where ``converged``
(at most 6e-7 at the default 1e-6).  The reported error bounds the zones left out where
their terms already fall like ``|m|^-3``; near the track's resonances they may not yet, so it
is an estimate: a median 4x the true error, at least 0.79x over 161 frequencies at 60 m/s
(the benchmark row ``Moving.track_moving_harmonics_smallest_reported_over_true_error_60_m_s``).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import ModuleType

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.sleepers import pole_count
from fourtrack.runtime.sleepers.green import rail_receptance, rail_waves
from fourtrack.runtime.sleepers.moving import EPSREL, MovingResponse, moving_response
from fourtrack.runtime.sleepers.rest import floquet_quadratic, u_coefficients

#: Zones a side: at least ``ZONES`` before a tolerance is judged out of reach, at most
#: ``MAX_ZONES``.
ZONES = 8
MAX_ZONES = 128
#: Radius of the derivative's circle, in zones (2 pi / d).
DELTA = 1e-6
#: The largest relative spread of the derivative's two central pairs accepted (the circle's
#: own error is about its square).
DERIVATIVE_SPREAD = 1e-4
#: The step of the Floquet coefficients' ``omega``-derivatives, relative to ``|omega| + 10``
#: rad/s, and the largest error of ``h~'`` accepted from them (the circle's, as above).
OMEGA_STEP = 1e-5
DERIVATIVE_ERROR = DERIVATIVE_SPREAD**2
#: Frequencies computed together (the poles found are kept: 8 kB a frequency), and in
#: a search afresh (four starts a zone).
BLOCK = 4096
SCAN_BLOCK = 256


def harmonics_bytes(n: int) -> float:
    """Peak bytes of :func:`moving_harmonics` on ``n`` frequencies at a time: the poles kept,
    a zone's temporaries, a search afresh over all zones and the count's sides (about 40
    complex temporaries an evaluation point), the count's frequency grid."""
    points = 4 * n + SCAN_BLOCK * (2 * MAX_ZONES + 1) * 4 + n * 2 * (pole_count.SIDE_POINTS + 1)
    return (resources.BASELINE + 16.0 * n * (2 + 4 * MAX_ZONES) + 16.0 * 40 * points
            + 16.0 * 20 * pole_count.MAX_GRID)


def _h(module, params, Omega, v, k):
    """``h~ = K_s + 1 / G_hat`` at ``(Omega - v k, k)`` and the free rail there; ``G_hat`` from
    its regular part, which stays accurate where the free rail is nearly static."""
    w = rail_waves(module, params, Omega - v * k)
    G = w.lattice_hat_regular(k) + rail_receptance(w.N, w.D, k) / w.d
    return w.K_s + 1 / G, w


def _derivative(module, params, Om, v, k, delta):
    """``h~'(k)`` by the circle of radius ``delta`` (error ``O(delta^4)``) and the relative
    difference of its real and imaginary central pairs (each ``O(delta^2)``, of opposite
    signs: the circle's error is about that difference squared)."""
    ring = [_h(module, params, Om, v, k + delta * 1j**j)[0] for j in range(4)]
    pair_re, pair_im = (ring[0] - ring[2]) / (2 * delta), (ring[1] - ring[3]) / (2j * delta)
    der = (pair_re + pair_im) / 2
    return der, np.abs(pair_re - pair_im) / np.abs(der)


def _residues(module, params, Om, v, k, d):
    """``K_s^2 / (d h~'(k))``, the free rail's ``N, D`` at the poles ``k``, the relative error
    of ``h~'`` and whether each pole is clean: ``P~(k) ~ 0`` and ``h~'`` known to
    ``DERIVATIVE_ERROR`` (module docstring); the others by :func:`_ring_residues`."""
    with np.errstate(all="ignore"):
        omega = Om - v * k
        w = rail_waves(module, params, omega)
        (A, B, C), (q, b, c) = floquet_quadratic(w), u_coefficients(w)
        u, du = 2 * np.cos(k * d), -2 * d * np.sin(k * d)
        step = OMEGA_STEP * (np.abs(omega) + 10.0)

        def slope(h):
            """``P~'(k)`` with the coefficients' ``omega``-derivatives over ``+-h``."""
            up, down = (floquet_quadratic(rail_waves(module, params, omega + s * h))
                        for s in (1, -1))
            dA, dB, dC = ((x - y) / (2 * h) for x, y in zip(up, down, strict=True))
            return (2 * A * u + B) * du - v * ((dA * u + dB) * u + dC)

        near, far = slope(step), slope(2 * step)
        der = (4 * near - far) / 3 / (b[0] * (c[1] - q[1] * u) + b[1] * (c[0] - q[0] * u))
        rel = np.abs(far - near) / (3 * np.abs(near))
        factor = w.K_s**2 / (d * der)
        ok = np.isfinite(factor) & (rel <= DERIVATIVE_ERROR)
        ok &= np.abs((A * u + B) * u + C) <= 1e-8 * (np.abs(A * u * u) + np.abs(B * u)
                                                     + np.abs(C))
        ok &= np.min(np.abs(w.beta), axis=0) * d >= 1e-2
    if not ok.all():
        bad = ~ok
        factor[bad], _, _, rel[bad], ok[bad] = _ring_residues(module, params, Om[bad], v,
                                                              k[bad], d)
    return factor, w.N, w.D, rel, ok


def _ring_residues(module, params, Om, v, k, d):
    """:func:`_residues` with ``h~'`` on the four-point circle: clean where ``h~(k) ~ 0`` and
    ``h~'`` is known to ``DERIVATIVE_SPREAD``.  Where a singularity of ``h~`` lies close (the
    spread is large at ``DELTA``) the circle is drawn ten, then a hundred times smaller."""
    delta = DELTA * 2 * np.pi / d
    with np.errstate(all="ignore"):
        der, spread = _derivative(module, params, Om, v, k, delta)
        for shrink in (10, 100):
            near = ~(spread <= DERIVATIVE_SPREAD)
            if not near.any():
                break
            der[near], spread[near] = _derivative(module, params, Om[near], v, k[near],
                                                  delta / shrink)
        h, w = _h(module, params, Om, v, k)
        factor = w.K_s**2 / (d * der)
        ok = (spread <= DERIVATIVE_SPREAD) & np.isfinite(factor)
        ok &= np.abs(h) <= 1e-8 * np.abs(w.K_s)
    return factor, w.N, w.D, spread**2, ok


def _terms(module, params, Om, v, k, d, heads):
    """``i K_s^2 H(k) H(k + 2 pi n / d) / (d h~')`` for ``n`` in ``heads``: ``(len(heads),
    ...)``, the relative error of each (its derivative's) and whether each pole is clean."""
    factor, N, D, rel, ok = _residues(module, params, Om, v, k, d)
    H = rail_receptance(N, D, k)
    terms = np.stack([1j * factor * H * rail_receptance(N, D, k + 2 * np.pi * n / d)
                      for n in heads])
    return terms, rel, ok


def moving_harmonics(module: ModuleType, params: Mapping[str, float], Omega: np.ndarray,
                     v: float, x0: float, sidebands, epsrel: float = EPSREL
                     ) -> MovingResponse:
    """The Floquet harmonics ``W_n / F`` (m/N) for ``n`` in ``sidebands`` of a load
    ``F exp(i Omega t)`` passing ``x0`` (m past a support, ``0 <= x0 < d``) at ``t = 0`` at
    the speed ``v`` (m/s, nonzero): ``values`` ``(n_Omega, len(sidebands))``.

    Accuracy: ``error`` is the bound on the zones left out (for a frequency handed to the
    quadrature, its estimate); it is below ``epsrel`` of the largest harmonic where
    ``converged``.  ``panels`` counts the quadrature's panels (0 where residues sufficed),
    ``poles`` the residues summed.
    """
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    d = float(params[module.SPACING])
    zone = 2 * np.pi / d
    sidebands = tuple(int(n) for n in sidebands)
    if v < 0:
        return moving_harmonics(module, params, Omega, -v, (d - x0) % d,
                                tuple(-n for n in sidebands), epsrel)
    block = min(Omega.size, BLOCK)
    resources.check("the moving Floquet poles", harmonics_bytes(block),
                    {"frequencies at a time": str(block)},
                    "ask for fewer frequencies or free memory")
    if Omega.size > BLOCK:
        parts = [moving_harmonics(module, params, Omega[s:s + BLOCK], v, x0, sidebands, epsrel)
                 for s in range(0, Omega.size, BLOCK)]
        return MovingResponse(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                                ("values", "error", "panels", "converged", "poles")))
    n = Omega.size
    heads = tuple(sorted(set(sidebands) | {0}))
    phase = np.exp(2j * np.pi * np.array(heads) * x0 / d)[:, None]
    cols = [heads.index(h) for h in sidebands]
    # zone 0: the two at-rest roots at Omega itself
    Om = np.broadcast_to(Omega, (2, n))
    start = pole_count.at_rest_roots(module, params, Omega + 0j, Omega, d)
    k0, clean = pole_count.settle(module, params, Om, v, start, d)
    terms, rel, ok = _terms(module, params, Om, v, k0, d, heads)
    clean &= ok
    clean = clean.all(axis=0)
    total = terms.sum(axis=1) * phase                     # (heads, n)
    found = np.full((n, 2 + 4 * MAX_ZONES), np.nan, dtype=complex)
    found[:, :2] = k0.T
    poles = np.full(n, 2)
    # the residues' own error (their derivatives'), then the bound on the zones left out
    inexact = (np.abs(terms).max(axis=0) * rel).sum(axis=0)
    error = np.zeros(n)
    # the sequences a side: (side, branch, n); sides +1 (right) and -1 (left)
    side = np.array([1.0, -1.0])[:, None, None]
    last = np.broadcast_to(k0, (2, 2, n)).copy()
    prev = last - side * zone
    edge = np.zeros((2, n))                               # |c| of the last zone a side
    pending = np.flatnonzero(clean)
    reachable = np.ones(n, dtype=bool)
    for m in range(1, MAX_ZONES + 1):
        if not pending.size:
            break
        Op = np.broadcast_to(Omega[pending], (2, 2, pending.size))
        guess = 2 * last[..., pending] - prev[..., pending]
        k, settled = pole_count.settle(module, params, Op, v, guess, d)
        # the poles of the last four zones (every pending frequency has as many found)
        recent = found[pending, max(0, poles[pending[0]] - 16):poles[pending[0]]]
        k, settled = pole_count.reseed(module, params, Op, v, guess, k, settled, recent, d)
        terms, rel, ok = _terms(module, params, Op, v, k, d, heads)
        inexact[pending] += (np.abs(terms).max(axis=0) * rel).sum(axis=(0, 1))
        good = (ok & settled).all(axis=(0, 1))
        clean[pending] &= good
        found[pending[:, None], poles[pending, None] + np.arange(4)] = k.reshape(4, -1).T
        poles[pending] += 4
        zone_sum = terms.sum(axis=2) * phase[:, None]     # (heads, side, p)
        total[:, pending] += zone_sum.sum(axis=1)
        size = np.abs(zone_sum).max(axis=0)               # (side, p)
        # terms falling at least like m^-3: the rest of a side is below |c_M| M / 2, and the
        # zone a side beyond the counted box (see below) adds at most |c_M| more
        bound = (np.maximum(size, edge[:, pending]) * (m / 2 + 1)).sum(axis=0)
        edge[:, pending] = size
        error[pending] = bound + inexact[pending]
        prev[..., pending], last[..., pending] = last[..., pending], k
        scale = np.abs(total[:, pending]).max(axis=0)
        more = good & (error[pending] > epsrel * scale)
        # a tolerance the bound (~ M^-3) would not meet by MAX_ZONES: the quadrature's
        hopeless = more & (m >= ZONES) & (error[pending] * (m / MAX_ZONES)**3 > epsrel * scale)
        reachable[pending[hopeless]] = False
        pending = pending[more & ~hopeless]
    met = error <= epsrel * np.abs(total).max(axis=0)
    sure = np.flatnonzero(clean & met)
    used = int(poles.max(initial=2))           # the columns any frequency filled
    clean[sure] = pole_count.all_found(module, params, Omega[sure], v, found[sure, :used], d)
    # where a sequence jumped over a pole, or a start went astray: every zone afresh
    retry = np.flatnonzero(~clean & reachable)
    reached = max(ZONES, int(np.max((poles[retry] - 2) // 4, initial=0)))
    # where the zones the sequences reached were too few for the tolerance: twice as many
    for zones in (reached, min(2 * reached, MAX_ZONES)):
        for s in range(0, retry.size, SCAN_BLOCK):
            at = retry[s:s + SCAN_BLOCK]
            total[:, at], error[at], poles[at], clean[at] = _scan(
                module, params, Omega[at], v, zones, d, heads, phase, epsrel)
        retry = retry[~clean[retry]]
    values = total[cols].T
    met = error <= epsrel * np.abs(values).max(axis=1)
    redo = np.flatnonzero(~clean | ~met)
    panels = np.zeros(n, dtype=int)
    if redo.size:
        q = moving_response(module, params, Omega[redo], v, (x0,), sidebands, epsrel=epsrel)
        values[redo], error[redo], panels[redo] = q.values, q.error, q.panels
        poles[redo] = 0
    converged = error <= epsrel * np.abs(values).max(axis=1)
    return MovingResponse(values=values, error=error, panels=panels, converged=converged,
                          poles=poles)


def _scan(module, params, Omega, v, zones, d, heads, phase, epsrel):
    """The harmonics from the poles of zones ``|m| <= zones`` found afresh: from both at-rest
    roots at two frequencies across each zone (those ``Omega - v k`` at ``k = (m + o)
    2 pi / d``, ``o = -1/4, 1/4``; a third start at ``o = 0`` found no more poles on the
    catalog track at 80 and 120 m/s), the duplicates dropped.  Returns the sums
    ``(heads, n)``, the error bound, the poles summed and whether the count confirmed
    them."""
    zone = 2 * np.pi / d
    n = Omega.size
    line = zone * (np.arange(-zones, zones + 1)[:, None] + np.array([-1, 1]) / 4)
    kappa = pole_count.at_rest_roots(module, params, Omega[:, None, None] - v * line + 0j, Omega, d)
    seeds = kappa + np.round((line - kappa.real) / zone) * zone      # the copy on the line
    seeds = np.moveaxis(seeds, 0, -1).reshape(n, -1)
    Om = np.broadcast_to(Omega[:, None], seeds.shape)
    k, settled = pole_count.settle(module, params, Om, v, seeds, d)
    k = np.where(settled, k, np.nan)
    k = np.take_along_axis(k, np.argsort(k.real, axis=1), axis=1)
    for lag in (1, 2, 3):
        twin = np.abs(k[:, lag:] - k[:, :-lag]) < 1e-7 * zone
        k[:, lag:][twin] = np.nan
    k = np.take_along_axis(k, np.argsort(k.real, axis=1), axis=1)
    keep = np.isfinite(k.real)
    # the terms at the poles kept only (the rest of the rows is padding)
    terms = np.zeros((len(heads),) + k.shape, dtype=complex)
    rel, ok = np.zeros(k.shape), np.ones(k.shape, dtype=bool)
    if keep.any():
        terms[:, keep], rel[keep], ok[keep] = _terms(module, params, Om[:, :k.shape[1]][keep],
                                                     v, k[keep], d, heads)
    terms = terms * phase[:, :, None]
    total = terms.sum(axis=2)
    inexact = np.where(keep, np.abs(terms).max(axis=0) * rel, 0).sum(axis=1)
    # the outermost zones a side, as in the zone-by-zone sum
    which = np.round(k.real / zone)
    size = [np.abs(np.where(keep & (which == j), terms, 0).sum(axis=2)).max(axis=0)
            for j in (-zones, -zones + 1, zones - 1, zones)]
    error = (np.maximum(size[0], size[1]) + np.maximum(size[2], size[3])) * (zones / 2 + 1)
    error = error + inexact
    clean = (ok | ~keep).all(axis=1) & (error <= epsrel * np.abs(total).max(axis=0))
    sure = np.flatnonzero(clean)
    clean[sure] = pole_count.all_found(module, params, Omega[sure], v, k[sure], d)
    return total, error, keep.sum(axis=1), clean
