"""Moving-frame Green's functions of the track: integrals over the wavenumber.

For a load moving at speed ``v`` with moving-frame frequency ``Omega``, layer ``j`` responds at
a distance ``xi`` ahead of the load with

    G_j(xi, Omega, v) = 1/(2 pi) ∫ exp(i k xi) w_j/p (k, omega = Omega - v k) dk      (m/N)

(``j = 0`` is the rail).  It gives the paper's receptance ``alpha(Omega, v) = 2 pi G_0(0)``
(eq. 33), the track matrix ``A_ij = G_0(l_j - l_i)`` (eq. 40), the rail deflection at fixed
points, the lower layers through the stack's layer ratios, and the moving dead load (eq. 22,
``Omega = 0``).

Two independent methods:

``residues`` (the fast path)
    ``w_j/p = num_j(k) / den(k)`` is rational in ``k`` with ``deg den - deg num_j >= 2``.  The
    roots of ``den`` for all frequencies at once (``runtime/track/stack.py``, ``runtime/track/roots.py``:
    continued across frequencies; for deep stacks polished on the continued fraction's values
    and with residues from the twisted factorisation of the stack) give ``G_j`` exactly by
    residues, closing the contour in the upper half-plane for ``xi >= 0`` and in the lower one
    for ``xi < 0`` (at ``xi = 0`` the arc vanishes by the degree condition).  Accuracy:
    tested against 30-digit mpmath quadrature to ``1e-10`` relative to ``max |G|`` (errors
    of 1e-15 to 1e-13 seen) for the catalog tracks and for stacks of 4 and 8 layers from 0 to
    2 kHz and 0 to 160 m/s; it degrades only when poles approach the real axis (nearly
    undamped tracks).
``quadrature`` (``runtime/track/quadrature.py``, re-exported here)
    Adaptive quadrature (``scipy.integrate.quad_vec``) over real ``k``, vectorized over
    ``Omega``, for checking and for kernels that are not rational (a foundation impedance
    supplied as a function).  Accuracy: the requested ``epsrel`` on the whole vector
    (default ``1e-10``), absolute floor ``epsabs = 1e-300`` so that the tiny receptances of
    a track (1e-10 .. 1e-6 m/N) are resolved; against the residues it agrees to 1e-8 for
    every catalog track, on and off the load (what the tests assert).

An undamped track has poles on the real ``k`` axis; the residue path refuses it with an error
that names the frequency and speed (give every Kelvin–Voigt layer some damping).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from fourtrack.runtime.checks import real_or_complex
from fourtrack.runtime.track import stack
from fourtrack.runtime.track.quadrature import greens_function_quad

__all__ = ["REAL_AXIS_TOL", "PoleExpansion", "TrackIntegralError", "greens_function",
           "greens_function_quad", "pole_expansion", "receptance"]

#: Poles with ``|Im k| <= REAL_AXIS_TOL * |k|`` count as real (undamped track).
REAL_AXIS_TOL = 1e-12


class TrackIntegralError(ValueError):
    """The wavenumber integral is not defined (poles on the real axis) for these inputs."""


@dataclass(frozen=True)
class PoleExpansion:
    """``w_j/p (k, Omega - v k) = sum_r residues[j, ..., r] / (k - roots[..., r])``.

    Attributes
    ----------
    roots : ndarray, shape (n_Omega, n)
        Poles in the complex ``k`` plane (rad/m).
    residues : ndarray, shape (n_layers, n_Omega, n)
        Residues of every layer's kernel ``w_j/p`` at every pole (m/N times rad/m).
    """

    roots: np.ndarray
    residues: np.ndarray

    def greens(self, xi: np.ndarray, layers: slice | int = 0) -> np.ndarray:
        """``G_j(xi, Omega)`` (m/N) for every frequency and offset.

        Returns shape ``(n_Omega, *xi.shape)`` for one layer, ``(n_layers, n_Omega,
        *xi.shape)`` for a slice of layers.  Repeated offsets (to 1e-12 m) are evaluated once; each
        offset sums only the poles of the half-plane the contour closes in (where
        ``exp(i r xi)`` decays): upper for ``xi >= 0``, lower for ``xi < 0``.
        """
        xi = np.asarray(xi, dtype=float)
        res = self.residues[layers]
        # offsets that differ by less than 1e-12 m (rounding of l_j - l_i) are one offset
        uniq, inverse = np.unique(np.round(xi.reshape(-1), 12), return_inverse=True)
        out = np.zeros(res.shape[:-1] + uniq.shape, dtype=complex)
        upper = self.roots.imag > 0
        for on_side, mask, sign in ((uniq >= 0, upper, 1.0), (uniq < 0, ~upper, -1.0)):
            x = uniq[on_side]
            if x.size == 0:
                continue
            count = mask.sum(axis=1)
            if np.all(count == count[0]):
                # the usual case: as many poles on this side at every frequency; keep those
                r = self.roots[mask].reshape(mask.shape[0], -1)
                c = res[..., mask].reshape(res.shape[:-1] + (-1,))
            else:
                r = np.where(mask, self.roots, 0)
                c = np.where(mask, res, 0)
            E = np.exp(1j * r[:, :, None] * x[None, None, :])
            out[..., on_side] = sign * 1j * (c[..., None, :] @ E)[..., 0, :]
        return out[..., inverse].reshape(out.shape[:-1] + xi.shape)

    def matrix(self, positions: np.ndarray, layer: int = 0) -> np.ndarray:
        """``A_ij = G_layer(l_j - l_i)`` (eq. 40 for the rail), shape ``(n_Omega, m, m)``."""
        positions = np.asarray(positions, dtype=float)
        return self.greens(positions[None, :] - positions[:, None], layer)


def _wave_speeds_note(module: ModuleType, params: Mapping[str, float], v: float) -> str:
    """What makes the roots hard to find, in words: a speed near a Timoshenko layer's shear
    or bending wave speed (the kernel's leading coefficient vanishes there and roots run
    off to infinity), else the stack's conditioning."""
    speeds = {}
    for layer, kind in zip(module.LAYERS, module.LAYER_KINDS, strict=True):
        if kind == "timoshenko":
            p = {q: float(params.get(f"{q}_{layer}", np.nan)) for q in ("EI", "GA", "rhoA", "rhoI")}
            speeds[layer] = min(np.sqrt(p["GA"] / p["rhoA"]), np.sqrt(p["EI"] / p["rhoI"]))
    near = {n: c for n, c in speeds.items() if np.isfinite(c) and abs(v) >= 0.8 * c}
    if near:
        listed = ", ".join(f"{n} {c:.5g} m/s" for n, c in near.items())
        return (f"The speed is near or above the shear or bending wave speed of layers "
                f"{listed}, where the beam model's leading term vanishes: give a lower speed")
    return ("The stack is too ill-conditioned for double precision there: layers whose "
            "masses and stiffnesses differ by many orders of magnitude, or very many nearly "
            "identical layers; merge layers or give fewer")


def pole_expansion(module: ModuleType, params: Mapping[str, float], Omega: np.ndarray,
                   v: float) -> PoleExpansion:
    """Poles and residues of every layer's moving-frame kernel, for all ``Omega`` at once."""
    Omega = np.atleast_1d(real_or_complex(Omega))
    # v as a scalar: the coefficients of the powers of Omega are then scalars
    ms = stack.MovingStack.of(module, Omega, float(v), params)
    degree = ms.degree()
    probe = np.unique(np.linspace(0, Omega.size - 1, 5).astype(int))
    num, _ = ms.rows(probe).expanded()
    cut = max(0, num.shape[-1] - degree + 1)
    if np.any(num[..., :cut] != 0):
        raise TrackIntegralError(
            f"at v = {float(v):g} m/s the kernel w/p does not decay like 1/k^2 (numerator "
            "degree too high for the denominator): the wavenumber integral diverges")
    try:
        roots, residues = ms.poles(degree)
    except (ArithmeticError, np.linalg.LinAlgError) as exc:
        raise TrackIntegralError(
            f"{module.NAME}: the poles of the track's kernel (degree {degree} in k, "
            f"{len(module.LAYERS)} layers) were not found at v = {float(v):g} m/s, "
            f"f = {Omega.real.min() / (2 * np.pi):.6g} to {Omega.real.max() / (2 * np.pi):.6g} "
            f"Hz ({exc}). {_wave_speeds_note(module, params, float(v))}") from None
    near_real = np.abs(roots.imag) <= REAL_AXIS_TOL * np.abs(roots)
    if np.any(near_real):
        i = int(np.argmax(near_real.any(axis=-1)))
        raise TrackIntegralError(
            f"poles of the track's receptance lie on the real wavenumber axis at "
            f"f = {Omega[i] / (2 * np.pi):.6g} Hz, v = {float(v):g} m/s (k = "
            f"{roots[i][near_real[i]].real[0]:.6g} rad/m): the track is undamped there, or so "
            "lightly damped that double precision cannot tell (|Im k| <= 1e-12 |k|), or the "
            "speed is at a critical speed; give every Kelvin-Voigt layer some damping"
        )
    return PoleExpansion(roots=roots, residues=residues)


def greens_function(module: ModuleType, params: Mapping[str, float], xi: np.ndarray,
                    Omega: np.ndarray, v: float, layer: int = 0) -> np.ndarray:
    """``G_layer(xi, Omega, v)`` (m/N) by residues; shape ``(n_Omega, *xi.shape)``."""
    return pole_expansion(module, params, Omega, v).greens(xi, layer)


def receptance(module: ModuleType, params: Mapping[str, float], Omega: np.ndarray,
               v: float) -> np.ndarray:
    """Rail displacement at the moving load per unit harmonic load (m/N), by residues.

    This is the paper's ``alpha(Omega, v) / (2 pi)`` (eq. 33) and ``A_ii`` of eq. 40.
    """
    return greens_function(module, params, np.zeros(1), Omega, v)[:, 0]
