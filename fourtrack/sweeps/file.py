"""Sweep files: a base scenario and the values to vary, validated before anything runs.

A sweep is a TOML file::

    [base]
    scenario = "bogie_dip.toml"        # relative to the sweep file; or the scenario's tables
                                       # inline: [base.track], [[base.vehicles]], ...
    [[axes]]                           # the Cartesian product of every axis (or zip group)
    key = "motion.speed"               # any scenario value by its dotted key
    values = [40.0, 80.0]
    [[axes]]
    key = "track.overrides.k_pad"
    values = [3.3e7, 6.6e7]
    # zip = "g1"                       # axes of one group vary together (equal lengths)

    [random]                           # a random design, instead of or besides the axes
    samples = 64
    method = "lhs"                     # "lhs" | "sobol" | "random": plain designs;
                                       # "morris": `samples` trajectories (elementary effects);
                                       # "saltelli": `samples` base points (Sobol indices)
    seed = 1
    [[random.parameters]]
    key = "track.overrides.c_pad"
    distribution = "uniform"           # range = [lo, hi] | "normal": mean, std |
    range = [2.0e3, 2.0e4]             # "lognormal": mean, std of the logarithm

    [output]
    metrics = ["peak_contact_force", "min_contact_force"]   # fourtrack.sweeps.metrics.METRICS
    keep = "metrics"                   # or "histories": each point's results.nc as well
    batch = 16                         # optional: points per task (default: from the size)

Keys: ``table.key`` and ``table.overrides.name`` for ``track``, ``motion``, ``irregularity``,
``spectrum`` and ``output``; ``vehicles[i].key`` for the vehicle ``i`` of the base scenario.
Setting ``motion.speed`` replaces a base ``speeds`` list and the other way round.

Validation is as strict as the scenario's and happens before any point runs: every key and
value is applied to the base scenario alone and the result validated (a value the scenario
refuses is refused here, naming the axis); a random design is checked at its extreme values.
A point that fails only in combination (a time window too short at one speed) is recorded
with its message when it runs, and the sweep goes on.
"""

from __future__ import annotations

import copy
import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fourtrack.runtime.inputs import InputFileError, read_toml
from fourtrack.study.scenario import Scenario, ScenarioError, scenario_from_dict
from fourtrack.sweeps import metrics as _metrics
from fourtrack.sweeps.design import DISTRIBUTIONS, METHODS, RandomDesign, RandomParameter
from fourtrack.sweeps.keys import SweepError, apply, dimension_name, flatten, parse_key

_TOP = {"base", "axes", "random", "output", "title", "description"}
_AXIS = {"key", "values", "zip"}
_RANDOM = {"samples", "method", "seed", "parameters"}
_PARAMETER = {"key", "distribution", "range", "mean", "std"}
_OUTPUT = {"metrics", "keep", "batch"}


@dataclass(frozen=True)
class Dimension:
    """One dimension of the sweep: an axis, or a zip group of axes varying together."""

    name: str
    keys: tuple[str, ...]
    values: tuple[tuple, ...]        # per key, the values along the dimension

    def __len__(self) -> int:
        return len(self.values[0])


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the base scenario's tables, its dimensions and what to keep."""

    source: str
    text: str
    base: dict
    base_dir: Path
    dimensions: tuple[Dimension, ...]
    design: RandomDesign | None
    metrics: tuple[str, ...]
    keep: str
    batch: int | None
    metric_shapes: dict = field(default_factory=dict)   # name -> (dims, shape) per point
    speeds: tuple[float, ...] = ()                       # of every point, if not varied
    _design_values: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """Points along every dimension; the random design is the last (``sample``)."""
        return tuple(len(d) for d in self.dimensions) + (
            (self.design.n_points,) if self.design else ())

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.dimensions) + (("sample",) if self.design else ())

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def digest(self) -> str:
        """SHA-256 of the sweep's text and the base scenario's tables (what a store holds)."""
        h = hashlib.sha256(self.text.encode())
        h.update(repr(sorted(flatten(self.base))).encode())
        return h.hexdigest()

    def assignments(self, index: int) -> dict[str, object]:
        """``{key: value}`` of the point with flat (C order) ``index``."""
        idx = np.unravel_index(index, self.shape) if self.shape else ()
        out: dict[str, object] = {}
        for d, i in zip(self.dimensions, idx, strict=False):
            for key, vals in zip(d.keys, d.values, strict=True):
                out[key] = vals[i]
        if self.design:
            row = self._design_values[idx[-1]]
            for p, value in zip(self.design.parameters, row, strict=True):
                out[p.key] = float(value)
        return out

    def point_tables(self, index: int) -> dict:
        """The scenario tables of one point: the base with the point's values set."""
        return apply(self.base, self.assignments(index), self.source)

    def point_scenario(self, index: int) -> Scenario:
        """The validated scenario of one point (raises :class:`ScenarioError`)."""
        return scenario_from_dict(self.point_tables(index), source=f"{self.source} point "
                                  f"{index}", base=self.base_dir)


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file (see the module docstring)."""
    path = Path(path)
    try:
        data, text = read_toml(path, "sweep file")
    except InputFileError as exc:
        raise SweepError(str(exc)) from None
    return sweep_from_dict(data, source=str(path), base_dir=path.parent, text=text)


def _table(data: Mapping, key: str, allowed: set[str], where: str) -> Mapping:
    t = data.get(key, {})
    if not isinstance(t, Mapping):
        raise SweepError(f"{where}: [{key}] must be a table, got {t!r}")
    unknown = sorted(set(t) - allowed)
    if unknown:
        raise SweepError(f"{where}: [{key}] has unknown keys {unknown}; allowed: "
                         f"{', '.join(sorted(allowed))}")
    return t


def _number(value: object, where: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SweepError(f"{where} = {value!r} must be a finite number")
    if positive and not value > 0:
        raise SweepError(f"{where} = {value!r} must be > 0")
    return float(value)


def sweep_from_dict(data: Mapping, source: str = "<dict>", base_dir: Path | None = None,
                    text: str = "") -> Sweep:
    """Validate a parsed sweep file; the base scenario and every value are checked here."""
    base_dir = base_dir or Path.cwd()
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise SweepError(f"{source}: unknown tables {unknown}; allowed: {', '.join(sorted(_TOP))}")
    if not text:
        text = repr(sorted(flatten(dict(data))))
    base, scenario_dir = _base(data, source, base_dir)
    try:
        base_scenario = scenario_from_dict(base, source=f"{source} [base]", base=scenario_dir)
    except ScenarioError as exc:
        raise SweepError(f"{source}: the base scenario is invalid: {exc}") from None

    dims = _dimensions(data, source)
    design = _design(data, source)
    o = _table(data, "output", _OUTPUT, source)
    names = o.get("metrics", list(_metrics.DEFAULT))
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise SweepError(f"{source}: [output] metrics = {names!r} must be a non-empty list of "
                         f"names; allowed: {', '.join(_metrics.METRICS)}")
    bad = [n for n in names if n not in _metrics.METRICS]
    if bad or len(set(names)) != len(names):
        raise SweepError(f"{source}: [output] metrics: {bad or names!r} "
                         f"{'unknown' if bad else 'repeated'}; allowed: "
                         f"{', '.join(_metrics.METRICS)}")
    keep = o.get("keep", "metrics")
    if keep not in ("metrics", "histories"):
        raise SweepError(f"{source}: [output] keep = {keep!r}: allowed \"metrics\" or "
                         "\"histories\"")
    batch = o.get("batch")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int)
                              or batch < 1):
        raise SweepError(f"{source}: [output] batch = {batch!r} must be an integer >= 1")
    if not dims and design is None:
        raise SweepError(f"{source}: nothing to vary: give [[axes]] or a [random] design")
    keys = [k for d in dims for k in d.keys] + [p.key for p in (design.parameters if design
                                                                  else ())]
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        raise SweepError(f"{source}: the keys {repeated} are varied twice")

    total = math.prod(len(d.values[0]) for d in dims) * (design.n_points if design else 1)
    if total > MAX_POINTS:
        raise SweepError(f"{source}: the axes times the random design make {total:.3g} points; "
                         f"a sweep takes at most {MAX_POINTS:.0e}")
    if design:
        from fourtrack.runtime import resources

        d = len(design.parameters)
        resources.check(f"{source}: the random design", resources.BASELINE
                        + 8.0 * design.n_points * (3 * d + 2),
                        {"design points": f"{design.n_points} ({design.method}, {d} "
                                          "parameters)"},
                        "Use fewer samples.")
    values = design.values() if design else None
    sweep = Sweep(source=source, text=text, base=base, base_dir=scenario_dir,
                  dimensions=dims, design=design, metrics=tuple(names), keep=keep, batch=batch,
                  _design_values=values)
    # every value alone on the base scenario: the scenario's own validation, before any run
    checks: list[tuple[str, dict]] = []
    for d in dims:
        for key, vals in zip(d.keys, d.values, strict=True):
            # distinct by their text: values may be lists (unhashable)
            checks += [(f"axis {key} = {v!r}", {key: v})
                       for v in {repr(v): v for v in vals}.values()]
    if design:
        for i, p in enumerate(design.parameters):
            for v in (values[:, i].min(), values[:, i].max()):
                checks.append((f"random parameter {p.key} = {v:.6g} (extreme of the design)",
                               {p.key: float(v)}))
    for what, assignment in checks:
        tables = apply(base, assignment, source)
        try:
            scenario_from_dict(tables, source=f"{source}: {what}", base=scenario_dir)
        except ScenarioError as exc:
            raise SweepError(str(exc)) from None
    try:
        first = sweep.point_scenario(0)
    except ScenarioError:   # recorded when the point runs; the base gives the shapes
        first = base_scenario
    try:
        shapes = _metrics.shapes(first, names, f"{source}: [output] metrics")
    except ValueError as exc:
        raise SweepError(str(exc)) from None
    return Sweep(**{**sweep.__dict__, "metric_shapes": shapes, "speeds": first.speeds})


def _base(data: Mapping, source: str, base_dir: Path) -> tuple[dict, Path]:
    b = data.get("base")
    if not isinstance(b, Mapping) or not b:
        raise SweepError(f"{source}: [base] is missing: scenario = \"file.toml\" or the "
                         "scenario's tables inline ([base.track], [[base.vehicles]], ...)")
    if "scenario" in b:
        if set(b) != {"scenario"}:
            raise SweepError(f"{source}: [base] gives scenario = {b['scenario']!r} and inline "
                             f"tables {sorted(set(b) - {'scenario'})}: give one of them")
        if not isinstance(b["scenario"], str):
            raise SweepError(f"{source}: [base] scenario = {b['scenario']!r} must be a path")
        path = base_dir / b["scenario"]
        try:
            return read_toml(path, "scenario")[0], path.parent
        except InputFileError as exc:
            raise SweepError(f"{source}: [base] scenario = {b['scenario']!r}: {exc}") from None
    return copy.deepcopy(dict(b)), base_dir


MAX_AXIS_VALUES = 10_000      # values of one axis (each is validated on the base scenario)
MAX_POINTS = 1_000_000        # points of a sweep, grid or random design


def _values(raw: object, where: str) -> tuple:
    if not isinstance(raw, list) or not raw:
        raise SweepError(f"{where}: values = {raw!r} must be a non-empty list")
    if len(raw) > MAX_AXIS_VALUES:
        raise SweepError(f"{where}: {len(raw)} values; an axis takes at most "
                         f"{MAX_AXIS_VALUES} (a [random] design samples a large space)")
    kinds = {type(v) for v in raw}
    if not (kinds <= {int, float} or len(kinds) == 1):
        raise SweepError(f"{where}: values = {raw!r} mix types; give numbers, or strings, "
                         "or lists of one kind")
    if len({repr(v) for v in raw}) != len(raw):
        raise SweepError(f"{where}: values = {raw!r}: a value is repeated")
    return tuple(float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                 for v in raw)


def _dimensions(data: Mapping, source: str) -> tuple[Dimension, ...]:
    axes = data.get("axes", [])
    if not isinstance(axes, list):
        raise SweepError(f"{source}: axes must be an array of tables [[axes]]")
    groups: dict[str, list[tuple[str, tuple]]] = {}
    order: list[str] = []
    for j, a in enumerate(axes):
        where = f"{source}: axes[{j}]"
        if not isinstance(a, Mapping):
            raise SweepError(f"{where} must be a table with key and values")
        unknown = sorted(set(a) - _AXIS)
        if unknown or "key" not in a or "values" not in a:
            raise SweepError(f"{where}: give key and values (and optionally zip); "
                             f"unknown: {unknown}")
        parse_key(a["key"], where)
        if a["key"] == "motion.speeds":
            raise SweepError(f"{where}: key = \"motion.speeds\" cannot be an axis (each "
                             "point's results have one speed dimension): vary motion.speed, "
                             "or give motion.speeds in [base] for every point")
        vals = _values(a["values"], f"{where} {a['key']}")
        group = a.get("zip", a["key"])
        if not isinstance(group, str) or not group:
            raise SweepError(f"{where}: zip = {group!r} must be a group name")
        if group not in groups:
            order.append(group)
        groups.setdefault(group, []).append((a["key"], vals))
    dims = []
    for g in order:
        members = groups[g]
        lengths = {len(v) for _, v in members}
        if len(lengths) != 1:
            raise SweepError(f"{source}: the axes of zip group {g!r} have different lengths "
                             f"{[len(v) for _, v in members]}: axes that vary together need "
                             "equal lengths")
        name = dimension_name(g)
        dims.append(Dimension(name, tuple(k for k, _ in members), tuple(v for _, v in members)))
    n_points = int(np.prod([len(d.values[0]) for d in dims], dtype=float)) if dims else 1
    if n_points > MAX_POINTS:
        raise SweepError(f"{source}: the axes span {n_points:.3g} points; a sweep takes at most "
                         f"{MAX_POINTS:.0e}: use fewer values, zip axes that vary together, or "
                         "a [random] design")
    names = [d.name for d in dims]
    if len(set(names)) != len(names) or "sample" in names:
        raise SweepError(f"{source}: the dimensions {names} must have distinct names (not "
                         "'sample')")
    return tuple(dims)


def _design(data: Mapping, source: str) -> RandomDesign | None:
    if "random" not in data:
        return None
    r = _table(data, "random", _RANDOM, source)
    where = f"{source}: [random]"
    samples = r.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) or not (
            2 <= samples <= MAX_POINTS):
        raise SweepError(f"{where} samples = {samples!r} must be an integer, 2 to "
                         f"{MAX_POINTS:.0e}")
    method = r.get("method", "lhs")
    if method not in METHODS:
        raise SweepError(f"{where} method = {method!r} is not allowed; allowed: "
                         f"{', '.join(METHODS)}")
    seed = r.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise SweepError(f"{where} seed = {seed!r} must be an integer >= 0")
    raw = r.get("parameters")
    if not isinstance(raw, list) or not raw:
        raise SweepError(f"{where}: give at least one [[random.parameters]] table")
    params = []
    for j, p in enumerate(raw):
        w = f"{where} parameters[{j}]"
        if not isinstance(p, Mapping):
            raise SweepError(f"{w} must be a table")
        unknown = sorted(set(p) - _PARAMETER)
        if unknown:
            raise SweepError(f"{w}: unknown keys {unknown}; allowed: "
                             f"{', '.join(sorted(_PARAMETER))}")
        parse_key(p.get("key"), w)
        dist = p.get("distribution", "uniform")
        if dist not in DISTRIBUTIONS:
            raise SweepError(f"{w} distribution = {dist!r}; allowed: {', '.join(DISTRIBUTIONS)}")
        if dist == "uniform":
            rng = p.get("range")
            if (not isinstance(rng, list) or len(rng) != 2 or "mean" in p or "std" in p):
                raise SweepError(f"{w} ({p.get('key')}): a uniform distribution needs range = "
                                 "[lo, hi] (and no mean or std)")
            lo, hi = (_number(x, f"{w} range") for x in rng)
            if not lo < hi:
                raise SweepError(f"{w} range = {rng!r} needs lo < hi")
            params.append(RandomParameter(p["key"], dist, lo, hi))
        else:
            if "range" in p or "mean" not in p or "std" not in p:
                raise SweepError(f"{w} ({p.get('key')}): a {dist} distribution needs mean and "
                                 "std (of the logarithm, for lognormal), and no range")
            params.append(RandomParameter(p["key"], dist, _number(p["mean"], f"{w} mean"),
                                          _number(p["std"], f"{w} std", positive=True)))
        if method == "morris" and dist != "uniform":
            raise SweepError(f"{w} ({p['key']}): the Morris design moves on a grid between "
                             "the bounds of a range; give uniform distributions")
    return RandomDesign(samples, method, seed, tuple(params))
