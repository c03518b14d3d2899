"""The periodic steady state of a train whose wheels carry irregularities (flats, polygons:
:mod:`fourtrack.runtime.excitation.wheel`).

Exact harmonic by harmonic: eq. 42 with the excitation on one wheel at the harmonics
``Omega_m = 2 pi m v / C`` of its circumference, as many as the profile's ``harmonics(tol)``
keeps.  Being linear, it adds to the response to rail irregularities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.excitation.wheel import WheelIrregularityError
from fourtrack.runtime.passage.fields import line_deflection
from fourtrack.runtime.passage.interaction import contact_response
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train

#: The highest harmonic a wheel irregularity may need (Hz): at 2.2 MHz the paper's slab
#: track's poles are within rounding of the real axis (a flat at tolerance 5e-9 failed
#: there); 1 MHz was computed (tolerance 1e-7 at 30 m/s).
MAX_HARMONIC_HZ = 1e6
#: Measured cost of one harmonic (s): the paper's bogie on the slab track, 91157 harmonics
#: in 15 s, end to end.
SECONDS_PER_HARMONIC = 1.6e-4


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


def plan_harmonics(wheels: dict, v: float, tol: float) -> int:
    """The number of harmonics the wheels' irregularities need at ``tol``, checked before
    any work: none above :data:`MAX_HARMONIC_HZ`, the time within the plan
    (:func:`~fourtrack.runtime.resources.check_time`)."""
    total = 0
    for i, irr in wheels.items():
        m, _ = irr.harmonics(tol)
        top = m[-1] * v / irr.circumference if m.size else 0.0
        if top > MAX_HARMONIC_HZ:
            raise WheelIrregularityError(
                f"wheel {i + 1}: tolerance {tol:g} needs {m.size} harmonics of the wheel's "
                f"turn ({v / irr.circumference:.4g} Hz at {v:g} m/s), up to {top / 1e6:.3g} "
                f"MHz; above {MAX_HARMONIC_HZ / 1e6:g} MHz the track's waves cannot be told "
                "from undamped ones in double precision: loosen the tolerance (or, for a new "
                "flat, use the rounded shape, whose harmonics fall faster)")
        total += m.size
    resources.check_time("the wheel irregularities' harmonics", SECONDS_PER_HARMONIC * total,
                         {"harmonics": str(total), "tolerance": f"{tol:g}"},
                         "loosen the tolerance")
    return total


def periodic_response(track: Track, train: Train, v: float, wheels: dict, t: np.ndarray,
                      tol: float = 1e-4) -> PeriodicResponse:
    """The steady state at times ``t`` (s) for ``wheels = {wheel index: irregularity}``."""
    t = np.asarray(t, dtype=float)
    plan_harmonics(wheels, v, tol)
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
        # every history at once: the columns of force, wheel, rail, layers and vehicle DOFs
        columns = [resp.force, resp.wheel, resp.rail, *fields, *vehicle]
        series = fourier_series(np.concatenate(columns, axis=1), m, Om[0] / m[0], t)
        parts = np.split(series, np.cumsum([c.shape[1] for c in columns])[:-1], axis=1)
        out["force"] += parts[0]
        out["wheel"] += parts[1]
        out["rail"] += parts[2]
        for layer in layers:
            under[:, layer] += parts[3 + layer]
        for d, amp in zip(dofs, parts[3 + len(fields):], strict=True):
            d += amp
        out["dr"][:, i] += irr.profile(v * t) - irr.mean
    return PeriodicResponse(time=t, contact_force=out["force"], wheel_displacement=out["wheel"],
                            rail_displacement=out["rail"], layer_displacement=under,
                            irregularity=out["dr"], vehicle_dofs=tuple(dofs),
                            responses=tuple(responses),
                            speed=float(v))


def fourier_series(coef: np.ndarray, m: np.ndarray, omega0: float, t: np.ndarray) -> np.ndarray:
    """``Re sum_j coef[j] exp(i m_j omega0 t)`` at the times ``t``, ``(t.size, K)`` for
    ``coef`` ``(M, K)``.  Consecutive harmonics ``m`` on uniform times (the passages' case)
    by one chirp-z transform per column, ``O((M + n_t) log)`` instead of ``M n_t`` complex
    exponentials (a flat at tolerance 1e-7: 91157 harmonics at 10,000 times, 8 minutes
    before); otherwise directly, in chunks.  The two agree to rounding (tested)."""
    t = np.asarray(t, dtype=float)
    uniform = (t.size > 2 and m.size > 1 and np.all(np.diff(m) == 1)
               and np.allclose(np.diff(t), t[1] - t[0], rtol=1e-9, atol=0.0))
    if not uniform:
        out = np.zeros((t.size, coef.shape[1]))
        for h in range(0, m.size, 2048):   # chunks bound the (time, harmonic) matrix
            out += np.real(np.exp(1j * omega0 * np.outer(t, m[h:h + 2048])) @ coef[h:h + 2048])
        return out
    from scipy.signal import czt  # here, not at import time (import cost)

    theta = omega0 * (t[1] - t[0])
    # sum_j x_j exp(i j theta k): x_j = coef_j exp(i (m0 + j) omega0 t0), then exp(i m0 theta k)
    x = coef * np.exp(1j * omega0 * m * t[0])[:, None]
    X = czt(x, m=t.size, w=np.exp(1j * theta), a=1.0, axis=0)
    return np.real(X * np.exp(1j * m[0] * theta * np.arange(t.size))[:, None])
