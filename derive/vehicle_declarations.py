"""Vehicle declarations: rigid bodies, springs, dampers and wheels (topology, no numbers).

A vehicle is a graph.  Bodies carry DOFs (``heave``, or ``heave`` and ``pitch``) and named
attachment points at longitudinal offsets from their centre; wheels are heave-only bodies in
contact with the rail; elements (springs and dampers, Kelvin–Voigt in parallel, or a series
chain of them) join two points, or a point and the ground of the vehicle's frame::

    name = "bogie_5dof"
    [[bodies]]
    name = "car"
    [[bodies]]
    name = "bogie"
    dofs = ["heave", "pitch"]
    inertia = "I_theta"                                # default I_<name>
    points = [{ name = "front", offset = "a" }, { name = "rear", offset = "-a" }]
    [[wheels]]
    name = "wheel_1"
    position = "0"                                     # l_i (m) behind the leading wheel
    mass = "m_w"                                       # default m_<name>
    [[elements]]
    name = "primary_1"
    between = ["bogie.front", "wheel_1"]               # "body", "body.point" or "ground"
    stiffness = "k1"                                   # parameter names
    damping = "c1"

Sign convention (stated once, used everywhere): ``x`` points forward (direction of travel),
displacements are positive downward, and a point at offset ``a`` (positive forward) moves
``heave + a * pitch``: positive pitch lowers the front.

Offsets and wheel positions are expressions in parameters (``"a"``, ``"-a"``, ``"2*a"``);
masses, inertias, stiffnesses and damping coefficients are parameter names.  Pure Python.
"""

from __future__ import annotations

import ast
import builtins
import keyword
from dataclasses import asdict, dataclass, field
from typing import Any

from .declarations import (
    DeclarationError,
    build_checked,
    check_keys,
    check_name,
    topology_digest,
)

DOF_KINDS = ("heave", "pitch")


def check_expression(text: Any, where: str) -> str:
    """An offset/position expression: numbers, parameter names, + - * / and parentheses."""
    if isinstance(text, int | float) and not isinstance(text, bool):
        return repr(float(text)) if isinstance(text, float) else str(text)
    if not isinstance(text, str):
        raise DeclarationError(f"{where}: {text!r} is not an expression (give a string like 'a')")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise DeclarationError(f"{where}: {text!r} is not a valid expression") from None
    allowed = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Name, ast.Constant, ast.Load,
               ast.Add, ast.Sub, ast.Mult, ast.Div, ast.USub, ast.UAdd)
    for node in ast.walk(tree):
        if not isinstance(node, allowed) or (
            isinstance(node, ast.Constant) and not isinstance(node.value, int | float)
        ):
            raise DeclarationError(
                f"{where}: {text!r} may use only numbers, parameter names, + - * / and ()"
            )
        if isinstance(node, ast.Name):
            check_name(node.id.lower(), f"{where}: parameter")
    return text


def expression_names(text: str) -> list[str]:
    return sorted({n.id for n in ast.walk(ast.parse(text, mode="eval")) if isinstance(n, ast.Name)})


#: Names the generated code uses itself (arguments, locals, the numpy module), besides
#: Python's keywords and built-ins: a parameter may not take them.
RESERVED = {"ground", "np", "Omega", "params", "g", "out", "x", "t"}


def check_parameter(name: Any, where: str) -> str:
    if not isinstance(name, str) or not name.isidentifier() or name == "ground":
        raise DeclarationError(f"{where}: parameter name {name!r} is not an identifier")
    if keyword.iskeyword(name) or keyword.issoftkeyword(name) or name in RESERVED \
            or name in dir(builtins) or name.startswith("_"):
        raise DeclarationError(
            f"{where}: parameter name {name!r} is reserved (a Python keyword or built-in, or "
            f"a name of the generated code: {', '.join(sorted(RESERVED))}); choose another")
    return name


@dataclass(frozen=True)
class Point:
    """An attachment point at ``offset`` (m, expression; positive forward) from the centre."""

    name: str
    offset: str

    def __post_init__(self) -> None:
        check_name(self.name, "point")
        object.__setattr__(self, "offset", check_expression(self.offset, f"point {self.name!r}"))


@dataclass(frozen=True)
class Body:
    """A rigid body with heave (and optionally pitch), mass ``mass`` and inertia ``inertia``."""

    name: str
    dofs: tuple[str, ...] = ("heave",)
    points: tuple[Point, ...] = ()
    mass: str = ""
    inertia: str = ""

    def __post_init__(self) -> None:
        check_name(self.name, "body")
        object.__setattr__(self, "dofs", tuple(self.dofs))
        object.__setattr__(self, "points", tuple(self.points))
        if self.dofs not in (("heave",), ("heave", "pitch")):
            raise DeclarationError(
                f"body {self.name!r}: dofs {list(self.dofs)} not allowed; use [\"heave\"] or "
                "[\"heave\", \"pitch\"]"
            )
        object.__setattr__(self, "mass", check_parameter(self.mass or f"m_{self.name}",
                                                         f"body {self.name!r}: mass"))
        if self.has_pitch:
            object.__setattr__(self, "inertia", check_parameter(
                self.inertia or f"I_{self.name}", f"body {self.name!r}: inertia"))
        elif self.inertia:
            raise DeclarationError(f"body {self.name!r}: 'inertia' needs a pitch DOF")
        names = [p.name for p in self.points]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise DeclarationError(f"body {self.name!r}: duplicate point names {dupes}")

    @property
    def has_pitch(self) -> bool:
        return "pitch" in self.dofs


@dataclass(frozen=True)
class Wheel:
    """A wheel(set): heave-only body in contact with the rail at ``l_i = position`` (m).

    With ``contact_spring`` a linear (linearised Hertz) spring ``k_H_<name>`` (N/m) joins the
    wheel to its contact point on the rail.
    """

    name: str
    position: str
    mass: str = ""
    contact_spring: bool = False

    def __post_init__(self) -> None:
        check_name(self.name, "wheel")
        object.__setattr__(self, "position",
                           check_expression(self.position, f"wheel {self.name!r}: position"))
        object.__setattr__(self, "mass", check_parameter(self.mass or f"m_{self.name}",
                                                         f"wheel {self.name!r}: mass"))
        if not isinstance(self.contact_spring, bool):
            raise DeclarationError(f"wheel {self.name!r}: contact_spring must be true or false")

    @property
    def contact_parameter(self) -> str:
        return f"k_H_{self.name}"


@dataclass(frozen=True)
class Link:
    """One Kelvin–Voigt link: a spring and/or a damper in parallel (parameter names)."""

    stiffness: str = ""
    damping: str = ""

    def check(self, where: str) -> None:
        if not (self.stiffness or self.damping):
            raise DeclarationError(f"{where}: give a stiffness, a damping or both")
        for p in (self.stiffness, self.damping):
            if p:
                check_parameter(p, where)


@dataclass(frozen=True)
class Element:
    """Spring/damper between two points; ``series`` chains Kelvin–Voigt links in series."""

    name: str
    between: tuple[str, str]
    stiffness: str = ""
    damping: str = ""
    series: tuple[Link, ...] = ()

    def __post_init__(self) -> None:
        check_name(self.name, "element")
        where = f"element {self.name!r}"
        between = tuple(self.between)
        if len(between) != 2 or not all(isinstance(b, str) for b in between):
            raise DeclarationError(f"{where}: 'between' must list two points, got {self.between!r}")
        object.__setattr__(self, "between", between)
        if between[0] == between[1]:
            raise DeclarationError(f"{where}: joins point {between[0]!r} to itself")
        series = tuple(Link(**s) if isinstance(s, dict) else s for s in self.series)
        object.__setattr__(self, "series", series)
        if series:
            if self.stiffness or self.damping:
                raise DeclarationError(f"{where}: give either stiffness/damping or series, not both")
            if len(series) < 2:
                raise DeclarationError(f"{where}: a series chain needs at least two links")
        for link in self.links:
            link.check(where)

    @property
    def links(self) -> tuple[Link, ...]:
        return self.series or (Link(self.stiffness, self.damping),)


@dataclass(frozen=True)
class VehicleDeclaration:
    """A vehicle graph; validated on construction (see the module docstring)."""

    name: str
    bodies: tuple[Body, ...]
    wheels: tuple[Wheel, ...]
    elements: tuple[Element, ...]
    description: str = ""
    _points: dict = field(default=None, repr=False, compare=False)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        check_name(self.name, "vehicle")
        for attr in ("bodies", "wheels", "elements"):
            object.__setattr__(self, attr, tuple(getattr(self, attr)))
        where = f"vehicle {self.name!r}"
        if not self.wheels:
            raise DeclarationError(f"{where}: no wheel; a vehicle needs at least one [[wheels]]")
        names = [b.name for b in self.bodies] + [w.name for w in self.wheels]
        dupes = sorted({n for n in names if names.count(n) > 1} | {"ground"} & set(names))
        if dupes:
            raise DeclarationError(f"{where}: duplicate or reserved body/wheel names {dupes}")
        enames = [e.name for e in self.elements]
        dupes = sorted({n for n in enames if enames.count(n) > 1})
        if dupes:
            raise DeclarationError(f"{where}: duplicate element names {dupes}")
        offsets = {}
        for b in self.bodies:
            offsets[b.name] = "0"
            for p in b.points:
                offsets[f"{b.name}.{p.name}"] = p.offset
        for w in self.wheels:
            offsets[w.name] = "0"
        object.__setattr__(self, "_points", offsets)
        for e in self.elements:
            for ref in e.between:
                if ref != "ground" and ref not in offsets:
                    raise DeclarationError(
                        f"{where}: element {e.name!r} refers to unknown point {ref!r}; known: "
                        f"{', '.join(['ground', *offsets])}"
                    )
            owners = [self.owner(r) for r in e.between]
            if owners[0] == owners[1] and owners[0] != "ground":
                raise DeclarationError(
                    f"{where}: element {e.name!r} joins body {owners[0]!r} to itself")
        for b in self.bodies:
            if b.has_pitch:
                continue
            for e in self.elements:
                for ref in e.between:
                    if self.owner(ref) == b.name and self.offset(ref) not in ("0", "0.0"):
                        raise DeclarationError(
                            f"{where}: body {b.name!r} has an off-centre attachment {ref!r} "
                            f"(element {e.name!r}) but no pitch DOF; add \"pitch\" to its dofs"
                        )
        self._check_connected(where)
        roles: dict[str, str] = {}
        for pname, role in self.parameter_roles():
            if roles.setdefault(pname, role) != role:
                raise DeclarationError(
                    f"{where}: parameter {pname!r} is used both as {roles[pname]} and as {role}")

    def owner(self, ref: str) -> str:
        return ref.split(".")[0]

    def offset(self, ref: str) -> str:
        return "0" if ref == "ground" else self._points[ref]

    def _check_connected(self, where: str) -> None:
        """Every body must reach a wheel through elements (else it floats on its springs)."""
        adj: dict[str, set[str]] = {b.name: set() for b in self.bodies}
        adj.update({w.name: set() for w in self.wheels})
        for e in self.elements:
            a, b = (self.owner(r) for r in e.between)
            if "ground" not in (a, b):
                adj[a].add(b)
                adj[b].add(a)
        reached = {w.name for w in self.wheels}
        todo = list(reached)
        while todo:
            for nxt in adj[todo.pop()] - reached:
                reached.add(nxt)
                todo.append(nxt)
        floating = [b.name for b in self.bodies if b.name not in reached]
        if floating:
            raise DeclarationError(
                f"{where}: bodies {floating} are not connected to any wheel through springs or "
                "dampers; connect them (a floating body has no static equilibrium on the rail)"
            )

    def parameter_roles(self) -> list[tuple[str, str]]:
        """(parameter, role) for every parameter use, in declaration order."""
        out = []
        for b in self.bodies:
            out.append((b.mass, "mass"))
            if b.has_pitch:
                out.append((b.inertia, "inertia"))
        for w in self.wheels:
            out.append((w.mass, "mass"))
        for w in self.wheels:
            if w.contact_spring:
                out.append((w.contact_parameter, "stiffness"))
        for e in self.elements:
            for link in e.links:
                if link.stiffness:
                    out.append((link.stiffness, "stiffness"))
                if link.damping:
                    out.append((link.damping, "damping"))
        geometry = [p.offset for b in self.bodies for p in b.points]
        geometry += [w.position for w in self.wheels]
        for text in geometry:
            out += [(n, "length") for n in expression_names(str(text))]
        return out

    @property
    def parameters(self) -> tuple[str, ...]:
        seen: dict[str, None] = {}
        for name, _ in self.parameter_roles():
            seen.setdefault(name, None)
        return tuple(seen)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("_points")
        return d

    def digest(self) -> str:
        """A stable hash of the topology (16 hex digits), written into generated modules."""
        return topology_digest(self.to_dict())


def vehicle_from_dict(data: dict[str, Any], source: str = "<dict>") -> VehicleDeclaration:
    """Build a :class:`VehicleDeclaration` from parsed TOML, rejecting unknown keys."""
    check_keys(data, {"name", "description", "bodies", "wheels", "elements"}, source,
                {"name", "wheels"})
    bodies = []
    for i, item in enumerate(data.get("bodies", [])):
        check_keys(item, {"name", "dofs", "points", "mass", "inertia"},
                    f"{source}: bodies[{i}]", {"name"})
        points = []
        for j, p in enumerate(item.get("points", [])):
            check_keys(p, {"name", "offset"}, f"{source}: bodies[{i}].points[{j}]",
                        {"name", "offset"})
            points.append(build_checked(Point, p, source))
        bodies.append(build_checked(Body, {**item, "points": tuple(points)}, source))
    wheels = []
    for i, item in enumerate(data["wheels"]):
        check_keys(item, {"name", "position", "mass", "contact_spring"},
                    f"{source}: wheels[{i}]", {"name", "position"})
        wheels.append(build_checked(Wheel, item, source))
    elements = []
    for i, item in enumerate(data.get("elements", [])):
        check_keys(item, {"name", "between", "stiffness", "damping", "series"},
                    f"{source}: elements[{i}]", {"name", "between"})
        for j, link in enumerate(item.get("series", [])):
            check_keys(link, {"stiffness", "damping"}, f"{source}: elements[{i}].series[{j}]",
                        set())
        elements.append(build_checked(Element, item, source))
    return build_checked(VehicleDeclaration, dict(
        name=data["name"], bodies=tuple(bodies), wheels=tuple(wheels), elements=tuple(elements),
        description=data.get("description", ""),
    ), source)
