"""Adaptive Gauss–Kronrod quadrature over the real line for many integrands at once.

Each of ``n`` integrands (one per frequency) peaks at its own places, so a subdivision shared
by all (``scipy.integrate.quad_vec``) would refine everywhere for everyone.  Here every
integrand has its own panels: all start on a common grid in ``theta`` (``k = k_s tan theta``
maps the real line onto ``(-pi/2, pi/2)``; an integrand decaying like ``1/k^2`` becomes
bounded), every panel is integrated by the 15-point Kronrod rule with the embedded 7-point
Gauss rule as its error estimate, and only the (integrand, panel) pairs whose estimate
exceeds their share of the tolerance are bisected, all of them in one vectorized call per
round.  Accuracy: the returned ``error`` is the sum of the panels' ``|K15 - G7|`` (a
conservative estimate: the Kronrod value is used); the loop stops when it is below
``epsrel`` times the largest value of each integrand (or ``epsabs``), or after ``rounds``
bisections, or when a round would evaluate more than ``MAX_PANELS`` panels (about half a
minute of work), and then says so through ``converged``.  The panels' bookkeeping is checked
against the memory budget before anything is allocated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import resources

#: The most (integrand, panel) pairs one refinement round may evaluate.
MAX_PANELS = 2_000_000

# 15-point Kronrod nodes on [-1, 1] and weights, with the 7-point Gauss weights embedded
_XK = np.array([0.991455371120812639, 0.949107912342758525, 0.864864423359769073,
                0.741531185599394440, 0.586087235467691130, 0.405845151377397167,
                0.207784955007898468, 0.0])
_WK = np.array([0.022935322010529225, 0.063092092629978553, 0.104790010322250184,
                0.140653259715525919, 0.169004726639267903, 0.190350578064785410,
                0.204432940075298892, 0.209482141084727828])
_WG = np.array([0.129484966168869693, 0.279705391489276668, 0.381830050505118945,
                0.417959183673469388])
X15 = np.concatenate([-_XK[:-1], _XK[::-1]])
W15 = np.concatenate([_WK[:-1], _WK[::-1]])
W7 = np.zeros(15)
W7[1:14:2] = np.concatenate([_WG[:-1], _WG[::-1]])


@dataclass(frozen=True)
class Integral:
    """``values`` ``(n, n_out)``, ``error`` ``(n,)`` (absolute, max over the outputs),
    ``panels`` ``(n,)`` used per integrand, ``converged`` ``(n,)``."""

    values: np.ndarray
    error: np.ndarray
    panels: np.ndarray
    converged: np.ndarray


def integrate_real_line(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], n: int,
                        k_scale: float, epsrel: float = 1e-6, epsabs: float = 0.0,
                        start: int = 48, rounds: int = 24, max_pairs: int = 200_000,
                        k_max: float | None = None) -> Integral:
    """``int f_i(k) dk`` over the real line for ``i < n`` (or over ``|k| <= k_max``).

    ``fun(index, k)`` gets integrand indices ``(m,)`` and wavenumbers ``(m, 15)`` and
    returns ``(m, 15, n_out)``.  With ``k_max`` the panels are uniform in ``k`` itself (for
    integrands that oscillate like ``exp(i k d)``: ``start`` panels of ``2 k_max / start``),
    and the caller accounts for the tails.  ``max_pairs`` caps the panels evaluated in one
    call (memory).
    """
    resources.check("the wavenumber quadrature", 3 * 8.0 * n * max(start, MAX_PANELS / max(n, 1))
                    + 16.0 * 15 * 40 * max_pairs,
                    {"integrands (frequencies)": str(n), "panels to start": str(start)},
                    "compute fewer frequencies at a time")
    span = np.pi if k_max is None else 2 * k_max
    linear = k_max is not None
    edges = (np.linspace(-np.pi / 2, np.pi / 2, start + 1) if not linear
             else np.linspace(-k_max, k_max, start + 1))

    def evaluate(idx, lo, hi):
        val, err = _panels(fun, idx, lo, hi, k_scale, max_pairs, linear)
        return err, lambda keep: _sum_by(idx[keep], val[keep], n)

    return _adaptive(evaluate, n, edges, span, epsrel, epsabs, rounds)


def _adaptive(evaluate, n, edges, span, epsrel, epsabs, rounds) -> Integral:
    """The refinement loop: ``evaluate(idx, lo, hi)`` gives every panel's error estimate
    ``(p,)`` and a function of a mask of the panels that sums their values per integrand
    ``(n, n_out)`` (only the panels kept are summed: with ``epsrel = 0`` the others' values
    are never needed); a panel is kept when its integrand has met its tolerance or the panel
    its share of it (by length), else bisected."""
    idx = np.repeat(np.arange(n), edges.size - 1)
    lo, hi = np.tile(edges[:-1], n), np.tile(edges[1:], n)
    accepted, error, panels = 0, np.zeros(n), np.zeros(n, dtype=int)
    for round_ in range(rounds + 1):
        err, total = evaluate(idx, lo, hi)
        pending_err = error + _sum_by(idx, err, n)
        if epsrel:
            pending = accepted + total(np.ones(idx.size, dtype=bool))
            tol = np.maximum(epsrel * np.max(np.abs(pending), axis=1), epsabs)
        else:
            tol = np.broadcast_to(np.asarray(epsabs, dtype=float), (n,))
        done = pending_err <= tol
        # the rest of an integrand's budget, shared among its panels by their length
        share = (tol - error)[idx] * (hi - lo) / span
        last = round_ == rounds or 2 * np.count_nonzero(~(done[idx] | (err <= share))) > MAX_PANELS
        keep = done[idx] | (err <= share) | last
        accepted = accepted + total(keep)
        error += _sum_by(idx[keep], err[keep], n)
        panels += _sum_by(idx[keep], np.ones(np.count_nonzero(keep), dtype=int), n)
        if keep.all():
            break
        split = ~keep
        mid = (lo[split] + hi[split]) / 2
        idx = np.repeat(idx[split], 2)
        lo = np.column_stack([lo[split], mid]).ravel()
        hi = np.column_stack([mid, hi[split]]).ravel()
    tol = np.maximum(epsrel * np.max(np.abs(accepted), axis=1), epsabs)
    return Integral(values=accepted, error=error, panels=panels, converged=error <= tol)


def _sum_by(idx: np.ndarray, val: np.ndarray, n: int) -> np.ndarray:
    """``out[i] = sum of val[idx == i]`` for ``idx`` sorted (the panels stay ordered by their
    integrand through every bisection): segment sums, far faster than ``np.add.at``."""
    out = np.zeros((n,) + val.shape[1:], dtype=val.dtype)
    if idx.size:
        starts = np.flatnonzero(np.concatenate([[True], idx[1:] != idx[:-1]]))
        out[idx[starts]] = np.add.reduceat(val, starts, axis=0)
    return out


def _panels(fun, idx, lo, hi, k_scale, max_pairs, linear):
    vals, errs = [], []
    for s in range(0, idx.size, max_pairs):
        a, b = lo[s:s + max_pairs], hi[s:s + max_pairs]
        mid, half = (a + b) / 2, (b - a) / 2
        theta = mid[:, None] + half[:, None] * X15[None, :]
        if linear:
            k, jac = theta, np.broadcast_to(half[:, None], theta.shape)
        else:
            k = k_scale * np.tan(theta)
            jac = k_scale / np.cos(theta) ** 2 * half[:, None]
        f = fun(idx[s:s + max_pairs], k) * jac[..., None]
        kron = (W15 @ f)                  # (p, c): BLAS, several times einsum's speed
        gauss = (W7 @ f)
        vals.append(kron)
        errs.append(np.max(np.abs(kron - gauss), axis=1))
    return np.concatenate(vals), np.concatenate(errs)


def _filon_matrix(nodes: np.ndarray) -> np.ndarray:
    """``C`` with ``ell_j(t) = sum_m C[m, j] P_m(t)``: the Lagrange polynomials of ``nodes``
    in the Legendre basis."""
    V = np.polynomial.legendre.legvander(nodes, nodes.size - 1)
    return np.linalg.inv(V)


_C15, _C7 = _filon_matrix(X15), _filon_matrix(X15[1::2])
#: Picks the 7 Gauss nodes out of the 15 Kronrod nodes.
_S7 = np.eye(15)[1::2]
#: ``P_m`` at the Kronrod nodes, ``(15, 15)``; the degrees the Gauss rule's interpolant misses.
_P15 = np.polynomial.legendre.legvander(X15, 14)
_HIGH = np.arange(7, 15)


def filon_weights(omega: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``int_-1^1 ell_j(t) exp(i omega t) dt`` for every ``omega`` (any shape): ``(...,
    nodes)``.  ``exp(i omega t) = sum_m (2m+1) i^m j_m(omega) P_m(t)`` (spherical Bessel
    functions) and ``int P_m P_n = 2 / (2m+1) delta_mn``, so the weight is ``sum_m C[m, j]
    2 i^m j_m(omega)``: exact for polynomials of the nodes' degree, whatever ``omega``."""
    from scipy.special import spherical_jn

    m = np.arange(C.shape[0])
    jm = spherical_jn(m, np.asarray(omega, dtype=float)[..., None])
    return (2 * (1j ** m) * jm) @ C


def integrate_oscillating(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], n: int,
                          xis: np.ndarray, edges: np.ndarray, epsrel: float = 1e-6,
                          epsabs: float | np.ndarray = 0.0, rounds: int = 30,
                          max_pairs: int = 20_000) -> Integral:
    """``int f_i(k) exp(i k xi) dk`` over ``edges[0] <= k <= edges[-1]`` for every ``xi`` of
    ``xis`` (m) at once: ``values`` of shape ``(n, len(xis) * n_out)``, ``xi`` major.

    ``fun(index, k)`` returns the smooth parts ``f`` ``(m, 15, n_out)`` only.  Each panel is
    integrated by Filon's idea: ``f`` interpolated at the 15 Kronrod nodes (and the 7 Gauss
    nodes, for the error estimate) and the oscillating factor integrated exactly against the
    interpolant (:func:`filon_weights`), so the panels follow the smoothness of ``f``, not
    the oscillation ``exp(i k xi)``: a wheel 20 m away costs no more than one at 2 m.  The
    estimate is ``|K15 - G7|`` of the two Filon rules, the largest over the ``xi`` and the
    outputs (conservative: the Kronrod value is used; tested against brute-force panels).
    With more ``xi`` than eight it is bounded from above instead of computed at every
    ``xi``: in the Legendre basis ``f = sum_m c_m P_m`` (``m <= 14``) the two rules differ
    only on ``m >= 7``, so ``|K15 - G7| <= sum_m |c_m| max_xi |D_m(xi)|`` (``D_m`` the
    rules' difference on ``P_m``): eight numbers a panel and output instead of one per
    ``xi`` (a train's 135 wheel separations; ``tests/test_sleeper_passing.py`` checks the
    bound against the estimate at every ``xi``).
    ``epsabs`` (per integrand) lets the caller measure the tolerance against a larger
    integral than these.
    """
    xis = np.asarray(xis, dtype=float)
    resources.check("the oscillating wavenumber quadrature",
                    16.0 * max_pairs * (15 * (1 + 2 * xis.size) + 2 * xis.size) * 8
                    + 3 * 8.0 * MAX_PANELS,
                    {"field points xi": str(xis.size), "integrands": str(n)},
                    "ask for fewer field points at a time")
    weights: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    by_coefficients = xis.size > _HIGH.size

    def rules(width):
        """Kronrod's Filon weights ``(x, 15)`` for the panels of half-width ``width``, their
        difference to Gauss's and that difference's largest size on each Legendre
        polynomial ``P_7 .. P_14`` over the ``xi`` (the bound above): the panels' widths
        are the first grid's halved, a few distinct ones, each computed once (a spherical
        Bessel call costs more than a panel)."""
        if width not in weights:
            k15 = filon_weights(width * xis, _C15)
            diff = filon_weights(width * xis, _C7) @ _S7 - k15
            weights[width] = k15, diff, np.max(np.abs(diff @ _P15[:, _HIGH]), axis=0)
        return weights[width]

    def evaluate(idx, lo, hi):
        """Every panel's error now (it decides what is kept); the values of the kept panels
        later, from the smooth parts kept meanwhile (``15 c`` numbers a panel against the
        values' ``x c``), summed per integrand as they are made: the values of a bisected
        panel are never formed."""
        chunks, errs = [], []
        for s in range(0, idx.size, max_pairs):
            a, b = lo[s:s + max_pairs], hi[s:s + max_pairs]
            mid, half = (a + b) / 2, (b - a) / 2
            f = fun(idx[s:s + max_pairs], mid[:, None] + half[:, None] * X15[None, :])
            c = f.shape[-1]
            if s == 0:      # the round's smooth parts are kept until its values are summed
                resources.check("the oscillating wavenumber quadrature's panels",
                                resources.BASELINE + 16.0 * 15 * c * idx.size * 1.5,
                                {"panels this round": str(idx.size), "columns": str(c)},
                                "ask for a looser tolerance or fewer frequencies at a time")
            widths, which = np.unique(half, return_inverse=True)
            err = np.empty(a.size)
            groups = []
            for u, width in enumerate(widths):
                sel = np.flatnonzero(which == u)
                fs = np.moveaxis(f[sel], 1, 0).reshape(15, -1)            # (15, p c)
                # |exp(i mid xi)| = 1: the difference needs no phase
                if by_coefficients:
                    size = rules(width)[2] @ np.abs(_C15[_HIGH] @ fs)     # (p c,)
                    err[sel] = half[sel] * np.max(size.reshape(sel.size, -1), axis=1)
                else:
                    d = (rules(width)[1] @ fs).reshape(xis.size, sel.size, -1)
                    err[sel] = half[sel] * np.sqrt(np.max(d.real**2 + d.imag**2, axis=(0, 2)))
                groups.append((s + sel, mid[sel], width, fs))
            chunks.extend(groups)
            errs.append(err)

        def total(keep):
            out = np.zeros((n, xis.size, c), dtype=complex)
            for at, mid, width, fs in chunks:
                kept = keep[at]
                if not kept.any():
                    continue
                at, mid = at[kept], mid[kept]
                fs = fs.reshape(15, -1, c)[:, kept].reshape(15, -1)
                values = (rules(width)[0] @ fs).reshape(xis.size, at.size, c)
                values *= (width * np.exp(1j * xis[:, None] * mid[None, :]))[..., None]
                # segment sums along the panels (sorted by integrand), as _sum_by
                i = idx[at]
                starts = np.flatnonzero(np.concatenate([[True], i[1:] != i[:-1]]))
                out[i[starts]] += np.moveaxis(np.add.reduceat(values, starts, axis=1), 1, 0)
            return out.reshape(n, -1)

        return np.concatenate(errs), total

    return _adaptive(evaluate, n, np.asarray(edges, dtype=float), edges[-1] - edges[0],
                     epsrel, epsabs, rounds)
