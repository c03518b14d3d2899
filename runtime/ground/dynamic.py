"""The ground's vibration from a passage's dynamic contact forces, at fixed points.

The wheels of a passage press on the rail with forces ``P_i(t)`` (the dynamic part, from
:func:`~fourtrack.runtime.ground.passage.simulate`) at ``x = v t - l_i``; their transform
(kernel ``exp(-i k x - i omega t)``) is

    Q(k, omega) = sum_i exp(i k l_i) P_i(omega + v k),

the track passes ``T(k, omega) Q`` to the ground (``T = K_g w_last / p``, both rails on the
strip), and a point ``(x_p, y)`` of the surface moves, at every fixed-frame frequency
``omega``, by

    U_p(omega) = int q(x', omega) G(x_p - x', y, omega) dx',

``q(x, omega)`` the track's press along the line and ``G`` the strip-averaged point-load
Green's function (:mod:`~fourtrack.runtime.ground.green`).  The wavenumbers are aligned with
the passage's FFT frequencies: ``k_j = j dOmega / v``, so that ``omega_m + v k_j`` is the FFT
frequency ``(m + j) dOmega`` and ``P_i`` is read, never interpolated; ``q`` comes on a line of
``x`` by one FFT per frequency (period ``v T``, the window's length travelled).  Only
wavenumbers up to ``K(omega)`` are kept, beyond which the surface at the nearest point has
fallen by ``exp(-SPATIAL_DECAY)`` (its lateral decay); only the line within ``R(omega)`` of
the point is summed, beyond which the soil's damping has taken the waves down by
``exp(-ATTENUATION)`` (the fastest wave's).

Approximations, stated: frequencies above :data:`F_TOP` are left out (tapered from
:data:`F_FLAT`: ground-borne vibration is assessed to 80 Hz); the mean ``U_p(0)`` is taken as
``U_p(dOmega)`` (a line load on a half-space has no finite static deflection, but the
spectrum is continuous); the line is cut at ``R``; the histories are periodic in the window
(the ground must have settled before it wraps around, as the vehicles must for the passage).
The static loads' part is :func:`~fourtrack.runtime.ground.static_loads.ground_histories`.
Accuracy: ``tests/test_ground_dynamic.py`` (stated in :func:`point_spectra`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground import green as _green
from fourtrack.runtime.ground.static_loads import GroundHistories
from fourtrack.runtime.ground.table import StiffnessTable
from fourtrack.runtime.ground.track_on_ground import K_HI, GroundError, TrackOnGround
from fourtrack.runtime.passage.window import Grid
from fourtrack.runtime.track import stack

#: The fixed-frame frequencies of the ground's response (Hz): flat to F_FLAT, a cos^2 taper
#: to F_TOP, nothing above.
F_FLAT, F_TOP = 100.0, 120.0
#: Wavenumbers kept: the surface ``d`` m from the strip's edge has fallen by ``exp(-d (k -
#: k_s))`` beyond the slowest shear wave's ``k_s`` (at most ``SPATIAL_DECAY`` e-folds left).
SPATIAL_DECAY = 15.0
#: The line summed: out to where the fastest wave has lost ``ATTENUATION`` e-folds to the
#: soil's damping (``exp(-xi omega R / c_p)``).
ATTENUATION = 9.2
#: The nearest a point may be to the strip's edge (m).
MIN_CLEARANCE = 1.0


@dataclass(frozen=True)
class _Plan:
    dk: float                # rad/m, dOmega / v: the wavenumbers' step
    X: float                 # m, v T: the line's period
    omega: np.ndarray        # (M,) rad/s, > 0, multiples of dOmega
    m: np.ndarray            # (M,) their FFT indices
    J: np.ndarray            # (M,) wavenumbers kept: |j| <= J
    N: np.ndarray            # (M,) FFT length along x
    R: np.ndarray            # (M,) m, the line summed on each side of a point


def _plan(tg: TrackOnGround, v: float, grid: Grid, y: np.ndarray | None, f_top: float,
          k_cap: float) -> _Plan:
    """The frequencies, wavenumbers and line lengths for points at distances ``y`` (m; None:
    the track itself, every wavenumber to ``k_cap``)."""
    soil = tg.soil.layers
    b = 0.5 * tg.contact_width
    d_omega = 2 * np.pi / grid.duration
    dk = d_omega / v
    X = v * grid.duration
    m = np.arange(1, min(int(np.floor(2 * np.pi * f_top / d_omega)), grid.n // 2) + 1)
    omega = m * d_omega
    c_slow = min(layer.shear_wave_speed for layer in soil)
    c_fast = max(layer.pressure_wave_speed for layer in soil)
    xi = min(layer.damping_ratio for layer in soil)
    if y is None:
        K, y = np.full(omega.shape, k_cap), np.zeros(1)
    else:
        clearance = float(np.min(np.abs(y))) - b
        K = np.minimum(omega / c_slow + SPATIAL_DECAY / clearance, k_cap)
    J = np.floor(K / dk).astype(np.int64)
    N = 2 ** np.ceil(np.log2(2 * J + 2)).astype(np.int64)
    R = np.minimum(float(np.max(np.abs(y))) + ATTENUATION * c_fast / (xi * omega), 0.45 * X)
    return _Plan(dk, X, omega, m, J, N, R)


def _taper(f: np.ndarray, f_top: float) -> np.ndarray:
    flat = F_FLAT * f_top / F_TOP
    a = np.clip((f - flat) / (f_top - flat), 0.0, 1.0)
    return np.cos(0.5 * np.pi * a) ** 2


def _press(tg: TrackOnGround, v: float, positions: np.ndarray, P: np.ndarray, plan: _Plan,
           rows: np.ndarray, table: StiffnessTable, layer: int | None | tuple
           ) -> tuple[np.ndarray, np.ndarray]:
    """The line's wavenumbers ``k_j`` and coefficients at the frequencies
    ``plan.omega[rows]``: ``dk / (2 pi)`` times the spectrum of the press on the strip (N/m,
    ``layer=None``) or of a layer's deflection (m); shape (rows, 2J + 1), or (layers, rows,
    2J + 1) for a tuple of layers."""
    J = int(plan.J[rows].max())
    j = np.arange(-J, J + 1)
    m = plan.m[rows]
    k = j * plan.dk
    w = np.broadcast_to(plan.omega[rows][:, None], (rows.size, k.size))
    kk = np.broadcast_to(np.abs(k)[None, :], w.shape)
    Kf = 0.5 * table(kk, w)
    d1, ratios, _ = stack.condensed(tg.track.module, kk, w, tg.track.params, Kf)
    chosen = layer if isinstance(layer, tuple) else (layer,)
    kernel = np.stack([(2 * Kf * ratios[-1] if c is None else ratios[c]) / d1
                       for c in chosen])
    # P_i(omega_m + v k_j): the FFT frequency (m + j) dOmega, conjugate below zero
    idx = m[:, None] + j[None, :]
    Pi = P[np.clip(np.abs(idx), 0, P.shape[0] - 1)]                 # (rows, 2J+1, wheels)
    Pi = np.where((idx < 0)[..., None], np.conj(Pi), Pi)
    Pi = np.where((np.abs(idx) >= P.shape[0])[..., None], 0.0, Pi)
    Q = np.einsum("rjw,jw->rj", Pi, np.exp(1j * np.outer(k, positions)))
    keep = np.abs(j)[None, :] <= plan.J[rows][:, None]
    coef = np.where(keep, kernel * Q, 0.0) * (plan.dk / (2 * np.pi))
    return k, (coef if isinstance(layer, tuple) else coef[0])


def _line(k: np.ndarray, dk: float, coef: np.ndarray, N: int, x0: float) -> np.ndarray:
    """``sum_j coef_j exp(i k_j (x0 + n X / N))`` for ``n = 0 .. N - 1`` (negative ``n``
    from the end; ``X = 2 pi / dk``), one FFT per row: the line's values on nodes from
    ``x0``."""
    j = np.rint(k / dk).astype(np.int64)
    c = np.zeros((coef.shape[0], N), complex)
    c[:, j % N] = coef * np.exp(1j * k * x0)
    return np.fft.ifft(c, axis=1) * N


def _groups(plan: _Plan, budget: float, wheels: int):
    """Row groups with one FFT length, each holding at most ``budget`` bytes of spectra (the
    wheels' forces at every wavenumber among them)."""
    for N in np.unique(plan.N):
        rows = np.nonzero(plan.N == N)[0]
        n_k = 2 * int(plan.J[rows].max()) + 1
        per = 16.0 * (8 * (n_k + N) + 3 * n_k * wheels)
        step = max(1, int(budget // per))
        for s in range(0, rows.size, step):
            yield rows[s:s + step]


#: Bound (bytes) on the spectra of one group of frequencies.
GROUP_BYTES = 2 ** 27


@dataclass(frozen=True)
class PointSpectra:
    """The surface's vertical displacement at fixed points as spectra (SI units)."""

    omega: np.ndarray          # (M,) rad/s, the fixed frame's frequencies (> 0)
    points: np.ndarray         # (n_points, 2): x along the track, y from its centre line, m
    displacement: np.ndarray   # (n_points, M) complex, m s: int u(t) exp(-i omega t) dt


def point_spectra(tg: TrackOnGround, v: float, positions, force_spectrum: np.ndarray,
                  grid: Grid, points, table: StiffnessTable, f_top: float = F_TOP
                  ) -> PointSpectra:
    """The ground's surface at ``points`` ((x, y) pairs, m; ``|y|`` at least
    :data:`MIN_CLEARANCE` beyond the strip's edge) under the dynamic contact forces
    ``force_spectrum`` ((n_Omega, wheels) N s on ``grid``'s plain window, as
    :func:`~fourtrack.runtime.ground.passage.simulate` computes them; :func:`force_spectrum`)
    of wheels at ``positions`` (m behind the first) running at ``v`` (m/s), as spectra at the
    fixed frame's frequencies ``m dOmega`` up to ``f_top`` Hz (untapered).  ``table``: the
    ground's stiffness (``ground_passage.stiffness_table``).  The static loads' part is not
    included (module docstring).

    Accuracy (``tests/test_ground_dynamic.py``): within 1e-3 of each point's peak against
    the lateral integral (:func:`~fourtrack.runtime.ground.stiffness.surface_response`) summed over the
    same wavenumbers, at 10, 20 and 50 m from a bogie's dip passage at 70 m/s on soil profile
    3 (seen 1.6e-4); the same assembly with the rail's kernel for the ground's gives the rail
    at fixed points within 2e-3 of the passage's own (moving-frame) rail under the wheels
    (seen 1e-3 at 40 m/s, from the frequencies above 250 Hz and the wavenumbers above 10
    rad/m that the test leaves out).
    """
    pts, plan = check_points(tg, v, grid, points, f_top)
    P = np.asarray(force_spectrum)
    U = _point_spectra(tg, v, np.asarray(positions, float), P, plan, pts, table)
    return PointSpectra(plan.omega, pts, U)


def check_points(tg: TrackOnGround, v: float, grid: Grid, points, f_top: float = F_TOP,
                 where: str = "") -> tuple[np.ndarray, _Plan]:
    """Refuse, before anything runs, ground points the dynamic forces' vibration does not
    compute (within :data:`MIN_CLEARANCE` of the strip), a grid that is not the plain
    window, or a computation over the memory budget (messages start with ``where``);
    returns the points and the plan."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise checks.InputValueError("ground points must be finite [x, y] pairs (m)")
    b = 0.5 * tg.contact_width
    near = np.abs(pts[:, 1]) - b < MIN_CLEARANCE
    if np.any(near):
        y = pts[near, 1][0]
        raise GroundError(
            f"{where}ground point y = {y:g} m is within {MIN_CLEARANCE:g} m of the track's contact "
            f"strip (half width {b:g} m): the ground's vibration of the dynamic forces is "
            f"computed away from the strip, |y| >= {b + MIN_CLEARANCE:g} m; the track itself "
            "is the passage's output")
    if grid.decay:
        raise GroundError(f"{where}the ground's vibration of the dynamic forces needs the "
                          "passage on the plain window (a soil has no exponential window)")
    plan = _plan(tg, v, grid, pts[:, 1], f_top, K_HI)
    _check_memory(plan, pts.shape[0], where)
    return pts, plan


def force_histories(tg: TrackOnGround, v: float, positions, force_spectrum: np.ndarray,
                    grid: Grid, points, t, table: StiffnessTable, f_top: float = F_TOP
                    ) -> GroundHistories:
    """:func:`point_spectra` brought back to the times ``t`` (s): displacement and velocity
    at every point, the spectra tapered from ``F_FLAT / F_TOP f_top`` to ``f_top``.  The
    histories are periodic in the passage's window ``[t0, t0 + T)``; outside it they are
    zero (before it no force acts; after it the passage and the ground have decayed, as the
    window is chosen for)."""
    spectra = point_spectra(tg, v, positions, force_spectrum, grid, points, table, f_top)
    t = np.atleast_1d(np.asarray(t, float))
    inside = (t >= grid.t0) & (t < grid.t0 + grid.duration)
    part = histories(spectra, t[inside], f_top)
    disp = np.zeros((spectra.points.shape[0], t.size))
    vel = np.zeros_like(disp)
    disp[:, inside], vel[:, inside] = part.displacement, part.velocity
    return GroundHistories(t, spectra.points, disp, vel)


def _check_memory(plan: _Plan, n_points: int, where: str = "") -> None:
    """Refuse before allocating: the point-load Green's function (every frequency, its
    transform's nodes), the spectra of a group of frequencies and the points' spectra."""
    n_m = plan.omega.size
    nodes = int(np.ceil((_green.U_TO - _green.U_FROM) * _green.N_LOG))
    need = (resources.BASELINE + 16.0 * n_m * nodes * 2 + 6 * GROUP_BYTES
            + 16.0 * n_points * n_m)
    resources.check(f"{where}the ground's vibration of the dynamic forces", need,
                    {"frequencies": f"{n_m} (to {plan.omega[-1] / (2 * np.pi):.4g} Hz)",
                     "points": str(n_points)},
                    "Use fewer ground points or a shorter passage window.")


def _point_spectra(tg, v, positions, P, plan: _Plan, pts, table) -> np.ndarray:
    """``U_p(omega_m)`` (m s) at every point, (points, M): per group of frequencies the
    press's coefficients, per point the line from ``x_p`` by one FFT, and per distance the
    strip's Green's function at the nodes ``n dx`` (even in ``n``)."""
    soil = tg.soil.layers
    b = 0.5 * tg.contact_width
    top = soil[0]
    c_slow = min(layer.shear_wave_speed for layer in soil)
    plane = _green.FlexibilityPlane.build(soil, plan.omega[0], plan.omega[-1])
    green = _green.point_green(plane, plan.omega, top.thickness, top.shear_wave_speed)
    distances, which = np.unique(np.abs(pts[:, 1]), return_inverse=True)
    U = np.zeros((pts.shape[0], plan.omega.size), complex)
    for rows in _groups(plan, GROUP_BYTES, P.shape[1]):
        k, coef = _press(tg, v, positions, P, plan, rows, table, None)
        N = int(plan.N[rows[0]])
        dx = plan.X / N
        n_r = int(np.floor(float(plan.R[rows].max()) / dx))
        s = dx * np.arange(n_r + 1)
        within = s[None, :] <= plan.R[rows][:, None]
        weight = np.where(within, dx * np.where(s > 0, 1.0, 0.5), 0.0)
        nodes = _green.strip_nodes(float(plan.omega[rows].max()) / c_slow, b)
        G = [_green.strip_green(green, rows, np.broadcast_to(s, (rows.size, s.size)), y, b, nodes)
             * weight for y in distances]
        for p, xp in enumerate(pts[:, 0]):
            q = _line(k, plan.dk, coef, N, xp)
            both = q[:, :n_r + 1] + q[:, (-np.arange(n_r + 1)) % N]
            U[p, rows] = np.sum(both * G[which[p]], axis=1)
    return U


#: Bound (bytes) on the phases ``exp(i omega t)`` held at once.
HISTORY_BYTES = 2 ** 26


def histories(spectra: PointSpectra, t, f_top: float = F_TOP) -> GroundHistories:
    """``u(t) = dOmega / (2 pi) (U(0) + 2 Re sum_m U_m exp(i omega_m t))`` at the times ``t``
    (s), ``U(0) = U(dOmega)``, tapered (``cos^2``) from ``F_FLAT / F_TOP f_top`` to ``f_top``
    Hz; the velocity with ``i omega``."""
    t = np.atleast_1d(np.asarray(t, float))
    U, pts, omega = spectra.displacement, spectra.points, spectra.omega
    d_omega = omega[0]
    taper = _taper(omega / (2 * np.pi), f_top)
    disp = np.zeros((pts.shape[0], t.size))
    vel = np.zeros_like(disp)
    step = max(1, min(4096, int(HISTORY_BYTES // (16 * max(t.size, 1)))))
    for s in range(0, omega.size, step):
        w = omega[s:s + step]
        e = np.exp(1j * np.outer(w, t))                              # (m, t)
        Um = U[:, s:s + step] * taper[s:s + step]
        disp += 2 * np.real(Um @ e)
        vel += 2 * np.real((Um * 1j * w) @ e)
    disp += np.real(U[:, :1])
    return GroundHistories(t, pts, disp * d_omega / (2 * np.pi), vel * d_omega / (2 * np.pi))


#: Fixed points on the track: frequencies to POINT_F_TOP Hz (tapered from 5/6 of it) and
#: wavenumbers to POINT_K_CAP rad/m: the rail within 2e-3 of its peak of the passage's
#: own under the wheels (``tests/test_ground_passage.py``, 40 m/s).  Chosen after measuring
#: once, a bogie over a 2 m dip on profile 3 at 70 m/s: 4.5e-4; 1.8e-3 with 10 rad/m, 1.7e-3
#: with 10 rad/m and 400 Hz (the wavenumbers matter more than the frequencies).
POINT_F_TOP, POINT_K_CAP = 250.0, 20.0


def layer_spectra(tg: TrackOnGround, v: float, positions, force_spectrum: np.ndarray,
                  grid: Grid, x, table: StiffnessTable, layer: int = 0,
                  f_top: float = POINT_F_TOP, k_cap: float = POINT_K_CAP) -> PointSpectra:
    """A track layer's deflection at fixed points ``x`` (m) under the dynamic forces, as
    spectra (m s): the same aligned sums as :func:`point_spectra` with the layer's kernel
    instead of the ground's press (frequencies to ``f_top`` Hz, wavenumbers to ``k_cap``
    rad/m)."""
    x = np.atleast_1d(np.asarray(x, float))
    P = np.asarray(force_spectrum)
    plan = _plan(tg, v, grid, None, f_top, k_cap)
    U = np.zeros((x.size, plan.omega.size), complex)
    for rows in _groups(plan, GROUP_BYTES, P.shape[1]):
        k, coef = _press(tg, v, np.asarray(positions, float), P, plan, rows, table, layer)
        U[:, rows] = (coef @ np.exp(1j * np.outer(k, x))).T
    return PointSpectra(plan.omega, np.stack([x, 0 * x], 1), U)


def rail_histories(tg: TrackOnGround, v: float, positions, force_spectrum: np.ndarray,
                   grid: Grid, x, t, table: StiffnessTable, layer: int = 0,
                   f_top: float = POINT_F_TOP, k_cap: float = POINT_K_CAP) -> np.ndarray:
    """:func:`layer_spectra` at the times ``t`` (s): (n_x, n_t) m."""
    spectra = layer_spectra(tg, v, positions, force_spectrum, grid, x, table, layer, f_top,
                            k_cap)
    return histories(spectra, t, f_top).displacement


def track_fields(tg: TrackOnGround, v: float, positions, force_spectrum: np.ndarray,
                 grid: Grid, table: StiffnessTable, points=(), times=(), x=(),
                 point_layer: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The track under the dynamic forces, from one pass over the frequencies (the press's
    coefficients at every ``(k, omega)`` are the costly part, shared):

    * ``point_layer``'s deflection at the fixed ``points`` (m) on the passage's own time
      axis, ``grid.time``: (n_t, n_points) m, by one inverse FFT (the spectra of
      :func:`layer_spectra` are on the grid's frequencies);
    * every layer along ``x`` (m) at the ``times`` (s): (n_times, n_layers, n_x) m, summed
      over frequency first (``C_j(t) = sum_m coef_mj exp(i omega_m t)``), then over the
      wavenumbers at each ``x`` (phases in chunks of :data:`PHASE_BYTES`).

    Frequencies to :data:`POINT_F_TOP` (tapered), wavenumbers to :data:`POINT_K_CAP`; the
    mean as in :func:`histories` (``U(0) = Re U(dOmega)``)."""
    points = np.atleast_1d(np.asarray(points, float))
    times, x = np.atleast_1d(np.asarray(times, float)), np.atleast_1d(np.asarray(x, float))
    P, positions = np.asarray(force_spectrum), np.asarray(positions, float)
    n_layers = len(tg.track.layers)
    snap = bool(times.size and x.size)
    layers = tuple(range(n_layers)) if snap else (point_layer,)
    at_points = layers.index(point_layer)
    plan = _plan(tg, v, grid, None, POINT_F_TOP, POINT_K_CAP)
    J = int(plan.J.max())
    taper = _taper(plan.omega / (2 * np.pi), POINT_F_TOP)
    U = np.zeros((points.size, plan.omega.size), complex)
    C = np.zeros((len(layers), times.size, 2 * J + 1), complex)      # 2 C_j(t)
    first = np.zeros((len(layers), 2 * J + 1), complex)              # U(dOmega)'s
    for rows in _groups(plan, GROUP_BYTES, P.shape[1] * len(layers)):
        k, coef = _press(tg, v, positions, P, plan, rows, table, layers)
        if points.size:
            U[:, rows] = (coef[at_points] @ np.exp(1j * np.outer(k, points))).T
        if snap:
            jr = (k.size - 1) // 2
            phase = np.exp(1j * np.outer(times, plan.omega[rows])) * (2 * taper[rows])
            C[:, :, J - jr:J + jr + 1] += np.einsum("sr,lrj->lsj", phase, coef)
            if rows[0] == 0:
                first[:, J - jr:J + jr + 1] = coef[:, 0]
    F = np.zeros((grid.n // 2 + 1, points.size), complex)
    m = np.rint(plan.omega / plan.omega[0]).astype(np.int64)
    F[m] = (U * taper).T
    F[0] = U[:, 0].real
    fixed = grid.to_time(F)
    along = np.zeros((times.size, n_layers, x.size))
    if snap:
        k = plan.dk * np.arange(-J, J + 1)
        step = max(1, int(PHASE_BYTES // (16 * k.size)))
        for a in range(0, x.size, step):         # the phases (2J + 1, chunk): bounded
            e = np.exp(1j * np.outer(k, x[a:a + step]))
            along[..., a:a + step] = (np.real(np.einsum("lsj,jx->slx", C, e))
                                      + np.real(first @ e)[None, :, :])
        along *= plan.omega[0] / (2 * np.pi)
    return fixed, along


#: Bound (bytes) on the phases ``exp(i k x)`` of :func:`track_fields` held at once.
PHASE_BYTES = 2 ** 26
