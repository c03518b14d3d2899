"""Fields away from the contacts: fixed-point histories, snapshots along the track.

Every value is a direct sum over the FFT grid's frequencies of the moving-frame Green's
function times the contact forces (the trigonometric interpolant that the inverse FFT
samples, valid at any time of the window); :func:`line_deflection` organises the sums for a
line in the ``(x, t)`` plane so that each sample costs one sum over (frequency, pole) terms
whatever the number of wheels.
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime.passage.coupling import wave_sides
from fourtrack.runtime.passage.interaction import ContactResponse
from fourtrack.runtime.passage.window import Grid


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
    :mod:`~fourtrack.runtime.passage.coupling`, built by one recurrence along the train): every sample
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
    (rU, gU), (rL, gL) = wave_sides(roots, res[None])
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
