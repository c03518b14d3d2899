"""A track on the layered ground: the receptance at rest, the moving constant load and the
critical speeds (the ground's vibration beside the track under the moving static loads is in
:mod:`fourtrack.runtime.ground.static_loads`).

The track's last support is a run-time ``impedance``, here the ground's.  A half-track model
carries half the load, so it rests on half of the strip of width ``contact_width`` under the
track: its foundation is ``K_g(k, omega) / 2`` (:func:`~fourtrack.runtime.ground.stiffness.
equivalent_stiffness`).  ``1 / D1`` is then not rational in ``k``, and the Green's functions

    G_layer(xi, Omega, v) = 1/(2 pi) int f(k, Omega - v k) exp(i k xi) dk,   f = w_layer / p,

are taken by quadrature over real wavenumbers.  ``f(-k, -omega) = conj f(k, omega)`` (real
loads give real displacements), so one half line suffices: Gauss–Legendre rules of order
:data:`QUAD_ORDER` on geometric panels (ratio :data:`QUAD_RATIO`) from :data:`K_LO` to
:data:`K_HI` rad/m; beyond ``K_HI`` the bending stiffness makes ``f ~ k^-4``, and the tail
``f(K_HI) K_HI / 3`` is added; below ``K_LO`` ``f`` grows only like ``A + B log(1 / k)`` (a
line load on the ground), and ``K_LO (f(K_LO) + B)`` is added, ``B`` from ``f`` at ``K_LO``
and a node above it.  For a moving constant load (``Omega = 0``, ``omega = -v k``) the
nodes are placed in the frequency the ground sees, ``s = v k``, on one grid for all speeds,
so that one :class:`~fourtrack.runtime.ground.flexibility.FlexibilityTable` serves a whole
amplification curve.  Accuracy: the rule is converged to ~1e-9 (halving the panels);
against QUADPACK over ``k`` with the ground stiffness built afresh at every wavenumber, 3e-7
of the largest deflection for a moving load near the critical speed and 9e-6 for the
receptance at rest (``tests/test_track_on_ground.py``): the ground stiffness's own ~1e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.ground import layers
from fourtrack.runtime.ground import stiffness as ground
from fourtrack.runtime.ground.soil import SoilProfile
from fourtrack.runtime.track import roots as _roots
from fourtrack.runtime.track import stack
from fourtrack.runtime.track.track import Track

#: Gauss–Legendre order and panel ratio of the wavenumber quadrature.
QUAD_ORDER, QUAD_RATIO = 6, 1.06
#: The quadrature's wavenumber range (rad/m).
K_LO, K_HI = 1e-6, 40.0


def _ends(a: np.ndarray, c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The wavenumbers at which the tails need the kernel: ``a``, a ``c > a`` near it, ``b``."""
    return np.stack(np.broadcast_arrays(a, c, b), axis=-1)


def _tails(f: np.ndarray, k: np.ndarray, xi: np.ndarray, phase: str = "cos") -> np.ndarray:
    """``int_0^a + int_b^inf`` of ``f(k) p(k xi)`` from ``f`` at ``k = (a, c, b)`` (last
    axis), ``p`` the ``phase``: ``"cos"``, ``"+"`` (``exp(i u)``) or ``"-"`` (``exp(-i u)``).

    Below ``a``: ``a (f(a) + B) p(a xi)`` with ``f ~ A + B log(1 / k)`` (``B`` from ``f(a)``
    and ``f(c)``; ``a xi`` is small).  Above ``b``: ``f ~ f(b) (b / k)^4``, whose integral with
    the phase is ``b f(b) E_4(-i b xi)`` (the generalised exponential integral; ``b f(b) / 3``
    at ``xi = 0``), so that a tail far from the load oscillates as it should."""
    a, c, b = (k[..., i:i + 1] for i in range(3))
    slope = (f[..., 0:1] - f[..., 1:2]) / np.log(c / a)
    x = b * xi
    if phase == "cos":
        low, high = np.cos(a * xi), 0.5 * (_e4(x) + _e4(-x))
    elif phase in ("+", "-"):
        sign = 1.0 if phase == "+" else -1.0
        low, high = np.exp(1j * sign * a * xi), _e4(sign * x)
    else:
        raise ValueError(f"_tails: phase = {phase!r}; allowed: 'cos', '+', '-'")
    return a * (f[..., 0:1] + slope) * low + b * f[..., 2:3] * high


def _e4(x: np.ndarray) -> np.ndarray:
    """``int_1^inf t^-4 exp(i x t) dt = E_4(-i x)`` (real ``x``): for ``|x| <= 40`` by the
    recurrence ``E_n(z) = (exp(-z) - z E_{n-1}(z)) / (n - 1)`` from ``E_1`` (1/3 at ``x =
    0``), which loses about ``log10 |x|`` digits a step; beyond, integration by parts,
    ``-exp(i x) / (i x) sum_n (4)_n / (i x)^n`` to 12 terms (relative error < 2e-8)."""
    from scipy.special import exp1

    x = np.asarray(x, dtype=float)
    near = np.abs(x) <= 40.0
    z = -1j * np.where(near & (x != 0), x, 1.0)
    e = exp1(z)
    for n in (2, 3, 4):
        e = (np.exp(-z) - z * e) / (n - 1)
    ix = 1j * np.where(near, 1.0, x)
    term, total = np.ones_like(ix), np.ones_like(ix)
    for n in range(12):
        term = term * (4 + n) / ix
        total = total + term
    far = -np.exp(ix) / ix * total
    return np.where(x == 0, 1.0 / 3.0, np.where(near, e, far))


class GroundError(checks.InputValueError):
    """A track and a soil that cannot be combined, or a speed range that cannot be computed."""


def _edges(lo: float, hi: float, ratio: float = QUAD_RATIO, width: float | None = None,
           until: float = 0.0) -> np.ndarray:
    """Panel edges from ``lo`` to ``hi``: geometric (at most ``ratio``), and below ``until``
    at most ``width`` wide."""
    n = max(1, int(np.ceil(np.log(hi / lo) / np.log(ratio))))
    edges = lo * (hi / lo) ** (np.arange(n + 1) / n)
    if width is None or until <= lo:
        return edges
    a = width / (ratio - 1)          # where the geometric panels grow wider than ``width``
    b = min(until, hi)
    if a >= b:
        return edges
    uniform = np.linspace(a, b, max(2, int(np.ceil((b - a) / width)) + 1))
    return np.unique(np.concatenate([edges[edges < a], uniform, edges[edges > b]]))


def _panels(lo: float, hi: float, ratio: float = QUAD_RATIO, width: float | None = None,
            until: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on the panels of :func:`_edges`, and the panel index
    of every node."""
    edges = _edges(lo, hi, ratio, width, until)
    n = edges.size - 1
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
    return (body + _tails(f[:, -3:], ends, xi)) / np.pi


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
    def build(cls, tg: TrackOnGround, v_min: float, v_max: float, reach: float = 0.0,
              ratio: float = QUAD_RATIO, width: float | None = None, until: float = 0.0
              ) -> SpeedGrid:
        """The grid for speeds ``v_min .. v_max`` (m/s), panels at most ``ratio`` (and, in
        ``k``, ``width`` rad/m below ``until`` rad/m, at the slowest speed); the table serves
        wavenumbers up to ``K_HI`` and ``reach`` (rad/m)."""
        lo, hi = v_min * K_LO, v_max * K_HI
        sw = None if width is None else width * v_min
        edges = _edges(lo, hi, ratio, sw, until * v_max)
        s, w, panel = _panels(lo, hi, ratio, sw, until * v_max)
        return cls(s, w, panel, edges, tg.table(np.concatenate([[0.0], s, edges]), reach))


#: The frequency (rad/s) of the quasi-static limit ``v -> 0+`` of a moving load.
QUASI_STATIC = ground.QUASI_STATIC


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
    w = (f[:-3] * wk) @ np.cos(np.outer(k, xi)) + _tails(f[-3:], ends, xi)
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


def _moving_sum(vm: np.ndarray, xi: np.ndarray, grid: SpeedGrid, values,
                derivative: bool = False) -> np.ndarray:
    """``1/pi Re int_0^inf f(k, -v k) exp(i k xi) dk`` for every speed ``vm`` (> 0) on the
    speed grid, ``values(k, omega) -> f`` of shape (points, m); returns (speeds, m, n_xi).
    With ``derivative`` the ``xi``-derivative (``i k f``; its tails are left out: ``k f``
    vanishes at both ends)."""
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
    if derivative:
        f = f * (1j * kk)[:, None]
    body = np.zeros((vm.size, m, xi.size), complex)
    fw = f[:n] * (grid.weights[cols] / vm[rows])[:, None]
    starts = np.searchsorted(rows, np.arange(vm.size + 1))
    block = max(1, 2 ** 22 // max(1, int(np.max(np.diff(starts)))))   # ~64 MB of phases
    for i in range(vm.size):        # per speed: (m, nodes) @ (nodes, xi), bounded memory
        sl = slice(starts[i], starts[i + 1])
        for j in range(0, xi.size, block):
            body[i, :, j:j + block] = fw[sl].T @ np.exp(1j * np.outer(k[sl], xi[j:j + block]))
    if derivative:
        return np.real(body) / np.pi
    tail_f = f[n:].reshape(vm.size, 3, m).transpose(0, 2, 1)      # (speeds, m, 3)
    tails = _tails(tail_f, (ends / vm[:, None])[:, None, :], xi, "+")
    return np.real(body + tails) / np.pi


#: The wavenumber rule of the ground's vibration: panels at most ``PHASE / xi_max`` wide up
#: to ``UNIFORM_UNTIL`` rad/m (``exp(i k xi)`` resolved out to ``xi_max``; above, the track's
#: bending leaves ``f`` ~1e-4 of its peak, whose coarse phases add no more).
PHASE, UNIFORM_UNTIL = 4.0, 10.0


def amplification(tg: TrackOnGround, speeds, grid: SpeedGrid | None = None,
                  xi: np.ndarray | None = None, layer: int = 0) -> np.ndarray:
    """Dynamic amplification of a constant load moving at each speed (m/s): the largest
    deflection of ``layer`` over ``xi`` (default :data:`~fourtrack.runtime.track.critical.
    AMPLIFICATION_XI`) over the quasi-static deflection under the load (:func:`static_deflection`
    as ``v -> 0``: the curve starts at 1 whatever the soil's damping)."""
    from fourtrack.runtime.track.critical import AMPLIFICATION_XI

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
    scanned speeds and amplifications (:func:`~fourtrack.runtime.track.critical.
    amplification_peaks`)."""
    from fourtrack.runtime.track.critical import amplification_peaks

    v_max = 1.5 * largest_wave_speed(tg) if v_max is None else float(v_max)
    grid = SpeedGrid.build(tg, v_min, v_max)
    return amplification_peaks(lambda v: amplification(tg, v, grid), v_min, v_max, n_scan)


def track_dispersion(track: Track, omega) -> np.ndarray:
    """Phase velocity (m/s) of the slowest free wave of the undamped track standing alone (its
    foundation removed) at the frequencies ``omega`` (rad/s): ``omega / k`` for the largest
    real root ``k`` of ``D1(k, omega) = 0``, 1e-3 to 50 rad/m; NaN where there is none."""
    from fourtrack.runtime.track.critical import _undamped

    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    module = track.module
    params = _undamped(module, track.params)
    free = getattr(module, "FOUNDATION", None) == "impedance"

    def d1(k, w):
        k, w = np.broadcast_arrays(k, w)
        args = (np.zeros(k.shape),) if free else ()
        # the undamped continued fraction divides by zero at its poles, which the bisection
        # meets and the root test rejects: no warning for the user there
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.real(stack.D1(module, k, w, params, *args))

    k = np.broadcast_to(np.geomspace(1e-3, 50.0, 600), (omega.size, 600))
    return omega / _roots.largest_real_root(d1, k, omega)


def dispersion_critical_speed(track: Track, soil: SoilProfile, omega: np.ndarray | None = None,
                              curves: tuple[np.ndarray, np.ndarray] | None = None
                              ) -> tuple[float | None, float | None]:
    """The lowest phase velocity (m/s) at which the track's dispersion curve
    (:func:`track_dispersion`) meets the ground's fundamental mode (:func:`~fourtrack.runtime.
    layers.fundamental_mode`), and its frequency (rad/s); ``(None, None)`` if they do not meet.

    The curves are compared on ``omega`` (default 400 geometric frequencies, 0.1 to 2000
    rad/s) and every crossing refined by bisection to 1e-10 (the simplified analysis of
    Mezher et al. 2016: the track without the ground against the ground without the track).
    ``curves``: the two phase velocities at ``omega``, if already at hand.
    """
    omega = np.geomspace(0.1, 2000.0, 400) if omega is None else np.asarray(omega, float)

    def gap(w):
        return track_dispersion(track, w) - layers.fundamental_mode(soil.layers, w)

    d = gap(omega) if curves is None else curves[0] - curves[1]
    idx = np.nonzero(np.sign(d[1:]) * np.sign(d[:-1]) < 0)[0]
    if idx.size == 0:
        return None, None
    w = _roots.bisect(lambda x, _: gap(x), omega[idx], omega[idx + 1], d[idx], idx, 1e-10)
    c = layers.fundamental_mode(soil.layers, w)
    i = int(np.nanargmin(c))
    return float(c[i]), float(w[i])
