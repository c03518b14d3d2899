"""The contact solve of a whole train: eq. 42 by a sweep of rail waves, O(m) per frequency.

Between wheels the track acts through its Green's function, a sum of waves (one per pole
``k_r`` of the moving-frame kernel): for wheel ``j`` a distance ``xi = l_j - l_i >= 0``
behind wheel ``i``

    A_ij = G(xi) = sum_{Im k_r > 0} g_r exp(i k_r xi),     g_r = i Res_r,

and with the lower half-plane's poles (``g_r = -i Res_r``) when ``j`` is ahead.  So the
coupling between two vehicles factorises through the wave amplitudes at a point between
them: the rail under vehicle ``V`` feels the vehicles behind it only through

    a_V[r] = sum_{W > V} sum_{j in W} exp(i k_r (l_j - lambda_V)) N_j ,

(``lambda_V`` the last wheel of ``V``), and those ahead through ``b_V`` (with the first wheel
``mu_V`` and the lower poles).  Both obey one-step recurrences along the train with factors
``|exp(i k_r d)| <= 1``.  Eliminating ``b`` front to back (a Riccati sweep: ``b_V`` and
then each vehicle's forces become affine in ``a_V``) and substituting ``a`` back to front
solves eq. 42 exactly, with the cost of a few small matrix products per vehicle and
frequency instead of the ``m^3`` of the dense solve and without the ``m^2`` track matrix.
Nothing is truncated: the result equals the dense solve to rounding (tested).

Frequencies are processed in chunks, so that the memory is bounded by the chunk, not by the
train; vehicles with the same model, parameters and wheel geometry share their impedance and
intra-vehicle track matrices within a chunk.
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime import resources

#: Most frequencies per chunk of the sweep.
CHUNK = 8192
#: Bound (bytes) on what the sweep keeps per chunk for the back substitution (about
#: ``(wheels + poles / 2) (1 + poles / 2)`` complex numbers per vehicle and frequency); long
#: trains get smaller chunks.
SAVED_BYTES = resources.SAVED_BYTES


def wave_sides(roots: np.ndarray, residues: np.ndarray):
    """Poles and wave amplitudes ``g_r`` of each half-plane, ``(n, p)`` and ``(L, n, p)``;
    where a frequency has fewer poles on a side than the most, padded with ``k = 0, g = 0``."""
    out = []
    for mask, sign in ((roots.imag > 0, 1j), (roots.imag <= 0, -1j)):
        count = mask.sum(axis=1)
        if np.all(count == count[0]):
            r = roots[mask].reshape(roots.shape[0], -1)
            g = sign * residues[..., mask].reshape(residues.shape[:-1] + (-1,))
        else:
            order = np.argsort(~mask, axis=1, kind="stable")[:, :count.max()]
            keep = np.take_along_axis(mask, order, axis=1)
            r = np.where(keep, np.take_along_axis(roots, order, axis=1), 0)
            g = np.where(keep, sign * np.take_along_axis(residues, order[None], axis=2), 0)
        out.append((r, g))
    return out


def _waves(r: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """``exp(i k_r xi)`` for ``r`` of shape ``(p, c)`` (frequency last): ``(len(xi), p, c)``."""
    return np.exp(1j * r[None] * np.asarray(xi, dtype=float)[:, None, None])


def _intra(upper, lower, l: np.ndarray) -> np.ndarray:
    """``G_layer(l_j - l_i)`` within one vehicle, ``(L, nw, nw, c)`` (frequency last)."""
    xi = l[None, :] - l[:, None]
    (rU, gU), (rL, gL) = upper, lower
    out = np.empty((gU.shape[0],) + xi.shape + (gU.shape[-1],), dtype=complex)
    for i in range(l.size):
        for j in range(l.size):
            r, g = (rU, gU) if xi[i, j] >= 0 else (rL, gL)
            out[:, i, j] = (g * np.exp(1j * r * xi[i, j])).sum(axis=1)
    return out


def _mm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Matrix products of small matrices stored frequency last: ``(..., i, k, c) @ (..., k,
    j, c) -> (..., i, j, c)``.  Elementwise over long contiguous frequency rows, which numpy
    does several times faster than a stack of tiny BLAS products."""
    out = a[..., :, 0, None, :] * b[..., None, 0, :, :]
    for k in range(1, a.shape[-2]):
        out += a[..., :, k, None, :] * b[..., None, k, :, :]
    return out


def _lin_solve(M: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``M^-1 B`` for small systems stored frequency last, ``(n, n, c)`` and ``(n, q, c)``:
    Gaussian elimination with partial pivoting, vectorised over the frequencies (a batched
    LAPACK call per tiny matrix costs several times more)."""
    M, B = M.copy(), B.copy()
    n, c = M.shape[0], M.shape[-1]
    cols = np.arange(c)
    for k in range(n):
        piv = k + np.argmax(np.abs(M[k:, k]), axis=0)
        if np.any(piv != k):
            row_M, row_B = M[k].copy(), B[k].copy()
            M[k], B[k] = M[piv, :, cols].T, B[piv, :, cols].T
            M[piv, :, cols], B[piv, :, cols] = row_M.T, row_B.T
        f = M[k + 1:, k] / M[k, k]
        M[k + 1:, k + 1:] -= f[:, None] * M[k, None, k + 1:]
        B[k + 1:] -= f[:, None] * B[k, None]
    X = np.empty_like(B)
    for k in range(n - 1, -1, -1):
        acc = B[k] - (M[k, k + 1:, None] * X[k + 1:]).sum(axis=0) if k + 1 < n else B[k]
        X[k] = acc / M[k, k]
    return X


def solve(roots: np.ndarray, residues: np.ndarray, positions: np.ndarray, vehicles,
          impedance, excitation, chunk: int | None = None):
    """Wheels, contact forces and every layer under the contacts, eq. 42 by the wave sweep.

    Parameters
    ----------
    roots : ndarray (n, p)
        Poles of the moving-frame kernel (rad/m) at each frequency.
    residues : ndarray (n_layers, n, p)
        Their residues for every layer (layer 0 is the rail; m/N times rad/m).
    positions : ndarray (m,)
        ``l_i`` (m) of every wheel, front to back.
    vehicles : list of (slice, key)
        The wheels of each vehicle, front to back; vehicles with equal ``key`` have the
        same impedance (same model and parameters).
    impedance : callable ``(key, index array) -> ndarray (c, nw, nw)``
        ``K*`` of a vehicle (N/m) at the frequencies ``index`` of the chunk.
    excitation : callable ``(index array) -> ndarray (c, m)``
        The irregularity under each contact (``w_wheel - w_rail``) at the frequencies
        ``index``.

    Returns
    -------
    wheel, force : ndarray (n, m)
        Wheel displacement and contact force (positive downward on the rail).
    layers : ndarray (n, n_layers, m)
        Displacement of every layer under the contacts (layer 0 = the rail).
    """
    positions = np.asarray(positions, dtype=float)
    n, m = roots.shape[0], positions.size
    n_layers = residues.shape[0]
    wheel = np.empty((n, m), dtype=complex)
    force = np.empty((n, m), dtype=complex)
    layers = np.empty((n, n_layers, m), dtype=complex)
    if chunk is None:
        p = roots.shape[1] / 2 + 1
        nw = max(s.stop - s.start for s, _ in vehicles)
        per = 16 * len(vehicles) * (nw + p) * (1 + p)
        chunk = int(min(CHUNK, max(256, SAVED_BYTES // per)))
    for c0 in range(0, n, chunk):
        idx = np.arange(c0, min(n, c0 + chunk))
        w, f, u = _solve_chunk(roots[idx], residues[:, idx], positions, vehicles,
                               lambda key, idx=idx: impedance(key, idx), excitation(idx))
        wheel[idx], force[idx], layers[idx] = w, f, u
    return wheel, force, layers


def _solve_chunk(roots, residues, positions, vehicles, impedance, e):
    """The sweep (module docstring) on one chunk of frequencies; ``e`` its excitation.

    Inside, every small matrix is stored with the frequency last (``(rows, cols, c)``), so
    that products and solves run over long contiguous rows (:func:`_mm`, :func:`_lin_solve`).
    """
    (rU, gU), (rL, gL) = [(np.ascontiguousarray(r.T), np.ascontiguousarray(g.transpose(0, 2, 1)))
                          for r, g in wave_sides(roots, residues)]
    upper, lower = (rU, gU), (rL, gL)
    c, pU, pL = roots.shape[0], rU.shape[0], rL.shape[0]
    e = np.ascontiguousarray(e.T)                                   # (m, c)
    nV = len(vehicles)
    first = [positions[s][0] for s, _ in vehicles]
    last = [positions[s][-1] for s, _ in vehicles]
    own: dict = {}
    steps: dict = {}

    def vehicle(V: int):
        """What depends only on vehicle V's model and its own wheel geometry."""
        s, key = vehicles[V]
        l = positions[s]
        geometry = (key, tuple(np.round(l - l[0], 9)))
        if geometry not in own:
            K = np.ascontiguousarray(np.moveaxis(impedance(key), 0, -1))   # (nw, nw, c)
            A = _intra(upper, lower, l)                                    # (L, nw, nw, c)
            # N = F (e + waves) within the vehicle: F = -K (I + A_0 K)^-1 (eq. 42), i.e.
            # F^T = (I + A_0 K)^-T (-K^T)
            M = _mm(A[0], K)
            M[np.arange(l.size), np.arange(l.size)] += 1.0
            F = np.ascontiguousarray(
                _lin_solve(M.transpose(1, 0, 2), -K.transpose(1, 0, 2)).transpose(1, 0, 2))
            P = gU[:, None] * _waves(rU, l[-1] - l)[None]                  # (L, nw, pU, c)
            Q = gL[:, None] * _waves(rL, l[0] - l)[None]                   # (L, nw, pL, c)
            own[geometry] = (A, F, P, Q, _mm(F, P[0]), _mm(F, Q[0]))
        return own[geometry]

    def step(V: int, ahead: bool):
        """The wave factors between vehicle V and its neighbour (behind: V-1's last wheel
        as reference; ahead: V+1's first wheel)."""
        s, _ = vehicles[V]
        ref = first[V + 1] if ahead else last[V - 1]
        xi = positions[s] - ref
        own_ref = first[V] if ahead else last[V]
        key = (ahead, round(own_ref - ref, 9), tuple(np.round(xi, 9)))
        if key not in steps:
            r = rL if ahead else rU
            # translation of the wave amplitudes to the neighbour, and the vehicle's own
            # wheels' contributions to them
            steps[key] = (np.exp(1j * r * (own_ref - ref)),
                          np.ascontiguousarray(_waves(r, xi).transpose(1, 0, 2)))
        return steps[key]

    # Front to back: b_V = beta_V + Gamma_V a_{V-1} and N_V = nu_V + Z_V a_V, kept side by
    # side as Psi = [beta | Gamma] and Y = [nu | Z]:
    #   N_V = F (e + P a_V + Q b_V),  a_{V-1} = D a_V + R N_V,  X = F Q
    #   => (I - X Gamma R) [nu | Z] = [F e | F P] + X [beta | Gamma D]
    #   b_{V+1} = dL b_V + S N_V
    #   => Psi_{V+1} = dL [beta | Gamma D] + (dL Gamma R + S) [nu | Z]
    Psi = np.zeros((pL, 1 + pU, c), dtype=complex)
    saved = []
    for V in range(nV):
        s, _ = vehicles[V]
        A, F, P, Q, FP, X = vehicle(V)
        Y = np.concatenate([_mm(F, e[s, None]), FP], axis=1)
        if V:
            D, R = step(V, ahead=False)
            PsiD = Psi.copy()
            PsiD[:, 1:] *= D[None]
            GR = _mm(Psi[:, 1:], R)
            M = -_mm(X, GR)
            M[np.arange(F.shape[0]), np.arange(F.shape[0])] += 1.0
            Y = _lin_solve(M, Y + _mm(X, PsiD))
        else:
            D = R = None
        saved.append((Psi, Y, D, R))
        if V + 1 < nV:
            dL, S = step(V, ahead=True)
            dL = dL[:, None]
            Psi = dL * PsiD + _mm(dL * GR + S, Y) if V else _mm(S, Y)
    # back to front: a_last = 0, a_{V-1} = D_V a_V + R_V N_V
    m = positions.size
    L = residues.shape[0]
    wheel = np.empty((m, c), dtype=complex)
    force = np.empty((m, c), dtype=complex)
    under = np.empty((L, m, c), dtype=complex)
    a = np.zeros((pU, 1, c), dtype=complex)
    for V in range(nV - 1, -1, -1):
        s, _ = vehicles[V]
        A, F, P, Q, FP, X = vehicle(V)
        Psi, Y, D, R = saved[V]
        N = Y[:, :1] + _mm(Y[:, 1:], a)
        if V:
            a_prev = D[:, None] * a + _mm(R, N)
            b = Psi[:, :1] + _mm(Psi[:, 1:], a_prev)
        else:
            a_prev, b = None, Psi[:, :1]
        u = _mm(A, N[None]) + _mm(P, a[None]) + _mm(Q, b[None])       # (L, nw, 1, c)
        force[s] = N[:, 0]
        under[:, s] = u[:, :, 0]
        wheel[s] = u[0, :, 0] + e[s]
        a = a_prev
    return wheel.T, force.T, under.transpose(2, 0, 1)
