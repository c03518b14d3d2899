"""Soil profiles: TOML files (read, never executed) of layers over a half-space.

A soil file, top layer first, SI units::

    name = "mezher_profile_3"
    description = "..."
    source = "..."                 # citation
    [[layers]]
    thickness = 2.0                # m
    youngs_modulus = 30.0e6        # Pa        (or shear_wave_speed, m/s)
    poisson_ratio = 0.35           #           (or pressure_wave_speed, m/s)
    density = 2000.0               # kg/m^3
    damping_ratio = 0.02           # hysteretic, of both moduli (or loss_factor = 2 x ratio)
    [half_space]                   # the same keys without thickness

Presets ship in ``runtime/ground/soils/`` and are given by name instead of a path.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fourtrack.runtime.ground.flexibility import MIN_DAMPING
from fourtrack.runtime.ground.layers import SoilLayer
from fourtrack.runtime.inputs import InputFileError, read_toml

SOILS = Path(__file__).parent / "soils"
#: The most layers a soil file may have above its half-space.
MAX_LAYERS = 50
_TOP = {"name", "description", "source", "layers", "half_space"}
_LAYER = {"thickness", "youngs_modulus", "shear_wave_speed", "poisson_ratio",
          "pressure_wave_speed", "density", "damping_ratio", "loss_factor"}


#: Allowed full width (m) of a track's contact with the soil: a sleeper is 2.6 m long, a
#: slab 2.5 to 3.2 m wide, an embankment's crest up to about 15 m.
CONTACT_WIDTH_RANGE = (0.1, 20.0)

class SoilError(ValueError):
    """A soil file is invalid; the message names the file, the key and the value."""


@dataclass(frozen=True)
class SoilProfile:
    name: str
    description: str
    source: str
    layers: tuple[SoilLayer, ...]      # the last is the half-space

    def rayleigh_wave_speeds(self) -> tuple[float, float]:
        """Of the top layer and of the half-space (m/s)."""
        return self.layers[0].rayleigh_wave_speed(), self.layers[-1].rayleigh_wave_speed()


def list_soils() -> dict[str, str]:
    """Preset name -> description."""
    out = {}
    for path in sorted(SOILS.glob("*.toml")):
        out[path.stem] = tomllib.loads(path.read_text(encoding="utf-8")).get("description", "")
    return out


def load_soil(name_or_path: str | Path) -> SoilProfile:
    """A preset by name, or a soil file by path (validated)."""
    text = str(name_or_path)
    path = SOILS / f"{text}.toml" if (SOILS / f"{text}.toml").is_file() else Path(text)
    if not path.exists():
        raise SoilError(f"unknown soil {text!r}: neither a preset ({', '.join(list_soils())}) "
                        "nor a file")
    try:
        data, _ = read_toml(path, "soil file")
    except InputFileError as exc:
        raise SoilError(str(exc)) from None
    return soil_from_dict(data, str(path))


def _number(table: Mapping, key: str, where: str) -> float:
    value = table[key]
    try:
        number = float(value) if isinstance(value, int | float) else np.nan
    except OverflowError:          # an integer beyond any float
        number = np.inf
    if isinstance(value, bool) or not np.isfinite(number):
        raise SoilError(f"{where}: {key} = {value!r} must be a finite number")
    return number


def _layer(table: object, where: str, half_space: bool) -> SoilLayer:
    if not isinstance(table, Mapping):
        raise SoilError(f"{where}: must be a table")
    allowed = _LAYER - {"thickness"} if half_space else _LAYER
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise SoilError(f"{where}: unknown keys {unknown}; allowed: {', '.join(sorted(allowed))}")

    def one_of(a: str, b: str) -> tuple[str, float]:
        if (a in table) == (b in table):
            raise SoilError(f"{where}: give exactly one of {a} and {b}")
        key = a if a in table else b
        return key, _number(table, key, where)

    if "density" not in table:
        raise SoilError(f"{where}: density (kg/m^3) is missing")
    rho = _number(table, "density", where)
    if not rho > 0:
        raise SoilError(f"{where}: density = {rho!r} must be > 0")
    stiff_key, stiff = one_of("youngs_modulus", "shear_wave_speed")
    nu_key, nu_value = one_of("poisson_ratio", "pressure_wave_speed")
    if "damping_ratio" in table and "loss_factor" in table:
        raise SoilError(f"{where}: give damping_ratio or loss_factor, not both")
    xi = (_number(table, "damping_ratio", where) if "damping_ratio" in table
          else _number(table, "loss_factor", where) / 2 if "loss_factor" in table else 0.0)
    if not stiff > 0:
        raise SoilError(f"{where}: {stiff_key} = {stiff!r} must be > 0")
    if nu_key == "pressure_wave_speed" and not nu_value > 0:
        raise SoilError(f"{where}: pressure_wave_speed = {nu_value!r} must be > 0 (m/s)")
    if nu_key == "poisson_ratio" and not -1 < nu_value < 0.5:
        raise SoilError(f"{where}: poisson_ratio = {nu_value!r} must lie between -1 and 0.5, "
                        "both excluded (soils: 0.2 to 0.49)")
    if stiff_key == "shear_wave_speed":
        if not 10.0 <= stiff <= 1e4:
            raise SoilError(f"{where}: shear_wave_speed = {stiff:g} m/s is outside 10 to 1e4 "
                            "m/s (peat is about 30 m/s, rock 3000 m/s)")
        mu = rho * stiff ** 2
        if nu_key == "pressure_wave_speed":
            r = (stiff / nu_value) ** 2
            if not r < 0.75:
                raise SoilError(f"{where}: pressure_wave_speed = {nu_value!r} must exceed "
                                f"2/sqrt(3) x shear_wave_speed ({stiff * 2 / np.sqrt(3):.6g})")
            nu_value = (1 - 2 * r) / (2 * (1 - r))
        E = 2 * mu * (1 + nu_value)
    else:
        E = stiff
        if nu_key == "pressure_wave_speed":
            raise SoilError(f"{where}: pressure_wave_speed goes with shear_wave_speed; with "
                            "youngs_modulus give poisson_ratio")
    h = np.inf if half_space else None
    if not half_space:
        if "thickness" not in table:
            raise SoilError(f"{where}: thickness (m) is missing")
        h = _number(table, "thickness", where)
    if xi < MIN_DAMPING:
        raise SoilError(f"{where}: damping_ratio = {xi:g} is below {MIN_DAMPING:g}: the "
                        "ground's free waves would be poles on the real wavenumber axis, "
                        "which the integrals over the ground cannot resolve (their cost grows "
                        "as 1 / damping); give the soil's damping (soils: 0.01 to 0.05)")
    try:
        return SoilLayer(h, E, nu_value, rho, xi)
    except ValueError as exc:
        raise SoilError(f"{where}: {exc}") from None


def soil_from_dict(data: Mapping, where: str = "<dict>") -> SoilProfile:
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise SoilError(f"{where}: unknown keys {unknown}; allowed: {', '.join(sorted(_TOP))}")
    if "half_space" not in data:
        raise SoilError(f"{where}: [half_space] is missing (the soil below the last layer)")
    raw = data.get("layers", [])
    if not isinstance(raw, list):
        raise SoilError(f"{where}: layers must be an array of tables [[layers]]")
    if len(raw) > MAX_LAYERS:
        raise SoilError(f"{where}: {len(raw)} layers; at most {MAX_LAYERS} (the ground's cost "
                        "grows with them: 20 layers take about 5x the time of 2); merge layers "
                        "of like stiffness")
    layers = [_layer(t, f"{where}: layers[{i}]", False) for i, t in enumerate(raw)]
    layers.append(_layer(data["half_space"], f"{where}: [half_space]", True))
    return SoilProfile(name=str(data.get("name", Path(where).stem)),
                       description=str(data.get("description", "")),
                       source=str(data.get("source", "")), layers=tuple(layers))
