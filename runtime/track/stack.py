"""The layered stack assembled from its entries: ``D1``, layer ratios, moving-frame polynomials.

A track of ``n`` layers gives a tridiagonal stack ``K'(k, omega) w = d_1 p e_1`` (row ``j`` is
layer ``j``'s transformed equation times its Timoshenko denominator ``d_j``).  The generated
module of a track gives its pieces: the diagonal ``K'_jj``, the denominators ``d_j`` and the
support impedances ``z_j``, with ``K'_{j,j+1} = -z_j d_j`` and ``K'_{j+1,j} = -z_j d_{j+1}``.
This module assembles what the integrals need, in O(n) steps vectorized over frequencies:

- the trailing minors ``phi_j = det K'[j:, j:]`` by the continuant recurrence
  ``phi_j = K'_jj phi_{j+1} - z_j^2 d_j d_{j+1} phi_{j+2}`` (``phi_n = 1``); the determinant is
  ``phi_0`` and the first-row cofactors are
  ``cof_0j = prod_{l=1..j} (z_{l-1} d_l) phi_{j+1}``, so that ``w_j / p = d_0 cof_0j / phi_0``;
- at given ``(k, omega)`` (the quadrature path, a run-time foundation impedance included) the
  same as a continued fraction of ratios ``psi_j = phi_j / phi_{j+1} = K'_jj -
  z_j^2 d_j d_{j+1} / psi_{j+1}``, which never overflows: ``D1 = psi_0 / d_0`` and
  ``w_j / w_{j-1} = z_{j-1} d_j / psi_j``;
- in the moving frame ``omega = Omega - v k`` the same recurrence on polynomials in ``k``
  (batched polynomial products) gives the numerators and the common denominator that the
  residue integration takes.

The assembly works on any numpy dtype, object arrays of exact rationals included (the tests
check it exactly).  Its degrees are the sums of the entries' degrees: a Timoshenko or
Euler–Bernoulli layer adds 4, a mass layer 2 (0 at ``v = 0``, where the leading coefficients
vanish exactly).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import ModuleType

import numpy as np

from fourtrack.runtime.track import roots as _roots
from fourtrack.runtime.track.polynomials import assemble, horner, padded, polymul


def degrees(module: ModuleType) -> tuple[tuple[int, ...], int]:
    """Degrees in ``k`` of the numerators of ``w_j / p`` and of the denominator (moving frame).

    Raises ``NotImplementedError`` for a track with a run-time foundation impedance.
    """
    if module.DIAGONAL_DEGREES is None:
        module.moving_stack(0.0, 0.0, {})  # raises the module's own message
    diag, sc, sup = module.DIAGONAL_DEGREES, module.SCALE_DEGREES, module.SUPPORT_DEGREES
    n = len(diag)
    nums, lower = [], sc[0]
    for j in range(n):
        if j:
            lower += sup[j - 1] + sc[j]
        nums.append(lower + sum(diag[j + 1:]))
    return tuple(nums), sum(diag)


#: Frequencies per chunk of :meth:`MovingStack.residues` (memory-bound array arithmetic).
RESIDUE_CHUNK = 256

#: Aberth steps allowed from companion roots (:meth:`MovingStack.roots`): a stack of 16
#: identical layers needs about 45 from roots 1e-2 off, then converges cubically.
COMPANION_STEPS = 200


def pole_seconds(n_frequencies: int, degree: int) -> float:
    """Rough time (s) of :meth:`MovingStack.poles` at ``n_frequencies`` frequencies for a
    kernel of ``degree`` in ``k`` (4 a Timoshenko layer) on the reference 2-core machine:
    ``1e-7 d^2 + 5e-13 d^5`` s a frequency (measured, 4096 frequencies of declared stacks
    of Timoshenko layers: 32, 95, 360-730 us and 17 ms for degrees 16, 32, 64 and 128; deep
    stacks of nearly identical layers need companion solves at many frequencies)."""
    return n_frequencies * (1e-7 * degree ** 2 + 5e-13 * degree ** 5)


def deep_stack_seconds(module: ModuleType, n_fft: int) -> float:
    """What a passage's FFT grid of ``n_fft`` samples spends on the poles of ``module``'s
    stack beyond a two-layer track's (s; those are in the measured rate per sample)."""
    degree, n_freq = degrees(module)[1], n_fft // 2 + 1
    return max(0.0, pole_seconds(n_freq, degree) - pole_seconds(n_freq, 8))


@dataclass(frozen=True)
class MovingStack:
    """The stack's entries in the moving frame for a batch of ``(Omega, v)``, as polynomials in k.

    ``diagonal`` and ``scales`` hold ``K'_jj`` and ``d_j`` of every layer, ``supports`` the
    ``z_j``, ``coupling`` the products ``q_j = z_j^2 d_j d_{j+1}``: arrays (B, degree + 1).
    """

    diagonal: tuple[np.ndarray, ...]
    scales: tuple[np.ndarray, ...]
    supports: tuple[np.ndarray, ...]
    coupling: tuple[np.ndarray, ...]

    @classmethod
    def of(cls, module: ModuleType, Omega: np.ndarray, v: float | np.ndarray,
           params: Mapping[str, float]) -> MovingStack:
        """Entries for the 1-D batch ``Omega`` (rad/s, real or complex) broadcast with ``v``."""
        diagonal, scales, supports = module.moving_stack(Omega, v, params)
        batch = np.broadcast_shapes(np.shape(Omega), np.shape(v))
        if len(batch) != 1:
            raise ValueError(f"MovingStack needs a 1-D batch of (Omega, v), got shape {batch}")

        def flat(ps):
            return tuple(np.ascontiguousarray(np.broadcast_to(p, batch + p.shape[-1:]))
                         for p in ps)

        diagonal, scales, supports = flat(diagonal), flat(scales), flat(supports)
        coupling = tuple(polymul(polymul(supports[j], supports[j]),
                                 polymul(scales[j], scales[j + 1]))
                         for j in range(len(diagonal) - 1))
        return cls(diagonal, scales, supports, coupling)

    def rows(self, index: np.ndarray) -> MovingStack:
        """The entries of the batch rows ``index``."""
        def take(ps):
            return tuple(p[index] for p in ps)
        return MovingStack(take(self.diagonal), take(self.scales), take(self.supports),
                           take(self.coupling))

    def degree(self) -> int:
        """The degree in ``k`` of ``det K'`` for this batch.  Leading coefficients that vanish
        identically for these inputs (the mass layers' terms that carry ``v^2``, at ``v = 0``)
        lower it; they vanish exactly, at every frequency, so a few spread rows show them."""
        B = self.diagonal[0].shape[0]
        probe = np.unique(np.linspace(0, B - 1, 5).astype(int))
        _, den = self.rows(probe).expanded()
        lead = int(np.argmax(np.any(den != 0, axis=0)))
        return den.shape[-1] - 1 - lead

    def expanded(self) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` of :func:`assemble`: expanded coefficients, for starting values."""
        return assemble(self.diagonal, self.scales, self.supports, normalise=True)

    @cached_property
    def _stacked(self) -> tuple[np.ndarray, np.ndarray]:
        """Diagonal (n, B, 5) and coupling (n-1, B, w) coefficients, zero-padded, for one
        batched evaluation of all entries."""
        empty = np.zeros((0,) + self.diagonal[0].shape[:1] + (1,), complex)
        return padded(self.diagonal), (padded(self.coupling) if self.coupling else empty)

    def _ratios(self, rows: np.ndarray | slice, z: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """``psi_j = phi_j / phi_{j+1}`` and ``psi_j'`` (n, len(rows), m) at ``z`` by the
        continued fraction ``psi_j = K'_jj - q_j / psi_{j+1}``."""
        diag, coup = self._stacked
        a, da = horner(diag[:, rows], z)
        q, dq = horner(coup[:, rows], z)
        psi, dpsi = np.empty_like(a), np.empty_like(a)
        psi[-1], dpsi[-1] = a[-1], da[-1]
        for j in range(a.shape[0] - 2, -1, -1):
            inv = 1.0 / psi[j + 1]
            psi[j] = a[j] - q[j] * inv
            dpsi[j] = da[j] - (dq[j] - q[j] * dpsi[j + 1] * inv) * inv
        return psi, dpsi

    def log_derivative(self, rows: np.ndarray | slice, z: np.ndarray) -> np.ndarray:
        """``det'(z) / det(z)`` of the batch rows ``rows`` at ``z`` (len(rows), m)."""
        psi, dpsi = self._ratios(rows, z)
        return (dpsi / psi).sum(axis=0)

    def residues(self, roots: np.ndarray) -> np.ndarray:
        """Residues of every layer's ``w_j / p`` at the simple roots (B, m) of ``det K'``.

        ``K' = diag(d) S`` with ``S`` symmetric tridiagonal, so at a root ``r`` the left null
        vector of ``K'`` is ``diag(d)^-1 u`` for the right one ``u``, and
        ``Res_j = u_0 u_j / (u^T diag(d)^-1 dK'/dk u)``.  ``u`` comes from the twisted
        factorisation (Fernando; Dhillon and Parlett): the top-down pivots ``theta_j`` and the
        bottom-up ``psi_j`` meet at the layer where ``|theta_k + psi_k - K'_kk|`` is least, and
        ``u`` is built upward with ``theta`` and downward with ``psi`` from there.  Every
        factor is then a dominant solution, so the mode shape is accurate whether the mode
        lives in the rail or in a layer deep below it.
        """
        B = roots.shape[0]
        if B > RESIDUE_CHUNK:
            # in chunks of frequencies: the (layers, chunk, roots) arrays then stay in cache
            return np.concatenate(
                [self.rows(np.arange(b, min(B, b + RESIDUE_CHUNK)))
                 .residues(roots[b:b + RESIDUE_CHUNK]) for b in range(0, B, RESIDUE_CHUNK)],
                axis=1)
        n = len(self.diagonal)
        a, da = horner(self._stacked[0], roots)
        d, dd = horner(padded(self.scales), roots)
        if n == 1:
            return (d[0] / da[0])[None]
        z, dz = horner(padded(self.supports), roots)
        # K'_{j,j+1} = -z_j d_j and K'_{j+1,j} = -z_j d_{j+1}, with their k-derivatives
        up, dup = z * d[:-1], dz * d[:-1] + z * dd[:-1]
        dn, ddn = z * d[1:], dz * d[1:] + z * dd[1:]
        q = up * dn                                                    # z_j^2 d_j d_{j+1}
        # (complex divisions dominate here: each reciprocal is formed once and reused)
        psi, theta = np.empty_like(a), np.empty_like(a)
        inv_psi, inv_theta = np.empty_like(a), np.empty_like(a)
        psi[-1], theta[0] = a[-1], a[0]
        inv_psi[-1], inv_theta[0] = 1.0 / a[-1], 1.0 / a[0]
        # (psi_0 and theta_{n-1} vanish at a root: their reciprocals are never needed)
        for j in range(n - 2, -1, -1):
            psi[j] = a[j] - q[j] * inv_psi[j + 1]
            if j:
                inv_psi[j] = 1.0 / psi[j]
        for j in range(1, n):
            theta[j] = a[j] - q[j - 1] * inv_theta[j - 1]
            if j < n - 1:
                inv_theta[j] = 1.0 / theta[j]
        gamma = np.abs(theta + psi - a)
        twist = gamma.argmin(axis=0)                                   # (B, m)
        layer = np.arange(n)[:, None, None]
        # factors u_j / u_{j-1} below the twist (psi) and u_j / u_{j+1} above it (theta)
        down = np.ones_like(a)
        down[1:] = dn * inv_psi[1:]
        upward = np.ones_like(a)
        upward[:-1] = up * inv_theta[:-1]
        u = np.ones_like(a)
        for j in range(1, n):                       # below the twist: u_j = down_j u_{j-1}
            u[j] = np.where(j > twist, down[j] * u[j - 1], 1.0)
        for j in range(n - 2, -1, -1):              # above the twist: u_j = upward_j u_{j+1}
            u[j] = np.where(j < twist, upward[j] * u[j + 1], u[j])
        u = np.where(layer == twist, 1.0, u)
        # u^T diag(d)^-1 dK'/dk u, with dK'_{j,j+1} = -(z_j d_j)', dK'_{j+1,j} = -(z_j d_{j+1})'
        inv_d = 1.0 / d
        form = (da * inv_d * u * u).sum(axis=0)
        for j in range(n - 1):
            form -= u[j] * u[j + 1] * (dup[j] * inv_d[j] + ddn[j] * inv_d[j + 1])
        return u * (u[0] / form)

    def poles(self, degree: int) -> tuple[np.ndarray, np.ndarray]:
        """Roots (B, degree) of ``det K'`` and the residues (n, B, degree) of every ``w_j / p``.

        A shallow stack (``degree <= roots.EXPANDED_DEGREE``) takes both from the expanded
        coefficients, which determine them to about 1e-13 there and cost least; a deeper
        one from the continued fraction (:meth:`roots`, :meth:`residues`), whose values stay
        accurate to rounding however far the coefficients spread.
        """
        if degree > _roots.EXPANDED_DEGREE:
            roots = self.roots(degree)
            return roots, self.residues(roots)
        num, den = self.expanded()
        den = den[:, den.shape[1] - degree - 1:]
        num = num[..., max(0, num.shape[-1] - degree - 1):]
        roots = _roots.continued_roots(den)
        # den'(r) = lead * prod_{q != r} (r - r_q): from the roots, accurate even where the
        # coefficients are large and cancel
        diff = roots[:, :, None] - roots[:, None, :]
        diff[:, np.arange(degree), np.arange(degree)] = 1.0
        dden = den[:, :1] * np.prod(diff, axis=-1)
        values = np.zeros(num.shape[:-1] + roots.shape[-1:], dtype=complex)
        for i in range(num.shape[-1]):
            values = values * roots + num[..., i, None]
        return roots, values / dden

    def roots(self, degree: int, strict: bool = True) -> np.ndarray:
        """The ``degree`` roots in ``k`` of ``det K'`` for every batch row (B, degree).

        Starting values from companion eigenvalues of the expanded determinant at every
        ``STRIDE``-th row of a long batch; the rows between are filled by halving the spacing,
        each level starting from the interpolated roots of its converged neighbours, and every
        row is polished by Aberth iterations on the continued fraction's values.  A row that
        does not converge gets its own companion solve and is polished again; if it still
        does not, ``strict`` raises ``ArithmeticError``, else the row keeps its companion
        roots (a double root, where the iteration converges slowly, is found so to about
        ``sqrt(eps)``).
        """
        B = self.diagonal[0].shape[0]
        roots = np.zeros((B, degree), dtype=complex)
        ok = np.zeros(B, dtype=bool)

        def polish(index, guess, steps=30):
            r, good = _roots.aberth(lambda i, z: self.log_derivative(index[i], z), guess, steps)
            roots[index], ok[index] = r, good

        def companion(index):
            den = self.rows(index).expanded()[1]
            return _roots.companion_roots(den[:, den.shape[1] - degree - 1:])

        step = _roots.STRIDE if B >= 4 * _roots.STRIDE and degree >= 2 else 1
        known = np.arange(0, B, step)
        if known[-1] != B - 1:
            known = np.append(known, B - 1)
        # a deep stack's companion roots can be off by 1e-2 (its coefficients spread over
        # hundreds of decades): Aberth then needs some 50 steps before converging fast; the
        # anchors are few, so they get the steps (the chains start close and need few)
        polish(known, companion(known), COMPANION_STEPS)
        # then every segment between anchors at once, one frequency at a time: each row
        # starts from its predecessor's roots extrapolated linearly (the roots keep their
        # order along a chain, so no pairing of roots between rows is needed)
        for o in range(1, step):
            rows = known[:-1] + o
            rows = rows[rows < known[1:]]
            if not rows.size:
                break
            if o == 1:
                guess, prev_ok = roots[rows - 1], ok[rows - 1]
            elif o == 2:
                guess = 2 * roots[rows - 1] - roots[rows - 2]
                prev_ok = ok[rows - 1] & ok[rows - 2]
            else:
                guess = 3 * (roots[rows - 1] - roots[rows - 2]) + roots[rows - 3]
                prev_ok = ok[rows - 1] & ok[rows - 2] & ok[rows - 3]
            guess = np.where(prev_ok[:, None], guess, roots[known[:-1][:rows.size]])
            polish(rows, guess)
        if not np.all(ok):
            bad = np.nonzero(~ok)[0]
            guess = companion(bad)
            polish(bad, guess, COMPANION_STEPS)
            if not strict:
                still = ~ok[bad]
                roots[bad[still]] = guess[still]
            elif not np.all(ok):
                raise ArithmeticError(
                    f"the poles of the track's kernel did not converge at {np.sum(~ok)} "
                    f"of {B} frequencies (degree {degree}); the stack is too ill-conditioned")
        return roots


def polynomial_coefficients(module: ModuleType, Omega: np.ndarray, v: float | np.ndarray,
                            params: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """``w_j / p = num_j(k) / den(k)`` at ``omega = Omega - v k``, for all ``Omega`` at once.

    Returns ``num`` (n_layers, ..., W) and ``den`` (..., D + 1), highest power of ``k`` first,
    numerators left-padded with zeros; ``...`` is the broadcast shape of ``Omega`` and ``v``.
    """
    diagonal, scales, supports = module.moving_stack(Omega, v, params)
    return assemble(diagonal, scales, supports)


def condensed(module: ModuleType, k: np.ndarray, omega: np.ndarray,
              params: Mapping[str, float], foundation: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``D1(k, omega)`` (N/m^2), the ratios ``w_j / w_1`` (n, ...) and the support forces.

    The support forces (N/m^2 per unit ``w_1``, compression positive, support ``j`` under
    layer ``j``) are ``z_j (w_j - w_{j+1}) / w_1``.  ``foundation`` is the foundation's
    dynamic stiffness at the same ``(k, omega)`` for a track whose last support is a run-time
    ``impedance``.  By the continued fraction: O(n), no overflow for deep stacks.
    """
    args = (k, omega, params) + (() if foundation is None else (foundation,))
    diag, scale, z = module.stack_entries(*args)
    n = diag.shape[0]
    psi = [diag[-1]]
    for j in range(n - 2, -1, -1):
        psi.insert(0, diag[j] - z[j] ** 2 * scale[j] * scale[j + 1] / psi[0])
    ratios = [np.ones_like(psi[0])]
    for j in range(1, n):
        ratios.append(ratios[-1] * z[j - 1] * scale[j] / psi[j])
    ratios = np.stack(ratios)
    below = np.concatenate([ratios[1:], np.zeros_like(ratios[:1])])
    return psi[0] / scale[0], ratios, z * (ratios - below)


def D1(module: ModuleType, k: np.ndarray, omega: np.ndarray, params: Mapping[str, float],
       foundation: np.ndarray | None = None) -> np.ndarray:
    """Condensed top-layer operator ``D1(k, omega) = p / w_1`` (N/m^2), eq. 13 generalised."""
    return condensed(module, k, omega, params, foundation)[0]


def layer_ratios(module: ModuleType, k: np.ndarray, omega: np.ndarray,
                 params: Mapping[str, float], foundation: np.ndarray | None = None
                 ) -> np.ndarray:
    """``w_j / w_1`` for every layer, stacked on a new first axis (eqs. 10–11, 14)."""
    return condensed(module, k, omega, params, foundation)[1]


def support_forces(module: ModuleType, k: np.ndarray, omega: np.ndarray,
                   params: Mapping[str, float], foundation: np.ndarray | None = None
                   ) -> np.ndarray:
    """Force per unit length (N/m^2, compression positive) in each support per unit ``w_1``."""
    return condensed(module, k, omega, params, foundation)[2]
