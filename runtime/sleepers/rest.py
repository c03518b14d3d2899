"""The rail on periodic supports at rest: receptances by the residues of the Floquet integral.

A harmonic force ``F exp(i omega t)`` on the rail at ``x0`` (m past a support, ``0 <= x0 < d``)
is carried by the free rail and by the reactions ``R_n = K_s w(n d)`` of the supports.  The
Floquet transform over the supports turns the infinite system for ``w(n d)`` into one
equation per Floquet wavenumber ``kappa``; back-transformed over the Brillouin zone
(``z = exp(i kappa d)`` on the unit circle)::

    w(x) / F = G(x - x0) - K_s (1 / 2 pi i) oint S(z; x0) S(1/z; x) / (1 + K_s G_hat(z)) dz / z

(:mod:`fourtrack.runtime.sleepers.green` for ``G``, ``S`` and ``G_hat``; ``0 <= x < d`` in the same bay).  The
integrand is rational in ``z``: its poles inside the unit circle are the free rail's
``q_j = exp(-beta_j d)`` and the two Floquet roots ``r`` of ``1 + K_s G_hat(z) = 0`` with
``|r| < 1``.  In ``u = z + 1/z`` the Floquet equation is a quadratic, so the roots are in
closed form, and the integral is the sum of four residues: exact, without quadrature, for
every frequency at once.  The Floquet roots are the track's propagation constants:
``r = exp(-gamma d)``, ``gamma`` the decay (real part, Np per m) and wavenumber of its waves.

The support must be damped (some ``c > 0``): undamped, a pass band's roots lie on the unit
circle and the response is not defined without a radiation rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime.sleepers.green import RailWaves


@dataclass(frozen=True)
class FloquetRoots:
    """The two Floquet roots ``r`` (``|r| < 1``) and ``G_hat'(r)`` at them, shape ``(2, ...)``."""

    r: np.ndarray
    dG: np.ndarray | None


def u_coefficients(w: RailWaves):
    """``q = exp(-beta d)``, ``b = a (1 - q^2)`` and ``c = 1 + q^2`` of the free rail's waves:
    ``G_hat = sum_j b_j / (c_j - q_j u)`` with ``u = z + 1/z``."""
    q = w.q
    b, c = w.a * (1 - q**2), 1 + q**2
    return q, b, c


def floquet_quadratic(w: RailWaves):
    """``(A, B, C)``: ``1 + K_s G_hat = (A u^2 + B u + C) / ((c_1 - q_1 u)(c_2 - q_2 u))``,
    every coefficient bounded (``|q| <= 1``)."""
    q, b, c = u_coefficients(w)
    Ks = w.K_s
    A = q[0] * q[1]
    B = -(c[0] * q[1] + c[1] * q[0]) - Ks * (b[0] * q[1] + b[1] * q[0])
    C = c[0] * c[1] + Ks * (b[0] * c[1] + b[1] * c[0])
    return A, B, C


def floquet_roots(w: RailWaves, derivative: bool = True) -> FloquetRoots:
    """The roots inside the unit circle of ``1 + K_s G_hat(z) = 0`` (and ``G_hat'`` at them,
    unless ``derivative`` is False: ``dG`` is then None)."""
    A, B, C = floquet_quadratic(w)
    disc = np.sqrt(B * B - 4 * A * C)
    t = -(B + np.where(np.real(np.conj(B) * disc) >= 0, disc, -disc)) / 2
    u = np.stack([t / A, C / t])
    root = np.sqrt(u * u - 4)
    big = (u + np.where(np.real(np.conj(u) * root) >= 0, root, -root)) / 2
    r = 1 / big
    if not derivative:
        return FloquetRoots(r=r, dG=None)
    q, b, c = u_coefficients(w)
    uu = r + 1 / r
    dG = np.sum((b * q)[:, None] / (c[:, None] - q[:, None] * uu[None]) ** 2, axis=0)
    return FloquetRoots(r=r, dG=dG * (1 - 1 / r**2))


def receptance_at_rest(w: RailWaves, x0: float, x: float | None = None) -> np.ndarray:
    """``w(x) / F`` (m/N) for the force at ``x0``; both in ``[0, d)``; ``x = x0`` by default.

    Symmetric in ``x`` and ``x0`` (reciprocity); ``tests/test_sleepers.py`` checks it, and
    the whole against a long finite-element rail.
    """
    x = x0 if x is None else x
    d = w.d
    if not (0 <= x0 < d and 0 <= x < d):
        raise ValueError(f"positions x0 = {x0!r}, x = {x!r} m must lie in [0, d) = [0, {d})")
    roots = floquet_roots(w)
    total = np.zeros(w.K_s.shape, dtype=complex)
    for r, dG in zip(roots.r, roots.dG, strict=True):
        total += w.lattice(r, x0) * w.lattice(1 / r, x) / (r * w.K_s * dG)
    # the free rail's residues at z = q_j give K_s * res = a_j exp(-beta_j (x - x0))
    direct = np.sum(w.a * (np.exp(-w.beta * abs(x - x0)) - np.exp(-w.beta * (x - x0))), axis=0)
    return direct - w.K_s * total


def transfer_at_rest(w: RailWaves, x0: float, x: np.ndarray) -> np.ndarray:
    """``w(x) / F`` (m/N) for the force at ``x0`` in ``[0, d)`` and field points ``x`` (m)
    anywhere on the rail; shape ``(n_omega, n_x)``.

    A field point ``m >= 1`` bays to the right adds ``z^m`` to the integrand: the Floquet
    residues gain ``r^m`` and the free rail's cancel the direct term as in the first bay.  A
    field point to the left of the force is turned into one to its right by reciprocity and a
    shift by whole bays (the supports are identical); the field point then never lies left
    of the load in its bay, so the direct term of :func:`receptance_at_rest` vanishes.  All
    field points at once (a fixed point's history needs thousands)."""
    d = w.d
    x = np.atleast_1d(np.asarray(x, dtype=float))
    left = x < x0
    m0 = np.floor(x / d)
    load = np.where(left, x - m0 * d, x0)
    field = np.where(left, x0 - m0 * d, x)
    m = np.floor(field / d)
    fb = np.clip(field - m * d, 0.0, d)
    # the load's position in its bay is x0 for every field point to its right, the field's
    # for every one to its left: each lattice sum is needed at about half the points
    u_load, i_load = np.unique(np.round(load, 12), return_inverse=True)
    u_field, i_field = np.unique(np.round(fb, 12), return_inverse=True)
    roots = floquet_roots(w)
    total = np.zeros(w.K_s.shape + x.shape, dtype=complex)
    for r, dG in zip(roots.r, roots.dG, strict=True):
        total += (_lattices(w, r, u_load)[..., i_load] * r[..., None] ** m
                  * _lattices(w, 1 / r, u_field)[..., i_field] / (r * w.K_s * dG)[..., None])
    return -w.K_s[..., None] * total


def _lattices(w: RailWaves, z: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """``S(z; x0)`` of :meth:`~fourtrack.runtime.sleepers.green.RailWaves.lattice` for every
    ``x0`` of ``xs`` (in ``[0, d]``): ``(..., len(xs))``."""
    a, beta, q = (c[..., None] for c in (w.a, w.beta, w.q))
    zz = z[None, ..., None]
    return np.sum(a * (np.exp(-beta * xs) / (1 - q * zz) + np.exp(-beta * (w.d - xs)) / (zz - q)),
                  axis=0)


def propagation_constants(w: RailWaves) -> np.ndarray:
    """``gamma`` (1/m) of the two Floquet waves: ``r = exp(-gamma d)``, ``Re gamma >= 0`` the
    decay (Np/m), ``Im gamma`` the wavenumber folded into the Brillouin zone."""
    return -np.log(floquet_roots(w, derivative=False).r) / w.d
