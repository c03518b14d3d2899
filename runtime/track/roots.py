"""Roots of many polynomials at once: companion eigenvalues, continuation, Aberth polishing.

The poles of a track's moving-frame kernel are the roots in ``k`` of ``det K'(k, Omega - v k)``
for every frequency.  Two sources of a polynomial's values are used:

- its expanded coefficients (``stack.assemble``), which give starting values through the
  eigenvalues of the scaled companion matrix; for a deep stack the coefficients span many
  decades and the roots they determine are accurate only to a few digits;
- its values and logarithmic derivative computed from the stack's entries by the continued
  fraction (``stack.MovingStack.log_derivative``), which are accurate to rounding for any
  depth.  Aberth–Ehrlich iterations on those values polish all roots of a polynomial together
  and keep them distinct (each root is repelled by the others), so starting values from the
  companion matrix or from neighbouring frequencies converge to the true, distinct roots.

Along a long axis of frequencies the roots move continuously: companion eigenvalues are
computed at every ``STRIDE``-th frequency only and interpolated between them as starting
values; a frequency whose iteration does not converge gets its own companion solve.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: Frequencies between the companion solves of the continuation.
STRIDE = 32
#: Highest degree whose roots and residues are taken from the expanded coefficients (the
#: catalog's stacks of up to two beams: 1e-13 relative against 30-digit quadrature).
EXPANDED_DEGREE = 8
#: Relative step after which an Aberth iteration has converged: near simple roots the error
#: after a step of relative size ``d`` is of order ``d^3`` (cubic convergence), so the root
#: after a step below ``RTOL`` is exact to rounding, provided the steps are shrinking (which
#: the iteration also requires).
RTOL = 1e-6


def newton(coeffs: np.ndarray, roots: np.ndarray, steps: int, rtol: float = 0.0
           ) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``steps`` Newton steps on every root of the polynomials ``coeffs`` (N, n+1).

    With ``rtol > 0`` a polynomial leaves the iteration once all its steps are below
    ``rtol`` times its largest root.  Returns the roots and the last step of each.
    """
    n = coeffs.shape[-1] - 1
    roots = np.array(roots, dtype=complex)
    step = np.zeros_like(roots)
    active = np.arange(roots.shape[0])
    tol = rtol * np.abs(roots).max(axis=1, keepdims=True)
    for _ in range(steps):
        z, c = roots[active], coeffs[active]
        p = np.repeat(c[:, :1], n, axis=1).astype(complex)
        dp = np.zeros_like(p)
        for i in range(1, n + 1):
            dp = dp * z + p
            p = p * z + c[:, i, None]
        d = np.where(dp != 0, p / np.where(dp != 0, dp, 1), 0)
        roots[active] = z - d
        step[active] = d
        if rtol:
            busy = np.any(np.abs(d) > tol[active], axis=1)
            active = active[busy]
            if active.size == 0:
                break
    return roots, step


def companion_roots(den: np.ndarray) -> np.ndarray:
    """Roots in ``k`` of the polynomials ``den`` (N, n+1), highest power first.

    Scales ``k = k0 s`` so that the leading and constant coefficients have equal magnitude (the
    roots are then O(1) and the companion eigenvalues well conditioned), one LAPACK call per
    polynomial, two Newton steps on the scaled polynomial against the eigensolver's error.
    """
    n = den.shape[-1] - 1
    monic, k0 = scaled_monic(den)
    companion = np.zeros(den.shape[:-1] + (n, n), dtype=complex)
    companion[..., 0, :] = -monic[..., 1:]
    idx = np.arange(n - 1)
    companion[..., idx + 1, idx] = 1.0
    roots = np.linalg.eigvals(companion)
    polished = newton(monic.reshape(-1, n + 1), roots.reshape(-1, n), 2)[0]
    return polished.reshape(roots.shape) * k0[..., None]


def scaled_monic(den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The monic polynomials in ``s = k / k0`` of ``den`` (..., n+1) and the scales ``k0``
    that give them leading and constant coefficients of equal magnitude.

    Formed in logarithms: a deep stack's ``k0^n`` alone overflows (degree 128 and up), while
    the scaled coefficients are moderate by construction."""
    n = den.shape[-1] - 1
    size = np.abs(den)
    with np.errstate(divide="ignore"):
        logs = np.log(size)
    log_k0 = (logs[..., -1] - logs[..., 0]) / n
    log_k0 = np.where(np.isfinite(log_k0), log_k0, 0.0)
    phase = np.divide(den, size, out=np.zeros(den.shape, dtype=complex), where=size > 0)
    power = np.arange(n + 1)
    monic = (phase / phase[..., :1]) * np.exp(logs - logs[..., :1]
                                              - power * log_k0[..., None])
    return monic, np.exp(log_k0)


def continued_roots(den: np.ndarray) -> np.ndarray:
    """Roots of the polynomials ``den`` (N, n+1) along a long first axis, from coefficients.

    Companion eigenvalues every ``STRIDE`` polynomials, Newton on the scaled polynomials for
    the others from interpolated guesses, all at once.  A polynomial whose iteration did not
    converge to ``n`` distinct roots that add up to ``-a_{n-1}`` (Vieta) falls back to its own
    companion solve, so the result never depends on the guesses.  Accurate where the
    coefficients determine the roots well: the shallow stacks (degree ``<= EXPANDED_DEGREE``).
    """
    N, n = den.shape[0], den.shape[-1] - 1
    if N < 4 * STRIDE or n < 2:
        return companion_roots(den)
    coeffs, k0 = scaled_monic(den)
    solved = np.arange(0, N, STRIDE)
    if solved[-1] != N - 1:
        solved = np.append(solved, N - 1)
    anchors = companion_roots(coeffs[solved])
    guess = interpolated_guesses(solved, anchors, N)
    roots, step = newton(coeffs, guess, 8, rtol=1e-14)
    scale = np.abs(roots).max(axis=1)
    gap = np.abs(roots[:, :, None] - roots[:, None, :])
    gap[:, np.arange(n), np.arange(n)] = np.inf
    ok = (np.all(np.abs(step) <= 1e-12 * scale[:, None], axis=1)
          & (gap.min(axis=(1, 2)) > 1e-8 * scale)
          & (np.abs(roots.sum(axis=1) + coeffs[:, 1]) <= 1e-11 * np.abs(roots).sum(axis=1)))
    ok[solved] = True
    if not np.all(ok):
        roots[~ok] = companion_roots(coeffs[~ok])
    roots[solved] = anchors
    return roots * k0[:, None]


def interpolated_guesses(solved: np.ndarray, anchors: np.ndarray, N: int) -> np.ndarray:
    """Starting roots for rows ``0 .. N-1`` from the roots ``anchors`` at rows ``solved``.

    Linear interpolation between neighbouring anchors whose roots pair up one to one by
    proximity; the nearest anchor where they do not.
    """
    n = anchors.shape[1]
    left, right = anchors[:-1], anchors[1:]
    pair = np.abs(left[:, :, None] - right[:, None, :]).argmin(axis=2)
    matched = np.take_along_axis(right, pair, axis=1)
    one_to_one = np.all(np.sort(pair, axis=1) == np.arange(n), axis=1)
    q = np.arange(N)
    seg = np.clip(np.searchsorted(solved, q, side="right") - 1, 0, solved.size - 2)
    frac = ((q - solved[seg]) / (solved[seg + 1] - solved[seg]))[:, None]
    nearest = np.where(frac < 0.5, left[seg], right[seg])
    return np.where(one_to_one[seg][:, None], left[seg] + frac * (matched[seg] - left[seg]),
                    nearest)


LogDerivative = Callable[[np.ndarray, np.ndarray], np.ndarray]


def aberth(log_derivative: LogDerivative, roots: np.ndarray, steps: int = 30
           ) -> tuple[np.ndarray, np.ndarray]:
    """Aberth–Ehrlich iterations on all roots (N, n) of N polynomials at once.

    ``log_derivative(rows, z)`` gives ``p'(z) / p(z)`` of the polynomials ``rows`` at the points
    ``z`` (len(rows), n).  A polynomial leaves the iteration once all its steps are below
    ``RTOL`` times its largest root.  Returns the roots and a flag per polynomial: converged
    to distinct roots.
    """
    roots = np.array(roots, dtype=complex)
    N, n = roots.shape
    active = np.arange(N)
    converged = np.zeros(N, dtype=bool)
    last = np.full(N, np.inf)
    for _ in range(steps):
        z = roots[active]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            w = 1.0 / log_derivative(active, z)              # p / p'
            diff = z[:, :, None] - z[:, None, :]
            diff[:, np.arange(n), np.arange(n)] = np.inf
            step = w / (1.0 - w * (1.0 / diff).sum(axis=2))
        step = np.where(np.isfinite(step), step, 0.0)
        roots[active] = z - step
        scale = np.abs(roots[active]).max(axis=1)
        size = np.abs(step).max(axis=1) / scale
        done = (size <= RTOL) & (size < 1e-3 * last[active])
        last[active] = size
        converged[active[done]] = True
        active = active[~done]
        if active.size == 0:
            break
    gap = np.abs(roots[:, :, None] - roots[:, None, :])
    gap[:, np.arange(n), np.arange(n)] = np.inf
    distinct = gap.min(axis=(1, 2)) > 1e-8 * np.abs(roots).max(axis=1) if n > 1 else True
    return roots, converged & distinct & np.all(np.isfinite(roots), axis=1)


def bisect(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray,
           fa: np.ndarray, args: np.ndarray, rtol: float = 1e-12) -> np.ndarray:
    """Roots of the real ``fun(x, args)`` in brackets ``[a, b]`` where it changes sign
    (``fa = fun(a, args)``), all at once by bisection to ``rtol`` of ``b``."""
    for _ in range(60):
        mid = 0.5 * (a + b)
        fm = fun(mid, args)
        left = np.sign(fm) == np.sign(fa)
        a, fa = np.where(left, mid, a), np.where(left, fm, fa)
        b = np.where(left, b, mid)
        if np.all(b - a <= rtol * b):
            break
    return 0.5 * (a + b)


def largest_real_root(fun: Callable[[np.ndarray, np.ndarray], np.ndarray], x: np.ndarray,
                      args: np.ndarray) -> np.ndarray:
    """The largest root of the real ``fun(x, args)`` per row on the ascending grids ``x``
    (rows, n) (``args`` (rows,)), NaN where there is none: every sign change refined by
    :func:`bisect`, kept where ``|fun|`` falls to it (a root), not where it grows (a pole
    of ``fun``, where it changes sign too)."""
    val = fun(x, args[:, None])
    rows, cols = np.nonzero(np.sign(val[:, 1:]) * np.sign(val[:, :-1]) < 0)
    root = bisect(fun, x[rows, cols], x[rows, cols + 1], val[rows, cols], args[rows])
    true = np.abs(fun(root, args[rows])) < np.minimum(np.abs(val[rows, cols]),
                                                      np.abs(val[rows, cols + 1]))
    largest = np.full(args.size, -np.inf)
    np.maximum.at(largest, rows[true], root[true])
    return np.where(np.isfinite(largest), largest, np.nan)
