"""Irregularities carried by the wheels: flats and polygonal (out-of-round) wheels.

A wheel irregularity ``dr(s)`` (m) is a loss of radius at arc length ``s`` along the tread,
periodic with the circumference ``C = 2 pi R``; positive ``dr`` lowers the wheel like a rail
depression (the contact restriction becomes ``w_wheel = w_rail + dw + dr``).  The wheel has
rolled ``s = v t + s0`` at time ``t`` (``s0``: where the contact is on the tread at
``t = 0``), so it excites the system at the harmonics ``Omega_m = 2 pi m v / C`` of its own
circumference, whatever its place in the train: the excitation moves with the wheel.

- :class:`WheelFlat`: a flat of length ``l``; ``dr = d (1 - cos(2 pi (s - s_f) / l)) / 2`` on
  ``s_f <= s <= s_f + l`` (the rounded-flat shape), depth ``d = l^2 / (16 R)`` by default
  (the chord of a new flat, for which the depth is the sagitta).
- :class:`PolygonalWheel`: ``dr = a cos(2 pi n s / C + phase)``, the ``n``-th order polygon.

The response is the periodic steady state, exact harmonic by harmonic (eq. 42 with the
excitation on one wheel), truncated where the discarded harmonics change the profile by less
than ``tol`` of its amplitude; a mean loss of radius only lowers the wheel rigidly and is
left out.  Being linear, it adds to the response to rail irregularities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime.checks import real
from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.passage.fields import line_deflection
from fourtrack.runtime.passage.interaction import contact_response
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train


class WheelIrregularityError(ValueError):
    """A wheel irregularity is invalid; the message names the field and the value."""


def _positive(cls: str, name: str, value: float) -> None:
    value = real(cls, name, value, "m")
    if not (np.isfinite(value) and value > 0):
        raise WheelIrregularityError(f"{cls}: {name} = {value!r} must be > 0")


@dataclass(frozen=True)
class WheelFlat:
    """Flat of ``length`` (m) on a wheel of ``radius`` (m), starting at tread position
    ``start`` (m of arc; where the contact is at ``t = 0`` is ``s = 0``)."""

    length: float
    radius: float
    depth: float | None = None
    start: float = 0.0

    def __post_init__(self) -> None:
        _positive("WheelFlat", "length", self.length)
        _positive("WheelFlat", "radius", self.radius)
        if self.depth is not None:
            _positive("WheelFlat", "depth", self.depth)
        real("WheelFlat", "start", self.start, "m")
        if self.depth is not None and self.depth >= self.radius:
            raise WheelIrregularityError(
                f"WheelFlat: depth = {self.depth:g} m is not smaller than the radius "
                f"{self.radius:g} m: no wheel has such a flat")
        if self.length >= self.circumference / 4:
            raise WheelIrregularityError(
                f"WheelFlat: length = {self.length:g} m is not small against the "
                f"circumference {self.circumference:.4g} m")

    @property
    def circumference(self) -> float:
        return 2 * np.pi * self.radius

    @property
    def amplitude(self) -> float:
        return self.length**2 / (16 * self.radius) if self.depth is None else self.depth

    @property
    def mean(self) -> float:
        """Mean loss of radius over the circumference (m): a rigid offset, left out."""
        return self.amplitude * self.length / (2 * self.circumference)

    def profile(self, s: np.ndarray) -> np.ndarray:
        u = np.mod(np.asarray(s, dtype=float) - self.start, self.circumference) / self.length
        return np.where(u <= 1, self.amplitude * (1 - np.cos(2 * np.pi * u)) / 2, 0.0)

    def harmonics(self, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """``(m, c_m)``, ``dr(s) = mean + Re sum_m c_m exp(2 pi i m s / C)``, m >= 1."""
        C = self.circumference
        # one period is a cosine dip: its Fourier coefficients are (2/C) times the dip's
        # transform at k_m = 2 pi m / C, truncated where the dip's own tail bound says
        dip = CosineDip(start=self.start, length=self.length, depth=self.amplitude)
        m = np.arange(1, int(np.ceil(dip.resolved_wavenumber(tol) * C / (2 * np.pi))) + 1)
        return m, 2 / C * dip.spectrum(2 * np.pi * m / C)


@dataclass(frozen=True)
class PolygonalWheel:
    """``order``-th order polygon: ``dr = amplitude cos(2 pi order s / C + phase)``."""

    order: int
    amplitude: float
    radius: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.order, int | np.integer) and self.order >= 1):
            raise WheelIrregularityError(f"PolygonalWheel: order = {self.order!r} must be an "
                                         "integer >= 1")
        _positive("PolygonalWheel", "radius", self.radius)
        real("PolygonalWheel", "amplitude", self.amplitude, "m")
        real("PolygonalWheel", "phase", self.phase, "rad")
        if not np.isfinite(self.amplitude) or abs(self.amplitude) >= self.radius:
            raise WheelIrregularityError(f"PolygonalWheel: amplitude = {self.amplitude!r}")

    @property
    def circumference(self) -> float:
        return 2 * np.pi * self.radius

    mean = 0.0

    def profile(self, s: np.ndarray) -> np.ndarray:
        return self.amplitude * np.cos(2 * np.pi * self.order * np.asarray(s, dtype=float)
                                       / self.circumference + self.phase)

    def harmonics(self, tol: float) -> tuple[np.ndarray, np.ndarray]:
        return np.array([self.order]), np.array([self.amplitude * np.exp(1j * self.phase)])


@dataclass(frozen=True)
class PeriodicResponse:
    """Steady-state histories ``(n_t, m)`` caused by the wheel irregularities."""

    time: np.ndarray
    contact_force: np.ndarray
    wheel_displacement: np.ndarray
    rail_displacement: np.ndarray
    layer_displacement: np.ndarray   # (n_t, n_layers, m)
    irregularity: np.ndarray         # dr under each wheel, (n_t, m)
    vehicle_dofs: tuple = ()         # per vehicle (n_t, n_dofs), module DOF order
    responses: tuple = ()            # the ContactResponse of each irregular wheel's harmonics
    speed: float = 0.0

    def along_track(self, x: np.ndarray, t: float, layer: int = 0) -> np.ndarray:
        """Deflection of ``layer`` along uniformly spaced ``x`` (m) at time ``t`` (s)."""
        x = np.asarray(x, dtype=float)
        dx = x[1] - x[0] if x.size > 1 else 0.0
        if x.size > 2 and not np.allclose(np.diff(x), dx, rtol=1e-9, atol=0):
            raise ValueError("snapshots of wheel irregularities need uniformly spaced x")
        return sum((line_deflection(resp, None, x[0], t, dx, 0.0, x.size, layer,
                                    weights=np.ones(resp.Omega.size))
                    for resp in self.responses), np.zeros(x.size))

    def fixed_points(self, points: np.ndarray, margin: float = 10.0,
                     atol: float = 0.0) -> np.ndarray:
        """Rail deflection at fixed ``points`` (m), ``(n_t, n_points)``, while the train is
        within ``margin`` (m), NaN elsewhere (the sums of runtime.fields.line_deflection
        on the harmonics)."""
        t, v = self.time, self.speed
        points = np.atleast_1d(np.asarray(points, dtype=float))
        out = np.full((t.size, points.size), np.nan)
        if not self.responses:
            return out
        uniform = t.size > 2 and np.allclose(np.diff(t), t[1] - t[0], rtol=1e-9, atol=0)
        last = self.responses[0].positions[-1]
        for p_i, xp in enumerate(points):
            span = np.nonzero(((xp - margin) / v <= t) & (t <= (xp + last + margin) / v))[0]
            if span.size == 0:
                continue
            if not uniform:
                raise ValueError("fixed points need uniformly spaced times")
            dt = t[1] - t[0] if t.size > 1 else 0.0
            out[span, p_i] = sum(
                line_deflection(resp, None, xp, t[span[0]], 0.0, dt, span.size,
                                atol=atol / len(self.responses),
                                weights=np.ones(resp.Omega.size))
                for resp in self.responses)
        return out


def periodic_response(track: Track, train: Train, v: float, wheels: dict, t: np.ndarray,
                      tol: float = 1e-4) -> PeriodicResponse:
    """The steady state at times ``t`` (s) for ``wheels = {wheel index: irregularity}``."""
    t = np.asarray(t, dtype=float)
    m_w = train.n_wheels
    layers = range(len(track.layers))
    out = {k: np.zeros((t.size, m_w)) for k in ("force", "wheel", "rail", "dr")}
    under = np.zeros((t.size, len(layers), m_w))
    dofs = [np.zeros((t.size, len(veh.module.DOFS))) for veh in train.vehicles]
    responses = []
    for i, irr in wheels.items():
        if not 0 <= i < m_w:
            raise WheelIrregularityError(f"wheel index {i!r}: the train has wheels 0 .. "
                                         f"{m_w - 1}")
        m, c = irr.harmonics(tol)
        Om = 2 * np.pi * m * v / irr.circumference
        exc = np.zeros((Om.size, m_w), dtype=complex)
        exc[:, i] = c
        resp = contact_response(track, train, v, Om, None, wheel_excitation=exc)
        responses.append(resp)
        fields = [resp.layers[:, layer] for layer in layers]
        vehicle = list(train.vehicle_dofs(Om, resp.wheel))
        for h in range(0, Om.size, 2048):   # chunks bound the (time, harmonic) matrix
            rot = np.exp(1j * np.outer(t, Om[h:h + 2048]))
            out["force"] += np.real(rot @ resp.force[h:h + 2048])
            out["wheel"] += np.real(rot @ resp.wheel[h:h + 2048])
            out["rail"] += np.real(rot @ resp.rail[h:h + 2048])
            for layer, field in zip(layers, fields, strict=True):
                under[:, layer] += np.real(rot @ field[h:h + 2048])
            for d, amp in zip(dofs, vehicle, strict=True):
                d += np.real(rot @ amp[h:h + 2048])
        out["dr"][:, i] += irr.profile(v * t) - irr.mean
    return PeriodicResponse(time=t, contact_force=out["force"], wheel_displacement=out["wheel"],
                            rail_displacement=out["rail"], layer_displacement=under,
                            irregularity=out["dr"], vehicle_dofs=tuple(dofs),
                            responses=tuple(responses),
                            speed=float(v))
