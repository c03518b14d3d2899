"""Passages over irregularities on the layered ground: the moving harmonic load's Green's
function by quadrature, the contact solve, back to time.

On the ground the moving-frame kernel is not rational in ``k`` (no poles, no residues), so
the track's response to a harmonic load ``exp(i Omega t)`` riding at ``v`` is the integral

    G_layer(xi, Omega, v) = 1/(2 pi) int f_layer(k, Omega - v k) exp(i k xi) dk,

``f = w_layer / p`` (:meth:`~fourtrack.runtime.ground.track_on_ground.TrackOnGround.kernel`,
``f(-k, omega) = f(k, omega)``), taken over both half lines by an adaptive Gauss–Legendre
rule vectorised over all frequencies (:func:`moving_receptance`) and the tails of
:mod:`~fourtrack.runtime.ground.track_on_ground`.  The ground's ``K_g`` comes from a
:class:`~fourtrack.runtime.ground.table.StiffnessTable` built once per study (``|k| <=``
:data:`GROUND_REACH`, ``|omega| <=`` :data:`OMEGA_TABLE`; beyond, the approximations stated
there, where the track's own stiffness and inertia leave the ground no part in the rail's
response).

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
from scipy.interpolate import CubicSpline

from fourtrack.runtime import checks, resources
from fourtrack.runtime.excitation.irregularity import CosineDip, Harmonic, SampledProfile
from fourtrack.runtime.ground import dynamic as ground_dynamic
from fourtrack.runtime.ground.stiffness import in_threads
from fourtrack.runtime.ground.table import StiffnessTable
from fourtrack.runtime.ground.track_on_ground import (
    K_HI,
    K_LO,
    QUAD_ORDER,
    UNIFORM_UNTIL,
    GroundError,
    TrackOnGround,
    _edges,
    _ends,
    _tails,
    dead_load_histories,
    dead_load_snapshots,
)
from fourtrack.runtime.passage.interaction import excitation, times_blocks, vehicle_forces
from fourtrack.runtime.passage.simulation import (
    Simulation,
    _check_passage_arguments,
    irregularity_spectrum,
    warn_contact_loss,
)
from fourtrack.runtime.passage.window import DEFAULT_TOL, Grid, WindowError, choose_grid
from fourtrack.runtime.track import stack
from fourtrack.runtime.vehicle.train import Train

#: Below this wavenumber (rad/m) the panels grow by 1.5: the kernel is smooth in ``log k``.
K_MID = 1e-3
#: The ground's stiffness table serves ``|k| <=`` GROUND_REACH rad/m (a rail's bending
#: stiffness is then ``> 1e3`` times the ground's) and ``|omega| <=`` OMEGA_TABLE rad/s.
GROUND_REACH, OMEGA_TABLE = 20.0, 1500.0
#: The most frequencies (rad/s) between the nodes of the Green's functions, and the relative
#: spacing (of ``Omega``) below it.
NODE_SPACING, NODE_RATIO = 8.0, 0.1


def base_panels(width: float | None = None) -> np.ndarray:
    """The first panels' edges (rad/m): geometric, ratio 1.5 from ``K_LO`` to :data:`K_MID`
    and :data:`BASE_RATIO` up to ``K_HI``, at most ``width`` wide below ``UNIFORM_UNTIL``."""
    return np.unique(np.concatenate([_edges(K_LO, K_MID, 1.5),
                                     _edges(K_MID, K_HI, BASE_RATIO, width, UNIFORM_UNTIL)]))


def _gauss(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights of order ``QUAD_ORDER`` on ``[a, b]``, (..., order)."""
    t, w = np.polynomial.legendre.leggauss(QUAD_ORDER)
    half = 0.5 * (np.asarray(b) - np.asarray(a))[..., None]
    return 0.5 * (np.asarray(a) + np.asarray(b))[..., None] + half * t, half * w


def stiffness_table(tg: TrackOnGround) -> StiffnessTable:
    """The ground's stiffness table a passage on ``tg`` reads (module docstring)."""
    return StiffnessTable.build(tg.soil.layers, tg.contact_width, GROUND_REACH, OMEGA_TABLE,
                                k_reach=K_HI)


#: Panel nodes evaluated per round of the adaptive quadrature (bounds its temporaries).
_NODES_PER_ROUND = 2 ** 18
#: A panel is accepted when its two halves' rule and the whole panel's agree to
#: ``PANEL_TOL`` of the layer's largest Green's function at that frequency; the halves' sum
#: is kept, whose error is far smaller (order 12 in the panel width: the passage on a
#: Kelvin-Voigt foundation meets the residue method to 3e-9).
PANEL_TOL = 1e-6
#: Geometric ratio of the first panels above ``K_MID``; the most halvings of a panel.
BASE_RATIO, MAX_DEPTH = 1.12, 40
#: The first panels' largest phase change ``k xi`` (rad) below ``UNIFORM_UNTIL``: a start for
#: the adaptive rule, which refines wherever the phase needs it.
PANEL_PHASE = 12.0
#: Bound (bytes) on the panels' sums held at once (frequencies are taken in groups).
GROUP_BYTES = 2 ** 28


def moving_receptance(tg: TrackOnGround, v: float, Omega, xi, table: StiffnessTable
                      ) -> np.ndarray:
    """``G_layer(xi, Omega, v)`` (m/N) for every layer, shape ``(n_Omega, n_layers, n_xi)``.

    The deflection of each layer at ``xi`` (m ahead of the load; the rail under wheel ``i``
    from wheel ``j`` is at ``xi = l_j - l_i``) per unit load ``exp(i Omega t)`` on the rail
    moving at ``v`` (m/s, > 0); ``Omega`` real (rad/s).  ``G(xi, -Omega) = conj G(xi,
    Omega)``.

    Adaptive Gauss–Legendre quadrature over both half lines (``f(-k, omega) = f(k,
    omega)``: ``omega = Omega + v |k|`` for ``k < 0``), vectorised over all frequencies at
    once: every panel is integrated whole and as two halves; where they differ by more than
    :data:`PANEL_TOL` of the layer's scale, the halves become panels of the next round (the
    track's free waves are lightly damped peaks at high frequency, the soil's waves broad
    ones).  The first panels are geometric (:func:`base_panels`), with an edge at ``k =
    Omega / v``, where ``omega`` changes sign and the hysteretic damping's sign with it, and
    at most ``PANEL_PHASE / max |xi|`` wide below ``UNIFORM_UNTIL``.  Tails beyond ``K_LO``
    and ``K_HI`` as in :mod:`~fourtrack.runtime.ground.track_on_ground`.  The cost grows with the
    number of distinct wheel distances (a whole train: all pairs).
    """
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    if Omega.ndim != 1 or not np.all(np.isfinite(Omega)):
        raise checks.InputValueError("moving_receptance: Omega must be a 1-D array of real "
                                     "frequencies (rad/s)")
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    # G(xi, -Omega) = conj G(xi, Omega): the rule below splits at k = Omega / v > 0 only
    negative = Omega < 0
    Omega = np.abs(Omega)
    module, params = tg.track.module, tg.track.params
    n_layers = len(tg.track.layers)

    def kernel(k, w):
        d1, ratios, _ = stack.condensed(module, k, w, params, 0.5 * table(k, w))
        return np.stack(ratios[:n_layers], axis=-2) / d1[..., None, :]    # (..., L, q)

    # the tails, per frequency and side
    ends = _ends(np.array(K_LO), np.array(10 * K_LO), np.array(K_HI))
    out = np.zeros((Omega.size, n_layers, xi.size), complex)
    for sign in (1.0, -1.0):
        f = kernel(np.broadcast_to(ends, (Omega.size, 3)), Omega[:, None] - sign * v * ends)
        out += _tails(f, ends, xi, "+" if sign > 0 else "-") / (2 * np.pi)
    # the first panels: the same for every frequency, plus the edge at Omega / v (k > 0)
    xi_max = float(np.max(np.abs(xi)))
    edges = base_panels(PANEL_PHASE / xi_max if xi_max > 0 else None)
    n_p = edges.size - 1
    # frequencies in groups: the panels' sums are held for a group at a time
    group = max(1, int(GROUP_BYTES // (2 * n_p * n_layers * xi.size * 16 * 6)))
    for s in range(0, Omega.size, group):
        out[s:s + group] += _adaptive(kernel, Omega[s:s + group], v, xi, edges,
                                      out[s:s + group])
    out[negative] = np.conj(out[negative])
    return out


def _adaptive(kernel, Omega, v, xi, edges, tails) -> np.ndarray:
    """The panels' part of :func:`moving_receptance` for the frequencies ``Omega`` (``tails``:
    theirs, for the scale of the acceptance test); (n, layers, n_xi)."""
    n_p = edges.size - 1
    out = np.zeros_like(tails)
    rows = np.repeat(np.arange(Omega.size), 2 * n_p)
    side = np.tile(np.repeat([1.0, -1.0], n_p), Omega.size)
    a = np.tile(np.concatenate([edges[:-1], edges[:-1]]), Omega.size)
    b = np.tile(np.concatenate([edges[1:], edges[1:]]), Omega.size)
    # split the panel holding k = Omega / v on the side k > 0
    star = Omega / v
    holder = np.searchsorted(edges, star) - 1
    cut = np.nonzero((holder >= 0) & (holder < n_p) & (star > edges[holder.clip(0)]))[0]
    first = cut * 2 * n_p + holder[cut]
    rows = np.concatenate([rows, cut])
    side = np.concatenate([side, np.ones(cut.size)])
    a = np.concatenate([a, star[cut]])
    b = np.concatenate([b, b[first]])
    b[first] = star[cut]
    scale = None
    for depth in range(MAX_DEPTH + 1):
        whole, halves = _panel_sums(kernel, Omega, v, xi, rows, side, a, b)
        if scale is None:
            # each layer's scale per frequency: its largest |G| over the distances
            total = np.zeros_like(out)
            np.add.at(total, rows, halves)
            scale = np.abs(tails + total / (2 * np.pi)).max(axis=-1) * 2 * np.pi  # (n, L)
            scale = np.maximum(scale, 1e-300)
        err = (np.abs(halves - whole).max(axis=-1) / scale[rows]).max(axis=-1)
        done = (err <= PANEL_TOL) | (depth == MAX_DEPTH)
        np.add.at(out, rows[done], halves[done] / (2 * np.pi))
        if np.all(done):
            break
        keep = ~done
        mid = 0.5 * (a[keep] + b[keep])
        rows = np.repeat(rows[keep], 2)
        side = np.repeat(side[keep], 2)
        a, b = np.stack([a[keep], mid], 1).ravel(), np.stack([mid, b[keep]], 1).ravel()
    return out


def _panel_sums(kernel, Omega, v, xi, rows, side, a, b):
    """``int_a^b f e^{i side k xi} dk`` of every panel by the rule on the whole panel and on
    its two halves, each ``(P, layers, n_xi)``; in blocks of :data:`_NODES_PER_ROUND` nodes,
    one thread per core (:func:`~fourtrack.runtime.ground.stiffness.in_threads`)."""
    step = max(1, _NODES_PER_ROUND // (3 * QUAD_ORDER * max(1, xi.size)))
    starts = range(0, rows.size, step)
    parts: list = [None] * len(starts)

    def block(s: int) -> None:
        sl = slice(s, s + step)
        lo, hi = a[sl], b[sl]
        mid = 0.5 * (lo + hi)
        k0, w0 = _gauss(lo, hi)
        k1, w1 = _gauss(lo, mid)
        k2, w2 = _gauss(mid, hi)
        k = np.concatenate([k0, k1, k2], axis=1)                          # (P, 3q)
        w = Omega[rows[sl], None] - side[sl, None] * v * k
        f = kernel(k, w)                                                  # (P, L, 3q)
        phase = np.exp(1j * (side[sl, None] * k)[..., None] * xi)         # (P, 3q, X)
        q = QUAD_ORDER
        fw0 = f[..., :q] * w0[:, None, :]
        fwh = np.concatenate([f[..., q:2 * q] * w1[:, None, :],
                              f[..., 2 * q:] * w2[:, None, :]], axis=-1)
        parts[s // step] = (np.einsum("plq,pqx->plx", fw0, phase[:, :q]),
                            np.einsum("plq,pqx->plx", fwh, phase[:, q:]))

    in_threads(block, starts)
    return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))


def receptance_nodes(Omega: np.ndarray) -> np.ndarray:
    """Indices into the FFT frequencies ``Omega`` (0, dOmega, ..., ascending) of the nodes of
    the Green's functions: every frequency while ``NODE_RATIO Omega`` is below the grid's
    step, then ``NODE_RATIO Omega`` apart up to ``NODE_SPACING (1 + Omega / 400)`` (the
    moving receptance varies on ever wider scales above the track's resonances), and the
    last frequency."""
    d = Omega[1] - Omega[0] if Omega.size > 1 else 1.0
    out, q = [0], 0
    while q < Omega.size - 1:
        w = Omega[q]
        step = max(1, int(min(NODE_RATIO * w, NODE_SPACING * (1 + w / 400.0)) / d))
        q = min(q + step, Omega.size - 1)
        out.append(q)
    return np.array(out)


#: The Green's functions' interpolation is refined until, at the midpoint of every interval
#: between nodes, the cubic through the nodes and the value computed there agree to
#: NODE_TOL of each layer's largest value.
NODE_TOL = 1e-6


def receptance_spline(tg: TrackOnGround, v: float, Omega: np.ndarray, xi: np.ndarray,
                      table: StiffnessTable) -> CubicSpline:
    """:func:`moving_receptance` on the FFT frequencies ``Omega`` as a cubic spline through
    nodes among them: :func:`receptance_nodes` first, then the midpoint of every interval is
    computed and the interval halved where the spline missed it by more than
    :data:`NODE_TOL` (a lightly damped resonance of the track), until none does."""
    nodes = receptance_nodes(Omega)
    values = moving_receptance(tg, v, Omega[nodes], xi, table)
    scale = np.maximum(np.abs(values).max(axis=(0, 2)), 1e-300)       # per layer
    left = nodes[:-1][np.diff(nodes) > 1]
    right = nodes[1:][np.diff(nodes) > 1]
    while left.size:
        spline = CubicSpline(Omega[nodes], values, axis=0)
        mids = (left + right) // 2
        computed = moving_receptance(tg, v, Omega[mids], xi, table)
        err = (np.abs(spline(Omega[mids]) - computed).max(axis=-1) / scale).max(axis=-1)
        order = np.argsort(np.concatenate([nodes, mids]))
        nodes = np.concatenate([nodes, mids])[order]
        values = np.concatenate([values, computed])[order]
        bad = err > NODE_TOL
        left, right = (np.concatenate([left[bad], mids[bad]]),
                       np.concatenate([mids[bad], right[bad]]))
        wide = right - left > 1
        left, right = left[wide], right[wide]
    return CubicSpline(Omega[nodes], values, axis=0)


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


def passage_memory(tg: TrackOnGround, train: Train, grid: Grid, n_points: int = 0,
                   n_snapshot_values: int = 0) -> float:
    """Estimated peak bytes of :func:`simulate` on ``grid``: the ground's stiffness table,
    the Green's functions on their nodes (twice :func:`receptance_nodes`, as refined) and on
    a block of the contact solve, the quadrature's panels (:data:`GROUP_BYTES`), the spectra
    and histories of a passage (:func:`~fourtrack.runtime.resources.passage_bytes`)."""
    n_freq = grid.n // 2 + 1
    m, n_layers = train.n_wheels, len(tg.track.layers)
    n_xi = separations(train.wheel_positions)[0].size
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
    return (resources.BASELINE + table + greens + solve + GROUP_BYTES + points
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
    moving constant loads (:func:`~fourtrack.runtime.ground.track_on_ground.dead_load_histories`,
    the loads within 60 m).  Snapshots (every layer along ``snapshot_x`` at
    ``snapshot_times``) likewise, from the same pass over the frequencies (its dead load by
    :func:`~fourtrack.runtime.ground.track_on_ground.dead_load_snapshots`).  Accuracy: module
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
