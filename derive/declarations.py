"""Track declarations: the topology of a layered track, with no numbers.

A track is an ordered stack of continuous layers, top (loaded, the rail) first.  Under every
layer lies a support: a Kelvin–Voigt layer (stiffness ``k`` and viscous damping ``c`` per unit
length, half track) joining it to the next layer, or, under the last layer, to the rigid
ground.  The last support may instead be a foundation impedance supplied at run time as a
function of ``(k, omega)`` (the entry point for a layered half-space).

Frozen dataclasses are the source of truth; TOML files are their serialisation::

    name = "slab_track"
    description = "rail on pads on a concrete slab on a Winkler subgrade"
    layers = [
      { name = "rail", kind = "timoshenko" },
      { name = "slab", kind = "timoshenko" },
    ]
    supports = [
      { name = "pad" },
      { name = "subgrade" },           # kind = "impedance" for a run-time foundation
    ]

This module is pure Python (no sympy), so that the CLI can read and check a declaration
before deciding to derive it; the runtime never imports ``derive/``.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

LAYER_KINDS = ("timoshenko", "euler_bernoulli", "mass")
#: Deepest stack accepted: its polynomial in ``k`` has degree up to ``4 * MAX_LAYERS``.
MAX_LAYERS = 64
SUPPORT_KINDS = ("kelvin_voigt", "impedance")
_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyz0123456789_")


class DeclarationError(ValueError):
    """A declaration (track or vehicle topology) is malformed; the message names the item."""


def check_name(name: Any, what: str) -> str:
    """Return ``name`` if it is a lowercase identifier usable in parameter names."""
    if not isinstance(name, str) or not name or name[0].isdigit() or set(name) - _NAME_CHARS:
        raise DeclarationError(
            f"{what}: name {name!r} is not allowed; use lowercase letters, digits and '_', "
            "not starting with a digit"
        )
    return name


@dataclass(frozen=True)
class Layer:
    """A continuous layer of the track (per unit length, half track).

    Parameters
    ----------
    name : str
        Lowercase identifier; parameter names are suffixed with it (``EI_rail``).
    kind : {"timoshenko", "euler_bernoulli", "mass"}
        ``timoshenko``: parameters ``EI`` (N m^2), ``GA`` (shear stiffness ``G A_Q``, N),
        ``rhoA`` (kg/m), ``rhoI`` (kg m).  ``euler_bernoulli``: ``EI``, ``rhoA``.
        ``mass``: ``rhoA`` only (e.g. smeared sleepers).
    shear, rotary_inertia, shear_rotation : bool
        Timoshenko only: keep the ``kappa_Q``, ``kappa_R`` and ``kappa_QR`` terms of the
        paper's eq. 9.  With all three off a Timoshenko layer is an Euler–Bernoulli beam.
    """

    name: str
    kind: str
    shear: bool = True
    rotary_inertia: bool = True
    shear_rotation: bool = True

    def __post_init__(self) -> None:
        check_name(self.name, "layer")
        if self.kind not in LAYER_KINDS:
            raise DeclarationError(
                f"layer {self.name!r}: unknown kind {self.kind!r}; allowed: {', '.join(LAYER_KINDS)}"
            )
        switches = (self.shear, self.rotary_inertia, self.shear_rotation)
        if not all(isinstance(s, bool) for s in switches):
            raise DeclarationError(
                f"layer {self.name!r}: shear, rotary_inertia and shear_rotation must be true/false"
            )
        if self.kind != "timoshenko" and not all(switches):
            raise DeclarationError(
                f"layer {self.name!r}: shear/rotary_inertia/shear_rotation switches apply to "
                f"kind 'timoshenko' only, not {self.kind!r}"
            )

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of this layer's parameters, in declaration order."""
        base = {
            "timoshenko": ("EI", "GA", "rhoA", "rhoI"),
            "euler_bernoulli": ("EI", "rhoA"),
            "mass": ("rhoA",),
        }[self.kind]
        if self.kind == "timoshenko":
            # GA appears only through kappa_Q and kappa_QR; rhoI through kappa_R and kappa_QR.
            if not (self.shear or self.shear_rotation):
                base = tuple(b for b in base if b != "GA")
            if not (self.rotary_inertia or self.shear_rotation):
                base = tuple(b for b in base if b != "rhoI")
        return tuple(f"{b}_{self.name}" for b in base)


@dataclass(frozen=True)
class Support:
    """A Kelvin–Voigt layer under a continuous layer, or the run-time foundation impedance.

    Parameters
    ----------
    name : str
        Lowercase identifier; parameters are ``k_<name>`` (N/m^2) and ``c_<name>`` (N s/m^2).
    kind : {"kelvin_voigt", "impedance"}
        ``impedance`` is allowed for the last support only: its dynamic stiffness per unit
        length (N/m^2, complex) is a function of ``(k, omega)`` given at run time.
    """

    name: str
    kind: str = "kelvin_voigt"

    def __post_init__(self) -> None:
        check_name(self.name, "support")
        if self.kind not in SUPPORT_KINDS:
            raise DeclarationError(
                f"support {self.name!r}: unknown kind {self.kind!r}; "
                f"allowed: {', '.join(SUPPORT_KINDS)}"
            )

    @property
    def parameters(self) -> tuple[str, ...]:
        return (f"k_{self.name}", f"c_{self.name}") if self.kind == "kelvin_voigt" else ()


@dataclass(frozen=True)
class TrackDeclaration:
    """An ordered stack of layers (top first) with one support under each layer."""

    name: str
    layers: tuple[Layer, ...]
    supports: tuple[Support, ...]
    description: str = ""

    def __post_init__(self) -> None:
        check_name(self.name, "track")
        object.__setattr__(self, "layers", tuple(self.layers))
        object.__setattr__(self, "supports", tuple(self.supports))
        if not self.layers:
            raise DeclarationError(f"track {self.name!r}: the layer stack is empty; give >= 1 layer")
        if len(self.layers) > MAX_LAYERS:
            raise DeclarationError(
                f"track {self.name!r}: {len(self.layers)} layers; at most {MAX_LAYERS} are allowed "
                f"(the moving-frame polynomial would have degree up to {4 * len(self.layers)}, "
                "beyond what the root finder resolves); merge thin layers of one material"
            )
        if len(self.supports) != len(self.layers):
            raise DeclarationError(
                f"track {self.name!r}: {len(self.layers)} layers need {len(self.layers)} supports "
                f"(one under each layer, the last on the ground), got {len(self.supports)}"
            )
        names = [x.name for x in (*self.layers, *self.supports)]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise DeclarationError(
                f"track {self.name!r}: duplicate layer/support names {dupes}; names must be unique"
            )
        for s in self.supports[:-1]:
            if s.kind != "kelvin_voigt":
                raise DeclarationError(
                    f"track {self.name!r}: support {s.name!r} has kind {s.kind!r}; only the last "
                    "support (the foundation) may be an 'impedance'"
                )
        if self.layers[0].kind == "mass":
            raise DeclarationError(
                f"track {self.name!r}: the top layer {self.layers[0].name!r} carries the moving "
                "loads and must be a beam ('timoshenko' or 'euler_bernoulli'), not 'mass'"
            )

    @property
    def foundation(self) -> Support:
        return self.supports[-1]

    @property
    def parameters(self) -> tuple[str, ...]:
        """All parameter names, layer by layer, top first."""
        out: list[str] = []
        for layer, support in zip(self.layers, self.supports, strict=True):
            out += [*layer.parameters, *support.parameters]
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def digest(self) -> str:
        """A stable hash of the topology (16 hex digits), written into generated modules."""
        return topology_digest(self.to_dict())


def topology_digest(data: dict[str, Any]) -> str:
    """16 hex digits of the SHA-256 of a declaration's canonical JSON (keys sorted, no
    spaces): the same topology gives the same digest, whatever the TOML's layout."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def check_keys(table: dict[str, Any], allowed: set[str], where: str, required: set[str]) -> None:
    if not isinstance(table, dict):
        raise DeclarationError(f"{where}: expected a table, got {type(table).__name__}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise DeclarationError(
            f"{where}: unknown keys {unknown}; allowed: {', '.join(sorted(allowed))}"
        )
    missing = sorted(required - set(table))
    if missing:
        raise DeclarationError(f"{where}: missing keys {missing}")


def _field_names(cls: type) -> set[str]:
    return {f.name for f in fields(cls)}


def track_from_dict(data: dict[str, Any], source: str = "<dict>") -> TrackDeclaration:
    """Build a :class:`TrackDeclaration` from parsed TOML, rejecting unknown keys."""
    check_keys(data, {"name", "description", "layers", "supports"}, source,
                {"name", "layers", "supports"})
    layers = []
    for i, item in enumerate(data["layers"]):
        check_keys(item, _field_names(Layer), f"{source}: layers[{i}]", {"name", "kind"})
        layers.append(build_checked(Layer, item, source))
    supports = []
    for i, item in enumerate(data["supports"]):
        check_keys(item, _field_names(Support), f"{source}: supports[{i}]", {"name"})
        supports.append(build_checked(Support, item, source))
    return build_checked(TrackDeclaration, dict(
        name=data["name"], layers=tuple(layers), supports=tuple(supports),
        description=data.get("description", ""),
    ), source)


def build_checked(cls: type, kwargs: dict[str, Any], source: str) -> Any:
    """Construct ``cls(**kwargs)``, prefixing validation errors with the file name."""
    try:
        return cls(**kwargs)
    except DeclarationError as exc:
        raise DeclarationError(f"{source}: {exc}") from None


def load_toml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise DeclarationError(f"{path}: no such file") from None
    except UnicodeDecodeError as exc:
        raise DeclarationError(f"{path}: not a UTF-8 text file (byte {exc.start}); a "
                               "declaration is TOML text") from None
    except tomllib.TOMLDecodeError as exc:
        raise DeclarationError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise DeclarationError(f"{path}: cannot read the declaration: {exc.strerror}") from None


def load_track(path: str | Path) -> TrackDeclaration:
    """Read a track declaration from a TOML file."""
    return track_from_dict(load_toml(path), str(path))

