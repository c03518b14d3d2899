"""A train over a rail irregularity on the sleepers, in time: linear or Hertz contact.

On a rail on sleepers a train at constant speed is never at rest: over every bay the rail's
deflection under a wheel rises and falls (the *parametric* excitation) and the wheels answer
with the sleeper-passing forces, periodic in ``d / v``.  That steady state is exact and
known (:func:`~fourtrack.runtime.sleepers.passage.sleeper_passing`, on the vehicles' linear
contact springs).  This module starts from it and steps the difference: with ``N = N_sp(t)
+ dN``, the wheels and the rail ``w_sp + dw``, ``u_sp + du``,

- the vehicles move by Newmark's rule under ``-B dN`` from rest
  (:mod:`~fourtrack.runtime.contact.vehicles`; the steady part is added exactly);
- the rail under the wheels moves ``du_i[s] = Re sum_n c_n exp(i n Omega_d t_s) sum_j sum_k
  h_ij^n[k] dN_j[s - k]`` (:mod:`~fourtrack.runtime.sleepers.impulse`), a convolution per
  Floquet harmonic by blocks of FFTs (:mod:`~fourtrack.runtime.contact.stepping`'s scheme);
- the contact, at each step: the linear springs ``N = k_H (delta - delta_0)`` (``law =
  "linear"``: the steady state and the steps are then one linear model, superposed
  exactly), or Hertz's law ``P0 + N = C_H [delta]_+^(3/2)`` with loss of contact (``law =
  "hertz"``; the steady state is then taken on the springs linearised at the static loads,
  and the difference of the two laws, second order in ``N_sp / P0``, leaves a small start
  transient), with ``delta = delta_0 + N_sp / k_H + dw - du - dw_rail``.

Accuracy: second order in the time step (both the vehicles' rule and the convolution);
the track's approximations are those of :class:`~fourtrack.runtime.sleepers.impulse.
PeriodicImpulses` (harmonics, memory, quadrature), each reported on the result.  Checked
against a time-domain finite-element rail with the sleepers as masses
(``tests/test_sleeper_transient.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.contact.hertz import linearised_stiffness, solve_forces, static_compression
from fourtrack.runtime.contact.passage import ContactPassage, ContactPassageError
from fourtrack.runtime.contact.sleeper_points import point_histories
from fourtrack.runtime.contact.stepping import (
    BlockConvolution,
    block_size,
    fft_length,
    stepping_seconds,
)
from fourtrack.runtime.contact.vehicles import Newmark, train_matrices
from fourtrack.runtime.excitation.irregularity import CosineDip, SampledProfile
from fourtrack.runtime.sleepers.impulse import (
    EPSREL_IMPULSES,
    HARMONICS,
    MEMORY,
    periodic_impulses,
)
from fourtrack.runtime.sleepers.passage import F_MAX, sleeper_passing
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.vehicle.train import Train, Vehicle

#: Default time step (s): the band to 5 kHz holds the wheels' contact resonance (1-2 kHz).
TIME_STEP = 1e-4
#: Tolerance of the steady state's wavenumber integrals: on the bogie at 80 m/s its forces
#: moved by less than 0.01 N against 1e-5 (their truncation leaves tens of newtons).
EPSREL_STEADY = 1e-4
#: The most fixed points of one passage (each costs the responses at every position a wheel
#: passes: about a second a wheel).
MAX_POINTS = 20


@dataclass(frozen=True, kw_only=True)
class SleeperTrackPassage(ContactPassage):
    """A passage on the sleepers: a :class:`~fourtrack.runtime.contact.passage.ContactPassage`
    (the contact force's dynamic part holds the sleeper-passing forces; ``rail_displacement``
    is measured from the dead load's mean deflection, ``rail_dead_load``) with the contact
    ``law``, the Floquet ``harmonics`` kept and the track's reported approximations:
    ``truncation`` (last harmonic's size), ``memory_cut`` (what the cut responses leave),
    ``steady_truncation`` (N, the steady state's harmonics' estimate)."""

    law: str
    harmonics: int
    truncation: float
    memory_cut: float
    steady_truncation: float

    @property
    def accuracy(self) -> str:
        contact = ("Hertz's law by Newton at each step" if self.law == "hertz"
                   else "linear contact springs")
        return (f"time stepping at dt = {self.time_step:.3g} s from the exact sleeper-passing "
                f"steady state ({contact}; second order in dt); the rail on sleepers through "
                f"{self.harmonics} Floquet harmonics a side (the last one {self.truncation:.2g} "
                f"of the point response), its responses kept for {self.track_memory:.3g} s "
                f"(the cut leaves {self.memory_cut:.2g} of the point response's sum)")

    @property
    def contact_residual(self) -> float:
        if self.law == "hertz":
            return super().contact_residual
        return 0.0            # the springs' law holds exactly at every step


def _has_springs(veh: Vehicle) -> bool:
    springs = getattr(veh.module, "CONTACT_SPRINGS", ())
    return bool(springs) and all(springs)


def _linear_train(train: Train, k_H: np.ndarray) -> Train:
    """The train with the contact springs it declares set to ``k_H`` (N/m, one per wheel)."""
    vehicles = []
    for veh, s in zip(train.vehicles, train.wheel_slices, strict=True):
        if _has_springs(veh):
            over = {f"k_H_{name}": float(k) for name, k in zip(veh.module.WHEELS, k_H[s],
                                                                 strict=True)}
            veh = Vehicle(veh.module, veh.parameters.with_overrides(over), veh.position)
        vehicles.append(veh)
    return Train(tuple(vehicles), train.name)


class _SeriesSprings:
    """A train whose rigid wheels stand on springs ``k_H``: at the contacts ``K_s = K* (I +
    D K*)^-1``, ``D = diag(1 / k_H)`` on those wheels (the springs in series with the
    wheels' impedance ``K*``), what the steady state of Hertz's law linearised needs."""

    def __init__(self, train: Train, k_H: np.ndarray):
        self.train = train
        rigid = np.concatenate([np.full(veh.module.N_CONTACT, not _has_springs(veh))
                                for veh in train.vehicles])
        self.D = np.where(rigid, 1.0 / k_H, 0.0)
        self.wheel_positions = train.wheel_positions
        self.n_wheels = train.n_wheels

    def static_wheel_loads(self, g: float = 9.81) -> np.ndarray:
        return self.train.static_wheel_loads(g)

    def wheel_impedance(self, Omega: np.ndarray) -> np.ndarray:
        K = self.train.wheel_impedance(Omega)
        A = np.eye(self.n_wheels) + self.D[:, None] * K
        return np.linalg.solve(np.swapaxes(A, -1, -2), np.swapaxes(K, -1, -2)).swapaxes(-1, -2)


def _contact_springs(train: Train) -> np.ndarray:
    """Each wheel's contact spring ``k_H`` (N/m), for the linear law; a vehicle without
    them is refused."""
    out = []
    for veh in train.vehicles:
        mod = veh.module
        if not _has_springs(veh):
            raise ContactPassageError(
                f"vehicle {mod.NAME!r} has no contact springs: on the sleepers a rigid wheel "
                "follows the rail's kink over every sleeper (its forces' harmonics never "
                "decay); use law = 'hertz' with its coefficient (a scenario's [contact]), or "
                "a vehicle declared with contact_spring = true (e.g. bogie_5dof_hertz)")
        out += [float(veh.params[f"k_H_{name}"]) for name in mod.WHEELS]
    return np.array(out)


def sleeper_track_passage(track: SleeperTrack, train: Train, v: float, irregularity=None,
                          law: str = "linear", coefficient=None, t_end: float | None = None,
                          t_start: float | None = None, time_step: float = TIME_STEP,
                          harmonics: int = HARMONICS, memory: float = MEMORY,
                          f_max: float = F_MAX, epsrel: float = EPSREL_IMPULSES,
                          g: float = 9.81, points=(),
                          point_margin: float = 10.0) -> SleeperTrackPassage:
    """The passage of ``train`` at ``v`` (m/s) over ``irregularity`` (``CosineDip``,
    ``SampledProfile`` or None: a smooth rail) on ``track`` (module docstring).

    ``law`` ``"linear"`` (the vehicles' contact springs) or ``"hertz"`` (``coefficient``
    ``C_H``, N/m^1.5, one or one per wheel).  ``t_start`` (s) by default one step before the
    leading wheel reaches the irregularity, ``t_end`` when the last wheel is 10 m past it;
    ``time_step`` (s); ``harmonics``, ``memory`` (s) and ``epsrel`` (their integrals'
    tolerance) of the track's responses; ``f_max`` (Hz) of the steady state's harmonics;
    ``points`` (m) fixed positions where the rail's history is wanted while the train is
    within ``point_margin`` (m) (:mod:`~fourtrack.runtime.contact.sleeper_points`; ``x = n d``
    over a sleeper, ``n d + d / 2`` at mid-span).
    """
    where = "sleeper_track_passage"
    checks.instance(where, "track", track, SleeperTrack,
                    "SleeperTrack.from_catalog(...) (a continuous track: hertz_passage or "
                    "simulate)")
    track._check_damped(where)
    v = checks.real(where, "v", v, "m/s")
    if not (np.isfinite(v) and v > 0):
        raise ContactPassageError(f"{where}: speed v = {v!r} m/s must be > 0 and finite")
    track._check_speed(where, v)
    if irregularity is not None and not isinstance(irregularity, CosineDip | SampledProfile):
        raise ContactPassageError(
            f"{where}: irregularity = {type(irregularity).__name__}; give a CosineDip, a "
            "SampledProfile or None (a harmonic one is a steady state: sleeper_passing(..., "
            "irregularity=Harmonic(...)))")
    if law not in ("linear", "hertz"):
        raise ContactPassageError(f"{where}: law = {law!r}; allowed: 'linear', 'hertz'")
    dt = checks.real(where, "time_step", time_step, "s")
    if not (np.isfinite(dt) and 1e-6 <= dt <= 1e-3):
        raise ContactPassageError(f"{where}: time_step = {dt!r} s must be in [1e-6, 1e-3] s")
    if not (isinstance(harmonics, int | np.integer) and 0 <= harmonics <= 20):
        raise ContactPassageError(f"{where}: harmonics = {harmonics!r} must be a whole "
                                  "number 0 .. 20")
    memory = checks.real(where, "memory", memory, "s")
    if not (np.isfinite(memory) and 20 * dt <= memory <= 2.0):
        raise ContactPassageError(f"{where}: memory = {memory!r} s must be in "
                                  f"[{20 * dt:.3g}, 2] s (20 steps at least)")
    epsrel = checks.real(where, "epsrel", epsrel, "")
    if not 1e-8 <= epsrel <= 1e-2:
        raise ContactPassageError(f"{where}: epsrel = {epsrel!r} must be in [1e-8, 1e-2]")
    points = np.atleast_1d(np.asarray(points, dtype=float))
    if points.ndim != 1 or points.size > MAX_POINTS or not np.all(np.isfinite(points)):
        raise ContactPassageError(f"{where}: points = {points.tolist()!r} m: give at most "
                                  f"{MAX_POINTS} finite positions")
    point_margin = checks.real(where, "point_margin", point_margin, "m")
    if not 0 < point_margin <= 1e3:
        raise ContactPassageError(f"{where}: point_margin = {point_margin!r} m must be in "
                                  "(0, 1000] m")
    k_springs = _contact_springs(train) if law == "linear" else None
    m, l = train.n_wheels, train.wheel_positions
    P0 = train.static_wheel_loads(g)
    if law == "hertz":
        if coefficient is None:
            raise ContactPassageError(f"{where}: law = 'hertz' needs the coefficient C_H "
                                      "(N/m^1.5)")
        C_H = np.broadcast_to(np.asarray(coefficient, dtype=float), (m,)).copy()
        if not np.all(np.isfinite(C_H) & (C_H > 0)):
            raise ContactPassageError(f"{where}: coefficient = {C_H.tolist()!r} N/m^1.5 "
                                      "must be > 0 and finite")
        k_H = linearised_stiffness(P0, C_H)
        train = _linear_train(train, k_H)
        steady_train = _SeriesSprings(train, k_H)
    else:
        steady_train = train
        C_H, k_H = np.full(m, np.nan), k_springs
    if t_start is None:
        first = irregularity.extent[0] / v if irregularity is not None else 0.0
        t_start = min(0.0, np.floor(first / dt) * dt - dt)
    if t_end is None:
        last = irregularity.extent[1] if irregularity is not None else 0.0
        t_end = (last + l[-1] + 10.0) / v
    t_start = checks.real(where, "t_start", t_start, "s")
    t_end = checks.real(where, "t_end", t_end, "s")
    if not (np.isfinite(t_start) and np.isfinite(t_end) and t_end > t_start):
        raise ContactPassageError(f"{where}: t_end = {t_end!r} s must be finite and after "
                                  f"the start, t_start = {t_start!r} s")
    n_t = int(np.ceil((t_end - t_start) / dt - 1e-9)) + 1
    L = int(np.ceil(memory / dt))
    resources.check("the passage on sleepers", resources.BASELINE
                    + 16.0 * (harmonics + 1) * (n_t + 4 * L) * m * (m + 1)
                    + 8.0 * n_t * (8 * m + 20 * len(train.vehicles)),
                    {"time steps": str(n_t), "wheels": str(m), "harmonics": str(harmonics)},
                    "Shorten the passage, use a longer time step or fewer vehicles.")
    resources.check_time("the passage's time steps on sleepers",
                         (harmonics + 1) * stepping_seconds(n_t, m, L),
                         {"time steps": str(n_t), "wheels": str(m)},
                         "Shorten the passage, use a longer time step or fewer vehicles.")
    t = t_start + dt * np.arange(n_t)
    steady = sleeper_passing(track, steady_train, v, f_max=f_max, g=g, epsrel=EPSREL_STEADY)
    r = np.zeros((n_t, m))
    if irregularity is not None:
        r += irregularity.profile(v * t[:, None] - l[None, :])
    r -= r[0]
    mats = train_matrices(train)
    phase = np.exp(2j * np.pi * np.outer(t / steady.period, steady.orders))      # (n_t, 2Q+1)
    N_sp = (phase @ steady.force).real
    u_sp = (phase[:, steady.orders != 0] @ steady.rail[steady.orders != 0]).real
    X_sp = _vehicle_harmonics(mats, steady)                                    # (2Q+1, dofs)
    x_sp = (phase @ X_sp).real
    imp = periodic_impulses(track, v, l, dt, memory=memory, n_max=harmonics, epsrel=epsrel)
    veh = Newmark(mats, dt)
    delta_sp = (static_compression(P0, C_H) if law == "hertz" else 0.0) + N_sp / k_H
    dN, dx, du, comp = _step(imp, veh, r, t, N_sp, delta_sp, P0, C_H, k_H, law)
    x = x_sp + dx
    wheel = x[:, mats.wheel_dofs]
    rail = u_sp + du
    dofs = []
    for vh, keep, off, s in zip(train.vehicles, mats.keep, mats.offsets, train.wheel_slices,
                                strict=True):
        n = len(vh.module.DOFS)
        out = np.empty((n_t, n))
        out[:, keep] = x[:, off:off + keep.size]
        r_free = n - vh.module.N_CONTACT
        for j in range(vh.module.N_CONTACT):       # a contact node: the rail surface
            if r_free + j not in keep:
                out[:, r_free + j] = rail[:, s.start + j] + r[:, s.start + j]
        dofs.append(out)
    total = N_sp + dN

    def force_at(ts: np.ndarray) -> np.ndarray:
        """The dynamic forces at step times ``ts``: the steady ones before the start."""
        i = np.round((ts - t[0]) / dt).astype(int)
        out = (np.exp(2j * np.pi * np.outer(ts / steady.period, steady.orders))
               @ steady.force).real
        inside = i >= 0
        out[inside] = total[i[inside]]
        return out

    p_dyn, p_dead = point_histories(track, v, l, t, force_at, P0, points, imp.memory * dt,
                                    point_margin)
    return SleeperTrackPassage(
        time=t, positions=l, contact_force=total, wheel_displacement=wheel,
        rail_displacement=rail, layer_displacement=rail[:, None, :], compression=comp,
        irregularity=r, static_load=P0, rail_dead_load=steady.rail[steady.orders == 0][0].real,
        vehicle_dofs=dofs, coefficient=C_H, time_step=dt, track_memory=imp.memory * dt,
        points=points, point_displacement=p_dyn, point_dead_load=p_dead,
        snapshots=np.zeros((0, 1, 0)), snapshot_dead_load=np.zeros((0, 1, 0)),
        law=law, harmonics=harmonics, truncation=imp.truncation, memory_cut=imp.cut,
        steady_truncation=steady.truncation)


def _vehicle_harmonics(mats, steady) -> np.ndarray:
    """The vehicles' DOFs in the steady state, ``(2Q+1, n_dofs)``: ``(K - Omega^2 M + i
    Omega C) X = -B N`` at every harmonic."""
    Omega = 2 * np.pi * steady.frequency
    n = mats.M.shape[0]
    X = np.zeros((Omega.size, n), dtype=complex)
    for q, Om in enumerate(Omega):
        if np.any(steady.force[q]):
            rhs = np.zeros(n, dtype=complex)
            rhs[mats.wheel_dofs] = -steady.force[q]
            X[q] = np.linalg.solve(mats.K - Om**2 * mats.M + 1j * Om * mats.C, rhs)
    return X


def _step(imp, vehicle, r, t, N_sp, delta_sp, P0, C_H, k_H, law):
    """The time loop on the differences from the steady state: ``(dN, dx, du, delta)``."""
    n_t, m = r.shape
    L, nh = imp.memory, imp.n_max + 1
    B = block_size(L)
    F = fft_length(L, B, real=False)
    H = imp.kernels(slice(0, L))                                    # (nh, L, m, m)
    padded = np.zeros((nh, F, m, m), dtype=complex)
    padded[:, :L] = H
    # (F, nh m, m), contiguous: one batched product a frequency for every harmonic at once
    Hf = np.ascontiguousarray(np.fft.fft(padded, axis=1).transpose(1, 0, 2, 3)).reshape(
        F, nh * m, m)
    near = np.zeros((B, nh, m, m), dtype=complex)
    near[:min(B, L)] = H[:, :min(B, L)].transpose(1, 0, 2, 3)
    mod = imp.modulation(t)                                         # (n_t, nh)
    H0 = H[:, 0].reshape(nh, m * m)
    S_v = vehicle.S
    dN = np.zeros((n_t, m))
    # every harmonic's kernel at once: (nh m) outputs of the m forces
    conv = BlockConvolution(near.reshape(B, nh * m, m), Hf, dN, F)
    du = np.zeros((n_t, m))
    comp = np.zeros((n_t, m))
    dx = np.zeros((n_t, vehicle.mats.M.shape[0]))
    N = np.zeros(m)
    eye = np.eye(m)
    for b0 in range(1, n_t, B):
        b1 = min(b0 + B, n_t)
        for s in range(b0, b1):
            w_star = vehicle.predict()
            u_star = (mod[s] @ conv.earlier(s, b0).reshape(nh, m)).real
            S_rail = (mod[s] @ H0).real.reshape(m, m)
            S = S_v + S_rail
            c = w_star - u_star - r[s]
            if law == "hertz":
                N = solve_forces(c, S, P0 + N_sp[s], C_H, delta_sp[s], N)
            else:
                N = np.linalg.solve(eye + k_H[:, None] * S, k_H * c)
            vehicle.advance(N)
            dN[s] = N
            du[s] = u_star + S_rail @ N
            comp[s] = delta_sp[s] + c - S @ N
            dx[s] = vehicle.x
        conv.close(b0, b1)
    comp[0] = delta_sp[0]
    return dN, dx, du, comp
