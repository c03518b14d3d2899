"""A discretely supported track: a generated sleeper-track module with validated numbers."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.catalog.models import ModelError, load_track
from fourtrack.runtime.catalog.parameters import ParameterSet, resolve_parameters
from fourtrack.runtime.sleepers.green import rail_waves
from fourtrack.runtime.sleepers.moving import EPSREL, MovingResponse, moving_response
from fourtrack.runtime.sleepers.residues import moving_harmonics
from fourtrack.runtime.sleepers.rest import (
    propagation_constants,
    receptance_at_rest,
    transfer_at_rest,
)

#: The Floquet harmonics reported beside the receptance of a moving load.
SIDEBANDS = (-2, -1, 0, 1, 2)


@dataclass(frozen=True)
class SleeperTrack:
    """A rail on identical point supports at the spacing ``d``: the object the sleeper
    computations take (``SleeperTrack.from_catalog("rail_on_sleepers",
    "rail_on_sleepers_uic60")``)."""

    module: ModuleType
    parameters: ParameterSet

    def __post_init__(self) -> None:
        if not getattr(self.module, "PERIODIC", False):
            raise ModelError(f"{self.module.NAME}: a continuous track; use "
                             "fourtrack.runtime.track.track.Track")

    def undamped(self) -> SleeperTrack:
        """The same track with every damper of the support set to 0 (for its pass and stop
        bands; its responses are not defined)."""
        return SleeperTrack(self.module, self.parameters.with_overrides(
            {f"c_{e}": 0.0 for e in self.module.SUPPORT_ELEMENTS}))

    def _check_damped(self, where: str) -> None:
        p = self.params
        if all(p[f"c_{e}"] == 0 for e in self.module.SUPPORT_ELEMENTS):
            names = ", ".join(f"c_{e}" for e in self.module.SUPPORT_ELEMENTS)
            raise checks.InputValueError(
                f"{where}: every damper of the support is 0 ({names}); give one of them a "
                "value > 0 (N s/m): undamped, the waves of a pass band never decay and the "
                "response is not defined")

    @property
    def layers(self) -> tuple[str, ...]:
        """The continuous layers: the rail alone (the supports are point bodies)."""
        return ("rail",)

    @classmethod
    def from_catalog(cls, model: str | Path | ModuleType, parameters,
                     overrides: dict | None = None) -> SleeperTrack:
        module = load_track(model)
        return cls(module, resolve_parameters(module, parameters, overrides))

    @property
    def params(self):
        return self.parameters.values

    @property
    def spacing(self) -> float:
        """The support spacing ``d`` (m)."""
        return float(self.params[self.module.SPACING])

    def _position(self, where: str, x: float) -> float:
        x = checks.real(where, "position", x, "m")
        d = self.spacing
        if not np.isfinite(x):
            raise checks.InputValueError(f"{where}: position = {x!r} m must be finite")
        return float(x % d)

    def _frequencies(self, where: str, Omega, positive: bool) -> np.ndarray:
        Omega = checks.frequencies(where, Omega).astype(float)
        if positive and np.any(Omega <= 0):
            raise checks.InputValueError(
                f"{where}: Omega = {Omega[Omega <= 0][:3].tolist()} rad/s: the rail on its "
                "supports at rest needs frequencies > 0 (the free rail between the supports "
                "has no static stiffness of its own); use a small positive frequency, or the "
                "moving load at Omega = 0")
        return Omega

    def support_impedance(self, Omega) -> np.ndarray:
        """``K_s(Omega)`` (N/m) of one support."""
        Omega = checks.frequencies("SleeperTrack.support_impedance", Omega)
        return np.asarray(self.module.operators(Omega, self.params)[2]) * np.ones(Omega.shape)

    def receptance(self, Omega, position: float = 0.0, field: float | None = None
                   ) -> np.ndarray:
        """Point (or transfer, to ``field``) receptance at rest (m/N) of the rail under a
        force at ``position`` (m past a support; ``d/2`` is mid-span).  Exact (residues)."""
        where = "SleeperTrack.receptance"
        self._check_damped(where)
        Omega = self._frequencies(where, Omega, positive=True)
        x0 = self._position(where, position)
        x = x0 if field is None else self._position(where, field)
        return receptance_at_rest(rail_waves(self.module, self.params, Omega), x0, x)

    def transfer(self, Omega, position: float, x) -> np.ndarray:
        """Transfer receptances at rest (m/N), shape ``(n_Omega, n_x)``: the rail at ``x``
        (m, anywhere; sleepers at ``n d``) under a force ``position`` m past sleeper 0."""
        where = "SleeperTrack.transfer"
        self._check_damped(where)
        Omega = self._frequencies(where, Omega, positive=True)
        x0 = self._position(where, position)
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if not np.all(np.isfinite(x)):
            raise checks.InputValueError(f"{where}: field points x must be finite (m)")
        return transfer_at_rest(rail_waves(self.module, self.params, Omega), x0, x)

    def propagation_constants(self, Omega) -> np.ndarray:
        """``gamma`` (1/m) of the two Floquet waves at rest, shape ``(2, n)``: decay
        ``Re gamma`` (Np/m; x 8.686 for dB/m) and wavenumber ``Im gamma`` (folded into the
        Brillouin zone ``|Im gamma| <= pi / d``).  Undamped, ``Re gamma = 0`` in a pass band
        and ``> 0`` in a stop band."""
        Omega = self._frequencies("SleeperTrack.propagation_constants", Omega, positive=True)
        return propagation_constants(rail_waves(self.module, self.params, Omega))

    def moving_receptance(self, Omega, v: float, position: float = 0.0,
                          sidebands=SIDEBANDS, epsrel: float = EPSREL,
                          method: str = "residues") -> MovingResponse:
        """The Floquet harmonics ``W_n / F`` (m/N) of the rail under a harmonic load at
        ``Omega`` passing ``position`` at ``t = 0`` at the speed ``v``: columns in the order
        of ``sidebands``.  At ``v = 0``: ``W_0`` is the receptance at rest, the rest 0.

        ``method``: ``"residues"`` (the default: sums of residues at the moving Floquet
        poles, counted by the argument principle; a frequency where they are not all found
        is handed to the quadrature, :mod:`fourtrack.runtime.sleepers.residues`) or
        ``"quadrature"`` (the adaptive wavenumber quadrature alone, the second method,
        :mod:`fourtrack.runtime.sleepers.moving`).  Either way ``error`` is below ``epsrel``
        of the largest harmonic where ``converged``."""
        where = "SleeperTrack.moving_receptance"
        if method not in ("residues", "quadrature"):
            raise checks.InputValueError(f"{where}: method = {method!r}; allowed: 'residues', "
                                         "'quadrature'")
        self._check_damped(where)
        v = checks.real(where, "v", v, "m/s")
        x0 = self._position(where, position)
        if v == 0:
            Om = self._frequencies(where, Omega, positive=True)
            out = np.zeros((Om.size, len(sidebands)), dtype=complex)
            if 0 in sidebands:
                out[:, list(sidebands).index(0)] = self.receptance(Om, x0)
            return MovingResponse(out, np.zeros(Om.size), np.zeros(Om.size, int),
                                  np.ones(Om.size, bool))
        self._check_speed(where, v)
        Omega = self._frequencies(where, Omega, positive=False)
        if method == "quadrature":
            return moving_response(self.module, self.params, Omega, v, (x0,),
                                   tuple(sidebands), epsrel=epsrel)
        return moving_harmonics(self.module, self.params, Omega, v, x0, tuple(sidebands),
                                epsrel=epsrel)

    def moving_load(self, v: float, positions, xis=(), epsrel: float = EPSREL
                    ) -> MovingResponse:
        """The steady deflection (m/N) of the rail under a constant unit load moving at ``v``
        as it passes each of ``positions`` (m past a support), and at every ``xi`` (m) ahead
        of it: columns position by position, each ``xi = 0`` (under the load) then ``xis``."""
        where = "SleeperTrack.moving_load"
        self._check_damped(where)
        v = checks.real(where, "v", v, "m/s")
        if v == 0:
            raise checks.InputValueError(
                f"{where}: v = 0: the load at rest on the free rail between supports needs the "
                "static solution; give a speed > 0 (a small one is the static limit)")
        self._check_speed(where, v)
        x0s = tuple(self._position(where, x) for x in positions)
        xis = (0.0, *[checks.real(where, "xi", x, "m") for x in xis])
        out = moving_response(self.module, self.params, np.array([0.0]), v, x0s, (), xis,
                              epsrel=epsrel)
        return out

    def _check_speed(self, where: str, v: float) -> None:
        p = self.params
        c_shear = np.sqrt(p.get("GA_rail", np.inf) / p["rhoA_rail"])
        if not np.isfinite(v) or abs(v) >= 0.5 * c_shear:
            raise checks.InputValueError(
                f"{where}: v = {v!r} m/s: allowed |v| < {0.5 * c_shear:.0f} m/s (half the rail's "
                "shear wave speed sqrt(GA/rhoA); trains run below 150 m/s)")
