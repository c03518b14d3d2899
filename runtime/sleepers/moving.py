"""A load moving over the periodic supports: Floquet harmonics and the moving-frame integral.

A force ``F exp(i Omega t)`` passing ``x0`` (m past support 0) at ``t = 0`` at the speed ``v``
loads every support in turn the same way, one bay and ``d / v`` seconds later: the reactions
satisfy ``R_{n+1}(t + d/v) = exp(i Omega d / v) R_n(t)``.  In the transformed domain
(``omega = Omega - v k``, the rail's free receptance ``H = D / N`` of :mod:`fourtrack.runtime.sleepers.green`) this
leaves one unknown, the reaction of support 0, and the rail's deflection under the load is
``sum_n W_n exp(i (Omega + n 2 pi v / d) t)``, the Floquet harmonics::

    W_n / F = delta_n0 (1/2pi) int H dk
              - exp(i 2 pi n x0 / d) / (2 pi d) int K_s H(k) H(k + 2 pi n / d) / (1 + K_s G_hat) dk

with ``K_s = K_s(omega)`` and ``G_hat = (1/d) sum_m H(k + 2 pi m / d, omega)`` the lattice sum,
in closed form (:meth:`fourtrack.runtime.sleepers.green.RailWaves.lattice_hat` at ``z = exp(i k d)``): no harmonic is
truncated.  Summed over ``n`` (again in closed form) the deflection at ``t = 0`` at a point
``x = x0 + xi`` is::

    w(x) / F = (1/2pi) int [H exp(i k xi) - K_s H exp(-i k x0) sum_m G(x + m d) exp(-i k m d)
                            / (1 + K_s G_hat)] dk.

The integrands are smooth on the real axis (the free rail's poles cancel between the two
terms), decay like ``1/k^2`` (Timoshenko) and are integrated by composite Gauss–Legendre
quadrature (:mod:`fourtrack.runtime.sleepers.quadrature`) in ``theta`` with
``k = k_s tan(theta)``, each frequency with its own panels, all frequencies at once.  The
panels' error estimate is reported (:attr:`MovingResponse.error`); the tolerance is asked
with a safety factor of 2 because the estimate was measured up to 1.5x below the true error.
At the default ``EPSREL = 1e-6`` the harmonics' true error is below 1e-6 of the largest
(``tests/test_sleepers.py``, against a run at 1e-10).  At ``v -> 0`` the harmonics ``n != 0`` vanish and
``W_0`` tends to the receptance at rest of :mod:`fourtrack.runtime.sleepers.rest`, a second, exact method.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from fourtrack.runtime.sleepers.green import rail_receptance, rail_waves
from fourtrack.runtime.sleepers.quadrature import integrate_oscillating, integrate_real_line

#: Default relative tolerance of the wavenumber integral (of the largest output column).
EPSREL = 1e-6
#: The oscillating part of a deflection is integrated over this many Brillouin zones a side
#: (a multiple of 4: its quarter and half are panel edges).
K_TAIL_BAYS = 400
#: The share of the tolerance given to each of a deflection's three truncated integrals: with
#: the harmonics' half, their errors (the outermost one's twice) fill the tolerance.
TAIL_SHARE = 1 / 8
#: The change between the two Richardson values is multiplied by this to estimate the error
#: left in the finer one (column by column the change alone was 0.8-6x the true error; the
#: estimate, the worst column's, 13-23x: ``tests/test_sleepers.py``).
TAIL_SAFETY = 2.0
#: Relative accuracy of the point receptance that sets :func:`harmonic_transfer`'s tolerance.
SCALE_EPSREL = 1e-2


@dataclass(frozen=True)
class MovingResponse:
    """``values`` of shape ``(n_Omega, n_out)`` (m/N); per frequency the estimated absolute
    quadrature ``error`` (m/N, of the worst column), the ``panels`` used and whether the
    tolerance was met (``converged``)."""

    values: np.ndarray
    error: np.ndarray
    panels: np.ndarray
    converged: np.ndarray
    #: residues summed per frequency, where the harmonics are sums of residues
    #: (:mod:`fourtrack.runtime.sleepers.residues`); 0 where the quadrature computed them
    poles: np.ndarray | None = None


def _chunk_pairs(columns: int) -> int:
    """Panels per integrand call: about 32 MB of temporaries.  Larger calls cost more in
    fresh pages than in arithmetic (measured 3.5x slower at 20,000 panels of 77 columns)."""
    return max(100, min(20_000, int(2 ** 25 // (15 * 16 * (8 + columns)))))


def _integrands(module, params, Omega, v, k, x0s, sidebands, xis, relative=False):
    """Per ``(Omega, k)`` (both per row): the columns ``W_n`` (``n`` in ``sidebands``, load
    at ``x0s[0]``), then the deflection at every ``(x0, xi)`` pair; with ``relative`` the
    latter less the ``W_0`` integrand (what remains oscillates and is integrated in ``k``)."""
    d = float(params[module.SPACING])
    omega = Omega[:, None] - v * k
    tiny = 1e-9 * max(1.0, float(np.max(np.abs(Omega), initial=0.0))) + 1e-9
    omega = np.where(np.abs(omega) < tiny, tiny, omega)  # the free rail is singular at 0
    w = rail_waves(module, params, omega)
    N, D, Ks = [_real_if_exact(c) for c in w.N], [_real_if_exact(c) for c in w.D], w.K_s
    H = rail_receptance(N, D, k)
    regular = 1 + Ks * w.lattice_hat_regular(k)     # 1 + K_s (G_hat - H / d)
    inverse = 1 / (regular + Ks * H / d)           # 1 / (1 + K_s G_hat)
    out = np.empty(k.shape + (len(sidebands) + len(x0s) * len(xis),), dtype=complex)
    for j, n in enumerate(sidebands):
        if n == 0:
            out[..., j] = H * regular * inverse / (2 * np.pi)
        else:
            Hn = rail_receptance(N, D, k + 2 * np.pi * n / d)
            out[..., j] = (-np.exp(2j * np.pi * n * x0s[0] / d) / (2 * np.pi * d)
                           * Ks * H * inverse * Hn)
    if not (x0s and xis):
        return out
    # the point x = x0 + xi: the reactions' lattice sum is exp(i k x) L_t(k), L_t depending
    # only on where x falls in its bay, t: one L_t per distinct t and one phase per xi, not
    # one lattice sum per (x0, xi) (a profile's 122 points fall on 6 places in a bay)
    x = np.add.outer(np.asarray(x0s, dtype=float), np.asarray(xis, dtype=float)).ravel()
    ts, which = np.unique(x / d - np.floor(x / d), return_inverse=True)
    W0 = H * regular * inverse / (2 * np.pi)
    g = [(H * regular - Ks * H * L) * inverse / (2 * np.pi) for L in w.lattice_regular(k, ts)]
    phases = {xi: np.exp(1j * k * xi) for xi in set(xis)}
    j = len(sidebands)
    for c, xi in enumerate(xi for _ in x0s for xi in xis):
        out[..., j + c] = phases[xi] * g[which[c]] - (W0 if relative else 0)
    return out


def moving_response(module: ModuleType, params: Mapping[str, float], Omega: np.ndarray,
                    v: float, x0s=(0.0,), sidebands=(), xis=(),
                    epsrel: float = EPSREL) -> MovingResponse:
    """The Floquet harmonics ``W_n / F`` for ``n`` in ``sidebands`` (load at ``x0s[0]``),
    then the deflection ``w(x0 + xi) / F`` at ``t = 0`` for every ``x0`` in ``x0s`` and ``xi``
    in ``xis`` (m/N); ``Omega`` (rad/s) 1-D, ``v`` (m/s) nonzero.

    The harmonics are integrated over the whole real line (their integrands are smooth and
    decay like ``1/k^2``).  A deflection is ``W_0`` plus the integral of its difference to
    the ``W_0`` integrand, which oscillates like ``exp(i k d)`` with a ``1/k^2`` envelope:
    that one is integrated on ``|k| <= K = K_TAIL_BAYS 2 pi / d``, ``K / 2`` and ``K / 4`` in
    ``k`` (nested: one integral, three parts), and extrapolated to ``K -> infinity``
    assuming the cut tails behave like ``A / K`` (Richardson, from ``K`` and ``K / 2``); the
    error estimate adds twice the change from the extrapolation one level down (``K / 2``
    and ``K / 4``).  It is an estimate, not a bound: the tails also oscillate like
    ``exp(i K x) / K^2``, slowly where ``xi`` is small (the worst columns, ``|xi| = 0.1`` m
    of a profile: a few 1e-6 of ``W_0`` estimated, 2e-7 true, at 30 and 80 m/s).
    """
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    d = float(params[module.SPACING])
    sidebands, positions = tuple(sidebands), [(x0, xi) for x0 in x0s for xi in xis]
    n_out = len(sidebands) + len(positions)
    pairs = _chunk_pairs(n_out)
    heads = tuple(sorted(set(sidebands) | ({0} if positions else set())))

    def harmonics(index, k):
        return _integrands(module, params, Omega[index], v, k, x0s, heads, ())

    # the panels' error estimate can miss a peak that falls between the nodes of both rules:
    # measured up to 1.5x below the true error, hence a safety factor of 2 on the tolerance
    out = integrate_real_line(harmonics, Omega.size, 2 * np.pi / d, epsrel=epsrel / 2,
                              max_pairs=pairs)
    values = [out.values[:, heads.index(n)] for n in sidebands]
    error, panels, converged = out.error, out.panels.copy(), out.converged
    if positions:
        k_max = K_TAIL_BAYS * 2 * np.pi / d

        def oscillating(index, k):
            # integrand 3 i + r: frequency i on the r-th of |k| <= K / 4, K / 4 < |k| <= K / 2
            # and K / 2 < |k| <= K.  The panels start a zone wide, so each lies in one of
            # them; the others' are zero
            f = np.zeros(k.shape + (len(positions),), dtype=complex)
            region = np.searchsorted([k_max / 4, k_max / 2], np.abs(k[:, k.shape[1] // 2]))
            rows = np.flatnonzero(region == index % 3)
            if rows.size:
                f[rows] = _integrands(module, params, Omega[index[rows] // 3], v, k[rows], x0s,
                                      (), xis, relative=True)
            return f

        tol = epsrel * np.max(np.abs(out.values), axis=1)
        # the differences are small beside W_0 (3 % across a bay): their tolerance is the
        # outputs', W_0's scale, not their own
        parts = integrate_real_line(oscillating, 3 * Omega.size, 2 * np.pi / d, epsrel=0.0,
                                    epsabs=np.repeat(TAIL_SHARE * tol, 3),
                                    start=2 * K_TAIL_BAYS, max_pairs=pairs, k_max=k_max)
        a, b, c = (parts.values[r::3] for r in range(3))
        # the cut-off at K leaves -A / K (the non-oscillating 1/k^2 part of the tails) and
        # oscillating terms ~ 1/K^2: Richardson from K and K / 2, R(K) = a + b + 2 c, removes
        # the first; its change from R(K / 2) = a + 2 b, twice, estimates what is left
        tail = TAIL_SAFETY * np.max(np.abs(2 * c - b), axis=1)
        W0 = out.values[:, heads.index(0)]
        values += [W0 + a[:, j] + b[:, j] + 2 * c[:, j] for j in range(len(positions))]
        error = error + parts.error[0::3] + parts.error[1::3] + 2 * parts.error[2::3] + tail
        panels += parts.panels[0::3] + parts.panels[1::3] + parts.panels[2::3]
        converged = (converged & parts.converged[0::3] & parts.converged[1::3]
                     & parts.converged[2::3] & (error <= tol))
    return MovingResponse(values=np.stack(values, axis=-1) if values else
                          np.zeros((Omega.size, 0), complex), error=error, panels=panels,
                          converged=converged)


def _real_if_exact(c: np.ndarray) -> np.ndarray:
    """An undamped rail's coefficients at real ``omega`` are real: the shifted free rails are
    then computed in real arithmetic (four times fewer operations than complex)."""
    c = np.asarray(c) * np.ones(1)
    return c.real if not np.any(c.imag) else c


def _transfer_integrands(module, params, Omega, v, k, orders):
    """Per ``(Omega, k)``: the smooth parts of :func:`harmonic_transfer`'s integrals, columns
    ``M`` then ``S_n`` for ``n`` in ``orders`` (without ``exp(i k xi)``)."""
    d = float(params[module.SPACING])
    omega = Omega[:, None] - v * k
    tiny = 1e-9 * max(1.0, float(np.max(np.abs(Omega), initial=0.0))) + 1e-9
    omega = np.where(np.abs(omega) < tiny, tiny, omega)
    w = rail_waves(module, params, omega)
    H = rail_receptance(w.N, w.D, k)
    regular = 1 + w.K_s * w.lattice_hat_regular(k)
    den = regular + w.K_s * H / d
    out = np.empty(k.shape + (1 + len(orders),), dtype=complex)
    out[..., 0] = H * regular / den / (2 * np.pi)
    # all the shifted free rails at once (one broadcast, not a list of columns)
    s = (k[..., None] + 2 * np.pi / d * np.asarray(orders, dtype=float)) ** 2
    N, D = [_real_if_exact(c)[..., None] for c in w.N], [_real_if_exact(c)[..., None] for c in w.D]
    out[..., 1:] = (w.K_s * H / den / (2 * np.pi * d))[..., None] * (D[0] * s + D[1]) / (
        (N[0] * s + N[1]) * s + N[2])
    return out


def harmonic_transfer(module: ModuleType, params: Mapping[str, float], Omega: np.ndarray,
                      v: float, xis, orders, epsrel: float = EPSREL,
                      scale: float | None = None) -> MovingResponse:
    """The Floquet harmonics between two points riding together: a force ``F exp(i Omega
    t)`` passing ``x0`` at ``t = 0`` at ``v``, the rail at ``x0 + xi + v t`` moves

        w = F [M(xi) + sum_{n != 0} exp(i 2 pi n (x0 + xi) / d) S_n(xi) exp(i n 2 pi v t / d)]
            exp(i Omega t),

        M(xi)   = (1/2pi) int H (1 + K_s (G_hat - H/d)) / (1 + K_s G_hat) exp(i k xi) dk,
        S_n(xi) = -(1/2pi d) int K_s H(k) H(k + 2 pi n/d) / (1 + K_s G_hat) exp(i k xi) dk,

    (the terms of the deflection's closed form of the module docstring, harmonic by harmonic;
    at ``xi = 0`` the ``W_n`` above).  ``values`` ``(n_Omega, len(xis), 1 + len(orders))``:
    ``M`` then ``S_n`` for ``n`` in ``orders`` (m/N).

    Accuracy: every column by Filon panels
    (:func:`~fourtrack.runtime.sleepers.quadrature.integrate_oscillating`) on ``|k| <= K``,
    tolerance ``epsrel`` of ``|M(0)|`` at that frequency (known to ``SCALE_EPSREL`` first,
    over the whole line; or of ``scale``, m/N, where that is larger: what an inverse
    transform over the frequencies sums is an absolute error); the cut tails are bounded and
    added to ``error``: ``M(0)``'s, ``~ c / k^2``, is added in closed form (the law's error
    bounded from ``f(2K)``), ``M``'s elsewhere, ``~ c / k^2`` and oscillating, by ``2 |f(K)|
    / |xi|``, the ``S_n``'s, decaying at least like ``1/k^2``, by ``K |f(K)|``.
    """
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    d = float(params[module.SPACING])
    xis, orders = np.asarray(xis, dtype=float), tuple(int(n) for n in orders)
    ncol = 1 + len(orders)
    pairs = _chunk_pairs(ncol)

    def smooth(index, k):
        out = _transfer_integrands(module, params, Omega[index], v, k, orders)
        out[..., 1:] *= -1
        return out

    # the tolerance is measured against the point receptance |M(0)|: a rough value of it
    # (1 %, over the whole line, k = k_s tan theta) is all that is needed for that
    point = integrate_real_line(
        lambda index, k: _transfer_integrands(module, params, Omega[index], v, k, ()),
        Omega.size, 2 * np.pi / d, epsrel=SCALE_EPSREL, start=16,
        max_pairs=pairs * ncol)
    size = np.abs(point.values[:, 0]) / (1 + SCALE_EPSREL)
    scale = size if scale is None else np.maximum(size, float(scale))
    # everything on Filon panels in k (exact for xi = 0 too: the weights are then
    # Kronrod's), tolerance measured against the point receptance
    reach = (2 * max((abs(n) for n in orders), default=0) + 4) * 2 * np.pi / d
    k_max = max(K_TAIL_BAYS * 2 * np.pi / d, 4 * reach)
    fine = np.linspace(0, reach, int(round(1 * reach * d / (2 * np.pi))) + 1)
    coarse = reach * 1.5 ** np.arange(1, int(np.ceil(np.log(k_max / reach) / np.log(1.5))) + 1)
    half = np.concatenate([fine, coarse])
    edges = np.concatenate([-half[:0:-1], half])
    k_max = edges[-1]
    out = integrate_oscillating(smooth, Omega.size, xis, edges, epsrel=0.0,
                                epsabs=epsrel / 2 * scale,
                                max_pairs=max(50, pairs // (2 * xis.size + 1)))
    values = out.values.reshape(Omega.size, xis.size, ncol)
    # the cut tails.  M(0)'s (~ c / k^2) is added, c / K a side with c = K^2 f(K); with f =
    # c / k^2 + e / k^4 that leaves (2/3) e / K^3, below K |f(K) - 4 f(2K)| (= (3/4) e / K).
    # M's at xi != 0 (~ c / k^2, oscillating) are below 2 |f(K)| / |xi|; the S_n's decay at
    # least like 1/k^2 (like 1/k^4 for a Timoshenko rail) and are below K |f(K)|
    index = np.arange(Omega.size)
    ends = smooth(index, np.tile([-k_max, k_max], (Omega.size, 1)))
    beyond = smooth(index, np.tile([-2 * k_max, 2 * k_max], (Omega.size, 1)))[..., 0]
    values[:, xis == 0, 0] += k_max * ends[..., 0].sum(axis=1)[:, None]
    tail = k_max * np.max(np.abs(ends[..., 1:]), axis=(1, 2), initial=0.0)
    if np.any(xis == 0):
        tail = tail + k_max * np.abs(ends[..., 0] - 4 * beyond).sum(axis=1)
    far = np.abs(xis[xis != 0])
    if far.size:
        tail = tail + 2 * np.max(np.abs(ends[..., 0]), axis=1) / far.min()
    error = out.error + tail
    panels = point.panels + out.panels
    converged = point.converged & out.converged & (error <= epsrel * scale)
    return MovingResponse(values=values, error=error, panels=panels, converged=converged)
