"""The ground's point-load Green's function at the surface, by fast Hankel transform.

A vertical point load ``exp(i omega t)`` on the surface of the layered ground deflects the
surface at a distance ``r`` (m) by (m/N)

    g(r, omega) = 1/(2 pi) int_0^inf kappa H_zz(kappa, omega) J_0(kappa r) dkappa,

``H_zz`` the surface flexibility (:func:`~fourtrack.runtime.ground.layers.surface_flexibility`).
Where a track presses on the ground along a line, the vibration a few tens of metres away is
a sum over that line of ``g`` averaged across the contact strip (:func:`strip_green`): one
function of ``r`` per frequency serves every point and every position along the track,
instead of the lateral integral that a point needs at every wavenumber and frequency.

How ``g`` is computed, per frequency:

* ``kappa H_zz`` is read from a :class:`FlexibilityPlane`, a table over ``(log omega, u =
  log(kappa / omega))`` like the ground stiffness's (the free waves stand at the same
  columns in every row, where the columns are dense: ``WAVE_DENSITY / xi`` per unit ``u``;
  their poles are ``xi`` wide), with the quasi-static ``kappa H_zz(kappa, 0+)`` beyond it
  (a table in ``log kappa``, then the top layer's static value ``C = (1 - nu) / mu``).
* ``kappa H_zz`` tends to ``C`` as ``kappa -> inf`` (Boussinesq), which no transform on a
  finite grid can take; ``C kappa / sqrt(kappa^2 + a^2)`` (``a = 1 / h_top``) is subtracted,
  whose transform is ``C exp(-a r) / r``, and the rest, which decays like ``kappa^-2``, is
  transformed by FFTLog (:func:`scipy.fft.fht`, Hamilton 2000) on :data:`N_LOG` points per
  unit ``log kappa`` from ``omega exp(U_FROM)`` to ``omega exp(U_TO)``: the same ``u``
  nodes in every row, so ``g`` comes out on the same ``rho = omega r`` nodes in every row.
* ``g`` between the nodes: cubic Lagrange in ``log r``.

Accuracy (``tests/test_ground_dynamic.py``): ``g`` against the static Boussinesq solution
of a half-space (1e-3, seen 5e-5 at 5 m), and its strip average summed along the track
against the package's lateral integral :func:`~fourtrack.runtime.ground.stiffness.surface_response`
(a second method) on soil profile 3 (1e-3 of a point's peak spectrum, seen 1.6e-4).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground import layers
from fourtrack.runtime.ground import stiffness as ground
from fourtrack.runtime.ground.flexibility import MIN_DAMPING
from fourtrack.runtime.ground.table import _nodes, _stencil

#: Columns of :class:`FlexibilityPlane` per unit ``u``: everywhere, and ``WAVE_DENSITY / xi``
#: more among the free waves (a pole ``xi`` wide gets ten), ``0.3`` of that in their skirt.
BASE_DENSITY, WAVE_DENSITY = 12.0, 10.0
#: Rows per unit ``log omega``: below a quarter of the layers' first resonance and above.
LOW_ROWS, HIGH_ROWS = 8.0, 32.0
#: The plane's columns reach this far (in ``u``) beyond the free waves on each side.
MARGIN = 6.0
#: The Hankel transform's nodes: ``kappa = omega exp(u)``, ``U_FROM <= u <= U_TO`` (rad/s
#: units: ``r`` from ``exp(-U_TO) / omega`` to ``exp(-U_FROM) / omega``), ``N_LOG`` per unit.
U_FROM, U_TO, N_LOG = -14.0, 6.0, 640.0


@dataclass(frozen=True)
class FlexibilityPlane:
    """``kappa H_zz(kappa, omega)`` (m^2/N per m) on rows ``log omega`` and columns ``u =
    log(kappa / omega)``, and ``kappa H_zz(kappa, 0+)`` on ``log kappa`` beyond (module
    docstring)."""

    log_omega: np.ndarray      # (R,)
    u: np.ndarray              # (U,)
    values: np.ndarray         # (R, U) complex
    log_k: np.ndarray          # (Q,) quasi-static nodes
    quasi_static: np.ndarray   # (Q,) complex
    static: complex            # the top layer's C = (1 - nu) / (mu (1 + 2 i xi))

    @classmethod
    def build(cls, profile: Sequence[layers.SoilLayer], omega_min: float, omega_max: float
              ) -> FlexibilityPlane:
        """The plane for ``omega_min <= omega <= omega_max`` (rad/s, > 0)."""
        xi = min(layer.damping_ratio for layer in profile)
        if xi < MIN_DAMPING:
            raise checks.InputValueError(
                f"soil: damping_ratio = {xi:g} is below {MIN_DAMPING:g}: the ground's "
                "free waves would be poles on the real wavenumber axis")
        c_fast = max(layer.pressure_wave_speed for layer in profile)
        c_slow = min(layer.shear_wave_speed for layer in profile)
        band_lo, band_hi = -np.log(1.25 * c_fast), -np.log(0.8 * c_slow)
        near = -np.log(0.4 * c_slow)
        u_lo, u_hi = band_lo - MARGIN, -np.log(c_slow) + MARGIN
        dense = WAVE_DENSITY / xi
        u = _nodes(u_lo, u_hi, [(band_lo, band_hi, dense), (band_hi, near, 0.3 * dense)],
                   BASE_DENSITY)
        top = profile[0]
        h_top = top.thickness if np.isfinite(top.thickness) else 0.0
        # a half-space is self-similar (kappa H depends on u alone): no resonance to resolve
        w_res = c_slow / h_top if h_top else 4.0 * omega_max
        lw_lo, lw_hi = np.log(omega_min), np.log(omega_max)
        lw = _nodes(lw_lo, lw_hi, [(np.log(w_res / 4), lw_hi, HIGH_ROWS - LOW_ROWS)],
                    LOW_ROWS)
        # two nodes beyond each end: every stencil inside the range has its four
        lw = np.concatenate([lw[0] - np.array([2, 1]) * (lw[1] - lw[0]), lw,
                             lw[-1] + np.array([1, 2]) * (lw[-1] - lw[-2])])
        u = np.concatenate([u[0] - np.array([2, 1]) * (u[1] - u[0]), u,
                            u[-1] + np.array([1, 2]) * (u[-1] - u[-2])])
        resources.check("the ground's flexibility plane", resources.BASELINE + 16.0 * (
            lw.size * u.size * (4 * (2 * len(profile)) ** 2 + 8)),
            {"frequencies": f"{lw.size}", "wavenumbers": f"{u.size}"},
            "Lower the highest frequency of the ground's response.")
        w = np.exp(lw)
        kap = np.exp(lw[:, None] + u[None, :])
        values = _kappa_h(profile, kap.ravel(), np.broadcast_to(w[:, None], kap.shape).ravel()
                          ).reshape(kap.shape)
        # quasi-static, from the plane's last column at the lowest row to far beyond the top
        # layer's thickness, where the top layer alone is left: kappa H = C
        k_far = 400.0 / h_top if h_top else np.exp(lw[0] + u[-1]) * 10
        log_k = _nodes(lw[0] + u[-1] - 1.0, np.log(k_far), [], BASE_DENSITY)
        qs = _kappa_h(profile, np.exp(log_k), np.full(log_k.size, ground.QUASI_STATIC))
        C = (1 - top.poisson_ratio) / (top.shear_modulus * (1 + 2j * top.damping_ratio))
        return cls(lw, u, values, log_k, qs, complex(C))

    def rows(self, u: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """``kappa H_zz`` at ``kappa = omega exp(u)``: the same ``u`` (1-D, ascending) for
        every frequency ``omega`` (1-D, > 0); shape ``(omega.size, u.size)``."""
        lw = np.log(omega)
        if lw.min() < self.log_omega[2] - 1e-9 or lw.max() > self.log_omega[-3] + 1e-9:
            raise ValueError("FlexibilityPlane: frequencies outside the plane's rows")
        i, wr = _stencil(self.log_omega, lw)
        rows = np.einsum("na,nau->nu", wr, self.values[i[:, None] + np.arange(4)])
        out = np.empty((omega.size, u.size), complex)
        inside = (u >= self.u[2]) & (u <= self.u[-3])
        j, wu = _stencil(self.u, u[inside])
        acc = np.zeros((omega.size, j.size), complex)
        for b in range(4):      # the four taps, each one gather (bounded temporaries)
            acc += wu[:, b] * rows[:, j + b]
        out[:, inside] = acc
        # long waves (kappa H -> kappa H(0, omega)): linear in kappa below the first column
        below = u < self.u[2]
        out[:, below] = rows[:, 2:3] * np.exp(u[below] - self.u[2])
        above = u > self.u[-3]
        if np.any(above):
            lk = (lw[:, None] + u[above][None, :]).ravel()
            qs = np.full(lk.shape, self.static)
            near = lk <= self.log_k[-3]
            jq, wq = _stencil(self.log_k, np.maximum(lk[near], self.log_k[2]))
            qs[near] = np.einsum("pb,pb->p", wq, self.quasi_static[jq[:, None] + np.arange(4)])
            out[:, above] = qs.reshape(omega.size, -1)
        return out


def _kappa_h(profile, kappa: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``kappa H_zz`` at the points, in chunks on one thread per core."""
    out = np.empty(kappa.size, complex)
    step = 65536

    def chunk(s: int) -> None:
        sl = slice(s, s + step)
        out[sl] = kappa[sl] * layers.surface_flexibility(profile, kappa[sl], omega[sl])

    resources.in_threads(chunk, range(0, kappa.size, step))
    return out


@dataclass(frozen=True)
class PointGreen:
    """``g(r, omega_m)`` (m/N) on the nodes ``rho = omega r`` (the same for every row);
    call it for any ``r`` within them (module docstring)."""

    omega: np.ndarray          # (M,) rad/s, > 0
    log_rho: np.ndarray        # (N,) uniform
    values: np.ndarray         # (M, N) complex

    def __call__(self, rows: np.ndarray, r: np.ndarray) -> np.ndarray:
        """``g`` at the radii ``r`` (m, > 0; (M', ...)) for the rows ``rows`` (M',)."""
        x = np.log(r) + np.log(self.omega[rows]).reshape((-1,) + (1,) * (r.ndim - 1))
        d = self.log_rho[1] - self.log_rho[0]
        s = (x - self.log_rho[0]) / d
        i = np.floor(s).astype(np.int64) - 1
        if i.min() < 0 or i.max() > self.log_rho.size - 4:
            raise ValueError("PointGreen: radii outside the transform's nodes")
        t = s - i - 1.0          # in [0, 1): between nodes i + 1 and i + 2
        w = (-t * (t - 1) * (t - 2) / 6, (t + 1) * (t - 1) * (t - 2) / 2,
             -(t + 1) * t * (t - 2) / 2, (t + 1) * t * (t - 1) / 6)
        row = np.asarray(rows).reshape((-1,) + (1,) * (r.ndim - 1))
        out = np.zeros(r.shape, complex)
        for a in range(4):      # gathered in place: no copy of the rows' values
            out += w[a] * self.values[row, i + a]
        return out


def point_green(plane: FlexibilityPlane, omega: np.ndarray, h_top: float, c_s: float
                ) -> PointGreen:
    """:class:`PointGreen` at the frequencies ``omega`` (rad/s, > 0), from ``plane``.

    ``h_top`` (m) is the top layer's thickness, the scale ``1 / a`` of the subtracted static
    part (for a half-space, ``inf``: ``a = omega / c_s`` per row).  Radii served:
    ``exp(-U_TO) / omega`` to ``exp(-U_FROM) / omega`` (less two nodes at each end).
    """
    omega = np.asarray(omega, float)
    n = int(np.ceil((U_TO - U_FROM) * N_LOG))
    n += n % 2
    dln = (U_TO - U_FROM) / (n - 1)
    u = U_FROM + dln * np.arange(n)
    from scipy.fft import fht, fhtoffset

    offset = fhtoffset(dln, 0.0, initial=0.0)
    u_c = 0.5 * (U_FROM + U_TO)
    # rho_j = omega r_j: r_j = exp(offset) / kappa_c exp((j - j_c) dln), kappa_c = omega e^u_c
    log_rho = offset - u_c + dln * (np.arange(n) - 0.5 * (n - 1))
    rho = np.exp(log_rho)
    C = plane.static
    values = np.empty((omega.size, n), complex)
    step = max(1, int(2 ** 22 // n))
    for s in range(0, omega.size, step):
        w = omega[s:s + step]
        kh = plane.rows(u, w)
        kap = w[:, None] * np.exp(u)[None, :]
        a = (1.0 / h_top) if np.isfinite(h_top) else w[:, None] / c_s
        a = np.broadcast_to(a, (w.size, 1))
        rest = kh - C * kap / np.sqrt(kap ** 2 + a ** 2)
        A = fht(rest.real, dln, 0.0, offset=offset) + 1j * fht(rest.imag, dln, 0.0,
                                                               offset=offset)
        r = rho[None, :] / w[:, None]
        values[s:s + step] = (A / r + C * np.exp(-a * r) / r) / (2 * np.pi)
    return PointGreen(omega, log_rho, values)


#: Gauss–Legendre nodes across the contact strip (the strip average of ``g``): the fewest,
#: and how many more per radian of the slowest wave's phase across the half strip.
STRIP_NODES_MIN, STRIP_NODES_MAX = 8, 32


def strip_nodes(k_slow: float, b: float) -> int:
    """Gauss–Legendre nodes that resolve waves of wavenumber ``k_slow`` (rad/m, the slowest
    wave's) across a strip ``2 b`` wide: ``k_slow b + 8`` (a Chebyshev series of ``exp(i k
    b t)`` on ``[-1, 1]`` is converged past degree ``k b``), at most STRIP_NODES_MAX."""
    return int(np.clip(np.ceil(k_slow * b) + STRIP_NODES_MIN, STRIP_NODES_MIN,
                       STRIP_NODES_MAX))


def strip_green(green: PointGreen, rows: np.ndarray, x: np.ndarray, y: float, b: float,
                nodes: int) -> np.ndarray:
    """The surface's deflection at ``(x, y)`` (m; ``x`` shape (M', n)) per unit load spread
    evenly across a strip ``2 b`` wide on the line ``x = 0`` (m/N): ``1/(2 b) int_{-b}^{b}
    g(sqrt(x^2 + (y - s)^2)) ds`` by ``nodes`` Gauss–Legendre nodes (:func:`strip_nodes`;
    ``|y| > b``: the integrand is smooth)."""
    t, wg = np.polynomial.legendre.leggauss(nodes)
    out = np.zeros(x.shape, complex)
    for s, wt in zip(b * t, wg, strict=True):
        out += 0.5 * wt * green(rows, np.sqrt(x ** 2 + (y - s) ** 2))
    return out
