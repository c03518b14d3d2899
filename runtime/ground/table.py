"""The ground's stiffness under a track, tabulated over the wavenumber–frequency plane.

A passage over an irregularity needs ``K_g(k, omega)`` (:func:`~fourtrack.runtime.ground.stiffness.
equivalent_stiffness`) wherever its wavenumber quadrature goes, ``omega = Omega - v k`` for
every frequency ``Omega`` of the moving frame: millions of points, each a strip integral.
:class:`StiffnessTable` computes it once on a grid and interpolates.

The grid's coordinates are ``log |omega|`` (rows) and ``u = log(|k| / |omega|)``, minus the
log of the phase velocity (columns).  The ground's free waves travel at phase velocities
between the fastest P wave and the slowest Rayleigh wave, so their features (``~ xi`` wide
in ``u`` for a damping ratio ``xi``) stand at the same columns in every row, where the
columns are dense (:data:`WAVE_DENSITY` ``/ xi`` per unit ``u``; :data:`BASE_DENSITY`
elsewhere).  Rows are :data:`HIGH_ROWS` per unit ``log omega`` from a quarter of the layers'
first resonance (``omega_1 = c_s / max(b, h_top)``) up, fewer below.  Beyond the grid:

* ``u > u_hi = QUASI_STATIC_MARGIN - log c_s`` (waves much shorter than the slowest shear
  wave): the quasi-static
  stiffness ``K_g(k, 0+)`` (hysteretic damping acting), a table in ``log k``; the inertia
  left out is ``(omega / (c_s k))^2 < exp(-2 QUASI_STATIC_MARGIN)``;
* ``u < u_lo = -log(1.25 c_p) - LONG_WAVE_MARGIN`` (waves much longer than the fastest P
  wave): ``K_g`` at the first column, which it approaches like ``k^2``;
* ``|omega|`` above the last row (``omega_max``): ``K_g`` grows like ``|omega|`` at a given
  phase velocity (a strip many wavelengths wide radiates like a dashpot), so the last row is
  scaled; only a track's response far above its ground-borne range reads it;
* ``|omega|`` below the first row: the first row, at the same ``k``.

Interpolation is cubic (Lagrange, four nodes) in each coordinate.  Accuracy against
:func:`~fourtrack.runtime.ground.stiffness.equivalent_stiffness` itself on soil profile 3 with 5 %
damping: ``tests/test_ground_passage.py`` (stated in :meth:`StiffnessTable.build`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground import layers
from fourtrack.runtime.ground import stiffness as ground

#: Columns per unit ``u``: everywhere, and ``WAVE_DENSITY / xi`` more among the free waves.
BASE_DENSITY, WAVE_DENSITY = 12.0, 3.0
#: Rows per unit ``log omega``: far below the layers' first resonance ``omega_1 = c_s /
#: max(b, h_top)`` (under ``omega_1 / 100``), below it (under ``omega_1 / 4``), and above.
FAR_ROWS, LOW_ROWS, HIGH_ROWS = 4.0, 8.0, 32.0
#: How far (in ``u``) the columns reach beyond the free waves, on each side.
QUASI_STATIC_MARGIN, LONG_WAVE_MARGIN = 6.0, 6.0
#: The lowest row (rad/s): below it the ground is the first row's (a region the quadrature
#: meets only at wavenumbers below ``OMEGA_MIN / v``).
OMEGA_MIN = 1e-4


def _density(x: np.ndarray, parts: Sequence[tuple[float, float, float]], base: float
             ) -> np.ndarray:
    """A node density: ``base`` plus ``extra`` on each ``(lo, hi, extra)`` interval."""
    out = np.full(x.shape, base)
    for lo, hi, extra in parts:
        out = out + extra * ((x >= lo) & (x <= hi))
    return out


def _nodes(lo: float, hi: float, parts, base: float) -> np.ndarray:
    """Nodes from ``lo`` to ``hi`` spaced by the density (:func:`_density`)."""
    x = np.linspace(lo, hi, 20001)
    rho = _density(x, parts, base)
    S = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(x))])
    n = max(int(np.ceil(S[-1])) + 1, 4)
    return np.interp(np.linspace(0.0, S[-1], n), S, x)


def _stencil(nodes: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first of the four nodes around each ``x`` and the cubic Lagrange weights (..., 4)."""
    i = np.clip(np.searchsorted(nodes, x, side="right") - 2, 0, nodes.size - 4)
    X = np.stack([nodes[i + a] for a in range(4)], axis=-1)
    w = np.ones(X.shape)
    for a in range(4):
        for b in range(4):
            if a != b:
                w[..., a] *= (x - X[..., b]) / (X[..., a] - X[..., b])
    return i, w


@dataclass(frozen=True)
class StiffnessTable:
    """``K_g(k, omega)`` (N/m^2, the whole strip's) on the ``(log |omega|, u)`` grid, and the
    quasi-static ``K_g(k, 0+)`` on ``log k``; call it to interpolate (module docstring)."""

    log_omega: np.ndarray        # (R,) rows
    u: np.ndarray                # (U,) columns, u = log(|k| / |omega|)
    values: np.ndarray           # (R, U) complex; NaN beyond the rows' reach in k
    log_k: np.ndarray            # (Q,) the quasi-static table's nodes
    quasi_static: np.ndarray     # (Q,) complex
    u_lo: float
    u_hi: float
    k_max: float
    k_reach: float

    @classmethod
    def build(cls, profile: Sequence[layers.SoilLayer], width: float, k_max: float,
              omega_max: float, k_reach: float | None = None, k_min: float = 1e-7
              ) -> StiffnessTable:
        """The table for a contact ``width`` (m) serving ``|k| <= k_max`` (rad/m) and
        ``|omega| <= omega_max`` (rad/s; above, the last row scaled).  Out to ``k_reach``
        (default ``k_max``) the stiffness at ``k_max`` is scaled like the quasi-static one,
        ``K_g(k, omega) ~ K_g(k_max, omega) K_g(k, 0+) / K_g(k_max, 0+)``: for wavenumbers
        where a track's bending stiffness leaves the ground's no part in its response (off by
        up to 30 % at 40 rad/m and 1000 rad/s on profile 3, where the Mezher rail's
        sensitivity ``d ln f / d ln K_g`` is 1.4e-5).

        Accuracy (``tests/test_ground_passage.py``, profile 3 with 5 % damping, 3 m contact):
        within 1e-3 of :func:`~fourtrack.runtime.ground.stiffness.equivalent_stiffness` below 300
        rad/s and within 5e-3 above, to ``omega_max`` (seen 6e-4 and 3.5e-3; the strip's
        edge waves ripple ``K_g`` at high frequency by a few parts in a thousand, which the
        rows resolve only in part); 2-3 % above ``omega_max``, where the last row is
        scaled.  A track's rail feels these errors reduced by its own stiffness: its moving
        Green's functions are within 3e-5 of a quadrature with the exact ``K_g``.
        """
        b = 0.5 * checks.real("StiffnessTable", "width", width, "m")
        k_max = float(k_max)
        omega_max = max(float(omega_max), 10 * OMEGA_MIN)
        xi = min(layer.damping_ratio for layer in profile)
        c_fast = max(layer.pressure_wave_speed for layer in profile)
        c_slow = min(layer.shear_wave_speed for layer in profile)
        top = profile[0]
        h_top = top.thickness if np.isfinite(top.thickness) else 0.0
        # columns: dense among the free waves, the skirt of their near field lighter
        band_lo, band_hi, near = -np.log(1.25 * c_fast), -np.log(0.8 * c_slow), \
            -np.log(0.4 * c_slow)
        u_lo, u_hi = band_lo - LONG_WAVE_MARGIN, -np.log(c_slow) + QUASI_STATIC_MARGIN
        dense = WAVE_DENSITY / xi
        u = _nodes(u_lo, u_hi, [(band_lo, band_hi, dense), (band_hi, near, 0.3 * dense)],
                   BASE_DENSITY)
        h = np.diff(u)
        u = np.concatenate([u[0] - h[:2][::-1].cumsum()[::-1], u, u[-1] + h[-2:].cumsum()])
        # rows: denser above the layers' first resonances
        w_res = c_slow / max(b, h_top)
        lw_lo, lw_hi, lw_res = np.log(OMEGA_MIN), np.log(omega_max), np.log(w_res)
        lw = _nodes(lw_lo, lw_hi, [(lw_res - np.log(100.0), lw_hi, LOW_ROWS - FAR_ROWS),
                                   (lw_res - np.log(4.0), lw_hi, HIGH_ROWS - LOW_ROWS)],
                    FAR_ROWS)
        step = np.diff(lw)
        lw = np.concatenate([lw[0] - step[:2][::-1].cumsum()[::-1], lw,
                             lw[-1] + step[-2:].cumsum()])
        w = np.exp(lw)
        K = np.exp(lw[:, None] + u[None, :])                         # (R, U) wavenumbers
        # the nodes any stencil of a point with |k| <= k_max can touch
        valid = K <= 2.5 * k_max
        n_points = int(valid.sum())
        resources.check("the ground's stiffness table", resources.BASELINE + 16.0 * (
            w.size * 600 * 8 * 4 + n_points * 40),
            {"frequencies": f"{w.size} (up to {omega_max:.4g} rad/s)",
             "points": f"{n_points}"},
            "Lower the passage's highest frequency (f_max, tolerance) or the speed.")
        table = ground.FlexibilityTable.build(profile, 2 * b, w, 2.5 * k_max)
        rows = np.broadcast_to(np.arange(w.size)[:, None], K.shape)[valid]
        values = np.full(K.shape, np.nan, dtype=complex)
        values[valid] = ground.strip_stiffness(profile, table, rows, K[valid], b)
        # the quasi-static table, in log k
        k_reach = max(k_max, float(k_reach or 0.0))
        log_k = _nodes(np.log(k_min), np.log(2.5 * k_reach), [], BASE_DENSITY)
        qs_table = ground.FlexibilityTable.build(profile, 2 * b,
                                                 np.array([ground.QUASI_STATIC]),
                                                 2.5 * k_reach)
        qs = ground.strip_stiffness(profile, qs_table, np.zeros(log_k.size, int),
                                     np.exp(log_k), b)
        return cls(lw, u, values, log_k, qs, float(u_lo), float(u_hi), k_max, k_reach)

    def __call__(self, k, omega) -> np.ndarray:
        """``K_g`` at ``(k, omega)`` (broadcast; ``|k| <= k_reach``), N/m^2."""
        k, omega = np.broadcast_arrays(np.asarray(k, float), np.asarray(omega, float))
        kk, w = np.abs(k).reshape(-1), np.abs(omega).reshape(-1)
        if kk.size and kk.max() > self.k_reach * (1 + 1e-12):
            raise ValueError(f"StiffnessTable: |k| = {kk.max():g} rad/m is beyond the table's "
                             f"reach, {self.k_reach:g} rad/m")
        out = np.empty(kk.shape, complex)
        w = np.maximum(w, np.exp(self.log_omega[2]))
        qs = np.log(np.maximum(kk, 1e-300)) - np.log(w) > self.u_hi
        if np.any(qs):
            out[qs] = self._quasi_static(kk[qs])
        d = ~qs
        if np.any(d):
            kd = np.minimum(kk[d], self.k_max)
            lw_top = self.log_omega[-3]
            lw = np.log(w[d])
            scale = np.exp(np.maximum(lw - lw_top, 0.0))
            i, wr = _stencil(self.log_omega, np.minimum(lw, lw_top))
            j, wu = _stencil(self.u, np.maximum(np.log(np.maximum(kd, 1e-300)) - lw, self.u_lo))
            rows = i[:, None, None] + np.arange(4)[None, :, None]
            cols = j[:, None, None] + np.arange(4)[None, None, :]
            out[d] = scale * np.einsum("pa,pb,pab->p", wr, wu, self.values[rows, cols])
            far = kk[d] > self.k_max
            if np.any(far):
                sub = out[d]
                sub[far] *= self._quasi_static(kk[d][far]) / self._quasi_static(
                    np.array([self.k_max]))
                out[d] = sub
        out = np.where(omega.reshape(-1) < 0, np.conj(out), out)
        return out.reshape(k.shape)

    def _quasi_static(self, k: np.ndarray) -> np.ndarray:
        j, wt = _stencil(self.log_k, np.log(np.maximum(k, np.exp(self.log_k[0]))))
        return np.einsum("pa,pa->p", wt, self.quasi_static[j[:, None] + np.arange(4)])


