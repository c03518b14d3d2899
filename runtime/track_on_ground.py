"""A track on the layered ground: the moving constant load, the receptance at rest, critical speeds.

The track's last support is a run-time ``impedance``, here the ground's.  A half-track model
carries half the load, so it rests on half of the strip of width ``contact_width`` under the
track: its foundation is ``K_g(k, omega) / 2`` (:func:`~fourtrack.runtime.ground.
equivalent_stiffness`).  ``1 / D1`` is then not rational in ``k``, and the Green's functions

    G_layer(xi, Omega, v) = 1/(2 pi) int f(k, Omega - v k) exp(i k xi) dk,   f = w_layer / p,

are taken by quadrature over real wavenumbers.  ``f(-k, -omega) = conj f(k, omega)`` (real
loads give real displacements), so one half line suffices: Gauss–Legendre rules of order
:data:`QUAD_ORDER` on geometric panels (ratio :data:`QUAD_RATIO`) from :data:`K_LO` to
:data:`K_HI` rad/m; beyond ``K_HI`` the bending stiffness makes ``f ~ k^-4``, and the tail
``f(K_HI) K_HI / 3`` is added; below ``K_LO`` ``f`` grows only like ``A + B log(1 / k)`` (a line
load on the ground), and ``K_LO (f(K_LO) + B)`` is added, ``B`` from ``f`` at ``K_LO`` and ``10
K_LO``.  For a moving constant load (``Omega = 0``,
``omega = -v k``) the nodes are placed in the frequency the ground sees, ``s = v k``, on one
grid for all speeds, so that one :class:`~fourtrack.runtime.ground.FlexibilityTable` serves a
whole amplification curve.  Accuracy: the rule is converged to ~1e-9 (halving the panels);
against QUADPACK over ``k`` with the ground stiffness built afresh at every wavenumber, 3e-7
of the largest deflection for a moving load near the critical speed and 9e-6 for the
receptance at rest (``tests/test_track_on_ground.py``): the ground stiffness's own ~1e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import checks, ground, stack
from .soil import SoilProfile
from .track import Track

#: Gauss–Legendre order and panel ratio of the wavenumber quadrature.
QUAD_ORDER, QUAD_RATIO = 6, 1.06
#: The quadrature's wavenumber range (rad/m).
K_LO, K_HI = 1e-6, 40.0


def _ends(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The wavenumbers at which the tails need the kernel: ``a``, a ``c > a`` near it, ``b``."""
    return np.stack(np.broadcast_arrays(a, c, b), axis=-1)


def _tails(f: np.ndarray, k: np.ndarray, xi: np.ndarray, phase) -> np.ndarray:
    """``int_0^a + int_b^inf`` of ``f(k) phase(k xi)`` from ``f`` at ``k = (a, c, b)`` (last
    axis): ``a (f(a) + B)`` with ``f ~ A + B log(1 / k)`` below ``a`` (``B`` from ``f(a)`` and
    ``f(c)``), and ``f(b) b / 3`` with ``f ~ k^-4`` above ``b``."""
    a, c, b = (k[..., i:i + 1] for i in range(3))
    slope = (f[..., 0:1] - f[..., 1:2]) / np.log(c / a)
    return a * (f[..., 0:1] + slope) * phase(a * xi) + b / 3 * f[..., 2:3] * phase(b * xi)


class GroundError(checks.InputValueError):
    """A track and a soil that cannot be combined, or a speed range that cannot be computed."""


def _panels(lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on geometric panels from ``lo`` to ``hi``, and the
    panel index of every node."""
    n = max(1, int(np.ceil(np.log(hi / lo) / np.log(QUAD_RATIO))))
    edges = lo * (hi / lo) ** (np.arange(n + 1) / n)
    t, w = np.polynomial.legendre.leggauss(QUAD_ORDER)
    half = 0.5 * np.diff(edges)
    nodes = (0.5 * (edges[1:] + edges[:-1]))[:, None] + half[:, None] * t
    return nodes.ravel(), (half[:, None] * w).ravel(), np.repeat(np.arange(n), QUAD_ORDER)


@dataclass(frozen=True)
class TrackOnGround:
    """A track whose last support is the ground: a soil profile under a strip of width
    ``contact_width`` (m, the full width of the track–ground contact)."""

    track: Track
    soil: SoilProfile
    contact_width: float

    def __post_init__(self):
        module = self.track.module
        if getattr(module, "FOUNDATION", None) != "impedance":
            name = getattr(module, "NAME", module.__name__)
            raise GroundError(
                f"track {name!r}: its last support {module.SUPPORTS[-1]!r} is a Kelvin-Voigt "
                "layer; a soil needs a track whose last support has kind = \"impedance\" "
                "(for example ballasted_track_ground or rail_euler_ground)")
        W = checks.real("TrackOnGround", "contact_width", self.contact_width, "m")
        if not (np.isfinite(W) and W > 0):
            raise GroundError(f"TrackOnGround: contact_width = {W!r} m must be a finite "
                              "number > 0")

    def foundation(self, k, omega, table: ground.FlexibilityTable | None = None) -> np.ndarray:
        """The half track's foundation stiffness ``K_g / 2`` (N/m^2) at ``(k, omega)``."""
        return 0.5 * ground.equivalent_stiffness(self.soil.layers, k, omega,
                                                 self.contact_width, table)

    def kernel(self, k, omega, layer: int = 0,
               table: ground.FlexibilityTable | None = None) -> np.ndarray:
        """``w_layer / p`` (m/N per m of wavenumber) at ``(k, omega)``."""
        k, omega = np.broadcast_arrays(np.asarray(k, float), np.asarray(omega, float))
        Kf = self.foundation(k, omega, table)
        d1, ratios, _ = stack.condensed(self.track.module, k, omega, self.track.params, Kf)
        return ratios[layer] / d1

    def table(self, omega: np.ndarray, reach: float = 0.0) -> ground.FlexibilityTable:
        """The ground's flexibility table at the frequencies ``|omega|`` for the quadrature's
        wavenumbers (up to ``K_HI``, and ``reach`` rad/m)."""
        return ground.FlexibilityTable.build(self.soil.layers, self.contact_width,
                                             np.unique(np.abs(omega)), max(K_HI, reach))


def _xi(xi) -> np.ndarray:
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    if xi.ndim != 1 or not np.all(np.isfinite(xi)):
        raise checks.InputValueError("xi must be a finite 1-D array of positions (m)")
    return xi


def receptance_at_rest(tg: TrackOnGround, Omega, xi=0.0, layer: int = 0) -> np.ndarray:
    """``G_layer(xi, Omega, v = 0)`` (m/N) of the track on the ground, shape (n_Omega, n_xi).

    The deflection of ``layer`` at ``xi`` (m from the load) per unit harmonic load
    ``exp(i Omega t)`` on the rail; ``xi = 0`` is the point receptance.
    """
    Omega = checks.frequencies("receptance_at_rest", Omega)
    xi = _xi(xi)
    k, wk, _ = _panels(K_LO, K_HI)
    table = tg.table(Omega)
    ends = _ends(np.array(K_LO), np.array(10 * K_LO), np.array(K_HI))
    f = tg.kernel(np.concatenate([k, ends])[None, :], Omega[:, None], layer, table)
    body = (f[:, :-3] * wk) @ np.cos(np.outer(k, xi))
    return (body + _tails(f[:, -3:], ends, xi, np.cos)) / np.pi


@dataclass(frozen=True)
class SpeedGrid:
    """The nodes ``s = v k`` (rad/s) for moving constant loads at speeds up to ``v_max`` and
    the ground's flexibility table at them (and at ``s = 0``, for the static deflection)."""

    s: np.ndarray
    weights: np.ndarray
    panel: np.ndarray
    edges: np.ndarray
    table: ground.FlexibilityTable

    @classmethod
    def build(cls, tg: TrackOnGround, v_min: float, v_max: float, reach: float = 0.0
              ) -> SpeedGrid:
        """The grid for speeds ``v_min .. v_max`` (m/s); the table serves wavenumbers up to
        ``K_HI`` and ``reach`` (rad/m)."""
        lo, hi = v_min * K_LO, v_max * K_HI
        s, w, panel = _panels(lo, hi)
        n = panel[-1] + 1
        edges = lo * (hi / lo) ** (np.arange(n + 1) / n)
        return cls(s, w, panel, edges, tg.table(np.concatenate([[0.0], s, edges]), reach))


#: The frequency (rad/s) of the quasi-static limit ``v -> 0+`` of a moving load.
QUASI_STATIC = 1e-12


def static_deflection(tg: TrackOnGround, xi=0.0, layer: int = 0, quasi_static: bool = False,
                      grid: SpeedGrid | None = None) -> np.ndarray:
    """Deflection of ``layer`` (m/N) at ``xi`` (m) under a unit load at rest, elastic moduli
    of the soil; with ``quasi_static`` the limit of a moving load as ``v -> 0``, where the
    soil's hysteretic damping still acts (``mu (1 + 2 i xi)`` at any frequency > 0: a load
    crawling along deflects the damped soil less, by about ``1 - Re 1 / (1 + 2 i xi)``)."""
    xi = _xi(xi)
    k, wk, _ = _panels(K_LO, K_HI)
    ends = _ends(np.array(K_LO), np.array(10 * K_LO), np.array(K_HI))
    kk = np.concatenate([k, ends])
    if quasi_static:
        omega, table = np.full(kk.shape, -QUASI_STATIC), tg.table(np.array([QUASI_STATIC]))
    else:
        omega = np.zeros(kk.shape)
        table = grid.table if grid is not None else tg.table(np.zeros(1))
    f = tg.kernel(kk, omega, layer, table)
    w = (f[:-3] * wk) @ np.cos(np.outer(k, xi)) + _tails(f[-3:], ends, xi, np.cos)
    return np.real(w) / np.pi


def moving_load(tg: TrackOnGround, speeds, xi=0.0, layer: int = 0,
                grid: SpeedGrid | None = None) -> np.ndarray:
    """Deflection of ``layer`` (m/N, real) at ``xi`` (m ahead of a unit constant load moving at
    each speed), shape (n_speeds, n_xi); a speed of 0 gives the static deflection."""
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    if v.ndim != 1 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise checks.InputValueError(f"moving_load: speeds = {speeds!r} must be finite and "
                                     ">= 0 (m/s)")
    xi = _xi(xi)
    out = np.zeros((v.size, xi.size))
    moving = v > 0
    if np.any(~moving):
        out[~moving] = static_deflection(tg, xi, layer, grid=grid)
    if not np.any(moving):
        return out
    vm = v[moving]
    if grid is None:
        grid = SpeedGrid.build(tg, float(vm.min()), float(vm.max()))

    def values(k, omega):
        return tg.kernel(k, omega, layer, grid.table)[:, None]

    out[moving] = _moving_sum(vm, xi, grid, values)[:, 0]
    return out


def _moving_sum(vm: np.ndarray, xi: np.ndarray, grid: SpeedGrid, values) -> np.ndarray:
    """``1/pi Re int_0^inf f(k, -v k) exp(i k xi) dk`` for every speed ``vm`` (> 0) on the
    speed grid, ``values(k, omega) -> f`` of shape (points, m); returns (speeds, m, n_xi)."""
    if vm.min() * K_LO < grid.edges[0] * (1 - 1e-12) or vm.max() * K_HI > grid.edges[-1] * (
            1 + 1e-12):
        raise ValueError("moving_load: the speed grid does not cover these speeds")
    # per speed, the panels that meet K_LO <= s / v <= K_HI (whole panels: exact rules)
    last = grid.edges.size - 1
    lo = np.clip(np.searchsorted(grid.edges, vm * K_LO, side="right") - 1, 0, last - 1)
    hi = np.clip(np.searchsorted(grid.edges, vm * K_HI, side="left"), lo + 1, last)
    use = (grid.panel[None, :] >= lo[:, None]) & (grid.panel[None, :] < hi[:, None])
    rows, cols = np.nonzero(use)
    k = grid.s[cols] / vm[rows]
    # the tails' points in s: each range's ends and the first node of its first panel
    first = grid.s[np.searchsorted(grid.panel, lo)]
    ends = _ends(grid.edges[lo], first, grid.edges[hi])           # (speeds, 3)
    kk = np.concatenate([k, (ends / vm[:, None]).ravel()])
    ss = np.concatenate([grid.s[cols], ends.ravel()])
    f = values(kk, -ss)                                           # (points, m)
    n, m = k.size, f.shape[1]
    body = np.zeros((vm.size, m, xi.size), complex)
    fw = f[:n] * (grid.weights[cols] / vm[rows])[:, None]
    starts = np.searchsorted(rows, np.arange(vm.size + 1))
    for i in range(vm.size):        # per speed: (m, nodes) @ (nodes, xi), bounded memory
        sl = slice(starts[i], starts[i + 1])
        body[i] = fw[sl].T @ np.exp(1j * np.outer(k[sl], xi))
    tail_f = f[n:].reshape(vm.size, 3, m).transpose(0, 2, 1)      # (speeds, m, 3)
    tails = _tails(tail_f, (ends / vm[:, None])[:, None, :], xi, lambda u: np.exp(1j * u))
    return np.real(body + tails) / np.pi


def ground_vibration(tg: TrackOnGround, speeds, xi, distances, grid: SpeedGrid | None = None
                     ) -> np.ndarray:
    """Vertical displacement (m per N on each rail, real) of the ground's surface at ``xi`` (m
    ahead of the load) and lateral ``distances`` (m from the track's centre line) under a
    constant load moving at each speed (> 0), shape (n_speeds, n_distances, n_xi).

    The track presses on the ground with ``q = K_g w_last`` (both rails: twice the half
    track's ``K_g / 2``), spread evenly over the contact width; the surface answers with
    :func:`~fourtrack.runtime.ground.surface_response`.  Its average over the strip is the
    last layer's deflection (tested)."""
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    if v.ndim != 1 or not np.all(np.isfinite(v) & (v > 0)):
        raise checks.InputValueError(f"ground_vibration: speeds = {speeds!r} must be finite "
                                     "and > 0 (m/s)")
    xi, y = _xi(xi), _xi(distances)
    if grid is None:
        grid = SpeedGrid.build(tg, float(v.min()), float(v.max()), reach=ground.CROSS_EXTENT
                               / (0.5 * tg.contact_width))
    module = tg.track.module

    def values(k, omega):
        Kg = 2.0 * tg.foundation(k, omega, grid.table)
        d1, ratios, _ = stack.condensed(module, k, omega, tg.track.params, Kg / 2)
        u = ground.surface_response(tg.soil.layers, k, omega, tg.contact_width, y, grid.table)
        return (Kg * ratios[-1] / d1)[:, None] * u

    return _moving_sum(v, xi, grid, values)


def amplification(tg: TrackOnGround, speeds, grid: SpeedGrid | None = None,
                  xi: np.ndarray | None = None, layer: int = 0) -> np.ndarray:
    """Dynamic amplification of a constant load moving at each speed (m/s): the largest
    deflection of ``layer`` over ``xi`` (default :data:`~fourtrack.runtime.critical.
    AMPLIFICATION_XI`) over the quasi-static deflection under the load (:func:`static_deflection`
    as ``v -> 0``: the curve starts at 1 whatever the soil's damping)."""
    from .critical import AMPLIFICATION_XI

    xi = AMPLIFICATION_XI if xi is None else xi
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    w = moving_load(tg, speeds, xi, layer, grid)
    return np.max(np.abs(w), axis=1) / static_deflection(tg, 0.0, layer, quasi_static=True)[0]


def largest_wave_speed(tg: TrackOnGround) -> float:
    """The fastest wave of the soil (m/s): the largest P-wave speed of its layers."""
    return max(layer.pressure_wave_speed for layer in tg.soil.layers)


def critical_speeds(tg: TrackOnGround, v_min: float = 1.0, v_max: float | None = None,
                    n_scan: int = 48) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speeds (m/s) of maximum steady-state amplification of a moving constant load between
    ``v_min`` and ``v_max`` (default 1.5 x :func:`largest_wave_speed`), ascending; with the
    scanned speeds and amplifications (:func:`~fourtrack.runtime.critical.
    amplification_peaks`)."""
    from .critical import amplification_peaks

    v_max = 1.5 * largest_wave_speed(tg) if v_max is None else float(v_max)
    grid = SpeedGrid.build(tg, v_min, v_max)
    return amplification_peaks(lambda v: amplification(tg, v, grid), v_min, v_max, n_scan)


def _real_roots_largest(fun, omega: np.ndarray, lo: float, hi: float, n: int = 600
                        ) -> np.ndarray:
    """The largest ``k`` in ``[lo, hi]`` with ``fun(k, omega) = 0`` (real-valued ``fun``) per
    frequency, NaN if none: sign changes on a geometric grid refined by bisection, keeping
    those where ``|fun|`` falls (roots), not where it grows (poles)."""
    k = lo * (hi / lo) ** np.linspace(0.0, 1.0, n)
    val = fun(k[None, :], omega[:, None])
    rows, cols = np.nonzero(np.sign(val[:, 1:]) * np.sign(val[:, :-1]) < 0)
    a, b = k[cols], k[cols + 1]
    ga = val[rows, cols]
    wr = omega[rows]
    for _ in range(60):
        mid = 0.5 * (a + b)
        gm = fun(mid, wr)
        left = np.sign(gm) == np.sign(ga)
        a, ga = np.where(left, mid, a), np.where(left, gm, ga)
        b = np.where(left, b, mid)
        if np.all(b - a <= 1e-12 * b):
            break
    root = 0.5 * (a + b)
    true = np.abs(fun(root, wr)) < np.minimum(np.abs(val[rows, cols]),
                                               np.abs(val[rows, cols + 1]))
    largest = np.full(omega.size, -np.inf)
    np.maximum.at(largest, rows[true], root[true])
    return np.where(np.isfinite(largest), largest, np.nan)


def track_dispersion(track: Track, omega) -> np.ndarray:
    """Phase velocity (m/s) of the slowest free wave of the undamped track standing alone (its
    foundation removed) at the frequencies ``omega`` (rad/s): ``omega / k`` for the largest
    real root ``k`` of ``D1(k, omega) = 0``, 1e-3 to 50 rad/m; NaN where there is none."""
    from .critical import _undamped

    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    module = track.module
    params = _undamped(module, track.params)
    free = getattr(module, "FOUNDATION", None) == "impedance"

    def d1(k, w):
        k, w = np.broadcast_arrays(k, w)
        args = (np.zeros(k.shape),) if free else ()
        return np.real(stack.D1(module, k, w, params, *args))

    return omega / _real_roots_largest(d1, omega, 1e-3, 50.0)


def dispersion_critical_speed(track: Track, soil: SoilProfile,
                              omega: np.ndarray | None = None) -> tuple[float | None, float | None]:
    """The lowest phase velocity (m/s) at which the track's dispersion curve
    (:func:`track_dispersion`) meets the ground's fundamental mode (:func:`~fourtrack.runtime.
    ground.fundamental_mode`), and its frequency (rad/s); ``(None, None)`` if they do not meet.

    The curves are compared on ``omega`` (default 400 geometric frequencies, 0.1 to 2000
    rad/s) and every crossing refined by bisection to 1e-10 (the simplified analysis of
    Mezher et al. 2016: the track without the ground against the ground without the track).
    """
    omega = np.geomspace(0.1, 2000.0, 400) if omega is None else np.asarray(omega, float)

    def gap(w):
        return track_dispersion(track, w) - ground.fundamental_mode(soil.layers, w)

    d = gap(omega)
    idx = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0]
    if idx.size == 0:
        return None, None
    a, b, ga = omega[idx], omega[idx + 1], d[idx]
    for _ in range(60):
        mid = 0.5 * (a + b)
        gm = gap(mid)
        left = np.sign(gm) == np.sign(ga)
        a, ga = np.where(left, mid, a), np.where(left, gm, ga)
        b = np.where(left, b, mid)
        if np.all(b - a <= 1e-10 * b):
            break
    w = 0.5 * (a + b)
    c = ground.fundamental_mode(soil.layers, w)
    i = int(np.nanargmin(c))
    return float(c[i]), float(w[i])
