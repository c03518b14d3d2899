"""An independent reference for nonlinear contact: a wheel on a finite-element rail in time.

A long Timoshenko rail (two-node elements with the interdependent interpolation of
``tests/fe_rail.py``) on a continuous Kelvin–Voigt foundation (consistent foundation
matrices by Gauss quadrature), integrated by Newmark's average-acceleration rule, with the
vehicle's own matrices, a contact point moving along the elements at ``v`` (its load and
its deflection through the shape functions), and Hertz's law with loss of contact solved
by Newton's method at each step.  The rail is first run under the constant static load
moving at ``v`` until its start transient has died out, which gives the moving dead load's
deflection as the reference of the compression; then the wheel is coupled.  Nothing here
imports the package's contact code.
"""

from __future__ import annotations

import numpy as np
from fe_rail import element_matrices, shape_functions


class MovingWheelOnRail:
    """Rail from ``-length/2`` to ``+length/2`` (m), elements of ``h`` (m)."""

    def __init__(self, p: dict, length: float = 30.0, h: float = 0.025):
        from scipy import sparse

        self.h = h
        self.n_el = int(round(length / h))
        self.x = -length / 2 + h * np.arange(self.n_el + 1)
        n = 2 * (self.n_el + 1)
        Ke, Me = element_matrices(p["EI_rail"], p["GA_rail"], p["rhoA_rail"], p["rhoI_rail"], h)
        self.phi = 12 * p["EI_rail"] / (p["GA_rail"] * h**2)
        g, w = np.polynomial.legendre.leggauss(5)
        N = np.array([shape_functions(self.phi, h, (xi + 1) / 2) for xi in g])   # (5, 4)
        Fe = h / 2 * (N.T * w) @ N                         # ∫ N N^T dx over one element
        idx = 2 * np.arange(self.n_el)[:, None] + np.arange(4)[None, :]
        r = np.repeat(idx, 4, axis=1).ravel()
        c = np.tile(idx, (1, 4)).ravel()

        def assemble(Ae):
            return sparse.coo_matrix((np.tile(Ae.ravel(), self.n_el), (r, c)),
                                     shape=(n, n)).tocsc()

        self.K = assemble(Ke + p["k_support"] * Fe)
        self.C = assemble(p["c_support"] * Fe)
        self.M = assemble(Me)
        self.n = n

    def load(self, x: float) -> np.ndarray:
        f = np.zeros(self.n)
        e = min(int((x - self.x[0]) // self.h), self.n_el - 1)
        f[2 * e:2 * e + 4] = shape_functions(self.phi, self.h, (x - self.x[e]) / self.h)
        return f

    def passage(self, vehicle: tuple, P0: float, C_H: float, v: float, profile,
                t_end: float, dt: float, x_start: float = -4.0, settle: float = 0.06):
        """The wheel's total contact force ``(t, P)`` (s, N) for the wheel irregularity
        ``profile(s)`` (m of lost radius at tread arc ``s = v t``), ``t`` from 0 (the contact
        at ``x_start + v settle``) to ``t_end``.  ``vehicle = (M, C, K, wheel DOF)`` about its
        static equilibrium."""
        from scipy.sparse.linalg import splu

        a0, a1 = 4 / dt**2, 2 / dt
        solve = splu((self.K + a1 * self.C + a0 * self.M).tocsc()).solve
        Mv, Cv, Kv, iw = vehicle
        Kv_eff = Kv + a1 * Cv + a0 * Mv
        Gv = np.linalg.inv(Kv_eff)
        u = splu(self.K).solve(P0 * self.load(x_start))
        vel, acc = np.zeros(self.n), np.zeros(self.n)
        n_settle = int(round(settle / dt))
        x = x_start
        for _ in range(n_settle):                 # the moving dead load, alone
            x += v * dt
            rhs = P0 * self.load(x) + self.M @ (a0 * u + 4 / dt * vel + acc) \
                + self.C @ (a1 * u + vel)
            new = solve(rhs)
            vel, acc = 2 * (new - u) / dt - vel, a0 * (new - u) - 4 / dt * vel - acc
            u = new
        u_ref = self.load(x) @ u
        d0 = (P0 / C_H) ** (2 / 3)
        xv, vv, av = (np.zeros(Mv.shape[0]) for _ in range(3))
        ts, Ps = [0.0], [P0]
        P = P0
        for i in range(1, int(round(t_end / dt)) + 1):
            t = i * dt
            x += v * dt
            phi = self.load(x)
            rhs = self.M @ (a0 * u + 4 / dt * vel + acc) + self.C @ (a1 * u + vel)
            u_star, g_r = solve(rhs), solve(phi)
            rhs_v = Mv @ (a0 * xv + 4 / dt * vv + av) + Cv @ (a1 * xv + vv)
            x_star = Gv @ rhs_v
            # delta(P) = d0 + (w* - Gv_ww (P - P0)) - (phi u* + phi g_r P - u_ref) - r
            c = d0 + x_star[iw] + Gv[iw, iw] * P0 - (phi @ u_star - u_ref) - profile(v * t)
            s = Gv[iw, iw] + phi @ g_r
            for _ in range(100):                  # Newton on P = C_H [c - s P]_+^1.5
                d = c - s * P
                f = C_H * max(d, 0.0) ** 1.5
                res = P - f
                if abs(res) < 1e-9 * P0:
                    break
                P = max(P - res / (1 + 1.5 * C_H * np.sqrt(max(d, 0.0)) * s), 0.0)
            new = u_star + g_r * P
            vel, acc = 2 * (new - u) / dt - vel, a0 * (new - u) - 4 / dt * vel - acc
            u = new
            xn = x_star - Gv[:, iw] * (P - P0)
            vv, av = 2 * (xn - xv) / dt - vv, a0 * (xn - xv) - 4 / dt * vv - av
            xv = xn
            ts.append(t)
            Ps.append(P)
        return np.array(ts), np.array(Ps)
