"""A passage with Hertz's contact law and loss of contact, from the static state.

Before the first step everything rests in its static equilibrium under gravity: each wheel
on the rail with its static load ``P0`` (compression ``delta_0``), the rail under the moving
dead load.  The wheels then meet the rail irregularity ``dw(v t - l_i)`` as they reach it and
their own irregularities ``dr(v t)`` (a flat, a polygon; the tread position ``start`` is in
contact at ``t = 0``), applied as given at the contact point (the point-contact model),
relative to where they stand at the first step (a polygon, never zero, starts from rest on
the tread point in contact: a start transient, which the wheel's damping takes away over
the first turns).  The compression is ``delta = delta_0 + w_wheel - w_rail - dw - dr``; the force
``P = C_H [delta]_+^(3/2)``.

What is computed how (:mod:`~fourtrack.runtime.contact.vehicles`,
:mod:`~fourtrack.runtime.contact.impulse`, :mod:`~fourtrack.runtime.contact.stepping`):
the vehicles by Newmark's average-acceleration rule on their matrices; the track by the
exact discrete convolution of its moving-frame receptances with forces linear between the
steps; the contact by Newton's method at every step.  Both parts are second order in the
time step: the error of a peak force falls 4x when the step is halved (measured in the
tests; ``tests/test_hertz_contact.py``).  The layers under the contacts are the same
convolutions of the force histories.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.contact.hertz import static_compression
from fourtrack.runtime.contact.impulse import contact_impulses
from fourtrack.runtime.contact.points import fixed_point_history
from fourtrack.runtime.contact.stepping import step_passage
from fourtrack.runtime.contact.vehicles import Newmark, train_matrices
from fourtrack.runtime.passage.dead_load import _dead_load_under_wheels, dead_load, static_poles
from fourtrack.runtime.passage.simulation import Simulation, loss_intervals
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train

DEFAULT_TIME_STEP = 5e-5     # s: 20 kHz, unless the excitation is shorter (time_step below)
STEPS_PER_FEATURE = 40       # time steps over the shortest feature of the excitation


class ContactPassageError(ValueError):
    """A nonlinear passage is not posed (a speed, coefficient, time step or window out of
    range)."""


@dataclass(frozen=True, kw_only=True)
class ContactPassage(Simulation):
    """Time histories of a nonlinear passage: a :class:`~fourtrack.runtime.passage.
    simulation.Simulation` (``(n_t, m)`` arrays, wheels front to back) with the Hertz
    compression (m, negative: no contact), each wheel's ``coefficient`` (N/m^1.5), the time
    step and the track's memory (s).

    ``contact_force`` is the dynamic part (``static_load + contact_force`` is the total force,
    never below zero); ``wheel_displacement`` the wheel's own heave; ``vehicle_dofs`` per
    vehicle in module DOF order (a contact-spring vehicle's contact nodes: the rail surface
    under the wheel, ``w_rail + dw + dr``).  No snapshots along the track (empty)."""

    compression: np.ndarray
    coefficient: np.ndarray
    time_step: float
    track_memory: float

    def contact_losses(self) -> list[list[tuple[float, float]]]:
        """Per wheel, every interval ``(t_start, t_end)`` (s) without contact, its ends
        interpolated linearly in the compression between the steps."""
        return loss_intervals(self.time, self.compression)

    @property
    def contact_residual(self) -> float:
        """``max |delta - (P / C_H)^(2/3)|`` (m) where the wheels touch: how well Hertz's law
        holds at the steps (Newton's tolerance), the counterpart of the linear model's
        contact residual."""
        P = np.maximum(self.total_contact_force, 0.0)
        on = self.compression > 0
        err = np.abs(self.compression - (P / self.coefficient) ** (2 / 3))
        return float(err[on].max()) if on.any() else 0.0

    @property
    def accuracy(self) -> str:
        return (f"time stepping at dt = {self.time_step:.3g} s (Newmark average acceleration "
                "for the vehicles, the track's exact convolution for forces linear between "
                "steps, Hertz's law by Newton at each step): second order in dt; the track's "
                f"impulse responses kept for {self.track_memory:.3g} s")

    def contact_loss(self) -> tuple[np.ndarray, np.ndarray]:
        """Per wheel: the smallest total force (N, >= 0) and the time without contact (s)."""
        lost = np.array([sum(b - a for a, b in iv) for iv in self.contact_losses()], float)
        return self.total_contact_force.min(axis=0), lost


def default_time_step(v: float, irregularity=None, wheel_irregularities=None) -> float:
    """``DEFAULT_TIME_STEP``, or shorter so that the shortest feature of the excitation (a
    dip's or flat's length, a polygon's wavelength, four samples of a sampled profile) takes
    ``STEPS_PER_FEATURE`` steps."""
    lengths = []
    if irregularity is not None and hasattr(irregularity, "length"):
        lengths.append(irregularity.length)
    if irregularity is not None and hasattr(irregularity, "dx"):
        lengths.append(4 * irregularity.dx)           # a sampled profile: four samples
    for irr in (wheel_irregularities or {}).values():
        lengths.append(irr.length if hasattr(irr, "length")
                       else irr.circumference / irr.order)
    shortest = min(lengths, default=np.inf) / v
    return float(min(DEFAULT_TIME_STEP, shortest / STEPS_PER_FEATURE))


def hertz_passage(track: Track, train: Train, v: float, coefficient, t_end: float,
                  irregularity=None, wheel_irregularities: dict | None = None,
                  t_start: float | None = None, time_step: float | None = None,
                  g: float = 9.81, tol: float = 1e-6, points=(),
                  point_margin: float = 10.0) -> ContactPassage:
    """The passage of ``train`` at ``v`` (m/s) with Hertz's law (module docstring).

    Parameters
    ----------
    coefficient : float or array (m,)
        ``C_H`` (N/m^1.5) of every wheel (:func:`~fourtrack.runtime.contact.hertz.
        hertz_coefficient`).
    t_end : float
        Last time (s).
    irregularity
        A rail irregularity with ``profile(x)`` (``CosineDip``, ``SampledProfile``) or None.
    wheel_irregularities : dict, optional
        ``{wheel index: WheelFlat | PolygonalWheel}``.
    t_start : float, optional
        First time (s), when everything is at rest; by default ``0`` or, if the leading wheel
        reaches the rail irregularity earlier, one step before that.
    time_step : float, optional
        ``dt`` (s); default :func:`default_time_step`.
    tol : float
        Relative accuracy of the track's impulse responses (their memory and period).
    points, point_margin
        Fixed ``x`` (m) where the rail's history is wanted while the train is within
        ``point_margin`` (m) (:mod:`~fourtrack.runtime.contact.points`).
    """
    v = checks.real("hertz_passage", "v", v, "m/s")
    if not (np.isfinite(v) and v > 0):
        raise ContactPassageError(f"hertz_passage: speed v = {v!r} m/s must be > 0 and finite")
    track.check_speed(v)
    wheels = dict(wheel_irregularities or {})
    m = train.n_wheels
    C_H = np.broadcast_to(np.asarray(coefficient, dtype=float), (m,)).copy()
    if not np.all(np.isfinite(C_H) & (C_H > 0)):
        raise ContactPassageError(f"hertz_passage: coefficient = {C_H.tolist()!r} N/m^1.5 "
                                  "must be > 0 and finite")
    dt = default_time_step(v, irregularity, wheels) if time_step is None else float(time_step)
    if not (np.isfinite(dt) and 0 < dt <= 1e-3):
        raise ContactPassageError(f"hertz_passage: time_step = {dt!r} s must be in (0, 1e-3] s")
    positions = train.wheel_positions
    if t_start is None:
        first = irregularity.extent[0] / v if irregularity is not None else 0.0
        t_start = min(0.0, np.floor(first / dt) * dt - dt)
    if not t_end > t_start:
        raise ContactPassageError(f"hertz_passage: t_end = {t_end!r} s must be after the "
                                  f"start, {t_start:g} s")
    n_t = int(np.ceil((t_end - t_start) / dt - 1e-9)) + 1
    t = t_start + dt * np.arange(n_t)
    r = np.zeros((n_t, m))
    if irregularity is not None:
        r += irregularity.profile(v * t[:, None] - positions[None, :])
    for i, irr in wheels.items():
        if not 0 <= i < m:
            raise ContactPassageError(f"wheel index {i!r}: the train has wheels 0 .. {m - 1}")
        r[:, i] += irr.profile(v * t)
    # the static state sits on the profiles as they are at the first step: a polygon (never
    # zero) or a start inside a dip begins from rest there, with a start transient
    r -= r[0]
    static0 = static_poles(track, v)
    P0, rail_static = _dead_load_under_wheels(track, train, v, g, static0)
    if np.any(P0 <= 0):
        raise ContactPassageError(f"static wheel loads {P0.tolist()} N must be > 0")
    d0 = static_compression(P0, C_H)
    imp = contact_impulses(track, v, positions, dt, tol, layers=len(track.layers))
    mats = train_matrices(train)
    hist = step_passage(imp, Newmark(mats, dt), r, P0, C_H, d0)
    under = imp.layer_response(hist.force)
    under[:, 0] = hist.rail
    dofs = []
    for veh, keep, off, s in zip(train.vehicles, mats.keep, mats.offsets, train.wheel_slices,
                                 strict=True):
        n = len(veh.module.DOFS)
        out = np.empty((n_t, n))
        out[:, keep] = hist.dofs[:, off:off + keep.size]
        r_free = n - veh.module.N_CONTACT
        for j in range(veh.module.N_CONTACT):     # a contact node: the rail surface
            if r_free + j not in keep:
                out[:, r_free + j] = hist.rail[:, s.start + j] + r[:, s.start + j]
        dofs.append(out)
    points = np.atleast_1d(np.asarray(points, dtype=float))
    return ContactPassage(time=t, positions=positions, contact_force=hist.force,
                          wheel_displacement=hist.wheel, rail_displacement=hist.rail,
                          layer_displacement=under, compression=hist.compression,
                          irregularity=r, static_load=P0, rail_dead_load=rail_static,
                          vehicle_dofs=dofs, coefficient=C_H, time_step=dt,
                          track_memory=imp.memory * dt, points=points,
                          point_displacement=fixed_point_history(
                              track, v, positions, t, hist.force, imp.memory * dt, points,
                              point_margin),
                          point_dead_load=dead_load(track, train, v, points[None, :],
                                                    t[:, None], g=g, poles=static0),
                          snapshots=np.zeros((0, len(track.layers), 0)),
                          snapshot_dead_load=np.zeros((0, len(track.layers), 0)))
