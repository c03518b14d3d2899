"""The moving static loads of a train on the layered ground: the ground's surface beside the
track (:func:`ground_vibration`, :func:`ground_histories`) and the track's layers at fixed
points and in snapshots (:func:`dead_load_histories`, :func:`dead_load_snapshots`).

The moving constant load's wavenumber rule of :mod:`fourtrack.runtime.ground.track_on_ground`
(nodes in the frequency the ground sees, ``s = v k``, one table for all speeds), with panels
narrow enough for ``exp(i k xi)`` over the distances the points need (:func:`reach`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.ground import stiffness as ground
from fourtrack.runtime.ground.track_on_ground import (
    PHASE,
    UNIFORM_UNTIL,
    SpeedGrid,
    TrackOnGround,
    _moving_sum,
    _xi,
)
from fourtrack.runtime.track import stack


def ground_vibration(tg: TrackOnGround, speeds, xi, distances, grid: SpeedGrid | None = None,
                     derivative: bool = False) -> np.ndarray:
    """Vertical displacement (m per N on each rail, real) of the ground's surface at ``xi`` (m
    ahead of the load) and lateral ``distances`` (m from the track's centre line) under a
    constant load moving at each speed (> 0), shape (n_speeds, n_distances, n_xi).

    The track presses on the ground with ``q = K_g w_last`` (both rails: twice the half
    track's ``K_g / 2``), spread evenly over the contact width; the surface answers with
    :func:`~fourtrack.runtime.ground.stiffness.surface_response`.  Its average over the strip is the
    last layer's deflection (tested).  ``derivative``: its slope along the track (1/m per N)."""
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    if v.ndim != 1 or not np.all(np.isfinite(v) & (v > 0)):
        raise checks.InputValueError(f"ground_vibration: speeds = {speeds!r} must be finite "
                                     "and > 0 (m/s)")
    xi, y = _xi(xi), _xi(distances)
    if grid is None:
        grid = vibration_grid(tg, float(v.min()), float(v.max()))
    return _moving_sum(v, xi, grid, _surface_values(tg, y, grid), derivative)


def vibration_grid(tg: TrackOnGround, v_min: float, v_max: float, xi_max: float = 60.0
                   ) -> SpeedGrid:
    """A :class:`SpeedGrid` that resolves ``exp(i k xi)`` out to ``|xi| = xi_max`` (m) and
    whose table also serves the lateral response's wavenumbers."""
    return SpeedGrid.build(tg, v_min, v_max, reach=ground.CROSS_EXTENT / (0.5 * tg.contact_width),
                           width=PHASE / xi_max, until=UNIFORM_UNTIL)


def _surface_values(tg: TrackOnGround, y: np.ndarray, grid: SpeedGrid):
    """``values(k, omega)`` of the surface at distances ``y`` per unit rail load (the last
    call's result kept: the displacement and its slope use the same nodes)."""
    module, kept = tg.track.module, {}

    def values(k, omega):
        key = (k.tobytes(), omega.tobytes())
        if key not in kept:
            Kg = 2.0 * tg.foundation(k, omega, grid.table)
            d1, ratios, _ = stack.condensed(module, k, omega, tg.track.params, Kg / 2)
            u = ground.surface_response(tg.soil.layers, k, omega, tg.contact_width, y,
                                        grid.table)
            kept.clear()
            kept[key] = (Kg * ratios[-1] / d1)[:, None] * u
        return kept[key]

    return values


@dataclass(frozen=True)
class GroundHistories:
    """The ground's surface at fixed points while a train's static loads pass (SI units)."""

    t: np.ndarray              # (n_t,) s
    points: np.ndarray         # (n_points, 2): x along the track, y from its centre line, m
    displacement: np.ndarray   # (n_points, n_t) m, positive downward
    velocity: np.ndarray       # (n_points, n_t) m/s


def ground_histories(tg: TrackOnGround, v: float, loads, positions, points, t,
                     grid: SpeedGrid | None = None) -> GroundHistories:
    """Quasi-static ground vibration: the surface at ``points`` ((x, y) pairs, m) at times
    ``t`` (s) while wheels with static ``loads`` (N each, on one rail; the other rail's
    mirror is implied by the half track) at ``positions`` ``l_i`` (m behind the first) run
    at ``v`` m/s, wheel ``i`` at ``x = v t - l_i``.  Superposes :func:`ground_vibration`
    (displacement, and ``-v d/dxi`` for the velocity) at ``xi = x - v t + l_i`` within
    :func:`reach` of each wheel."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise checks.InputValueError("ground_histories: points must be finite [x, y] pairs (m)")
    t = _xi(t)
    loads, positions = np.asarray(loads, float), np.asarray(positions, float)
    disp = np.zeros((points.shape[0], t.size))
    vel = np.zeros_like(disp)
    if grid is None:
        grid = vibration_grid(tg, v, v, max(reach(y0) for y0 in points[:, 1]))
    # the track's press on the ground and the surface at every distance, once for all points
    distances, column = np.unique(np.abs(points[:, 1]), return_inverse=True)
    every = _surface_values(tg, distances, grid)
    for j, (x0, y0) in enumerate(points):       # a few points; each one sum over the wheels
        def values(k, omega, c=column[j]):
            return every(k, omega)[:, c:c + 1]

        disp[j], vel[j] = _pass_by(v, grid, values, loads, positions, x0, t, reach(y0))
    return GroundHistories(t, points, disp, vel)


def _pass_by(v: float, grid: SpeedGrid, values, loads: np.ndarray, positions: np.ndarray,
             x0: float, t: np.ndarray, L: float) -> tuple[np.ndarray, np.ndarray]:
    """The field ``values`` (per unit load, of ``xi``) at the fixed ``x0`` while the loads
    pass, and its time derivative ``-v d/dxi`` (:func:`_loads_field` at ``xi = x0 - v t +
    l_i``)."""
    u, du = _loads_field(v, grid, values, loads, x0 - v * t[None, :] + positions[:, None], L)
    return u, -v * du


def _loads_field(v: float, grid: SpeedGrid, values, loads: np.ndarray, xi: np.ndarray,
                 L: float, derivative: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """``sum_i loads_i f(xi_i)`` over the wheels (``xi``: (wheels, n) m ahead of each) and its
    ``xi``-derivative: every wheel's field within ``L`` m, tapered (``cos^2``) over the last
    fifth, the slope with the taper's own."""
    shape = xi.shape
    xi = xi.ravel()
    near = np.abs(xi) < L
    vv = np.array([float(v)])
    u = np.zeros(xi.size)
    a = np.clip((np.abs(xi[near]) - 0.8 * L) / (0.2 * L), 0.0, 1.0)
    taper = np.cos(0.5 * np.pi * a) ** 2
    un = _moving_sum(vv, xi[near], grid, values)[0, 0]
    u[near] = un * taper
    total = loads @ u.reshape(shape)
    if not derivative:
        return total, None
    du = np.zeros(xi.size)
    dtaper = np.where((a > 0) & (a < 1), -0.5 * np.pi * np.sin(np.pi * a) / (0.2 * L),
                      0.0) * np.sign(xi[near])
    du[near] = _moving_sum(vv, xi[near], grid, values, True)[0, 0] * taper + un * dtaper
    return total, loads @ du.reshape(shape)


def dead_load_histories(tg: TrackOnGround, v: float, loads, positions, x, t, layer: int = 0,
                        grid: SpeedGrid | None = None) -> np.ndarray:
    """The track's ``layer`` (m, (n_t, n_x)) at fixed ``x`` (m) at times ``t`` (s) while
    static ``loads`` (N, on one rail) at ``positions`` (m behind the first) run at ``v``
    m/s: every wheel's moving constant-load deflection within :func:`reach` (60 m) of the
    point, tapered over its last fifth (the approximation stated there)."""
    x, t = _xi(x), _xi(t)
    loads, positions = np.asarray(loads, float), np.asarray(positions, float)
    L = reach(0.0)
    if grid is None:
        grid = vibration_grid(tg, v, v, L)
    every = _layer_values(tg, grid)

    def values(k, omega):
        return every(k, omega)[:, layer:layer + 1]

    out = np.empty((t.size, x.size))
    for j, x0 in enumerate(x):
        out[:, j] = _loads_field(v, grid, values, loads,
                                 x0 - v * t[None, :] + positions[:, None], L, False)[0]
    return out


def _layer_values(tg: TrackOnGround, grid: SpeedGrid):
    """``values(k, omega)``: every layer's kernel ``w_layer / p`` (points, layers) on the
    grid's table; a moving constant load meets the same nodes at every call, so the last
    call's result is kept."""
    n_layers, kept = len(tg.track.layers), {}

    def every(k, omega):
        key = (k.tobytes(), omega.tobytes())
        if key not in kept:
            d1, ratios, _ = stack.condensed(tg.track.module, k, omega, tg.track.params,
                                            tg.foundation(k, omega, grid.table))
            kept.clear()
            kept[key] = (ratios[:n_layers] / d1).T
        return kept[key]

    return every


def dead_load_snapshots(tg: TrackOnGround, v: float, loads, positions, times, x,
                        grid: SpeedGrid | None = None) -> np.ndarray:
    """Every track layer (m, (n_times, n_layers, n_x)) along ``x`` (m) at the ``times`` (s)
    under the static ``loads`` running at ``v`` (as :func:`dead_load_histories`)."""
    x, times = _xi(x), _xi(times)
    loads, positions = np.asarray(loads, float), np.asarray(positions, float)
    L = reach(0.0)
    if grid is None:
        grid = vibration_grid(tg, v, v, L)
    n_layers = len(tg.track.layers)
    every = _layer_values(tg, grid)
    out = np.empty((times.size, n_layers, x.size))
    for layer in range(n_layers):
        def values(k, omega, layer=layer):
            return every(k, omega)[:, layer:layer + 1]

        for s, ts in enumerate(times):
            out[s, layer] = _loads_field(v, grid, values, loads,
                                         x[None, :] - v * ts + positions[:, None], L, False)[0]
    return out


def reach(y: float) -> float:
    """How far along the track (m) a load's field is summed for a point ``y`` m from the
    centre line: ``max(60 m, 10 |y|)``, tapered (``cos^2``) over its last fifth.  An
    approximation: what is left out is the field beyond, which falls about like one over the
    distance in displacement (a few % of its peak 60 m along the centre line) and faster in
    velocity."""
    return max(60.0, 10.0 * abs(y))
