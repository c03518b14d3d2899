"""Time histories: frequency grid, contact solve, inverse FFT, moving dead load.

The moving-frame response is computed on the FFT grid ``Omega_q = 2 pi q / T`` and brought
back to time by an inverse real FFT over a window of length ``T`` from ``t0``.  Two windows:

``exponential`` (default; Kausel's exponential window)
    The spectra are evaluated on the shifted line ``Omega_q - i eps``: the transform of
    ``x(t) exp(-eps t)``, whose wrap-around is damped by ``exp(-eps T)``; multiplying the
    inverse FFT by ``exp(eps t)`` restores ``x``.  The response is causal (zero before the
    leading wheel reaches the irregularity, which is after ``t0``), so the wrap-around error
    is at most ``exp(-eps T) / (1 - exp(-eps T))`` of the peak, uniformly, whatever the
    damping of the vehicle (undamped suspensions too).  Only the output window
    ``[t0, t0 + T_out]`` is returned: there the restoring factor amplifies the frequency
    truncation error by at most ``exp(eps T_out) = e^2``, which the grid compensates
    (``eps = 2 / T_out``, ``T = ln(2 / tol) / eps``, ``f_max`` times ``e``).  The period
    is shorter when the vehicles are damped: after the last wheel leaves the irregularity
    (at ``t_last``) the response decays by itself, at least like ``exp(-sigma (t -
    t_last))`` with ``sigma`` the decay rate of the least damped vehicle mode (wheels held;
    on the track the car body's tail was measured to decay slightly faster), so ``T`` with
    ``(sigma + eps) T = ln(2 / tol) + sigma (t_last - t0)`` (at least ``T_out``) keeps the
    wrap-around below ``tol / 2`` of the peak: 21 s instead of 55 s for 32 cars, and the
    period grows like ``T_out`` plus a constant instead of ``5 T_out``.  Tested: four cars,
    this period against the window's alone, 6e-8 of the peak (a period that assumes the
    response dies within 20 ms is seen, 1.5e-2).  Shifting
    ``Omega`` adds damping to every mass term of track and vehicle (``omega -> omega - i
    eps``), so the poles in ``k`` move away from the real axis, never across it.
``plain``
    Real frequencies; the window covers the passage plus ``ln(1/tol) / sigma``, ``sigma``
    the decay rate of the least damped vehicle mode (wheels held), so that the response has
    decayed before it wraps around; undamped vehicles and short windows are refused.  It is
    kept as the independent check of the exponential window (they agree to ``tol``, tested;
    forces on a band wide enough that the Gibbs ringing near curvature jumps, which the
    exponential window amplifies up to ``e^2``, stays below it).

Both truncate in frequency where the discarded tail of the irregularity's spectrum changes
the profile by less than ``tol`` of its depth (cosine dip: spectrum ``~ u^-3``, tail
``~ 1 / (2 pi u^2)``), or at the profile's Nyquist frequency for sampled data; a coarser
``f_max`` is refused.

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

from . import checks, resources, stack
from .interaction import ContactResponse, InteractionError, contact_response
from .irregularity import CosineDip, Harmonic, SampledProfile
from .track import Track
from .train import Train


class WindowError(ValueError):
    """The requested time window or frequency grid cannot resolve the response."""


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


#: Default accuracy target of passages (see the module docstring for what it buys).
DEFAULT_TOL = 1e-4

#: Bound (bytes) on the temporaries of one block of inverse transforms in :meth:`Grid.to_time`.
TO_TIME_BYTES = resources.TO_TIME_BYTES


@dataclass(frozen=True)
class Grid:
    """Time window and its FFT frequency grid.

    ``decay`` is the ``eps`` (1/s) of the exponential window (0: plain window); ``n_out``
    the number of samples returned from ``t0`` (the accurate part; default all ``n``).
    """

    t0: float
    dt: float
    n: int
    decay: float = 0.0
    n_out: int | None = None

    @property
    def duration(self) -> float:
        """Length ``T`` (s) of the FFT window."""
        return self.n * self.dt

    @property
    def n_time(self) -> int:
        return self.n if self.n_out is None else self.n_out

    @property
    def time(self) -> np.ndarray:
        """The output times (s)."""
        return self.t0 + self.dt * np.arange(self.n_time)

    @property
    def Omega(self) -> np.ndarray:
        """``2 pi q / T - i eps`` (rad/s): where every spectrum is evaluated."""
        Om = 2 * np.pi * np.fft.rfftfreq(self.n, self.dt)
        return Om - 1j * self.decay if self.decay else Om

    def to_time(self, spectrum: np.ndarray) -> np.ndarray:
        """Inverse transform ``(1/2pi) ∫ F(Omega) exp(i Omega t) dOmega`` on the window.

        ``spectrum`` has the frequency axis first, ``(n_Omega, ...)``, evaluated at
        :attr:`Omega`; returns ``(n_time, ...)``.  Real signals: ``F(-Omega*) = F(Omega)*``.
        """
        shape = (-1,) + (1,) * (spectrum.ndim - 1)
        phase = np.exp(1j * self.Omega.real * self.t0).reshape(shape)
        flat = spectrum.reshape(spectrum.shape[0], -1)
        out = np.empty((self.n_time, flat.shape[1]))
        # a few columns at a time: the full-length inverse transform is needed only in part
        # (the output window), so its temporaries stay bounded by TO_TIME_BYTES
        step = max(1, int(TO_TIME_BYTES // (24 * self.n)))
        for c in range(0, flat.shape[1], step):
            block = flat[:, c:c + step] * phase.reshape(-1, 1)
            out[:, c:c + step] = np.fft.irfft(block, n=self.n, axis=0)[:self.n_time]
        out = out.reshape((self.n_time,) + spectrum.shape[1:])
        out /= self.dt
        if self.decay:
            out *= np.exp(self.decay * self.time).reshape(shape)
        return out


def next_fast_len(n: int) -> int:
    """The smallest even ``2^a 3^b 5^c >= n``: a length the FFT handles fast."""
    best = 2 ** int(np.ceil(np.log2(max(n, 2))))
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35
            while m < n or m % 2:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def _needed_f_max(irregularity, v: float, tol: float) -> float:
    """The frequency (Hz) up to which the irregularity's spectrum must be resolved."""
    if isinstance(irregularity, CosineDip):
        return irregularity.resolved_wavenumber(tol) * v / (2 * np.pi)
    if isinstance(irregularity, SampledProfile):
        return v / (2 * irregularity.dx)
    raise WindowError(f"no time window for irregularity {type(irregularity).__name__}")


#: ``exp(eps T_out)``: the exponential window's largest amplification in the output window.
AMPLIFICATION = np.e**2


def choose_grid(train: Train, v: float, irregularity, tol: float = DEFAULT_TOL,
                f_max: float | None = None, duration: float | None = None,
                t_start: float | None = None, window: str = "exponential",
                margin: float = 10.0, period: float | None = None) -> Grid:
    """The time window and frequency grid that resolve the passage to ``tol``.

    ``window = "exponential"``: ``t_start`` and ``duration`` (s) set the output window,
    any window that starts before the leading wheel reaches the irregularity; by default
    from a little before that instant until the last wheel is ``margin`` (m) past it.
    ``window = "plain"``: the FFT window itself, which must let the slowest vehicle mode
    decay to ``tol``.  ``f_max`` (Hz) may be given; an insufficient value is refused with
    the value required.  ``period`` (s; exponential window) is a least FFT period: passages
    at several speeds share one grid (the longest period any of them needs).
    """
    x_a, x_b = irregularity.extent
    positions = train.wheel_positions
    first = x_a / v
    last = (x_b + positions[-1]) / v
    if window not in ("exponential", "plain"):
        raise WindowError(f"window = {window!r}; allowed: 'exponential', 'plain'")
    if t_start is not None and t_start > first:
        raise WindowError(
            f"t_start = {t_start:g} s is after the leading wheel reaches the irregularity "
            f"(t = {first:.4g} s)")
    exponential = window == "exponential"
    tol_f = tol / AMPLIFICATION if exponential else tol
    needed_f = _needed_f_max(irregularity, v, tol_f)
    if f_max is not None and f_max < needed_f:
        raise WindowError(
            f"f_max = {f_max:g} Hz is too coarse for the irregularity at v = {v:g} m/s: its "
            f"spectrum needs up to {needed_f:.4g} Hz for tol = {tol:g}")
    f_top = needed_f if f_max is None else float(f_max)
    if exponential:
        end = last + margin / v
        t0 = first - 0.05 * (end - first) if t_start is None else float(t_start)
        T_out = end - t0 if duration is None else float(duration)
        if not T_out > 0:
            raise WindowError(f"duration = {T_out!r} s must be > 0")
        eps = np.log(AMPLIFICATION) / T_out
        T = np.log(2 / tol) / eps
        sigma, _ = train.slowest_decay()
        if sigma > 0:
            # after the last wheel leaves the irregularity the response also decays by
            # itself, at least like exp(-sigma (t - last)): the wrap-around of x(t + T)
            # into t >= t0 is then below exp(-eps T - sigma (t0 + T - last)) of the peak
            # (and a little longer than the output window, which must fit in the period)
            T = max(T_out + 2 / f_top,
                    min(T, (np.log(2 / tol) + sigma * (last - t0)) / (sigma + eps)))
        if period is not None:
            T = max(T, float(period))
        n = next_fast_len(int(np.ceil(2 * f_top * T)) + 2)
        dt = T / n
        return Grid(t0=t0, dt=dt, n=n, decay=eps, n_out=int(np.floor(T_out / dt)) + 1)
    sigma, f_mode = train.slowest_decay()
    if not sigma > 0:
        raise WindowError(
            f"a vehicle mode at {f_mode:.3g} Hz is undamped: the response never decays and no "
            "plain time window avoids wrap-around; use the exponential window or give the "
            "suspension some damping")
    decay = np.log(1 / tol) / sigma
    t0 = first - 0.05 * (last - first + decay) if t_start is None else float(t_start)
    if duration is not None and t0 + duration < last + decay:
        raise WindowError(
            f"time window of {duration:g} s is too short: the response must decay to {tol:g} "
            f"(slowest vehicle mode {f_mode:.3g} Hz decays at {sigma:.3g} 1/s), which needs "
            f"{last + decay - t0:.4g} s from t_start = {t0:.4g} s")
    T = last + decay - t0 if duration is None else float(duration)
    n = next_fast_len(int(np.ceil(2 * f_top * T)) + 2)
    return Grid(t0=t0, dt=T / n, n=n)


def _check_passage_arguments(where: str, track, train, v, tol) -> tuple[float, float]:
    """Types and ranges of the arguments every passage takes; ``(v, tol)`` as floats."""
    checks.instance(where, "track", track, Track, "Track.from_catalog(model, parameters)")
    from .train import Vehicle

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
    :func:`~fourtrack.runtime.interaction.contact_response` for those."""
    grid: Grid | None = None

    @property
    def total_contact_force(self) -> np.ndarray:
        """Static plus dynamic contact force (N), ``(n_t, m)``: below zero the wheel would
        lift off, which the model (permanent contact) does not allow for."""
        return self.static_load[None, :] + self.contact_force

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


def dead_load(track: Track, train: Train, v: float, x: np.ndarray, t: np.ndarray,
              layer: int = 0, g: float = 9.81) -> np.ndarray:
    """Moving dead load (eq. 22): deflection of ``layer`` at ``x`` (m) and times ``t`` (s).

    ``w(x, t) = sum_i G_i G_layer(x - v t + l_i, Omega = 0, v)``; broadcasts ``x`` against
    ``t``.  Exact (residues); at ``v = 0`` the static deflection.
    """
    track.check_speed(v)
    loads = train.static_wheel_loads(g)
    xi = np.asarray(x, dtype=float) - v * np.asarray(t, dtype=float)
    poles = track.poles(np.zeros(1), v)
    total = 0.0
    for load, l in zip(loads, train.wheel_positions, strict=True):
        total = total + load * poles.greens(xi + l, layer)[0]
    return np.real(total)


def _dead_load_under_wheels(track: Track, train: Train, v: float, g: float
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Static wheel loads (N) and the rail under each wheel from them (m): ``sum_j G_j
    A_ij(Omega = 0)``, constant in the moving frame."""
    static = train.static_wheel_loads(g)
    A0 = track.poles(np.zeros(1), v).matrix(train.wheel_positions)[0]
    return static, np.real(A0) @ static


def _snapshot_dead_load(track: Track, train: Train, v: float, sx: np.ndarray, st: np.ndarray,
                        g: float) -> np.ndarray:
    """Moving dead load of every layer along ``sx`` at the times ``st``, (n_t, layers, n_x)."""
    layers = range(len(track.layers))
    return np.array([[dead_load(track, train, v, sx, ts, layer, g) for layer in layers]
                     for ts in st]).reshape(st.size, len(layers), sx.size)


def simulate(track: Track, train: Train, v: float, irregularity, points=(),
             tol: float = DEFAULT_TOL, f_max: float | None = None,
             duration: float | None = None,
             t_start: float | None = None, g: float = 9.81,
             point_margin: float = 10.0, snapshot_times=(), snapshot_x=(),
             window: str = "exponential", wheel_irregularities: dict | None = None,
             period: float | None = None) -> Simulation:
    """Passage of ``train`` at ``v`` over ``irregularity``: all time histories.

    Fixed-point histories ``w(x_p, t)`` (while the train is within ``point_margin`` m of the
    point) and snapshots of every layer at ``snapshot_times`` along ``snapshot_x`` are direct
    sums over frequencies of the moving-frame Green's function (:func:`line_deflection`).

    ``tol``, ``f_max``, ``duration``, ``t_start``, ``window`` and ``period`` choose the time
    grid (:func:`choose_grid`).

    ``wheel_irregularities`` (``{wheel index: WheelFlat | PolygonalWheel}``) adds the periodic
    steady state they cause (:func:`~fourtrack.runtime.wheel_irregularity.periodic_response`)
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
    grid = choose_grid(train, v, irregularity, tol, f_max, duration, t_start, window,
                       period=period)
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
    static, rail_static = _dead_load_under_wheels(track, train, v, g)
    # fields away from the contacts drop terms worth less than tol / 10 of each layer's peak
    atol = 0.1 * tol * np.abs(under).max(axis=(0, 2))
    force = grid.to_time(resp.force)
    profile = irregularity.profile(v * t[:, None] - positions[None, :])
    if wheel_irregularities:
        from .wheel_irregularity import periodic_response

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
        point_dead_load=dead_load(track, train, v, points[None, :], t[:, None], g=g),
        snapshot_times=st,
        snapshot_x=sx,
        snapshots=np.array([[along_track(resp, grid, sx, ts, layer, atol[layer])
                             + (per.along_track(sx, ts, layer) if wheel_irregularities else 0.0)
                             for layer in layers] for ts in st]
                           ).reshape(st.size, len(layers), sx.size),
        snapshot_dead_load=_snapshot_dead_load(track, train, v, sx, st, g),
        response=resp,
        grid=grid,
    )
    warn_contact_loss(sim, v)
    return sim


def deflection(resp: ContactResponse, grid: Grid, x: np.ndarray, t: np.ndarray,
               layer: int = 0, chunk: int = 16) -> np.ndarray:
    """Dynamic deflection of ``layer`` at fixed positions ``x`` (m) and times ``t`` (s).

    ``w(x, t) = (1/2pi) ∫ exp(i Omega t) sum_j N_j(Omega) G(x - v t + l_j, Omega) dOmega``,
    summed on the FFT grid with the weights of :meth:`Grid.to_time` (exact on the grid: the
    same trigonometric interpolant, valid at any ``t`` of the window).  ``x`` and ``t``
    broadcast.  Terms below ``1e-16`` of the largest are skipped.  Each ``(x, t)`` pair costs
    a sum over all frequencies and poles.
    """
    x, t = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
    shape = x.shape
    x, t = x.reshape(-1), t.reshape(-1)
    out = np.zeros(x.size)
    Om = resp.Omega
    keep, coef = _weighted_forces(resp, grid)                   # (n_kept, m)
    Om = Om[keep]
    roots = resp.poles.roots[keep]
    res = resp.poles.residues[layer][keep]
    v = resp.speed
    Om_full = np.broadcast_to(Om[:, None], roots.shape)
    for side, sign in ((roots.imag > 0, 1.0), (roots.imag < 0, -1.0)):
        # one half-plane at a time; (Omega, pole) pairs flattened so that far from the
        # wheels only the slowly decaying poles that still matter are summed
        r, c, w = roots[side], res[side], Om_full[side]
        idx_o = np.nonzero(side)[0]
        for j, l in enumerate(resp.positions):
            a = c * coef[idx_o, j]
            log_floor = np.log(1e-16 * np.abs(a).max())
            log_a = np.log(np.abs(a) + 1e-300)
            xi_all = x - v * t + l
            idx = np.nonzero((xi_all >= 0) if sign > 0 else (xi_all < 0))[0]
            for s in range(0, idx.size, chunk):
                ii = idx[s:s + chunk]
                xi = xi_all[ii]
                sel = log_a - np.abs(r.imag) * np.abs(xi).min() > log_floor
                ph = np.exp(1j * (r[None, sel] * xi[:, None] + w[None, sel] * t[ii, None]))
                out[ii] += sign * np.real(1j * (ph @ a[sel]))
    return out.reshape(shape)


def fixed_point_history(resp: ContactResponse, grid: Grid, points: np.ndarray,
                        layer: int = 0, margin: float = 10.0, atol: float = 0.0) -> np.ndarray:
    """Dynamic deflection ``w_layer(x_p, t)`` at fixed points, shape ``(n_t, n_points)``.

    Lightly damped rail waves carry the response far from the wheels, so every time sample
    costs a sum over all frequencies and poles (:func:`line_deflection`): the history is
    evaluated only while the train is within ``margin`` (m) of the point,
    ``(x_p - margin) / v <= t <= (x_p + l_last + margin) / v``, and is NaN elsewhere.
    """
    t = grid.time
    out = np.full((t.size, points.size), np.nan)
    v = resp.speed
    for p_i, xp in enumerate(points):
        span = np.nonzero(((xp - margin) / v <= t) & (t <= (xp + resp.positions[-1] + margin) / v))[0]
        if span.size:
            out[span, p_i] = line_deflection(resp, grid, xp, t[span[0]], 0.0, grid.dt,
                                             span.size, layer, atol)
    return out


def along_track(resp: ContactResponse, grid: Grid, x: np.ndarray, t: float,
                layer: int = 0, atol: float = 0.0) -> np.ndarray:
    """Dynamic deflection of ``layer`` along ``x`` (m) at time ``t`` (s): a snapshot."""
    x = np.asarray(x, dtype=float)
    d = np.diff(x)
    if x.size > 2 and np.all(np.abs(d - d[0]) <= 1e-9 * np.abs(d[0])):
        return line_deflection(resp, grid, x[0], t, d[0], 0.0, x.size, layer, atol)
    return deflection(resp, grid, x, t, layer)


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
    static, rail_static = _dead_load_under_wheels(track, train, v, g)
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
        point_dead_load=dead_load(track, train, v, points[None, :], t[:, None], g=g),
        snapshot_times=st,
        snapshot_x=sx,
        snapshots=np.array([[field_at(sx, ts, layer) for layer in layers] for ts in st]
                           ).reshape(st.size, len(layers), sx.size),
        snapshot_dead_load=_snapshot_dead_load(track, train, v, sx, st, g),
        response=resp,
        grid=None,
    )
    warn_contact_loss(sim, v)
    return sim


def _weighted_forces(resp: ContactResponse, grid: Grid | None,
                     weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The frequencies that matter and their ``N_j(Omega_q)`` times the weights of the
    inverse real FFT on the grid (or ``weights``): ``(keep (n_Omega,), coef (n_kept, m))``.

    Frequencies whose weighted forces are all below 1e-14 of the largest are left out; only
    the kept rows are copied (a long train's spectra are the largest arrays of a study)."""
    if weights is None:
        weights = np.full(resp.Omega.size, 2.0 / grid.duration)
        weights[0] = 1.0 / grid.duration
        if grid.n % 2 == 0:
            weights[-1] = 1.0 / grid.duration
    mag = np.abs(resp.force).max(axis=1) * np.abs(weights)
    keep = mag > 1e-14 * mag.max() if mag.max() > 0 else np.zeros(mag.size, bool)
    return keep, resp.force[keep] * weights[keep, None]


def line_deflection(resp: ContactResponse, grid: Grid | None, x0: float, t0: float, dx: float,
                    dt: float, n: int, layer: int = 0, atol: float = 0.0,
                    chunk: int = 2048, weights: np.ndarray | None = None) -> np.ndarray:
    """Dynamic deflection of ``layer`` at ``(x0 + s dx, t0 + s dt)``, ``s = 0 .. n-1``.

    The same sum as :func:`deflection` (exact on the grid), organised for a uniform line in
    the ``(x, t)`` plane: a fixed point (``dx = 0``) or a snapshot (``dt = 0``).

    Between two consecutive wheels along the line the wheels ahead of a sample act through
    the upper poles and those behind through the lower ones, and their sum is a wave sum
    from the nearest wheel with cumulative amplitudes (the wave amplitudes of
    :mod:`~fourtrack.runtime.coupling`, built by one recurrence along the train): every sample
    costs one sum over (frequency, pole) terms per side, whatever the number of wheels.
    Each term is a geometric sequence along the line, ``a exp(i (r xi_s + Omega t_s)) =
    a exp(i (r xi_ref + Omega t_ref)) z^s``, so blocks of ``B ~ sqrt(n)`` samples become one
    matrix product ``(blocks x terms) @ (terms x B)``; offsets run away from the reference
    wheel, where the wave factors decay.

    With ``atol > 0`` (m) the smallest terms of each side are dropped as long as the sum of
    their largest magnitudes over the intervals (times the window's largest restoring
    factor), a bound on the error since every ``|exp(i r xi)| <= 1`` on its side, stays
    below ``atol / 2``; otherwise terms below ``1e-16`` of the largest.

    ``weights`` replaces the inverse-FFT weights of ``grid``: ``1`` for a Fourier series
    ``Re sum_q N_q G exp(i Omega_q t)`` (periodic steady states).
    """
    from .coupling import _sides

    out = np.zeros(n)
    keep, coef = _weighted_forces(resp, grid, weights)
    if not keep.any() or n == 0:
        return out
    Om = resp.Omega[keep]
    roots, res = resp.poles.roots[keep], resp.poles.residues[layer][keep]
    v, pos = resp.speed, np.asarray(resp.positions, dtype=float)
    m = pos.size
    dxi = dx - v * dt
    base = x0 - v * t0 + pos                      # xi_j at s = 0, increasing with j
    # interval k: the samples with exactly k wheels behind them (xi_j < 0 for j < k)
    # (counted without an (n, m) array: base is sorted, xi_j < 0 <=> base_j < -s dxi)
    k_of_s = np.searchsorted(base, -np.arange(n) * dxi, side="left")
    order = np.argsort(k_of_s, kind="stable")      # each interval's samples stay in order
    bounds = np.searchsorted(k_of_s[order], np.arange(m + 2))
    intervals = [order[bounds[k]:bounds[k + 1]] for k in range(m + 1)]
    growth = float(np.exp(np.max(-np.imag(Om)) * max(t0, t0 + (n - 1) * dt, 0.0)))
    (rU, gU), (rL, gL) = _sides(roots, res[None])
    # wheels ahead of a sample act through the upper poles, referred to the nearest of them
    # (wheel k of interval k), with amplitudes alpha_k = sum_{j >= k} N_j exp(i r (l_j - l_k))
    # built back to front; wheels behind through the lower poles, referred to wheel k - 1,
    # built front to back
    sides = ((rU, gU[0], range(m - 1, -1, -1), 0, -1), (rL, gL[0], range(m), 1, 1))
    for r, g, order, shift, direction in sides:
        w = np.broadcast_to(Om[:, None], r.shape)
        # the distance from the wheel handled before (the recurrence's step)
        steps = [(j, pos[j - direction] - pos[j] if 0 <= j - direction < m else 0.0)
                 for j in order]
        # first pass: each term's largest amplitude over the intervals, for the truncation
        amp = np.zeros(r.shape, dtype=complex)
        biggest = np.zeros(r.shape)
        hop = _Hops(r)
        for j, d in steps:
            amp = amp * hop(d) + coef[:, j, None]
            biggest = np.maximum(biggest, np.abs(g * amp))
        big = biggest > 1e-16 * biggest.max() if biggest.max() > 0 else biggest > 0
        if atol > 0:
            flat = np.argsort(biggest, axis=None)
            dropped = np.cumsum(biggest.reshape(-1)[flat]) * growth <= atol / 2
            big.reshape(-1)[flat[dropped]] = False
        q, c = np.nonzero(big)
        _interval_sums(out, r[q, c], g[q, c], w[q, c], coef, q, steps, intervals, shift,
                       base, t0, dxi, dt, chunk)
    return out


class _Hops:
    """``exp(i r d)`` for the few distinct distances ``d`` between consecutive wheels of a
    train (wheelbase, bogie centres, car ends), each computed once."""

    def __init__(self, r: np.ndarray):
        self.r, self.seen = r, {}

    def __call__(self, d: float) -> np.ndarray:
        key = round(d, 9)
        if key not in self.seen:
            self.seen[key] = np.exp(1j * self.r * d)
        return self.seen[key]


def _flush(out: np.ndarray, pending: list, E: tuple | None) -> None:
    """The stacked block starts times the offsets ``E = (z^o, Re, Im)``, added where they
    belong (``-1``: past an interval's end)."""
    if pending:
        R = np.concatenate([p[0] for p in pending])
        P = np.concatenate([p[1] for p in pending])
        # only the real part is wanted: two real products instead of one complex one
        vals = R.real @ E[1].T - R.imag @ E[2].T
        valid = P >= 0
        out[P[valid]] += vals[valid]      # each sample once per side: no repeats
        pending.clear()


def _interval_sums(out: np.ndarray, r: np.ndarray, g: np.ndarray, w: np.ndarray,
                   coef: np.ndarray, q: np.ndarray, steps, intervals, shift: int,
                   base: np.ndarray, t0: float, dxi: float, dt: float, chunk: int,
                   rows_per_product: int = 256) -> None:
    """Add ``Re sum_terms g amp_k exp(i (r xi_k(s) + w t_s))`` over every interval's samples
    to ``out``; term ``(q, r)`` has amplitude ``amp_k``, built wheel by wheel (``steps``:
    wheel ``j`` and the distance to the next one) from the weighted forces ``coef[q, j]``.

    Every interval walks away from its reference wheel in the same direction, so all share
    one offset matrix ``z^o`` (``B x terms``, one exponential per term), and the block starts
    of many intervals are stacked into one matrix product ``(starts x terms) @ (terms x B)``.
    """
    total = sum(idx.size for idx in intervals)
    block = int(np.clip(np.sqrt(max(total, 1)), 16, 128))
    for c0 in range(0, r.size, chunk):
        rc, gc, wc, qc = r[c0:c0 + chunk], g[c0:c0 + chunk], w[c0:c0 + chunk], q[c0:c0 + chunk]
        amp = np.zeros(rc.size, dtype=complex)
        E, walk = None, 0
        pending: list[tuple[np.ndarray, np.ndarray]] = []
        hop = _Hops(rc)
        for j, d in steps:
            amp = amp * hop(d) + coef[qc, j] if d else amp + coef[qc, j]
            idx = intervals[j + shift]
            if idx.size == 0:
                continue
            if np.abs(base[j] + idx[-1] * dxi) < np.abs(base[j] + idx[0] * dxi):
                idx = idx[::-1]           # walk away from the reference wheel j
            sgn = 1 if idx.size < 2 else int(idx[1] - idx[0])
            if E is None or sgn != walk:
                _flush(out, pending, E)
                walk = sgn
                Z = np.empty((block, rc.size), dtype=complex)
                Z[0] = 1.0
                if block > 1:
                    z = np.exp(1j * (rc * dxi + wc * dt) * sgn)
                    for o in range(1, block):      # (numpy's complex cumprod is slower)
                        np.multiply(Z[o - 1], z, out=Z[o])
                E = (Z, np.ascontiguousarray(Z.real), np.ascontiguousarray(Z.imag))
            # the block starts idx[0] + sgn block i: one exponential for the first, then
            # powers of z^(sgn block) (which decay too: the walk is away from the wheel)
            ref = np.empty((-(-idx.size // block), rc.size), dtype=complex)
            ref[0] = (gc * amp) * np.exp(1j * (rc * (base[j] + idx[0] * dxi)
                                               + wc * (t0 + idx[0] * dt)))
            if ref.shape[0] > 1:
                zB = Z[-1] * Z[1]               # block >= 16
                for i in range(1, ref.shape[0]):
                    np.multiply(ref[i - 1], zB, out=ref[i])
            where = np.full(ref.shape[0] * block, -1)
            where[:idx.size] = idx
            pending.append((ref, where.reshape(-1, block)))
            if sum(p[0].shape[0] for p in pending) >= rows_per_product:
                _flush(out, pending, E)
        _flush(out, pending, E)
