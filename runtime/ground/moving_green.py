"""The moving harmonic load's Green's functions on the layered ground, by quadrature.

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
response).  A passage's FFT grid is far finer than the Green's functions vary, so they are
computed on adaptive nodes among its frequencies and interpolated by a cubic spline
(:func:`receptance_spline`).  Accuracy: on soil profile 3 within 3e-5 of a quadrature with
the exact ``K_g`` (``tests/test_ground_passage.py``).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground.table import StiffnessTable
from fourtrack.runtime.ground.track_on_ground import (
    K_HI,
    K_LO,
    QUAD_ORDER,
    UNIFORM_UNTIL,
    TrackOnGround,
    _edges,
    _ends,
    _tails,
)
from fourtrack.runtime.track import stack

#: Below this wavenumber (rad/m) the panels grow by 1.5: the kernel is smooth in ``log k``.
K_MID = 1e-3
#: The ground's stiffness table serves ``|k| <=`` GROUND_REACH rad/m (a rail's bending
#: stiffness is then ``> 1e3`` times the ground's) and ``|omega| <=`` OMEGA_TABLE rad/s.
GROUND_REACH, OMEGA_TABLE = 20.0, 1500.0
#: The most frequencies (rad/s) between the nodes of the Green's functions, and the relative
#: spacing (of ``Omega``) below it.
NODE_SPACING, NODE_RATIO = 8.0, 0.1
#: Geometric ratio of the first panels above ``K_MID``; the most halvings of a panel.
BASE_RATIO, MAX_DEPTH = 1.12, 40
#: Bound (bytes) on the panels' sums held at once (frequencies are taken in groups).
GROUP_BYTES = 2 ** 28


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


#: The first panels' largest phase change ``k xi`` (rad) below ``UNIFORM_UNTIL``: a start for
#: the adaptive rule, which refines wherever the phase needs it.
PANEL_PHASE = 12.0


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
    edges = _first_panels(xi)
    # frequencies in groups: the panels' sums are held for a group at a time
    group = max(1, int(GROUP_BYTES // _frequency_bytes(edges, n_layers, xi.size)))
    for s in range(0, Omega.size, group):
        out[s:s + group] += _adaptive(kernel, Omega[s:s + group], v, xi, edges,
                                      out[s:s + group])
    out[negative] = np.conj(out[negative])
    return out


def _first_panels(xi: np.ndarray) -> np.ndarray:
    xi_max = float(np.max(np.abs(xi)))
    return base_panels(PANEL_PHASE / xi_max if xi_max > 0 else None)


def _frequency_bytes(edges: np.ndarray, n_layers: int, n_xi: int) -> float:
    """Bytes of one frequency's first panels in :func:`_adaptive` (both sides, six arrays)."""
    return 2.0 * (edges.size - 1) * n_layers * n_xi * 16 * 6


def panel_bytes(n_frequencies: int, n_layers: int, xi: np.ndarray) -> float:
    """Peak bytes of :func:`moving_receptance`'s panels at ``n_frequencies`` frequencies and
    separations ``xi`` (m): one group of frequencies (within :data:`GROUP_BYTES` unless one
    frequency alone needs more)."""
    per = _frequency_bytes(_first_panels(np.asarray(xi, dtype=float)), n_layers, len(xi))
    return max(1, min(n_frequencies, int(GROUP_BYTES // per))) * per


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
    one thread per core (:func:`~fourtrack.runtime.resources.in_threads`)."""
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

    resources.in_threads(block, starts)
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
