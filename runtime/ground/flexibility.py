"""The ground's flexibility table: ``kappa H_zz(kappa, |omega|)`` of the layered ground's
surface (:func:`~fourtrack.runtime.ground.layers.surface_flexibility`) tabulated per frequency
on wavenumbers that resolve its free waves, with a cubic on every interval, so that the
integrals over the ground (:mod:`fourtrack.runtime.ground.stiffness`) read it instead of
solving the layers again; its memory and time planned before it is built.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground.layers import (
    SoilLayer,
    flexibility_seconds,
    surface_flexibility,
)

#: The table's lowest wavenumber (rad/m): a wavelength of 6000 km.
KAPPA_MIN = 1e-6
#: The least damping ratio of a soil layer that the integrals over the ground accept.
MIN_DAMPING = 5e-3
#: Table points per unit of ``log kappa`` everywhere, and per unit of ``log kappa`` times
#: ``xi`` in the band of the ground's free waves (``xi`` the least damping ratio).
BASE_DENSITY, WAVE_DENSITY = 12.0, 7.0
#: The fraction of that density in the waves' near field, beyond the slowest Rayleigh wave.
NEAR_FIELD = 0.3
#: ``sinc^2(k_y b)`` is integrated on panels ``0.5 / b`` wide out to ``STRIP_EXTENT / b``;
#: beyond, its mean ``1 / (2 b^2 k_y^2)`` is used (the rest oscillates to ~(b k_y)^-3).
STRIP_EXTENT = 80.0
_CHUNK = 65536          # values per batched evaluation (bounded temporaries)


def _wave_band(profile: Sequence[SoilLayer], omega_abs: np.ndarray) -> tuple[np.ndarray, ...]:
    """Wavenumbers between which the ground's free waves (poles and branch points of
    ``H_zz``) lie: from the fastest P wave's to the slowest shear wave's over 0.8 (a Rayleigh
    wave is slower than its shear wave, by 0.87 .. 0.96 for Poisson ratios 0 .. 0.5); and
    the end of their near field, at the slowest shear wave's over 0.4."""
    c_fast = max(layer.pressure_wave_speed for layer in profile)
    c_slow = min(layer.shear_wave_speed for layer in profile)
    return (omega_abs / (1.25 * c_fast), omega_abs / (0.8 * c_slow),
            omega_abs / (0.4 * c_slow))


#: Frequencies of the table placed and fitted at a time (bounded temporaries).
ROWS = 256


def table_bytes(frequencies: int, nodes: int, dofs: int) -> float:
    """Peak memory (bytes) of :meth:`FlexibilityTable.build`: the table (nodes, values,
    origins, cubics: 13 numbers a point), one batch of ``H_zz`` (the layers' matrices) and
    one group of :data:`ROWS` frequencies' placement and divided differences."""
    points = frequencies * nodes
    return (resources.BASELINE + 8.0 * 14 * points + 16.0 * min(points, _CHUNK) * (
        4 * dofs ** 2 + 60) + 8.0 * min(frequencies, ROWS) * (4001 * 10 + nodes * 60))


@dataclass(frozen=True)
class FlexibilityTable:
    """``kappa H_zz(kappa, |omega_r|)`` tabulated on wavenumbers that resolve it, per frequency.

    Each row ``r`` holds the nodes ``kappa`` (rad/m, ascending, from :data:`KAPPA_MIN` to
    beyond the free waves, the layers' scale and the strip's ``STRIP_EXTENT / b``) and, on
    every interval between them, the cubic through the four nearest nodes in ``log kappa``
    (powers of ``log kappa - origin``, highest first).  The nodes follow a density (points
    per unit ``log kappa``): :data:`BASE_DENSITY` everywhere plus ``WAVE_DENSITY / xi`` in the
    band of the free waves, whose peaks are ``~ xi kappa`` wide.  Every row has as many nodes
    as the densest needs.
    """

    omega: np.ndarray        # (R,) |omega| rad/s, ascending
    kappa: np.ndarray        # (R, N)
    origin: np.ndarray       # (R, N-1)
    coef: np.ndarray         # (R, N-1, 4)

    @classmethod
    def build(cls, profile: Sequence[SoilLayer], width: float, omega: np.ndarray,
              k_max: float = 0.0) -> FlexibilityTable:
        """The table at the frequencies ``|omega|`` (rad/s; ascending, distinct) for a
        contact ``width`` (m), serving track wavenumbers up to ``k_max`` (rad/m)."""
        b = 0.5 * width
        w = np.abs(np.asarray(omega, float).reshape(-1))
        if w.size > 1 and not np.all(np.diff(w) > 0):
            raise ValueError("FlexibilityTable.build: |omega| must be ascending and distinct")
        for i, layer in enumerate(profile):
            if layer.damping_ratio < MIN_DAMPING:
                name = "the half-space" if i == len(profile) - 1 else f"layer {i + 1}"
                raise checks.InputValueError(
                    f"soil: damping_ratio = {layer.damping_ratio:g} of {name} is below "
                    f"{MIN_DAMPING:g}: the ground's free waves would be poles on the real "
                    "wavenumber axis, which the integrals over the ground cannot resolve "
                    "(their cost grows as 1 / damping); give the soil's damping (soils: "
                    "0.01 to 0.05)")
        xi = min(layer.damping_ratio for layer in profile)
        lo, hi, near = _wave_band(profile, w)
        top = profile[0]
        reach = max(1.5 * STRIP_EXTENT / b, 4.0 * float(k_max),
                    20.0 / top.thickness if np.isfinite(top.thickness) else 0.0)
        x0 = np.log(KAPPA_MIN)
        span = np.log(np.maximum(reach, 4.0 * near))[:, None] - x0    # (R, 1)
        u = np.linspace(0.0, 1.0, 4001)
        # the frequencies by groups of ROWS: every step below holds (ROWS, 4001) or (ROWS, N)
        groups = [slice(g, g + ROWS) for g in range(0, w.size, ROWS)]

        def cumulative(r: slice) -> np.ndarray:
            """The nodes' cumulative density over ``u`` (``log kappa = x0 + span u``)."""
            kap = np.exp(x0 + span[r] * u)
            band = (kap >= lo[r, None]) & (kap <= hi[r, None])
            skirt = (kap > hi[r, None]) & (kap <= near[r, None])
            density = (BASE_DENSITY + WAVE_DENSITY / xi * (band + NEAR_FIELD * skirt)) * span[r]
            return np.concatenate([np.zeros((kap.shape[0], 1)), np.cumsum(
                0.5 * (density[:, 1:] + density[:, :-1]) * np.diff(u), axis=1)], axis=1)

        n = max(max((int(np.ceil(cumulative(r)[:, -1].max())) for r in groups), default=0) + 1, 4)
        dofs = 2 * len(profile)
        resources.check("the ground's flexibility table", table_bytes(w.size, n, dofs),
                        {"frequencies": f"{w.size}", "wavenumbers per frequency": f"{n}"},
                        "Use fewer frequencies, or a soil damping ratio that is not tiny.")
        resources.check_time("the ground's flexibility table", flexibility_seconds(
            w.size * n, len(profile) - 1), {"frequencies": f"{w.size}",
                                            "wavenumbers per frequency": f"{n}",
                                            "soil layers": f"{len(profile) - 1}"},
            "Use fewer soil layers (merge layers of like stiffness) or fewer frequencies.")
        xn = np.empty((w.size, n))
        for r in groups:
            # invert every row's cumulative density at once: rows offset by 2 keep the
            # concatenated abscissae ascending
            S = cumulative(r)
            rows = 2.0 * np.arange(S.shape[0])[:, None]
            target = (np.linspace(0.0, 1.0, n)[None, :] + rows).ravel()
            xn[r] = x0 + span[r] * np.interp(target, (S / S[:, -1:] + rows).ravel(),
                                             np.broadcast_to(u, S.shape).ravel()).reshape(-1, n)
        kappa = np.exp(xn)
        values = np.empty_like(kappa, dtype=complex)
        flat_k, flat_w, flat_v = kappa.reshape(-1), np.repeat(w, n), values.reshape(-1)
        def chunk(s: int) -> None:
            sl = slice(s, s + _CHUNK)
            flat_v[sl] = flat_k[sl] * surface_flexibility(profile, flat_k[sl], flat_w[sl])

        resources.in_threads(chunk, range(0, flat_k.size, _CHUNK))
        # the cubic through nodes j0 .. j0 + 3 on interval i (j0 = i - 1, kept inside), in
        # Newton's divided differences, then as powers of y = log kappa - x_j0
        j0 = np.clip(np.arange(n - 1) - 1, 0, n - 4)
        origin, coef = np.empty((w.size, n - 1)), np.empty((w.size, n - 1, 4), complex)
        for r in groups:
            X = np.stack([xn[r, j0 + m] for m in range(4)], axis=-1)      # (ROWS, N-1, 4)
            F = np.stack([values[r, j0 + m] for m in range(4)], axis=-1)
            d1 = (F[..., 1:] - F[..., :-1]) / (X[..., 1:] - X[..., :-1])
            d2 = (d1[..., 1:] - d1[..., :-1]) / (X[..., 2:] - X[..., :-2])
            d3 = (d2[..., 1:] - d2[..., :-1]) / (X[..., 3:] - X[..., :-3])
            a, c = X[..., 1] - X[..., 0], X[..., 2] - X[..., 0]
            f0, f1, f2, f3 = F[..., 0], d1[..., 0], d2[..., 0], d3[..., 0]
            coef[r] = np.stack([f3, f2 - (a + c) * f3, f1 - a * f2 + a * c * f3, f0], axis=-1)
            origin[r] = X[..., 0]
        return cls(w, kappa, origin, coef)
