"""An independent reference: a long finite-element Timoshenko rail on discrete supports.

Used by ``tests/test_sleepers.py`` and the benchmarks as the second method beside the
package's Floquet solution.  Two-node Timoshenko elements with the interdependent
interpolation (exact statics; Przemieniecki's / Friedman & Kosmatka's consistent mass with
rotary inertia), ``per_bay`` elements per bay, the support impedance added at the sleeper
nodes, free ends.  The rail is long enough that the waves reflected at its ends come back
attenuated below the tolerance (the tests show it by changing the length).  Nothing here
imports the package's sleeper code: it reads the parameters only.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded


def element_matrices(EI, GA, rhoA, rhoI, L):
    """Stiffness and consistent mass (translation + rotary inertia) of one element,
    DOFs ``(w1, theta1, w2, theta2)``, ``theta = dw/dx`` of the bending part."""
    p = 12 * EI / (GA * L**2)
    K = EI / ((1 + p) * L**3) * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, (4 + p) * L**2, -6 * L, (2 - p) * L**2],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, (2 - p) * L**2, -6 * L, (4 + p) * L**2]])
    a1, a2 = 13 / 35 + 7 * p / 10 + p**2 / 3, (11 / 210 + 11 * p / 120 + p**2 / 24) * L
    a3, a4 = 9 / 70 + 3 * p / 10 + p**2 / 6, (13 / 420 + 3 * p / 40 + p**2 / 24) * L
    a5, a6 = (1 / 105 + p / 60 + p**2 / 120) * L**2, (1 / 140 + p / 60 + p**2 / 120) * L**2
    Mt = rhoA * L / (1 + p) ** 2 * np.array([
        [a1, a2, a3, -a4], [a2, a5, a4, -a6], [a3, a4, a1, -a2], [-a4, -a6, -a2, a5]])
    b1, b2 = 6 / 5, (1 / 10 - p / 2) * L
    b3, b4 = (2 / 15 + p / 6 + p**2 / 3) * L**2, (1 / 30 + p / 6 - p**2 / 6) * L**2
    Mr = rhoI / ((1 + p) ** 2 * L) * np.array([
        [b1, b2, -b1, b2], [b2, b3, -b2, -b4], [-b1, -b2, b1, -b2], [b2, -b4, -b2, b3]])
    return K, Mt + Mr


class FiniteRail:
    """``2 n_bays`` bays of rail centred on sleeper 0, ``per_bay`` elements per bay."""

    def __init__(self, p: dict, n_bays: int = 150, per_bay: int = 24):
        self.d = p["sleeper_spacing"]
        self.per_bay, self.n_bays = per_bay, n_bays
        self.n_el = 2 * n_bays * per_bay
        self.h = self.d / per_bay
        self.x = (np.arange(self.n_el + 1) - n_bays * per_bay) * self.h
        self.K, self.M = element_matrices(p["EI_rail"], p["GA_rail"], p["rhoA_rail"],
                                          p["rhoI_rail"], self.h)
        self.p = p
        self.sleepers = np.arange(0, self.n_el + 1, per_bay)

    def support_impedance(self, omega):
        p = self.p
        kp, kb = p["k_pad"] + 1j * omega * p["c_pad"], p["k_ballast"] + 1j * omega * p["c_ballast"]
        return kp * (kb - p["m_sleeper"] * omega**2) / (kp + kb - p["m_sleeper"] * omega**2)

    def _banded(self, omega):
        n = 2 * (self.n_el + 1)
        ab = np.zeros((7, n), dtype=complex)  # 3 bands above and below the diagonal
        E = self.K - omega**2 * self.M
        for i in range(4):
            for j in range(4):
                off = i - j
                cols = 2 * np.arange(self.n_el) + j
                np.add.at(ab, (3 + off, cols), E[i, j] * np.ones(self.n_el))
        ab[3, 2 * self.sleepers] += self.support_impedance(omega)
        return ab

    def node(self, x: float) -> int:
        i = int(round(x / self.h)) + self.n_bays * self.per_bay
        if abs(self.x[i] - x) > 1e-9:
            raise ValueError(f"x = {x} m is not a node (h = {self.h} m)")
        return i

    def receptance(self, omega: float, pairs) -> np.ndarray:
        """``w(x) / F`` (m/N) under a harmonic unit force at ``x0`` (m from sleeper 0), for
        every ``(x0, x)`` of ``pairs``."""
        f = np.zeros((2 * (self.n_el + 1), len(pairs)), dtype=complex)
        for j, (x0, _) in enumerate(pairs):
            f[2 * self.node(x0), j] = 1.0
        u = solve_banded((3, 3), self._banded(omega), f)
        return np.array([u[2 * self.node(x), j] for j, (_, x) in enumerate(pairs)])


def shape_functions(p: float, L: float, xi: float) -> np.ndarray:
    """The interdependent-interpolation element's ``(w1, theta1, w2, theta2)`` shape functions
    for ``w`` at ``xi = x / L`` (exact for the static beam between the nodes)."""
    return np.array([2 * xi**3 - 3 * xi**2 - p * xi + 1 + p,
                     L * (xi**3 - (2 + p / 2) * xi**2 + (1 + p / 2) * xi),
                     -2 * xi**3 + 3 * xi**2 + p * xi,
                     L * (xi**3 - (1 - p / 2) * xi**2 - p / 2 * xi)]) / (1 + p)


class MovingFiniteRail(FiniteRail):
    """The same rail in the time domain, the sleepers as masses on pads and ballast, for a
    constant load moving along it (Newmark's average acceleration, a factorised sparse
    effective stiffness; the load's nodal forces from the shape functions)."""

    def __init__(self, p: dict, n_bays: int = 60, per_bay: int = 24):
        from scipy import sparse

        super().__init__(p, n_bays, per_bay)
        nr, ns = 2 * (self.n_el + 1), self.sleepers.size
        self.n = nr + ns
        rows, cols, kv, mv = [], [], [], []
        for e in range(self.n_el):
            idx = 2 * e + np.arange(4)
            rows.append(np.repeat(idx, 4))
            cols.append(np.tile(idx, 4))
            kv.append(self.K.ravel())
            mv.append(self.M.ravel())
        r, c = np.concatenate(rows), np.concatenate(cols)
        K = sparse.coo_matrix((np.concatenate(kv), (r, c)), shape=(self.n, self.n)).tolil()
        M = sparse.coo_matrix((np.concatenate(mv), (r, c)), shape=(self.n, self.n)).tolil()
        C = sparse.lil_matrix((self.n, self.n))
        for s, node in enumerate(self.sleepers):
            a, b = 2 * node, nr + s
            for mat, val in ((K, p["k_pad"]), (C, p["c_pad"])):
                mat[a, a] += val
                mat[b, b] += val
                mat[a, b] -= val
                mat[b, a] -= val
            K[b, b] += p["k_ballast"]
            C[b, b] += p["c_ballast"]
            M[b, b] += p["m_sleeper"]
        self.Ks, self.Ms, self.Cs = K.tocsc(), M.tocsc(), C.tocsc()
        self.phi = 12 * p["EI_rail"] / (p["GA_rail"] * self.h**2)

    def _load(self, x: float) -> np.ndarray:
        f = np.zeros(self.n)
        e = min(int((x - self.x[0]) // self.h), self.n_el - 1)
        xi = (x - self.x[e]) / self.h
        f[2 * e:2 * e + 4] = shape_functions(self.phi, self.h, xi)
        return f

    def moving_harmonic_load(self, v: float, f: float, bays: int, sub: int = 32):
        """Deflection (m/N) under the load ``cos(2 pi f t)`` passing node ``x = 0`` at
        ``t = 0`` at the speed ``v``, the rail at rest at the start (``bays`` bays earlier):
        ``(t, w)`` at every time step, interpolated under the load by the shape functions."""
        from scipy.sparse.linalg import splu

        dt = self.h / (v * sub)
        a0, a1 = 4 / dt**2, 2 / dt
        solve = splu((self.Ks + a1 * self.Cs + a0 * self.Ms).tocsc()).solve
        u, vel, acc = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        steps = bays * self.per_bay * sub
        t0 = -steps * dt
        ts, ws = [], []
        for i in range(1, steps + 1):
            t = t0 + i * dt
            load = self._load(v * t)
            rhs = np.cos(2 * np.pi * f * t) * load + self.Ms @ (a0 * u + 4 / dt * vel + acc) \
                + self.Cs @ (a1 * u + vel)
            new = solve(rhs)
            new_vel = 2 * (new - u) / dt - vel
            acc = 4 * (new - u) / dt**2 - 4 * vel / dt - acc
            u, vel = new, new_vel
            ts.append(t)
            ws.append(load @ u)
        return np.array(ts), np.array(ws)

    def moving_constant_load(self, v: float, x_start: float, bays: int, sub: int = 32):
        """Deflection (m/N) under a unit load moving at ``v`` from ``x_start`` (a node) for
        ``bays`` bays, from the static state under it at ``x_start``; sampled when the load
        is at a node (``sub`` time steps per element).  Returns ``(x_load, w)``."""
        from scipy.sparse.linalg import splu

        dt = self.h / (v * sub)
        a0, a1 = 4 / dt**2, 2 / dt
        solve = splu((self.Ks + a1 * self.Cs + a0 * self.Ms).tocsc()).solve
        u = splu(self.Ks.tocsc()).solve(self._load(x_start))
        vel = np.zeros(self.n)
        acc = np.zeros(self.n)      # the static state: at rest
        steps = bays * self.per_bay * sub
        xs, ws = [x_start], [u[2 * self.node(x_start)]]
        for i in range(1, steps + 1):
            x = x_start + v * dt * i
            rhs = self._load(x) + self.Ms @ (a0 * u + 4 / dt * vel + acc) \
                + self.Cs @ (a1 * u + vel)
            new = solve(rhs)
            new_vel = 2 * (new - u) / dt - vel
            acc = 4 * (new - u) / dt**2 - 4 * vel / dt - acc
            u, vel = new, new_vel
            if i % sub == 0:
                x = x_start + i // sub * self.h
                xs.append(x)
                ws.append(u[2 * self.node(x)])
        return np.array(xs), np.array(ws)


class BogieOnFiniteRail(MovingFiniteRail):
    """A bogie (car body on the secondary, bogie heave and pitch, two wheelsets on the
    primaries, each on a linear contact spring) rolling at a constant speed along the
    time-domain rail, written out here from the ``bogie_5dof_hertz`` parameters' meaning:
    DOFs ``(car, bogie, pitch, wheel 1, wheel 2)``, the front primary at ``bogie + a pitch``,
    wheel 2 ``2 a`` behind wheel 1.  Newmark's average acceleration for rail and vehicle;
    the two contact forces solved at every step from both sides' flexibilities."""

    def vehicle_matrices(self, q: dict):
        a = q["a"]
        M = np.diag([q["m_c"], q["m_b"], q["I_theta"], q["m_w"], q["m_w"]])
        K, C = np.zeros((5, 5)), np.zeros((5, 5))
        for mat, s, p in ((K, "k2", "k1"), (C, "c2", "c1")):
            # secondary between car and bogie; primaries between the bogie's ends and wheels
            for u in (np.array([1.0, -1, 0, 0, 0]),
                      np.array([0, 1.0, a, -1, 0]), np.array([0, 1.0, -a, 0, -1])):
                mat += (q[s] if u[0] else q[p]) * np.outer(u, u)
        return M, C, K

    def passage(self, q: dict, v: float, x_start: float, bays: int, sub: int = 16,
                g: float = 9.81, irregularity=None, points=(), hertz: float | None = None):
        """Contact forces ``(t, N (steps, 2))`` from the static state with wheel 1 at
        ``x_start`` (m) for ``bays`` bays; ``t = 0`` when wheel 1 is at ``x = 0``.
        ``irregularity(x)``: the rail's depression (m) under a wheel at ``x``.  With
        ``points`` (nodes, m) also the rail's total deflection there, ``(steps, n)``.  With
        ``hertz`` (``C_H``, N/m^1.5) the contact is Hertz's law ``N = C_H [delta]_+^1.5``
        instead of the springs (the static compression ``(P / C_H)^(2/3)``), solved by
        Newton's method at every step; the wheels may lift off."""
        dw = (lambda x: 0.0 * x) if irregularity is None else irregularity
        from scipy.sparse.linalg import splu

        Mv, Cv, Kv = self.vehicle_matrices(q)
        kH = np.array([q["k_H_wheel_1"], q["k_H_wheel_2"]])
        l = np.array([0.0, 2 * q["a"]])
        E = np.zeros((5, 2))
        E[3, 0] = E[4, 1] = 1.0
        weight = g * np.array([q["m_c"], q["m_b"], 0.0, q["m_w"], q["m_w"]])
        dt = self.h / (v * sub)
        a0, a1 = 4 / dt**2, 2 / dt
        solve = splu((self.Ks + a1 * self.Cs + a0 * self.Ms).tocsc()).solve
        Sv_inv = np.linalg.inv(Kv + a1 * Cv + a0 * Mv)
        # the static state: the rail under both static loads, the vehicle on its contact
        # springs over it (its suspension compressed by the weights)
        P = np.full(2, g * (q["m_c"] / 2 + q["m_b"] / 2 + q["m_w"]))
        loads = [self._load(x_start - li) for li in l]
        u = splu(self.Ks.tocsc()).solve(loads[0] * P[0] + loads[1] * P[1])
        rail_at = np.array([f @ u for f in loads])
        rail_at = rail_at + dw(x_start - l)
        y = np.linalg.solve(Kv + E @ np.diag(kH) @ E.T, weight + E @ (kH * rail_at))
        uv, ua = np.zeros(self.n), np.zeros(self.n)
        yv, ya = np.zeros(5), np.zeros(5)
        steps = bays * self.per_bay * sub
        ts, Ns, Ws = [], [], []
        nodes = [self.node(xp) for xp in points]
        for i in range(1, steps + 1):
            x = x_start + v * dt * i
            loads = [self._load(x - li) for li in l]
            Rr = self.Ms @ (a0 * u + 4 / dt * uv + ua) + self.Cs @ (a1 * u + uv)
            Rv = Mv @ (a0 * y + 4 / dt * yv + ya) + Cv @ (a1 * y + yv) + weight
            u0 = solve(Rr)
            Phi = np.column_stack([solve(f) for f in loads])       # rail per unit force
            F = np.array(loads)                                    # (2, n)
            y0 = Sv_inv @ Rv
            # N = kH (E^T y - F u - dw), y = y0 - Sv_inv E N, u = u0 + Phi N
            Amat = np.diag(1 / kH) + E.T @ Sv_inv @ E + F @ Phi
            c0 = E.T @ y0 - F @ u0 - dw(x - l)
            if hertz is None:
                N = np.linalg.solve(Amat, c0)
            else:
                # the springs' coordinate shifted to Hertz's static compression
                S = E.T @ Sv_inv @ E + F @ Phi
                base = c0 - P / kH + (P / hertz) ** (2 / 3)
                N = P.copy() if i == 1 else Ns[-1].copy()
                for _ in range(100):
                    delta = base - S @ N
                    root = np.sqrt(np.maximum(delta, 0.0))
                    res = N - hertz * root**3
                    if np.abs(res).max() < 1e-9 * P.max():
                        break
                    J = np.eye(2) + 1.5 * hertz * root[:, None] * S
                    N = np.maximum(N - np.linalg.solve(J, res), 0.0)
                else:
                    raise RuntimeError("Hertz's law: no convergence")
            new_u, new_y = u0 + Phi @ N, y0 - Sv_inv @ E @ N
            ua = 4 * (new_u - u) / dt**2 - 4 * uv / dt - ua
            uv = 2 * (new_u - u) / dt - uv
            ya = 4 * (new_y - y) / dt**2 - 4 * yv / dt - ya
            yv = 2 * (new_y - y) / dt - yv
            u, y = new_u, new_y
            ts.append(x / v)
            Ns.append(N)
            Ws.append([u[2 * n] for n in nodes])
        if points:
            return np.array(ts), np.array(Ns), np.array(Ws)
        return np.array(ts), np.array(Ns)
