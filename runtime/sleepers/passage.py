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
the forces are solved again with ``2Q/3`` harmonics; the sum of their harmonics' changes,
the most any force can change over the bay, is :attr:`SleeperPassing.truncation`: an
estimate, tested within 0.3-4x of the change to twice the harmonics), and the wavenumber
integrals carry their quadrature error (relative ``epsrel`` of the point receptance;
:attr:`SleeperPassing.quadrature_error` is its effect on the forces, estimated through the
solution's size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.sleepers.moving import MovingResponse, harmonic_transfer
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
    sleeper.  ``truncation`` and ``quadrature_error`` (N) estimate the forces' error over
    the bay (module docstring): estimates, not bounds."""

    speed: float
    spacing: float
    positions: np.ndarray
    static_load: np.ndarray
    orders: np.ndarray
    force: np.ndarray
    rail: np.ndarray
    truncation: float
    quadrature_error: float
    #: with a harmonic irregularity: its frequency ``v / wavelength`` (Hz) and the forces'
    #: and rail's complex amplitudes at ``v / wavelength + m v / d`` (``Re(. exp(i .. t))``)
    irregularity_frequency: float | None = None
    irregularity_force: np.ndarray | None = None
    irregularity_rail: np.ndarray | None = None

    @property
    def frequency(self) -> np.ndarray:
        """The harmonics' frequencies ``m v / d`` (Hz)."""
        return self.orders * self.speed / self.spacing

    @property
    def period(self) -> float:
        """The time to pass one bay, ``d / v`` (s)."""
        return self.spacing / self.speed

    def history(self, samples: int = 128, duration: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, total contact force (samples, n_wheels) in N, rail under the wheels in m)``
        from ``t = 0`` (the leading wheel over a sleeper) over ``duration`` (s; default one
        bay, ``d / v``; with an irregularity the response is not periodic in the bay)."""
        span = self.period if duration is None else float(duration)
        t = np.arange(samples) / samples * span
        phase = np.exp(2j * np.pi * np.outer(t / self.period, self.orders))
        force, rail = self.static_load + (phase @ self.force).real, (phase @ self.rail).real
        if self.irregularity_force is not None:
            beat = np.exp(2j * np.pi * self.irregularity_frequency * t)[:, None] * phase
            force = force + (beat @ self.irregularity_force).real
            rail = rail + (beat @ self.irregularity_rail).real
        return t, force, rail


def sleeper_passing(track: SleeperTrack, train: Train, v: float, f_max: float = F_MAX,
                    epsrel: float = EPSREL_PASSAGE, g: float = 9.81,
                    irregularity=None) -> SleeperPassing:
    """The steady contact forces of ``train`` at ``v`` (m/s) on ``track`` (module docstring),
    harmonics up to ``f_max`` (Hz) of the sleeper-passing frequency; on a smooth rail, or
    with a harmonic ``irregularity`` (``Harmonic``: a corrugation, the rail's ``dw =
    amplitude cos(2 pi x / wavelength + phase)``), whose response the sleepers modulate:
    its forces lie at ``v / wavelength + m v / d``."""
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
    if irregularity is not None and not (hasattr(irregularity, "complex_amplitude")
                                         and hasattr(irregularity, "wavelength")):
        raise checks.InputValueError(
            f"{where}: irregularity = {type(irregularity).__name__}: on a rail on sleepers only "
            "a harmonic irregularity (Harmonic: a corrugation) is built; a dip or a profile "
            "couples every frequency of a passage to its sleeper sidebands")
    # a corrugation adds 2Q + 1 frequencies without the real track's symmetry: about 2x more
    seconds = estimate_seconds(Q, offsets.size) * (1 if irregularity is None else 3)
    resources.check_time("the sleeper-passing harmonics", seconds,
                         {"harmonics": str(Q), "wheel offsets": str(offsets.size)},
                         "give a smaller f_max (fewer harmonics) or fewer vehicles")
    Omega = np.arange(-Q, Q + 1) * 2 * np.pi * v / d
    out = _transfer(track, Omega[Q:], np.arange(Q + 1), v, offsets, Q, epsrel)
    # a real track answers exp(-i Omega t) with the conjugates: M(-Omega) = conj M(Omega),
    # S_n(-Omega) = conj S_-n(Omega) (orders are symmetric: reversed)
    half = out.values
    values = np.concatenate([np.conj(np.concatenate([half[:0:-1, :, :1],
                                                     half[:0:-1, :, :0:-1]], axis=-1)), half])
    # A[q, n, i, j] = A_ij^(n)(q Omega_d), n = -2Q .. 2Q
    A = _assemble(values[:, where_xi.reshape(m, m)], orders, l, d)
    K = train.wheel_impedance(Omega)                             # (2Q+1, m, m)
    dead = A[Q, 2 * Q + np.arange(-Q, Q + 1)] @ P               # (2Q+1, m): A^(m)(0) P
    short = max(1, int(np.ceil(2 * Q / 3)))
    # the wheels' mean loads are the static ones: harmonic 0 is not an unknown
    force, through = _solve(A, K, dead, Q, Q, skip_zero=True)
    coarse, _ = _solve(A, K, dead, Q, short, skip_zero=True)
    truncation = float(np.sum(np.abs(force - coarse), axis=0).max())
    scale = np.max(np.abs(half[:, offsets == 0]), axis=(1, 2))
    rel = float(np.max(out.error / scale))
    extra = {}
    if irregularity is not None:
        a = complex(irregularity.complex_amplitude)
        kappa = 2 * np.pi / float(irregularity.wavelength)
        Omega_r = kappa * v + Omega
        out_r = _transfer(track, Omega_r, np.arange(-Q, Q + 1), v, offsets, Q, epsrel)
        A_r = _assemble(out_r.values[:, where_xi.reshape(m, m)], orders, l, d)
        e = np.zeros((2 * Q + 1, m), dtype=complex)
        e[Q] = a * np.exp(-1j * kappa * l)          # dw under wheel i: a exp(i kappa (v t - l_i))
        K_r = train.wheel_impedance(Omega_r)
        f_r, rail_r = _solve(A_r, K_r, e, Q, Q, skip_zero=False)
        c_r, _ = _solve(A_r, K_r, e, Q, short, skip_zero=False)
        truncation += float(np.sum(np.abs(f_r - c_r), axis=0).max())
        rel = max(rel, float(np.max(out_r.error / np.max(np.abs(out_r.values[:, offsets == 0]),
                                                         axis=(1, 2)))))
        extra = dict(irregularity_frequency=kappa * v / (2 * np.pi), irregularity_force=f_r,
                     irregularity_rail=rail_r)
        force_size = float(np.sum(np.abs(force) + np.abs(f_r), axis=0).max())
    else:
        force_size = float(np.sum(np.abs(force), axis=0).max())
    return SleeperPassing(
        speed=float(v), spacing=d, positions=l, static_load=P, orders=np.arange(-Q, Q + 1),
        force=force, rail=dead + through, truncation=truncation,
        quadrature_error=rel * (force_size + float(np.abs(P).max())), **extra)


def _transfer(track: SleeperTrack, Omega: np.ndarray, harmonic: np.ndarray, v: float,
              offsets: np.ndarray, Q: int, epsrel: float) -> MovingResponse:
    """The transfer harmonics ``M``, ``S_n`` (columns ``n = -2Q .. 2Q``, ``n != 0``) at the
    frequencies ``Omega`` of the harmonics ``q`` (``harmonic``), each with the orders the
    system reads only: ``m - q`` for ``|m| <= Q`` (``2Q`` of the ``4Q``; on a smooth rail
    frequency ``-q`` reads the conjugates of the same); the others are left 0."""
    orders = np.arange(-2 * Q, 2 * Q + 1)
    values = np.zeros((Omega.size, offsets.size, orders.size), dtype=complex)
    error = np.zeros(Omega.size)
    panels = np.zeros(Omega.size, dtype=int)
    converged = np.ones(Omega.size, dtype=bool)
    for i, q in enumerate(harmonic):
        need = np.arange(-Q - q, Q - q + 1)
        need = need[need != 0]
        out = harmonic_transfer(track.module, track.params, Omega[i:i + 1], v, offsets, need,
                                epsrel=epsrel)
        columns = np.concatenate([[0], np.searchsorted(orders[orders != 0], need) + 1])
        values[i][:, columns] = out.values[0]
        error[i], panels[i], converged[i] = out.error[0], out.panels[0], out.converged[0]
    return MovingResponse(values=values, error=error, panels=panels, converged=converged)


def _assemble(T: np.ndarray, orders: np.ndarray, l: np.ndarray, d: float) -> np.ndarray:
    """``A[q, n, i, j] = A_ij^(n)`` at the ``q``-th frequency from the transfer values ``T``
    ``(q, i, j, 1 + len(orders != 0))``: ``M`` for ``n = 0``, else ``exp(-i 2 pi n l_i / d)
    S_n``."""
    m = l.size
    A = np.zeros((T.shape[0], orders.size, m, m), dtype=complex)
    nz = orders != 0
    A[:, orders == 0] = T[..., 0][:, None]
    phase = np.exp(-2j * np.pi * orders[nz, None] * l[None, :] / d)      # (n, i)
    A[:, nz] = np.moveaxis(T[..., 1:], -1, 1) * phase[None, :, :, None]
    return A


def estimate_seconds(Q: int, offsets: int) -> float:
    """Rough time (s) on the reference 2-core machine: every frequency and harmonic column is
    integrated over panels that grow with the highest harmonic, so about ``Q^2.3``; the
    wheels' offsets other than 0 share one set of integrands, each adding its oscillating
    weights (measured at ``Q = 19``: a bogie 1.0-2.0 s, 16 wheels with 63 offsets 4.6 s,
    32 with 135 6.7 s, 24 with 183 6.9 s: ``1 + 0.21 (offsets - 1)^0.6``; a bogie at
    ``Q = 50`` 13 s)."""
    return 1.5 * (Q / 19) ** 2.3 * (1 + 0.21 * max(0, offsets - 1) ** 0.6)


def _solve(A, K, e, Q, order, skip_zero):
    """The harmonics ``|m| <= order`` (without ``m = 0`` if ``skip_zero``) of ``w = A N + e``,
    ``N = -K* w``: the forces ``(2Q+1, m)`` and ``A N`` at every harmonic (the rail's part
    that the forces cause)."""
    m = e.shape[1]
    keep = np.array([q for q in range(-order, order + 1) if q or not skip_zero])
    rows = keep + Q                                              # index into -Q .. Q
    # system[(a, i), (b, j)] = delta + sum_k A_ik^(m_a - q_b)(q_b) K*_kj(q_b)
    Aab = A[rows[None, :], (keep[:, None] - keep[None, :]) + 2 * Q]          # (a, b, m, m)
    system = np.einsum("abik,bkj->aibj", Aab, K[rows]).reshape(keep.size * m, -1)
    system += np.eye(keep.size * m)
    w = np.linalg.solve(system, e[rows].reshape(-1)).reshape(keep.size, m)
    force = np.zeros((2 * Q + 1, m), dtype=complex)
    force[rows] = -np.einsum("bij,bj->bi", K[rows], w)
    n_all = (np.arange(-Q, Q + 1)[:, None] - keep[None, :]) + 2 * Q
    return force, np.einsum("abij,bj->ai", A[rows[None, :], n_all], force[rows])
