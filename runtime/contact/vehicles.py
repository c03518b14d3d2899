"""The train on its wheels in time: every vehicle's mass, damping and stiffness matrices
from its generated module, integrated by Newmark's average-acceleration rule.

The contact forces ``N_i`` (positive downward on the rail) push the wheels up: the train
obeys ``M x'' + C x' + K x = -B N`` in its dynamic DOFs (about the static equilibrium, so
gravity drops out), ``B`` putting wheel ``i``'s force on its heave DOF.  A vehicle declared
with contact springs (a linearised Hertz spring ``k_H`` under each wheel) has them and their
massless rail-side nodes removed: the nonlinear law takes their place.

Newmark with ``beta = 1/4, gamma = 1/2`` (the trapezoidal rule): second order, unconditionally
stable, no numerical damping, and it keeps the discrete energy balance of the linear parts
exactly, so that a passage's energy can be checked.  One step is

    K_eff x[n+1] = M (4/dt^2 x + 4/dt x' + x'') + C (2/dt x + x') - B N[n+1],
    K_eff = K + (2/dt) C + (4/dt^2) M,

and the wheels move ``w[n+1] = w* - S N[n+1]`` with ``S = B^T K_eff^-1 B``: the step's
compliance that the contact solve needs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime.vehicle.train import Train, TrainError


@dataclass(frozen=True)
class TrainMatrices:
    """The train's matrices without contact springs; ``wheel_dofs[i]`` is wheel ``i``'s heave
    DOF; ``keep[v]`` the module DOFs of vehicle ``v`` that are kept (in module order)."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    wheel_dofs: np.ndarray
    keep: tuple[np.ndarray, ...]
    offsets: tuple[int, ...]


def _vehicle(veh) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    mod, p = veh.module, veh.params
    M, C, K = (np.array(f(p), dtype=float) for f in
               (mod.mass_matrix, mod.damping_matrix, mod.stiffness_matrix))
    n, m = len(mod.DOFS), mod.N_CONTACT
    r = n - m
    springs = getattr(mod, "CONTACT_SPRINGS", (False,) * m)
    keep = np.ones(n, dtype=bool)
    wheel = np.arange(r, n)
    for j, spring in enumerate(springs):
        if not spring:
            continue
        c = r + j
        # the contact node hangs on its wheel by k_H alone: find the wheel by the coupling
        rows = np.nonzero(K[:r, c])[0]
        if rows.size != 1 or np.any(M[c]) or np.any(C[c]):
            raise TrainError(f"vehicle {mod.NAME}: contact DOF {mod.DOFS[c]!r} is not a "
                             "massless node on one wheel by a spring; the nonlinear contact "
                             "needs the wheel it belongs to")
        w = rows[0]
        K[w, w] += K[w, c]           # K[w, c] = -k_H: the spring leaves the wheel's diagonal
        keep[c] = False
        wheel[j] = w
    idx = np.nonzero(keep)[0]
    new_index = -np.ones(n, dtype=int)
    new_index[idx] = np.arange(idx.size)
    return M[np.ix_(idx, idx)], C[np.ix_(idx, idx)], K[np.ix_(idx, idx)], new_index[wheel], idx


def train_matrices(train: Train) -> TrainMatrices:
    """Block-diagonal ``M, C, K`` of the whole train (the vehicles couple only through the
    track) and each wheel's DOF."""
    parts = [_vehicle(veh) for veh in train.vehicles]
    n = sum(p[0].shape[0] for p in parts)
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    wheels, offsets, start = [], [], 0
    for Mv, Cv, Kv, wv, _ in parts:
        s = slice(start, start + Mv.shape[0])
        M[s, s], C[s, s], K[s, s] = Mv, Cv, Kv
        wheels.append(wv + start)
        offsets.append(start)
        start += Mv.shape[0]
    return TrainMatrices(M, C, K, np.concatenate(wheels), tuple(p[4] for p in parts),
                         tuple(offsets))


@dataclass
class Newmark:
    """Average-acceleration Newmark for ``M x'' + C x' + K x = -B N`` (module docstring)."""

    mats: TrainMatrices
    dt: float

    def __post_init__(self) -> None:
        M, C, K, dt = self.mats.M, self.mats.C, self.mats.K, self.dt
        K_eff = K + 2 / dt * C + 4 / dt**2 * M
        try:
            self.K_inv = np.linalg.inv(K_eff)
        except np.linalg.LinAlgError:
            raise TrainError("the train's effective stiffness K + 2C/dt + 4M/dt^2 is singular "
                             "(a DOF with no mass, damping or stiffness)") from None
        w = self.mats.wheel_dofs
        self.S = self.K_inv[np.ix_(w, w)]
        self.K_inv_w = np.ascontiguousarray(self.K_inv[:, w])
        n = M.shape[0]
        self.x, self.xd, self.xdd = np.zeros(n), np.zeros(n), np.zeros(n)

    def predict(self) -> np.ndarray:
        """``x[n+1]`` for ``N[n+1] = 0``; the wheels then move ``w* = x*[wheel_dofs]``."""
        M, C, dt = self.mats.M, self.mats.C, self.dt
        rhs = M @ (4 / dt**2 * self.x + 4 / dt * self.xd + self.xdd) + C @ (2 / dt * self.x
                                                                               + self.xd)
        self.x_star = self.K_inv @ rhs
        return self.x_star[self.mats.wheel_dofs]

    def advance(self, N: np.ndarray) -> None:
        """Complete the step with the contact forces ``N[n+1]``."""
        dt = self.dt
        x = self.x_star - self.K_inv_w @ N
        xd = 2 / dt * (x - self.x) - self.xd
        self.xdd = 4 / dt**2 * (x - self.x) - 4 / dt * self.xd - self.xdd
        self.x, self.xd = x, xd
