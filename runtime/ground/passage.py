"""Passages over irregularities on the layered ground: the moving harmonic load's Green's
functions (:mod:`fourtrack.runtime.ground.moving_green`), the contact solve, back to time.

The passage's FFT grid (the plain window of :mod:`~fourtrack.runtime.passage.window`: real
frequencies, because the soil's hysteretic damping has no analytic continuation to the
exponential window's complex ones) is far finer than the Green's functions vary, so they
are computed on adaptive nodes among its frequencies and interpolated by a cubic spline
(:func:`receptance_spline`); the vehicles' impedances and the dense contact solve are taken
at every FFT frequency.  Accuracy (``tests/test_ground_passage.py``): the whole passage meets
the residue method to 3e-9 when the ground is replaced by a Kelvin–Voigt foundation; on soil
profile 3 the Green's functions are within 3e-5 of a quadrature with the exact ``K_g`` (the
table's error, reduced by the track's stiffness).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.excitation.irregularity import CosineDip, Harmonic, SampledProfile
from fourtrack.runtime.ground import dynamic as ground_dynamic
from fourtrack.runtime.ground.moving_green import (
    moving_receptance,
    panel_bytes,
    receptance_nodes,
    receptance_spline,
    stiffness_table,
)
from fourtrack.runtime.ground.static_loads import dead_load_histories, dead_load_snapshots
from fourtrack.runtime.ground.table import StiffnessTable
from fourtrack.runtime.ground.track_on_ground import (
    GroundError,
    TrackOnGround,
)
from fourtrack.runtime.passage.interaction import excitation, times_blocks, vehicle_forces
from fourtrack.runtime.passage.simulation import (
    Simulation,
    _check_passage_arguments,
    irregularity_spectrum,
    warn_contact_loss,
)
from fourtrack.runtime.passage.window import DEFAULT_TOL, Grid, WindowError, choose_grid
from fourtrack.runtime.vehicle.train import Train


def separations(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ``l_j - l_i`` (m) and, for every pair ``(i, j)``, its index."""
    xi = positions[None, :] - positions[:, None]
    unique, index = np.unique(np.round(xi, 9), return_inverse=True)
    return unique, index.reshape(xi.shape)


def passage_grid(train: Train, v: float, irregularity, tol: float = DEFAULT_TOL,
                 f_max: float | None = None, duration: float | None = None,
                 t_start: float | None = None) -> Grid:
    """The plain window's grid of a passage on the ground (:func:`~fourtrack.runtime.passage.window.
    choose_grid`), with the reason the exponential window cannot serve."""
    try:
        return choose_grid(train, v, irregularity, tol, f_max, duration, t_start,
                           window="plain")
    except WindowError as exc:
        if "undamped" in str(exc):
            raise GroundError(
                f"{exc}. On a soil only the plain window applies (the soil's hysteretic "
                "damping is defined at real frequencies only): give the suspension some "
                "damping") from None
        raise


#: Peak bytes each thread beyond the first adds to a passage on the ground (measured).
THREAD_BYTES = 64 * 2 ** 20


def passage_memory(tg: TrackOnGround, train: Train, grid: Grid, n_points: int = 0,
                   n_snapshot_values: int = 0) -> float:
    """Estimated peak bytes of :func:`simulate` on ``grid``: the ground's stiffness table,
    the Green's functions on their nodes (twice :func:`receptance_nodes`, as refined) and on
    a block of the contact solve, the quadrature's panels (one group, :func:`panel_bytes`),
    the spectra
    and histories of a passage (:func:`~fourtrack.runtime.resources.passage_bytes`)."""
    n_freq = grid.n // 2 + 1
    m, n_layers = train.n_wheels, len(tg.track.layers)
    xi = separations(train.wheel_positions)[0]
    n_xi = xi.size
    n_dofs = sum(len(veh.module.DOFS) for veh in train.vehicles)
    d = 2 * np.pi / grid.duration
    n_nodes = min(n_freq, 2 * receptance_nodes(d * np.arange(n_freq)).size)
    table = 64.0 * 2 ** 20
    greens = 16.0 * n_layers * n_xi * (5 * n_nodes + _solve_block(m))
    solve = 16.0 * _solve_block(m) * m * m * 3
    points = (6 * ground_dynamic.GROUP_BYTES + 16.0 * n_points * (3 * n_freq + grid.n)
              if n_points or n_snapshot_values else 0.0)
    if n_snapshot_values:       # the phases along x (bounded) and the layers' values
        points += ground_dynamic.PHASE_BYTES + 16.0 * n_layers * n_snapshot_values * 4
    # each further thread: ~70 MB more at the peak (measured, bogie over the dip: 250 MB on
    # one thread, 320 MB on two; the BLAS threads' buffers and the table's parallel parts)
    threads = THREAD_BYTES * (resources.threads() - 1)
    return (resources.BASELINE + table + greens + solve + panel_bytes(n_nodes, n_layers, xi)
            + threads + points
            + resources.passage_bytes(grid.n, grid.n_time, m, n_layers, 0, n_dofs,
                                      len(train.vehicles), n_points))


def check_passage(tg: TrackOnGround, train: Train, grid: Grid, what: str,
                  n_points: int = 0, n_snapshot_values: int = 0) -> None:
    """Refuse (:class:`~fourtrack.runtime.resources.ResourceError`) a passage on the ground
    whose :func:`passage_memory` is over the budget, before anything is allocated."""
    resources.check(
        what, passage_memory(tg, train, grid, n_points, n_snapshot_values),
        {"FFT grid": f"{grid.n:.4g} samples, {grid.duration:.4g} s at dt = {grid.dt:.3g} s "
                     "(plain window: the passage and the vehicles' decay)",
         "wheels": str(train.n_wheels)},
        "Loosen the tolerance, lower f_max, shorten the window or run fewer vehicles.")


#: Bound (bytes) on the dense contact solve's matrices per block of frequencies.
SOLVE_BYTES = 2 ** 27


def _solve_block(m: int) -> int:
    """Frequencies per block of the contact solve for ``m`` wheels (at most 4096)."""
    return int(max(1, min(4096, SOLVE_BYTES // (16 * 3 * m * m))))


def simulate(tg: TrackOnGround, train: Train, v: float, irregularity,
             tol: float = DEFAULT_TOL, g: float = 9.81, grid: Grid | None = None,
             table: StiffnessTable | None = None, points=(), snapshot_times=(),
             snapshot_x=()) -> Simulation:
    """Passage of ``train`` at ``v`` (m/s) over ``irregularity`` on the track on the ground:
    the contact forces, the wheels, every layer under the contacts, the vehicles' DOFs.

    The grid is the plain window's (:func:`passage_grid`, from ``tol``) unless given; the
    contact solve is eq. 42 with the matrix ``A_ij = G_rail(l_j - l_i, Omega, v)`` of
    :func:`moving_receptance` (interpolated between its nodes, :func:`receptance_nodes`),
    dense (the train's vehicles all couple through the ground).  The dead load under the
    wheels is the same Green's functions at ``Omega = 0``.  At fixed ``points`` (x, m) the
    rail's dynamic deflection comes from the contact forces' spectra by
    :func:`~fourtrack.runtime.ground.dynamic.track_fields` (frequencies to 250 Hz,
    wavenumbers to 20 rad/m: within 2e-3 of the rail's peak) and its dead load from the
    moving constant loads (:func:`~fourtrack.runtime.ground.static_loads.dead_load_histories`,
    the loads within 60 m).  Snapshots (every layer along ``snapshot_x`` at
    ``snapshot_times``) likewise, from the same pass over the frequencies (its dead load by
    :func:`~fourtrack.runtime.ground.static_loads.dead_load_snapshots`).  Accuracy: module
    docstring.
    """
    v, tol = _check_passage_arguments("ground_passage.simulate", tg.track, train, v, tol)
    checks.instance("ground_passage.simulate", "irregularity", irregularity,
                    CosineDip | SampledProfile, "a CosineDip or a SampledProfile")
    if grid is None:
        grid = passage_grid(train, v, irregularity, tol)
    elif grid.decay:
        raise GroundError("ground_passage.simulate: the grid has an exponential window "
                          "(decay > 0); on a soil only the plain window applies "
                          "(passage_grid)")
    # t = 0 (the leading wheel at x = 0) on a sample, as in every passage
    grid = replace(grid, t0=np.floor(grid.t0 / grid.dt + 1e-9) * grid.dt)
    n_freq = grid.n // 2 + 1
    st, sx = np.atleast_1d(np.asarray(snapshot_times, float)), np.atleast_1d(
        np.asarray(snapshot_x, float))
    check_passage(tg, train, grid, f"the passage at v = {v:g} m/s on the ground",
                  int(np.size(points)), st.size * sx.size)
    if table is None:
        table = stiffness_table(tg)
    Omega = grid.Omega
    positions = train.wheel_positions
    m, n_layers = positions.size, len(tg.track.layers)
    xi, pair = separations(positions)
    spline = receptance_spline(tg, v, Omega, xi, table)
    static = train.static_wheel_loads(g)
    G0 = spline(0.0).real                                           # (layers, n_xi)
    rail_static = G0[0][pair] @ static
    dw = irregularity_spectrum(irregularity, Omega, v)
    wheel = np.empty((n_freq, m), complex)
    force = np.empty((n_freq, m), complex)
    layers = np.empty((n_freq, n_layers, m), complex)
    block = _solve_block(m)
    for s in range(0, n_freq, block):
        sl = slice(s, s + block)
        G = spline(Omega[sl])                                       # (b, layers, n_xi)
        A = G[:, 0][:, pair]                                        # (b, m, m)
        blocks = train.wheel_impedance_blocks(Omega[sl])
        system = times_blocks(A, blocks)
        system += np.eye(m)
        w = np.linalg.solve(system, excitation(Omega[sl], positions, v, dw[sl])[..., None])
        wheel[sl] = w[..., 0]
        force[sl] = vehicle_forces(blocks, wheel[sl])
        layers[sl] = np.einsum("blij,bj->bli", G[:, :, pair], force[sl])
    t = grid.time
    points = np.atleast_1d(np.asarray(points, dtype=float))
    fields = _no_fields(t.size, n_layers)
    snap = bool(st.size and sx.size)
    if points.size or snap:
        # one pass over the frequencies for both (the press's coefficients are shared)
        fixed, along = ground_dynamic.track_fields(tg, v, positions, force, grid, table,
                                                   points, st if snap else (), sx)
        if points.size:
            fields.update(points=points, point_displacement=fixed,
                          point_dead_load=dead_load_histories(tg, v, static, positions,
                                                              points, t))
        if snap:
            fields.update(snapshot_times=st, snapshot_x=sx, snapshots=along,
                          snapshot_dead_load=dead_load_snapshots(tg, v, static, positions,
                                                                 st, sx))
    sim = Simulation(
        time=t,
        positions=positions,
        contact_force=grid.to_time(force),
        wheel_displacement=grid.to_time(wheel),
        rail_displacement=grid.to_time(layers[:, 0]),
        layer_displacement=grid.to_time(layers),
        irregularity=irregularity.profile(v * t[:, None] - positions[None, :]),
        static_load=static,
        rail_dead_load=rail_static,
        vehicle_dofs=[grid.to_time(d) for d in train.vehicle_dofs(Omega, wheel)],
        grid=grid,
        **fields,
    )
    warn_contact_loss(sim, v)
    return sim


def steady_state(tg: TrackOnGround, train: Train, v: float, irregularity: Harmonic,
                 g: float = 9.81, samples_per_period: int = 32,
                 time: np.ndarray | None = None, margin: float = 10.0,
                 table: StiffnessTable | None = None) -> Simulation:
    """Steady state of ``train`` at ``v`` over a harmonic rail profile on the ground (one
    frequency ``Omega0 = 2 pi v / wavelength``, no window, so exact up to the Green's
    functions' quadrature): every output ``Re(X exp(i Omega0 t))``, ``X`` from eq. 42 with
    :func:`moving_receptance` at ``Omega0``.  The time axis covers the train's passage over
    ``x = 0`` (``-margin / v .. (l_last + margin) / v``) at ``samples_per_period``, unless
    ``time`` (s) is given.  Fixed points and snapshots are not computed (empty)."""
    v, _ = _check_passage_arguments("ground_passage.steady_state", tg.track, train, v,
                                    DEFAULT_TOL)
    checks.instance("ground_passage.steady_state", "irregularity", irregularity, Harmonic,
                    "a Harmonic profile; passages over other profiles: simulate()")
    if table is None:
        table = stiffness_table(tg)
    positions = train.wheel_positions
    n_layers = len(tg.track.layers)
    xi, pair = separations(positions)
    Omega0 = irregularity.wavenumber * v
    Om = np.array([Omega0])
    G = moving_receptance(tg, v, np.array([0.0, Omega0]), xi, table)
    blocks = train.wheel_impedance_blocks(Om)
    system = times_blocks(G[1:, 0][:, pair], blocks)
    system += np.eye(positions.size)
    wheel = np.linalg.solve(system, excitation(Om, positions, v, np.array(
        [irregularity.complex_amplitude]))[..., None])[..., 0]
    force = vehicle_forces(blocks, wheel)
    layers = np.einsum("blij,bj->bli", G[1:, :, pair], force)
    if time is None:
        dt = 2 * np.pi / Omega0 / samples_per_period
        t = np.arange(np.floor(-margin / v / dt), np.ceil((positions[-1] + margin) / v / dt)
                      + 1) * dt
    else:
        t = np.asarray(time, dtype=float)
    rot = np.exp(1j * Omega0 * t)

    def history(amplitude: np.ndarray) -> np.ndarray:
        a = amplitude[0]
        return np.real(a[None, ...] * rot.reshape((-1,) + (1,) * a.ndim))

    static = train.static_wheel_loads(g)
    sim = Simulation(
        time=t,
        positions=positions,
        contact_force=history(force),
        wheel_displacement=history(wheel),
        rail_displacement=history(layers[:, 0]),
        layer_displacement=history(layers),
        irregularity=irregularity.profile(v * t[:, None] - positions[None, :]),
        static_load=static,
        rail_dead_load=G[0, 0].real[pair] @ static,
        vehicle_dofs=[history(d) for d in train.vehicle_dofs(Om, wheel)],
        **_no_fields(t.size, n_layers),
    )
    warn_contact_loss(sim, v)
    return sim


def _no_fields(n_t: int, n_layers: int) -> dict:
    """A :class:`~fourtrack.runtime.passage.simulation.Simulation`'s fixed points and snapshots,
    empty (not computed on the ground) but shaped as its Dataset expects."""
    return dict(point_displacement=np.zeros((n_t, 0)), point_dead_load=np.zeros((n_t, 0)),
                snapshots=np.zeros((0, n_layers, 0)),
                snapshot_dead_load=np.zeros((0, n_layers, 0)))


def force_spectrum(sim) -> np.ndarray:
    """The dynamic contact forces' spectrum (n_Omega, wheels) on a passage's plain-window
    grid, from its histories (which cover the whole window): the inverse of
    :meth:`~fourtrack.runtime.passage.window.Grid.to_time`."""
    grid = sim.grid
    if grid is None or grid.decay or grid.n_time != grid.n:
        raise GroundError("force_spectrum: needs a passage on the plain window, whole")
    F = np.fft.rfft(sim.contact_force, axis=0) * grid.dt
    return F * np.exp(-1j * grid.Omega.real * grid.t0)[:, None]
