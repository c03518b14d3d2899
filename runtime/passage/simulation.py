"""Passages: the contact solve on a time window's grid, back to time, the moving dead load.

:func:`simulate` chooses the window and its FFT grid (:mod:`~fourtrack.runtime.passage.window`, which
states what the grid resolves and what it costs), solves eq. 42 for the whole train at every
frequency (:mod:`~fourtrack.runtime.passage.coupling`), brings every spectrum back to time, adds
fixed-point histories and snapshots (:mod:`~fourtrack.runtime.passage.fields`) and the moving dead
load, and the periodic response to wheel irregularities
(:mod:`~fourtrack.runtime.excitation.wheel`).  :func:`steady_state` is the exact response
to a harmonic profile (one frequency, no window).

Accuracy: displacements (rail, layers, wheels) converge to about ``tol`` of their peak or
better; contact forces more slowly, like ``sqrt(tol)``: a rigid wheel over a cosine dip has
a force that jumps where the dip's curvature jumps, so its spectrum decays only like
``1 / f``.  ``tests/test_trains.py`` asserts, for the paper's bogie over a 2 m dip on
``slab_track`` at the default ``tol = 1e-4`` against ``tol = 1e-6``: force within 3e-3 of
its peak (2.1e-3 seen), rail within ``tol`` (5e-6 seen).  Measured once against
``tol = 1e-8`` (not asserted): the bogie's force within 1.1e-4 at ``1e-6``; the quarter car
over a 20 m dip within 5e-3 near the jumps and 3e-4 elsewhere at ``1e-4``.  The default
``1e-4`` is what an engineer reads a force to (0.2 %); tighter tolerances cost frequencies
like ``sqrt(1 / tol) ln(1 / tol)``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.excitation.irregularity import CosineDip, Harmonic, SampledProfile
from fourtrack.runtime.passage.dead_load import (
    _dead_load_under_wheels,
    _snapshot_dead_load,
    dead_load,
    static_poles,
)
from fourtrack.runtime.passage.fields import (
    along_track,
    deflection,
    fixed_point_history,
    line_deflection,
)
from fourtrack.runtime.passage.interaction import (
    ContactResponse,
    InteractionError,
    contact_response,
)
from fourtrack.runtime.passage.periodic import periodic_response, plan_harmonics
from fourtrack.runtime.passage.window import (
    AMPLIFICATION,
    DEFAULT_TOL,
    TO_TIME_BYTES,
    Grid,
    WindowError,
    choose_grid,
    next_fast_len,
)
from fourtrack.runtime.track import stack
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train

# the window's and the fields' names stay importable from here, where they used to live
__all__ = [
    "AMPLIFICATION", "DEFAULT_TOL", "TO_TIME_BYTES", "ContactLossWarning", "Grid",
    "Simulation", "WindowError", "along_track", "check_passage", "choose_grid", "dead_load",
    "deflection", "fixed_point_history", "irregularity_spectrum", "line_deflection",
    "next_fast_len", "passage_memory", "simulate", "steady_state", "warn_contact_loss",
]


class ContactLossWarning(UserWarning):
    """The total contact force goes below zero: the wheel would lose contact."""


def warn_contact_loss(sim: Simulation, v: float) -> None:
    """Warn (:class:`ContactLossWarning`, in words) when a wheel's total contact force goes
    below zero: the linear model keeps the wheel on the rail, so the results are not
    physical there."""
    low, duration = sim.contact_loss()
    lost = np.nonzero(low < 0)[0]
    if lost.size:
        i = lost[np.argmin(low[lost])]
        warnings.warn(ContactLossWarning(
            f"v = {v:g} m/s: the total contact force of wheel(s) "
            f"{', '.join(str(j + 1) for j in lost)} goes below zero (wheel {i + 1}: down to "
            f"{low[i] / 1e3:.4g} kN against a static load of {sim.static_load[i] / 1e3:.4g} kN, "
            f"for {duration[i] * 1e3:.3g} ms): the wheel would lose contact, which the model "
            "(permanent contact) does not allow for; the results are not physical there"),
            stacklevel=3)


def _check_passage_arguments(where: str, track, train, v, tol) -> tuple[float, float]:
    """Types and ranges of the arguments every passage takes; ``(v, tol)`` as floats."""
    checks.instance(where, "track", track, Track, "Track.from_catalog(model, parameters)")
    from fourtrack.runtime.vehicle.train import Vehicle

    hint = ("wrap a single vehicle as Train((vehicle,))" if isinstance(train, Vehicle)
            else "Train((Vehicle.from_catalog(...), ...))")
    checks.instance(where, "train", train, Train, hint)
    v = checks.real(where, "v", v, "m/s")
    if not (np.isfinite(v) and v > 0):
        raise InteractionError(f"{where}: speed v = {v!r} m/s must be > 0 and finite: the "
                               "vehicles roll over the irregularity")
    tol = checks.real(where, "tol", tol)
    if not 0 < tol < 0.1:
        raise WindowError(f"{where}: tol = {tol!r} must be in (0, 0.1) (a relative accuracy)")
    return v, tol


def passage_memory(track: Track, train: Train, grid: Grid, n_points: int = 0,
                   n_snapshot_x: int = 0) -> float:
    """Estimated peak memory (bytes) of :func:`simulate` on ``grid`` (the memory plan)."""
    n_dofs = sum(len(veh.module.DOFS) for veh in train.vehicles)
    return resources.passage_bytes(grid.n, grid.n_time, train.n_wheels, len(track.layers),
                                   stack.degrees(track.module)[1], n_dofs,
                                   len(train.vehicles), n_points,
                                   n_snapshot_x * len(track.layers))


def check_passage(track: Track, train: Train, grid: Grid, tol: float, n_points: int = 0,
                  n_snapshot_x: int = 0, window: str = "", what: str = "this passage") -> None:
    """Refuse (:class:`~fourtrack.runtime.resources.ResourceError`) a passage whose
    estimated peak memory (:func:`passage_memory`) is over the budget, before anything is
    allocated.  The message gives the grid and what set it: the output window (``window``
    says where it came from, e.g. a far fixed point) and the tolerance."""
    T_out = grid.n_time * grid.dt
    resources.check(
        what, passage_memory(track, train, grid, n_points, n_snapshot_x),
        {"FFT grid": f"{grid.n:.4g} samples, {grid.duration:.4g} s at dt = {grid.dt:.3g} s",
         "output window": f"{T_out:.4g} s{' ' + window if window else ''}",
         "frequency range": f"0 to {0.5 / grid.dt:.4g} Hz, set by the irregularity and "
                            f"tolerance {tol:g}",
         "wheels": str(train.n_wheels)},
        "Shorten the output window (time_range, fewer or nearer fixed points), loosen the "
        "tolerance, or run fewer vehicles.")
    seconds = resources.passage_seconds(grid.n, train.n_wheels, n_points) + \
        stack.deep_stack_seconds(track.module, grid.n)
    resources.check_time(what, seconds, {"FFT grid": f"{grid.n:.4g} samples", "wheels": str(
        train.n_wheels), "track": f"{len(track.layers)} layers"}, "Shorten the output window, "
                         "loosen the tolerance, or give a track with fewer layers.")


def irregularity_spectrum(irregularity, Omega: np.ndarray, v: float) -> np.ndarray:
    """``dw(Omega)`` under the leading wheel: ``DW(Omega / v) / v`` (m s)."""
    return irregularity.spectrum(Omega / v) / v


@dataclass(frozen=True)
class Simulation:
    """Time histories of a passage (dynamic part unless named ``dead_load``).

    All arrays have time first.  Wheels front to back; ``points`` the fixed ``x`` (m).
    """

    time: np.ndarray
    positions: np.ndarray
    contact_force: np.ndarray        # (n_t, m) N, positive downward on the rail
    wheel_displacement: np.ndarray   # (n_t, m) m
    rail_displacement: np.ndarray    # (n_t, m) m, rail at the moving contacts
    layer_displacement: np.ndarray   # (n_t, n_layers, m) m, every layer under the contacts
    irregularity: np.ndarray         # (n_t, m) m, dw(v t - l_i), exact profile
    static_load: np.ndarray          # (m,) N
    rail_dead_load: np.ndarray       # (m,) m, rail under each wheel from the dead load
    vehicle_dofs: list[np.ndarray]   # per vehicle (n_t, n_dofs), module DOF order
    points: np.ndarray = field(default_factory=lambda: np.zeros(0))
    point_displacement: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    point_dead_load: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    snapshot_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    snapshot_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    snapshots: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    """(n_snapshots, n_layers, n_x) m: dynamic deflection of every layer along the track"""
    snapshot_dead_load: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    response: ContactResponse | None = None
    """The contact forces' spectra and the poles (what fixed points and snapshots sum); from
    :func:`simulate` without the wheels' and layers' spectra (memory): see
    :func:`~fourtrack.runtime.passage.interaction.contact_response` for those."""
    grid: Grid | None = None

    @property
    def total_contact_force(self) -> np.ndarray:
        """Static plus dynamic contact force (N), ``(n_t, m)``: below zero the wheel would
        lift off, which the model (permanent contact) does not allow for."""
        return self.static_load[None, :] + self.contact_force

    def contact_losses(self) -> list[list[tuple[float, float]]]:
        """Per wheel, every interval ``(t_start, t_end)`` (s) with a total force below zero
        (where the wheel would lift off; the model keeps it on the rail)."""
        return loss_intervals(self.time, self.total_contact_force)

    def contact_loss(self) -> tuple[np.ndarray, np.ndarray]:
        """Per wheel: the smallest total contact force (N) and how long (s) it is below
        zero on the time axis (0: the wheel keeps contact)."""
        total = self.total_contact_force
        dt = np.diff(self.time).mean() if self.time.size > 1 else 0.0
        return total.min(axis=0), (total < 0).sum(axis=0) * dt

    @property
    def contact_residual(self) -> float:
        """``max |w_wheel - w_rail - dw|`` (m): how well eq. 23 holds in time."""
        return float(np.max(np.abs(self.wheel_displacement - self.rail_displacement
                                   - self.irregularity)))


def loss_intervals(t: np.ndarray, contact: np.ndarray) -> list[list[tuple[float, float]]]:
    """Per column of ``contact (n_t, m)`` (a compression or a total force: positive in
    contact), the intervals ``(t_start, t_end)`` (s) where it is not, ends interpolated
    linearly between the samples."""
    out = []
    for d in np.asarray(contact, dtype=float).T:
        off = d <= 0
        flips = np.nonzero(np.diff(off.astype(int)))[0]
        ends = [float(t[k] + (t[k + 1] - t[k]) * d[k] / (d[k] - d[k + 1])) for k in flips]
        if off[0]:
            ends.insert(0, float(t[0]))
        if off[-1]:
            ends.append(float(t[-1]))
        out.append(list(zip(ends[::2], ends[1::2], strict=True)))
    return out


def simulate(track: Track, train: Train, v: float, irregularity, points=(),
             tol: float = DEFAULT_TOL, f_max: float | None = None,
             duration: float | None = None,
             t_start: float | None = None, g: float = 9.81,
             point_margin: float = 10.0, snapshot_times=(), snapshot_x=(),
             window: str = "exponential", wheel_irregularities: dict | None = None,
             period: float | None = None, grid: Grid | None = None) -> Simulation:
    """Passage of ``train`` at ``v`` over ``irregularity``: all time histories.

    Fixed-point histories ``w(x_p, t)`` (while the train is within ``point_margin`` m of the
    point) and snapshots of every layer at ``snapshot_times`` along ``snapshot_x`` are direct
    sums over frequencies of the moving-frame Green's function (:func:`line_deflection`).

    ``tol``, ``f_max``, ``duration``, ``t_start``, ``window`` and ``period`` choose the time
    grid (:func:`choose_grid`), unless a ``grid`` chosen already is given (a study's plan).

    ``wheel_irregularities`` (``{wheel index: WheelFlat | PolygonalWheel}``) adds the periodic
    steady state they cause (:func:`~fourtrack.runtime.passage.periodic.periodic_response`)
    to the contact forces, the wheels, the layers under the contacts and the irregularity
    columns (which then hold ``dw + dr``), the vehicle DOFs, the fixed-point histories and the
    snapshots (uniform ``snapshot_x``).
    """
    v, tol = _check_passage_arguments("simulate", track, train, v, tol)
    if isinstance(irregularity, Harmonic):
        raise checks.InputTypeError("simulate: a Harmonic irregularity has an exact steady "
                                    "state; use steady_state(track, train, v, harmonic)")
    checks.instance("simulate", "irregularity", irregularity, CosineDip | SampledProfile,
                    "a CosineDip or a SampledProfile")
    if wheel_irregularities:
        plan_harmonics(wheel_irregularities, v, tol)      # before any grid is sized
    if grid is None:
        grid = choose_grid(train, v, irregularity, tol, f_max, duration, t_start, window,
                           period=period)
    else:
        checks.instance("simulate", "grid", grid, Grid, "choose_grid(...)")
    # put t = 0 (the leading wheel at x = 0) on a sample, so that passages line up with it
    # (a t_start already on a sample stays there despite rounding in t0 / dt)
    grid = replace(grid, t0=np.floor(grid.t0 / grid.dt + 1e-9) * grid.dt)
    points = np.atleast_1d(np.asarray(points, dtype=float))
    st = np.atleast_1d(np.asarray(snapshot_times, dtype=float))
    sx = np.atleast_1d(np.asarray(snapshot_x, dtype=float))
    check_passage(track, train, grid, tol, points.size, st.size * sx.size)
    # the exponential window damps every spectrum (Omega - i eps), so an undamped track
    # would give numbers that depend on the window: refuse it on a few real frequencies
    track.poles(np.linspace(0.0, np.pi / grid.dt, 9)[1:], v)
    layers = range(len(track.layers))
    t_end = grid.time[-1]
    if st.size and not np.all((grid.t0 <= st) & (st <= t_end)):
        raise WindowError(f"snapshot times {st.tolist()} s must lie in the window "
                          f"[{grid.t0:.4g}, {t_end:.4g}] s")
    Omega = grid.Omega
    dw = irregularity_spectrum(irregularity, Omega, v)
    resp = contact_response(track, train, v, Omega, dw)
    t = grid.time
    positions = resp.positions
    # each spectrum is dropped once it is a history (only the forces' feed the field sums),
    # so that long trains never hold every spectrum beside every history
    wheel = grid.to_time(resp.wheel)
    dofs = [grid.to_time(d) for d in train.vehicle_dofs(Omega, resp.wheel)]
    resp = replace(resp, wheel=None)
    under = grid.to_time(resp.layers)
    resp = replace(resp, layers=None)
    static0 = static_poles(track, v)       # the dead load's, once per passage
    static, rail_static = _dead_load_under_wheels(track, train, v, g, static0)
    # fields away from the contacts drop terms worth less than tol / 10 of each layer's peak
    atol = 0.1 * tol * np.abs(under).max(axis=(0, 2))
    force = grid.to_time(resp.force)
    profile = irregularity.profile(v * t[:, None] - positions[None, :])
    if wheel_irregularities:
        per = periodic_response(track, train, v, wheel_irregularities, t, tol)
        force, wheel = force + per.contact_force, wheel + per.wheel_displacement
        under = under + per.layer_displacement
        profile = profile + per.irregularity
        points_wheels = per.fixed_points(points, point_margin, atol[0])
        dofs = [d + p for d, p in zip(dofs, per.vehicle_dofs, strict=True)]
    sim = Simulation(
        time=t,
        positions=positions,
        contact_force=force,
        wheel_displacement=wheel,
        rail_displacement=under[:, 0],
        layer_displacement=under,
        irregularity=profile,
        static_load=static,
        rail_dead_load=rail_static,
        vehicle_dofs=dofs,
        points=points,
        point_displacement=fixed_point_history(resp, grid, points, margin=point_margin,
                                               atol=atol[0])
        + (points_wheels if wheel_irregularities else 0.0),
        point_dead_load=dead_load(track, train, v, points[None, :], t[:, None], g=g,
                                  poles=static0),
        snapshot_times=st,
        snapshot_x=sx,
        snapshots=np.array([[along_track(resp, grid, sx, ts, layer, atol[layer])
                             + (per.along_track(sx, ts, layer) if wheel_irregularities else 0.0)
                             for layer in layers] for ts in st]
                           ).reshape(st.size, len(layers), sx.size),
        snapshot_dead_load=_snapshot_dead_load(track, train, v, sx, st, g, static0),
        response=resp,
        grid=grid,
    )
    warn_contact_loss(sim, v)
    return sim


def steady_state(track: Track, train: Train, v: float, irregularity: Harmonic, points=(),
                 g: float = 9.81, point_margin: float = 10.0, samples_per_period: int = 32,
                 snapshot_times=(), snapshot_x=(), time: np.ndarray | None = None
                 ) -> Simulation:
    """Steady-state response to a harmonic profile (exact: one frequency, no time window).

    The wheels see ``dw(v t - l_i) = Re(a exp(-i kappa l_i) exp(i Omega0 t))`` with
    ``kappa = 2 pi / wavelength`` and ``Omega0 = kappa v``; every output is
    ``Re(X exp(i Omega0 t))`` with ``X`` from eq. 42 at ``Omega0``.  The time axis covers the
    passage of the train over the fixed points, ``(x_min - point_margin) / v <= t <=
    (x_max + l_last + point_margin) / v``, at ``samples_per_period`` samples per period,
    unless ``time`` (s) is given.
    """
    v, _ = _check_passage_arguments("steady_state", track, train, v, DEFAULT_TOL)
    checks.instance("steady_state", "irregularity", irregularity, Harmonic,
                    "other irregularities need simulate()")
    Omega0 = irregularity.wavenumber * v
    Om = np.array([Omega0])
    resp = contact_response(track, train, v, Om, np.array([irregularity.complex_amplitude]))
    positions = resp.positions
    points = np.atleast_1d(np.asarray(points, dtype=float))
    st = np.atleast_1d(np.asarray(snapshot_times, dtype=float))
    sx = np.atleast_1d(np.asarray(snapshot_x, dtype=float))
    lo = (points.min() if points.size else 0.0) - point_margin
    hi = (points.max() if points.size else 0.0) + positions[-1] + point_margin
    period = 2 * np.pi / Omega0
    dt = period / samples_per_period
    t = (np.arange(np.floor(lo / v / dt), np.ceil(hi / v / dt) + 1) * dt if time is None
         else np.asarray(time, dtype=float))
    rot = np.exp(1j * Omega0 * t)

    def history(amplitude: np.ndarray) -> np.ndarray:
        amplitude = amplitude[0]
        return np.real(amplitude[None, ...] * rot.reshape((-1,) + (1,) * amplitude.ndim))

    layers = range(len(track.layers))
    under = resp.layers

    def field_at(x: np.ndarray, time: np.ndarray, layer: int) -> np.ndarray:
        # w(x, t) = Re(sum_j N_j G(x - v t + l_j, Omega0) exp(i Omega0 t)), exact
        x, time = np.broadcast_arrays(np.asarray(x, float), np.asarray(time, float))
        xi = x[..., None] - v * time[..., None] + positions
        G = resp.poles.greens(xi, layer)[0]
        return np.real((G @ resp.force[0]) * np.exp(1j * Omega0 * time))

    dofs = [history(d) for d in train.vehicle_dofs(Om, resp.wheel)]
    static0 = static_poles(track, v)       # the dead load's, once per passage
    static, rail_static = _dead_load_under_wheels(track, train, v, g, static0)
    sim = Simulation(
        time=t,
        positions=positions,
        contact_force=history(resp.force),
        wheel_displacement=history(resp.wheel),
        rail_displacement=history(under[:, 0]),
        layer_displacement=history(under),
        irregularity=irregularity.profile(v * t[:, None] - positions[None, :]),
        static_load=static,
        rail_dead_load=rail_static,
        vehicle_dofs=dofs,
        points=points,
        point_displacement=field_at(points[None, :], t[:, None], 0),
        point_dead_load=dead_load(track, train, v, points[None, :], t[:, None], g=g,
                                  poles=static0),
        snapshot_times=st,
        snapshot_x=sx,
        snapshots=np.array([[field_at(sx, ts, layer) for layer in layers] for ts in st]
                           ).reshape(st.size, len(layers), sx.size),
        snapshot_dead_load=_snapshot_dead_load(track, train, v, sx, st, g, static0),
        response=resp,
        grid=None,
    )
    warn_contact_loss(sim, v)
    return sim
