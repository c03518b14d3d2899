"""A track: a generated track module together with a validated parameter set."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import ModuleType

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.catalog.models import load_track
from fourtrack.runtime.catalog.parameters import ParameterSet, resolve_parameters
from fourtrack.runtime.track import receptance as _rec
from fourtrack.runtime.track.critical import critical_speeds, local_resonances


@dataclass(frozen=True)
class Track:
    """A layered track with numbers: the object every runtime computation takes."""

    module: ModuleType
    parameters: ParameterSet

    def __post_init__(self) -> None:
        if getattr(self.module, "PERIODIC", False):
            from fourtrack.runtime.catalog.models import ModelError

            raise ModelError(
                f"{self.module.NAME}: a discretely supported track (a rail on sleepers); it is "
                "computed by fourtrack.runtime.sleepers.track.SleeperTrack, which gives its "
                "receptances and moving loads, and a train's steady passage on a smooth or "
                "corrugated rail by fourtrack.sleeper_passing (fourtrack sleeper-passing); "
                "passages over other irregularities and fits take a continuous track")

    @classmethod
    def from_catalog(cls, model: str | Path, parameters: str | Path | dict,
                     overrides: dict | None = None) -> Track:
        """``Track.from_catalog("slab_track", "slab_track_paper", {"c_pad": 5e4})``."""
        module = load_track(model)
        pset = resolve_parameters(module, parameters, overrides)
        return cls(module, pset)

    @property
    def params(self):
        return self.parameters.values

    @property
    def layers(self) -> tuple[str, ...]:
        return self.module.LAYERS

    def poles(self, Omega: np.ndarray, v: float) -> _rec.PoleExpansion:
        Omega = checks.frequencies("Track.poles", Omega)
        v = checks.real("Track.poles", "v", v, "m/s")
        return _rec.pole_expansion(self.module, self.params, Omega, v)

    def receptance(self, Omega: np.ndarray, v: float, derivatives: bool = False):
        """Rail displacement per unit moving harmonic load (m/N): ``alpha / (2 pi)``.

        ``Omega`` (rad/s): a finite 1-D array (or a number); ``v`` (m/s) finite.  With
        ``derivatives=True`` returns ``(values, gradient)``, ``gradient`` of shape
        ``(n_params, n_Omega)``: the exact derivatives with respect to every parameter, in
        the order of ``module.PARAMETERS`` (m/N per SI unit; :mod:`~fourtrack.runtime.
        derivatives`)."""
        Omega = checks.frequencies("Track.receptance", Omega)
        v = checks.real("Track.receptance", "v", v, "m/s")
        if not np.isfinite(v):
            raise _rec.TrackIntegralError(f"Track.receptance: v = {v!r} m/s must be finite")
        if derivatives:
            from fourtrack.runtime.track.sensitivities import receptance_gradient

            g = receptance_gradient(self, Omega, v)
            return g.values, g.gradient
        return _rec.receptance(self.module, self.params, Omega, v)

    def critical_speeds(self) -> np.ndarray:
        """Critical speeds (m/s) of the undamped track, ascending."""
        return self._critical_speeds.copy()

    @cached_property
    def _critical_speeds(self) -> np.ndarray:
        return critical_speeds(self.module, self.params)

    def check_speed(self, v: float) -> None:
        """Warn (:class:`CriticalSpeedWarning`) when ``v`` is at or above a critical speed.

        A track with ``mass`` layers also warns, once per track, that their local resonances
        are crossed by the moving load (:class:`LocalResonanceWarning`).
        """
        resonances = local_resonances(self.module, self.params)
        if resonances and v and not self.__dict__.get("_resonance_warned"):
            self.__dict__["_resonance_warned"] = True
            listed = ", ".join(f"{n} {f:.4g} Hz" for n, f in resonances.items())
            warnings.warn(LocalResonanceWarning(
                f"the mass layers' local resonances ({listed}) are crossed by the moving "
                f"load at k = 2 pi f / v (v = {abs(v):g} m/s): near those wavenumbers the "
                "response is governed by the layers' damping"), stacklevel=3)
        if not v:
            return
        # only the speeds up to |v|, on the whole scan's 0.5 m/s grid: a passage at train
        # speeds pays for a few hundred root counts, not the 4001 of the whole scan
        below = self.__dict__.setdefault("_critical_below", {})
        if "_critical_speeds" in self.__dict__:
            below[abs(v)] = self._critical_speeds
        elif abs(v) not in below:
            below[abs(v)] = critical_speeds(self.module, self.params, v_max=abs(v))
        vc = below[abs(v)][below[abs(v)] <= abs(v)]
        if vc.size:
            warnings.warn(CriticalSpeedWarning(
                f"speed v = {abs(v):g} m/s is at or above the lowest critical speed "
                f"{vc[0]:.6g} m/s of the undamped track (those up to v: "
                f"{np.round(vc, 3).tolist()} m/s): "
                "the moving dead load is resonant; the damped response is computed, but it is "
                "governed by the track's damping"), stacklevel=3)


class CriticalSpeedWarning(UserWarning):
    """A vehicle runs at or above a critical speed of the track."""


class LocalResonanceWarning(UserWarning):
    """A moving load crosses the local resonance of a mass layer (no bending stiffness)."""
