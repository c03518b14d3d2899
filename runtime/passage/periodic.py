"""The periodic steady state of a train whose wheels carry irregularities (flats, polygons:
:mod:`fourtrack.runtime.excitation.wheel`).

Exact harmonic by harmonic: eq. 42 with the excitation on one wheel at the harmonics
``Omega_m = 2 pi m v / C`` of its circumference, as many as the profile's ``harmonics(tol)``
keeps.  Being linear, it adds to the response to rail irregularities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime.excitation.wheel import WheelIrregularityError
from fourtrack.runtime.passage.fields import line_deflection
from fourtrack.runtime.passage.interaction import contact_response
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train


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
