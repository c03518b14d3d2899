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

Each profile gives its harmonics (:meth:`WheelFlat.harmonics`), truncated where the discarded
harmonics change the profile by less than ``tol`` of its amplitude; a mean loss of radius only
lowers the wheel rigidly and is left out.  The response to them is in
:mod:`fourtrack.runtime.passage.periodic`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime.checks import real
from fourtrack.runtime.excitation.irregularity import CosineDip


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
