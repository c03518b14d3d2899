"""Exact derivatives of the moving-contact receptance with respect to every track parameter.

The generated module of a track gives the derivatives of its moving-frame coefficients with
respect to each parameter (``moving_stack_gradient``: sympy's derivatives of the same
expressions).  At every pole ``r`` (a simple root of ``D = det K'``) the stack's entries and
their derivatives are evaluated, and the tridiagonal determinant -- linear in each diagonal
entry ``K'_jj`` (cofactor ``theta_{j-1} phi_{j+1}``, leading times trailing minor) and each
coupling ``q_j = z_j^2 d_j d_{j+1}`` (cofactor ``-theta_{j-1} phi_{j+2}``) -- gives
``D_p(r)``, ``D'_p(r)`` and the rail numerator's ``N_p(r)`` without expanding anything;
implicit differentiation (``r_p = -D_p(r) / D'(r)``) then gives

    d/dp [N(r) / D'(r)] = (N_p(r) + N'(r) r_p) / D'(r) - N(r) (D'_p(r) + D''(r) r_p) / D'(r)^2,

so that ``d alpha / dp = 2 pi i sum_{Im r > 0} d/dp Res_r`` -- the receptance's residue sum
differentiated term by term; the Green's function at an offset ``xi`` adds ``i xi Res r_p``
to each term (:meth:`PoleGradient.greens_gradient`), and the passage's contact forces follow
through the contact solve (:mod:`fourtrack.runtime.passage.sensitivities`).  Exact up to
rounding: tested
against fourth-order central differences to 1e-8 of each derivative's largest value for
every parameter of the one-, two- and three-layer catalog tracks at rest and at 80 m/s, and
of ``simulate``'s contact forces for the slab track (1e-8); for the four-layer
``slab_track_hbl`` (its roots continued on the continued fraction) the differences themselves
limit the check to ``|error| p <= 1e-8 max |G|``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.track import polynomials, stack
from fourtrack.runtime.track import roots as _roots
from fourtrack.runtime.track.receptance import REAL_AXIS_TOL, pole_expansion

if TYPE_CHECKING:     # annotations only: Track itself calls receptance_gradient
    from fourtrack.runtime.track.track import Track


@dataclass(frozen=True)
class ReceptanceGradient:
    """``alpha / (2 pi)`` (m/N) and its derivatives with respect to every parameter.

    Attributes
    ----------
    values : ndarray (n_Omega,)
    gradient : ndarray (n_params, n_Omega)
        ``d (alpha / 2 pi) / d p`` in m/N per unit of ``p`` (SI).
    names : tuple of str
        The parameters, in the order of the track's parameter table.
    """

    values: np.ndarray
    gradient: np.ndarray
    names: tuple[str, ...]


def _entries(ms: stack.MovingStack, Omega: np.ndarray, v: float, track: Track,
             names: tuple[str, ...], roots: np.ndarray):
    """At the roots (B, m), as (value, k-derivative) pairs: the stack's diagonal entries
    ``a_j = K'_jj``, the couplings ``q_j = z_j^2 d_j d_{j+1}`` and ``d_0``, and their
    parameter derivatives as pieces ``((indices, (value, k-derivative)), factor)`` over only
    the parameters each depends on (arrays (len, B, m); a ``q_j`` has one piece per entry it
    is made of, with the factor that entry enters with)."""
    a, d, z = ms.diagonal, ms.scales, ms.supports
    grads = track.module.moving_stack_gradient(Omega, v, track.params)
    B = Omega.size

    def flat(x):
        return np.ascontiguousarray(np.broadcast_to(x, (B,) + np.shape(x)[-1:])).astype(complex)

    def at(poly):
        return _jet(flat(poly), roots)

    def tangent(group: int, j: int):
        idx = [i for i, n in enumerate(names)
               if n in grads and grads[n][group][j] is not None]
        if not idx:
            empty = np.zeros((0,) + roots.shape, complex)
            return np.zeros(0, int), (empty, empty)
        arr = np.array([flat(grads[names[i]][group][j]) for i in idx])
        return np.array(idx), polynomials.horner(arr, roots)

    av = [at(x) for x in a]
    dv = [at(x) for x in d]
    zv = [at(x) for x in z[:len(a) - 1]]
    ta = [[(tangent(0, j), None)] for j in range(len(a))]
    td = [tangent(1, j) for j in range(len(d))]
    tz = [tangent(2, j) for j in range(len(z))]
    qv, tq = [], []
    for j in range(len(a) - 1):
        zz = _jmul(zv[j], zv[j])
        dd = _jmul(dv[j], dv[j + 1])
        qv.append(_jmul(zz, dd))
        # q_p = (2 z d_j d_{j+1}) z_p + (z^2 d_{j+1}) d_j,p + (z^2 d_j) d_{j+1},p: each
        # source's tangent with the (B, m) factor it enters with
        tq.append([(tz[j], _product(zv[j], dd, 2.0)), (td[j], _product(zz, dv[j + 1])),
                   (td[j + 1], _product(zz, dv[j]))])
    return av, ta, qv, tq, dv[0], td[0]


def _jet(c: np.ndarray, z: np.ndarray):
    """Value, first and second derivative of polynomials ``c`` (B, d+1) at ``z`` (B, m)."""
    p = np.broadcast_to(c[:, :1], z.shape).astype(complex)
    dp, ddp = np.zeros_like(p), np.zeros_like(p)
    for i in range(1, c.shape[-1]):
        ddp = ddp * z + 2 * dp
        dp = dp * z + p
        p = p * z + c[:, i:i + 1]
    return p, dp, ddp


def _jmul(x, y):
    """The jet (value, first, second derivative) of a product of two jets."""
    return (x[0] * y[0], x[1] * y[0] + x[0] * y[1],
            x[2] * y[0] + 2 * x[1] * y[1] + x[0] * y[2])


def _determinant_jet(a, q):
    """The jets of ``phi_0 = det K'`` and ``phi_1`` at the roots (value, first and second
    k-derivative), by the continuant recurrence."""
    n = len(a)
    one, zero = np.ones_like(a[0][0]), np.zeros_like(a[0][0])
    phi = [None] * (n + 2)
    phi[n], phi[n + 1] = (one, zero, zero), (zero, zero, zero)
    for j in range(n - 1, -1, -1):
        first = _jmul(a[j], phi[j + 1])
        if j < n - 1:
            second = _jmul(q[j], phi[j + 2])
            first = tuple(f - g for f, g in zip(first, second, strict=True))
        phi[j] = first
    return phi[0], phi[1]


def _minors(a: list[np.ndarray], q: list[np.ndarray], first: int):
    """Leading minors ``theta_j`` of the rows ``first..j`` and trailing minors ``phi_j`` of
    rows ``j..n-1`` of the tridiagonal stack at the roots, with their k-derivatives:
    ``theta[j + 1]`` holds rows ``first..j`` (``theta[first] = 1``), ``phi[j]`` rows
    ``j..n-1`` (``phi[n] = 1``, ``phi[n + 1] = 0``).  ``a``, ``q``: (value, k-derivative)."""
    n = len(a)
    one, zero = np.ones_like(a[0][0]), np.zeros_like(a[0][0])
    phi = [None] * (n + 2)
    phi[n], phi[n + 1] = (one, zero), (zero, zero)
    for j in range(n - 1, -1, -1):
        (aj, daj), (p1, dp1), (p2, dp2) = a[j][:2], phi[j + 1], phi[j + 2]
        qj, dqj = q[j][:2] if j < n - 1 else (zero, zero)
        phi[j] = (aj * p1 - qj * p2, daj * p1 + aj * dp1 - dqj * p2 - qj * dp2)
    theta = [None] * (n + 1)
    theta[first] = (one, zero)
    prev = (zero, zero)
    for j in range(first, n):
        (aj, daj), (t1, dt1), (t2, dt2) = a[j][:2], theta[j], prev
        qj, dqj = q[j - 1][:2] if j > first else (zero, zero)
        prev = theta[j]
        theta[j + 1] = (aj * t1 - qj * t2, daj * t1 + aj * dt1 - dqj * t2 - qj * dt2)
    return theta, phi


def _trailing_tangent(a, ta, q, tq, theta, phi, first: int, P: int, shape):
    """``d phi_first / dp`` and its k-derivative at the roots, (P, B, m): the trailing
    determinant is linear in each ``a_j`` (cofactor ``theta_{j-1} phi_{j+1}``) and each
    ``q_j`` (cofactor ``-theta_{j-1} phi_{j+2}``).  ``ta[j]``, ``tq[j]``: lists of
    ``((indices, (value, k-derivative)), factor)`` pieces, a factor ``None`` meaning 1."""
    out = np.zeros((P,) + shape, complex)
    dout = np.zeros((P,) + shape, complex)
    n = len(a)
    for j in range(first, n):
        pieces = [(t, factor, _product(theta[j], phi[j + 1])) for t, factor in ta[j]]
        if j < n - 1:
            cof = _product(theta[j], phi[j + 2], -1.0)
            pieces += [(t, factor, cof) for t, factor in tq[j]]
        for (idx, (tv, tdv)), factor, (c, dc) in pieces:
            if not idx.size:
                continue
            if factor is not None:
                c, dc = _product((c, dc), factor)
            rows = _rows(idx)
            out[rows] += tv * c
            dout[rows] += tdv * c + tv * dc
    return out, dout


def _rows(idx: np.ndarray):
    """A slice for a contiguous run of indices (a view, no copy), else the indices."""
    if idx.size and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def _product(x, y, sign: float = 1.0):
    """(value, k-derivative) of ``sign x y`` (of jets or pairs: the first two components)."""
    return sign * x[0] * y[0], sign * (x[1] * y[0] + x[0] * y[1])


@dataclass(frozen=True)
class PoleGradient:
    """The rail's poles and residues and their parameter derivatives, at every frequency.

    ``roots`` (B, m), ``residues`` (B, m), ``d_residues`` and ``d_roots`` (P, B, m) with
    respect to ``names``.  With ``upper_only`` only the poles above the real axis are kept
    (enough for ``xi >= 0``)."""

    roots: np.ndarray
    residues: np.ndarray
    d_residues: np.ndarray
    d_roots: np.ndarray
    names: tuple[str, ...]

    def _sides(self, xi: np.ndarray):
        upper = self.roots.imag > 0
        for on_side, mask, sign in ((xi >= 0, upper, 1.0), (xi < 0, ~upper, -1.0)):
            if np.any(on_side):
                yield on_side, mask, sign

    def greens(self, xi: np.ndarray) -> np.ndarray:
        """``G_rail(xi)`` (m/N), shape ``(B, *xi.shape)``."""
        xi = np.asarray(xi, dtype=float)
        flat = xi.reshape(-1)
        out = np.zeros((self.roots.shape[0], flat.size), complex)
        for on_side, mask, sign in self._sides(flat):
            E = np.exp(1j * self.roots[:, :, None] * flat[None, None, on_side])
            c = np.where(mask, self.residues, 0)
            out[:, on_side] = sign * 1j * np.einsum("bm,bmx->bx", c, E)
        return out.reshape((self.roots.shape[0],) + xi.shape)

    def greens_gradient(self, xi: np.ndarray) -> np.ndarray:
        """``d G_rail(xi) / dp``, shape ``(P, B, *xi.shape)``: each term ``Res e^{i r xi}``
        differentiated, ``(dRes + i xi Res dr) e^{i r xi}``."""
        xi = np.asarray(xi, dtype=float)
        flat = xi.reshape(-1)
        out = np.zeros((len(self.names), self.roots.shape[0], flat.size), complex)
        for on_side, mask, sign in self._sides(flat):
            x = flat[on_side]
            E = np.exp(1j * self.roots[:, :, None] * x[None, None, :])        # (B, m, X)
            dres = np.where(mask, self.d_residues, 0)
            rdr = np.where(mask, self.residues * self.d_roots, 0)
            out[:, :, on_side] = sign * 1j * (
                np.einsum("pbm,bmx->pbx", dres, E)
                + 1j * x * np.einsum("pbm,bmx->pbx", rdr, E))
        return out.reshape((len(self.names), self.roots.shape[0]) + xi.shape)


def pole_gradient(track: Track, Omega: np.ndarray, v: float,
                  parameters: tuple[str, ...] | None = None,
                  upper_only: bool = False) -> PoleGradient:
    """The rail's poles, residues and their exact parameter derivatives (module docstring)."""
    Omega = np.atleast_1d(np.asarray(Omega)).astype(complex)
    names = tuple(track.module.PARAMETERS) if parameters is None else tuple(parameters)
    unknown = [n for n in names if n not in track.module.PARAMETERS]
    if unknown:
        raise checks.InputValueError(f"receptance_gradient: unknown parameters {unknown}")
    module, params = track.module, track.params
    ms = stack.MovingStack.of(module, Omega, v, params)
    degree = ms.degree()
    if degree > _roots.EXPANDED_DEGREE:
        # a deep stack: roots continued along the frequencies on the continued fraction
        roots = ms.roots(degree)
    else:
        roots = _roots.continued_roots(ms.expanded()[1][..., -degree - 1:])
    if np.any(np.abs(roots.imag) <= REAL_AXIS_TOL * np.abs(roots)):
        pole_expansion(module, params, Omega, v)   # raises its message (undamped track)
    if upper_only:
        # the poles above the real axis (G at xi >= 0): half of them at every frequency
        upper = roots.imag > 0
        if np.all(upper.sum(axis=1) == degree // 2):
            roots = roots[upper].reshape(Omega.size, degree // 2)
    # the entries and their tangents at the roots
    av, tav, qv, tqv, d0v, td0 = _entries(ms, Omega, v, track, names, roots)
    # N = d_0 phi_1 and D = phi_0 with their k-derivatives, from the entries' values (no
    # expanded coefficients: accurate for deep stacks too)
    (_, D1, D2), (p1, dp1, _) = _determinant_jet(av, qv)
    N, dN = d0v[0] * p1, d0v[1] * p1 + d0v[0] * dp1
    P, shape = len(names), roots.shape
    theta0, phi = _minors(av, qv, 0)
    Dp, D1p = _trailing_tangent(av, tav, qv, tqv, theta0, phi, 0, P, shape)
    # the rail's numerator d_0 phi_1: phi_1's tangent from the minors of rows 1..n-1
    if len(av) > 1:
        theta1, _ = _minors(av, qv, 1)
        phi1p, _ = _trailing_tangent(av, tav, qv, tqv, theta1, phi, 1, P, shape)
    else:
        phi1p = np.zeros((P,) + shape, complex)
    Np = d0v[0] * phi1p
    idx, (tv, _) = td0
    if idx.size:
        Np[_rows(idx)] += tv * phi[1][0]
    inv = 1.0 / D1
    R = N * inv                                       # the residues
    rp = -Dp * inv                                    # r_p = -D_p / D'
    # d Res / dp = (N_p + N' r_p - R (D'_p + D'' r_p)) / D'
    dres = (Np - R * D1p + rp * (dN - R * D2)) * inv
    return PoleGradient(roots=roots, residues=R, d_residues=dres, d_roots=rp, names=names)


def receptance_gradient(track: Track, Omega: np.ndarray, v: float,
                        parameters: tuple[str, ...] | None = None) -> ReceptanceGradient:
    """``alpha / (2 pi)`` at the moving contact and its exact parameter derivatives (with
    respect to ``parameters``, by default all of the track's parameter table)."""
    Omega = checks.frequencies("receptance_gradient", Omega).astype(complex)
    v = float(checks.real("receptance_gradient", "v", v, "m/s"))
    g = pole_gradient(track, Omega, v, parameters, upper_only=True)
    upper = g.roots.imag > 0
    values = 1j * np.where(upper, g.residues, 0).sum(axis=-1)
    gradient = 1j * np.where(upper, g.d_residues, 0).sum(axis=-1)
    return ReceptanceGradient(values=values, gradient=gradient, names=g.names)
