"""Irregularities carried by the wheels: flats and polygonal (out-of-round) wheels.

A wheel irregularity ``dr(s)`` (m) is a loss of radius at arc length ``s`` along the tread,
periodic with the circumference ``C = 2 pi R``; positive ``dr`` lowers the wheel like a rail
depression (the contact restriction becomes ``w_wheel = w_rail + dw + dr``).  The wheel has
rolled ``s = v t + s0`` at time ``t`` (``s0``: where the contact is on the tread at
``t = 0``), so it excites the system at the harmonics ``Omega_m = 2 pi m v / C`` of its own
circumference, whatever its place in the train: the excitation moves with the wheel.

- :class:`WheelFlat`: a flat of length ``l``; ``shape = "rounded"`` (default):
  ``dr = d (1 - cos(2 pi (s - s_f) / l)) / 2`` on ``s_f <= s <= s_f + l`` (the worn, rounded
  flat), depth ``d = l^2 / (16 R)`` by default; ``shape = "new"``: the chord of a freshly
  ground flat, ``dr = R (1 - cos(theta_0) / cos(theta))`` with ``theta`` the angle from the
  flat's centre, ``theta_0 = l / (2 R)``, depth ``R (1 - cos theta_0) ~ l^2 / (8 R)`` (its
  slope jumps at the edges, so its harmonics fall like ``1 / m^2``).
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
    shape: str = "rounded"

    def __post_init__(self) -> None:
        if self.shape not in ("rounded", "new"):
            raise WheelIrregularityError(f"WheelFlat: shape = {self.shape!r} is not allowed; "
                                         "allowed: 'rounded', 'new' (the chord)")
        if self.shape == "new" and self.depth is not None:
            raise WheelIrregularityError("WheelFlat: a new flat's depth is its chord's sagitta "
                                         "R (1 - cos(l / 2R)); give the length only")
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
        if self.shape == "new":
            return self.radius * (1 - np.cos(self.length / (2 * self.radius)))
        return self.length**2 / (16 * self.radius) if self.depth is None else self.depth

    @property
    def mean(self) -> float:
        """Mean loss of radius over the circumference (m): a rigid offset, left out."""
        if self.shape == "new":
            R, t0 = self.radius, self.length / (2 * self.radius)
            # R^2 int (1 - cos t0 sec t) dt over |t| <= t0
            area = R**2 * (2 * t0 - 2 * np.cos(t0) * np.log(1 / np.cos(t0) + np.tan(t0)))
            return area / self.circumference
        return self.amplitude * self.length / (2 * self.circumference)

    def profile(self, s: np.ndarray) -> np.ndarray:
        u = np.mod(np.asarray(s, dtype=float) - self.start, self.circumference) / self.length
        if self.shape == "new":
            R, t0 = self.radius, self.length / (2 * self.radius)
            theta = (np.clip(u, 0, 1) - 0.5) * 2 * t0
            return np.where(u <= 1, R * (1 - np.cos(t0) / np.cos(theta)), 0.0)
        return np.where(u <= 1, self.amplitude * (1 - np.cos(2 * np.pi * u)) / 2, 0.0)

    def harmonics(self, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """``(m, c_m)``, ``dr(s) = mean + Re sum_m c_m exp(2 pi i m s / C)``, m >= 1."""
        if self.shape == "new":
            return self._chord_harmonics(tol)
        C = self.circumference
        # one period is a cosine dip: its Fourier coefficients are (2/C) times the dip's
        # transform at k_m = 2 pi m / C, truncated where the dip's own tail bound says
        dip = CosineDip(start=self.start, length=self.length, depth=self.amplitude)
        m = np.arange(1, int(np.ceil(dip.resolved_wavenumber(tol) * C / (2 * np.pi))) + 1)
        return m, 2 / C * dip.spectrum(2 * np.pi * m / C)


    def _chord_harmonics(self, tol: float) -> tuple[np.ndarray, np.ndarray]:
        """The chord's harmonics: its slope jumps by ``tan theta_0`` at the edges, so
        ``|c_m| <= (2 / C) 2 tan(theta_0) / k_m^2`` and the harmonics beyond ``M`` change the
        profile by at most ``tan(theta_0) C / (pi^2 M)``: ``M`` sets that to ``tol`` of the
        depth.  ``c_m = (2/C) int dr(u) exp(-i k_m (s_f + u)) du`` by the trapezoidal rule
        with Euler-Maclaurin's end correction (``dr`` vanishes at the edges, its slope does
        not) on nodes ``h`` with ``h k_M <= 1/2`` (relative error below 1e-4), all harmonics
        at once by a chirp-z transform."""
        from scipy.signal import czt  # here, not at import time (import cost)

        C, R, l = self.circumference, self.radius, self.length
        t0 = l / (2 * R)
        M = int(np.ceil(np.tan(t0) * C / (np.pi**2 * tol * self.amplitude)))
        if M > 2_000_000:
            raise WheelIrregularityError(
                f"WheelFlat: a new flat of {l:g} m needs {M:.3g} harmonics for tol = {tol:g} "
                "(its slope jumps at the edges); loosen the tolerance or use the rounded shape")
        k_top = 2 * np.pi * M / C
        n = max(64, int(np.ceil(2 * k_top * l)))
        h = l / n
        u = h * np.arange(n + 1)
        f = self.profile(self.start + u)
        f[0] = f[-1] = 0.0
        w = np.full(n + 1, h)
        w[0] = w[-1] = h / 2
        dk = 2 * np.pi / C
        m = np.arange(1, M + 1)
        k = dk * m
        trap = czt(f * w * np.exp(-1j * dk * u), M, np.exp(-1j * dk * h), 1.0)
        slope = np.tan(t0)               # dr'(0) = -tan t0 (falling in), dr'(l) = +tan t0
        # trapezoid - exact = (h^2 / 12) [g'(l) - g'(0)], g' = dr' exp(-i k u) at the ends
        trap -= h**2 / 12 * (slope * np.exp(-1j * k * l) + slope)
        return m, 2 / C * trap * np.exp(-1j * k * self.start)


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
