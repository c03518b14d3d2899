"""A train at constant speed on the sleepers: the steady contact forces of sleeper passing.

On a smooth rail over identical supports every wheel meets the same rail again one bay and
``T = d / v`` seconds later, so in the steady state the contact forces are periodic in ``T``:
``N_i(t) = P_i + sum_m N_im exp(i m Omega_d t)``, ``Omega_d = 2 pi v / d`` (the
sleeper-passing frequency and its harmonics).  The rail under wheel ``i`` (at ``x = v t - l_i``,
sleeper 0 at ``x = 0``) answers a force ``exp(i Omega t)`` of wheel ``j`` with every Floquet
harmonic (:func:`~fourtrack.runtime.sleepers.moving.harmonic_transfer`,
``xi = l_j - l_i``)::

    A_ij^(n)(Omega) = M(xi) delta_n0 + exp(-i 2 pi n l_i / d) S_n(xi)   (n != 0),

so harmonic ``m`` of the rail under the wheels is ``sum_q A^(m-q)(q Omega_d) N_q`` plus the
moving dead load's ``A^(m)(0) P``: the wheels ride on the rail's static deflection, which is
larger at mid-span than over a sleeper (the *parametric* excitation), and the rail answers
their dynamic forces with the same harmonics.  With the vehicle's ``K*(Omega)`` at the
contacts (``N = -K* w``) and the contact point on the rail (``w = w_rail``), the harmonics
``m = -Q .. Q`` (``m != 0``) of all wheels solve one linear system::

    w_m + sum_{q != 0} A^(m-q)(q Omega_d) (-K*(q Omega_d) w_q) = A^(m)(0) P.

The wheels' mean loads are their static loads (``N_i0 = 0``, as in the continuous model).
Approximations, both reported: the harmonics above ``Q`` are left out (``Q`` from ``f_max``;
the forces are solved again with ``2Q/3`` harmonics and their largest difference over the bay
is :attr:`SleeperPassing.truncation`), and the wavenumber integrals carry their quadrature
error (relative ``epsrel`` of the point receptance; :attr:`SleeperPassing.quadrature_error`
is its effect on the forces, estimated through the solution's size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.sleepers.moving import harmonic_transfer
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.vehicle.train import Train

#: Default highest harmonic frequency (Hz): above the pinned-pinned resonance (about 1 kHz).
F_MAX = 2500.0
#: Default tolerance of the wavenumber integrals, relative to the point receptance: the
#: forces' truncation error is far larger.
EPSREL_PASSAGE = 1e-5
#: The most harmonics ``Q`` (each side): the system has ``2 Q`` blocks of the wheels.
MAX_ORDER = 200


@dataclass(frozen=True)
class SleeperPassing:
    """The steady state of a train at ``speed`` on the sleepers (smooth rail).

    ``orders`` ``m = -Q .. Q``; ``force`` ``(2Q+1, n_wheels)`` the dynamic contact forces'
    Fourier coefficients (N, positive downward on the rail; ``m = 0`` is 0: the mean load is
    ``static_load``); ``rail`` the same for the rail under each wheel (m, the dead load's
    deflection included, ``m = 0`` its mean); ``t = 0`` when the leading wheel is over a
    sleeper.  ``truncation`` and ``quadrature_error`` (N) bound the forces' error over the
    bay (module docstring)."""

    speed: float
    spacing: float
    positions: np.ndarray
    static_load: np.ndarray
    orders: np.ndarray
    force: np.ndarray
    rail: np.ndarray
    truncation: float
    quadrature_error: float

    @property
    def frequency(self) -> np.ndarray:
        """The harmonics' frequencies ``m v / d`` (Hz)."""
        return self.orders * self.speed / self.spacing

    @property
    def period(self) -> float:
        """The time to pass one bay, ``d / v`` (s)."""
        return self.spacing / self.speed

    def history(self, samples: int = 128) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, total contact force (samples, n_wheels) in N, rail under the wheels in m)``
        over one bay, ``t`` from 0 (the leading wheel over a sleeper) to ``d / v``."""
        t = np.arange(samples) / samples * self.period
        phase = np.exp(2j * np.pi * np.outer(t / self.period, self.orders))
        return (t, self.static_load + (phase @ self.force).real, (phase @ self.rail).real)


def sleeper_passing(track: SleeperTrack, train: Train, v: float, f_max: float = F_MAX,
                    epsrel: float = EPSREL_PASSAGE, g: float = 9.81) -> SleeperPassing:
    """The steady contact forces of ``train`` at ``v`` (m/s) on the smooth rail of ``track``
    (module docstring), harmonics up to ``f_max`` (Hz) of the sleeper-passing frequency."""
    where = "sleeper_passing"
    if not isinstance(track, SleeperTrack):
        raise checks.InputValueError(f"{where}: track is a {type(track).__name__}; give a "
                                     "SleeperTrack (a continuous track has no sleeper passing)")
    track._check_damped(where)
    v = checks.real(where, "v", v, "m/s")
    if not v > 0:
        raise checks.InputValueError(f"{where}: v = {v!r} m/s: the train must move (v > 0)")
    track._check_speed(where, v)
    f_max = checks.real(where, "f_max", f_max, "Hz")
    d = track.spacing
    if not f_max >= v / d:
        raise checks.InputValueError(
            f"{where}: f_max = {f_max!r} Hz is below the sleeper-passing frequency v / d = "
            f"{v / d:.4g} Hz; give f_max >= {v / d:.4g} Hz")
    Q = max(2, int(np.ceil(f_max * d / v - 1e-9)))
    if Q > MAX_ORDER:
        raise checks.InputValueError(
            f"{where}: f_max = {f_max:g} Hz at v = {v:g} m/s needs {Q} harmonics of v / d = "
            f"{v / d:.4g} Hz (allowed <= {MAX_ORDER}): give a smaller f_max or a higher speed")
    l, P = train.wheel_positions, train.static_wheel_loads(g)
    m = l.size
    xi = l[None, :] - l[:, None]
    offsets, where_xi = np.unique(np.round(xi, 9), return_inverse=True)
    orders = np.arange(-2 * Q, 2 * Q + 1)
    resources.check("the sleeper-passing harmonics",
                    16.0 * (2 * Q + 1) * offsets.size * orders.size * 3
                    + 16.0 * (2 * Q * m) ** 2 * 3,
                    {"harmonics": str(Q), "wheels": str(m), "wheel offsets": str(offsets.size)},
                    "give a smaller f_max or fewer vehicles")
    resources.check_time("the sleeper-passing harmonics", estimate_seconds(Q, offsets.size),
                         {"harmonics": str(Q), "wheel offsets": str(offsets.size)},
                         "give a smaller f_max (fewer harmonics) or fewer vehicles")
    Omega = np.arange(-Q, Q + 1) * 2 * np.pi * v / d
    out = harmonic_transfer(track.module, track.params, Omega[Q:], v, offsets,
                            orders[orders != 0], epsrel=epsrel)
    # a real track answers exp(-i Omega t) with the conjugates: M(-Omega) = conj M(Omega),
    # S_n(-Omega) = conj S_-n(Omega) (orders are symmetric: reversed)
    half = out.values
    values = np.concatenate([np.conj(np.concatenate([half[:0:-1, :, :1],
                                                     half[:0:-1, :, :0:-1]], axis=-1)), half])
    # A[q, n, i, j] = A_ij^(n)(q Omega_d), n = -2Q .. 2Q
    T = values[:, where_xi.reshape(m, m)]                        # (2Q+1, m, m, 1 + 4Q)
    A = np.zeros((2 * Q + 1, orders.size, m, m), dtype=complex)
    nz = orders != 0
    A[:, orders == 0] = T[..., 0][:, None]
    phase = np.exp(-2j * np.pi * orders[nz, None] * l[None, :] / d)      # (n, i)
    A[:, nz] = np.moveaxis(T[..., 1:], -1, 1) * phase[None, :, :, None]
    K = train.wheel_impedance(Omega)                             # (2Q+1, m, m)
    force, rail = _solve(A, K, P, Q, Q)
    short = max(1, int(np.ceil(2 * Q / 3)))
    coarse, _ = _solve(A, K, P, Q, short)
    scale = np.max(np.abs(half[:, offsets == 0]), axis=(1, 2))
    rel = float(np.max(out.error / scale))
    return SleeperPassing(
        speed=float(v), spacing=d, positions=l, static_load=P, orders=np.arange(-Q, Q + 1),
        force=force, rail=rail, truncation=float(np.sum(np.abs(force - coarse), axis=0).max()),
        quadrature_error=rel * float(np.sum(np.abs(force), axis=0).max() + np.abs(P).max()))


def estimate_seconds(Q: int, offsets: int) -> float:
    """Rough time (s) on the reference 2-core machine: every frequency and harmonic column is
    integrated over panels that grow with the highest harmonic, so about ``Q^2.7``; the
    wheels' offsets other than 0 share one set of integrands, each adding its oscillating
    weights (measured at ``Q = 19``: a bogie 2.6 s, a 16-wheel train with 63 offsets 26 s;
    a bogie at ``Q = 50`` 34 s)."""
    return 1.8 * (Q / 19) ** 2.7 * (1 + 0.21 * max(0, offsets - 1))


def _solve(A, K, P, Q, order):
    """Forces and rail harmonics ``(2Q+1, m)`` keeping the harmonics ``|m| <= order``."""
    m = P.size
    keep = [q for q in range(-order, order + 1) if q != 0]
    rows = np.array(keep) + Q                                   # index into -Q .. Q
    n_idx = (np.array(keep)[:, None] - np.array(keep)[None, :]) + 2 * Q   # m - q -> orders
    # w = A N + dead and N = -K* w: system[(a, i), (b, j)] = delta + sum_k A_ik^(m_a - q_b)(q_b)
    # K*_kj(q_b)
    Aab = A[rows[None, :], n_idx]                                # (a, b, m, m)
    system = np.einsum("abik,bkj->aibj", Aab, K[rows]).reshape(len(keep) * m, -1)
    system += np.eye(len(keep) * m)
    dead = A[Q, 2 * Q + np.arange(-Q, Q + 1)] @ P               # (2Q+1, m): A^(m)(0) P
    w = np.linalg.solve(system, dead[rows].reshape(-1)).reshape(len(keep), m)
    force = np.zeros((2 * Q + 1, m), dtype=complex)
    force[rows] = -np.einsum("bij,bj->bi", K[rows], w)
    # the rail: the dead load's harmonics and every force's
    n_all = (np.arange(-Q, Q + 1)[:, None] - np.array(keep)[None, :]) + 2 * Q
    rail = dead + np.einsum("abij,bj->ai", A[rows[None, :], n_all], force[rows])
    return force, rail
