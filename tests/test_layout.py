"""The house rules, checked from the source: which folder may import which, which subpackage
may use which (one way), no import circle, and the sizes of modules and folders.

The flow is one way: ``derive/`` writes ``generated/``; ``runtime/`` reads ``generated/`` and
needs numpy and scipy only; ``fourtrack/`` (API, command line, studies, sweeps) may use all.
Inside, every subpackage is one part of the physics (``runtime/``) or of the user's work
(``fourtrack/``), and :data:`LAYERS` says which others each may use; the docs' "How it is
built" page prints the same table.  Every rule has a negative control below it.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STDLIB = set(sys.stdlib_module_names) | {"__future__"}
FOLDERS = {"fourtrack": "fourtrack", "runtime": "fourtrack.runtime",
           "derive": "fourtrack.derive", "generated": "fourtrack.generated"}

#: Per folder: the third-party packages and the fourtrack subpackages it may import.
ALLOWED = {
    "generated": ({"numpy"}, set()),
    "runtime": ({"numpy", "scipy"}, {"fourtrack.runtime", "fourtrack.generated"}),
    "derive": ({"sympy", "jinja2"}, {"fourtrack.derive", "fourtrack.generated"}),
}

#: Per subpackage (``runtime`` and ``fourtrack`` stand for the modules directly in them): the
#: subpackages it may import.  Read down the table: a part uses only what stands above it.
LAYERS = {
    "fourtrack.runtime": set(),                       # checks, resources: shared by all
    "fourtrack.runtime.catalog": {"fourtrack.runtime", "fourtrack.generated"},
    "fourtrack.runtime.track": {"fourtrack.runtime", "fourtrack.runtime.catalog"},
    "fourtrack.runtime.vehicle": {"fourtrack.runtime", "fourtrack.runtime.catalog"},
    "fourtrack.runtime.excitation": {"fourtrack.runtime"},
    "fourtrack.runtime.passage": {"fourtrack.runtime", "fourtrack.runtime.catalog",
                                  "fourtrack.runtime.track", "fourtrack.runtime.vehicle",
                                  "fourtrack.runtime.excitation"},
    "fourtrack.runtime.ground": {"fourtrack.runtime", "fourtrack.runtime.catalog",
                                 "fourtrack.runtime.track", "fourtrack.runtime.vehicle",
                                 "fourtrack.runtime.excitation", "fourtrack.runtime.passage"},
    "fourtrack.runtime.inverse": {"fourtrack.runtime", "fourtrack.runtime.catalog",
                                  "fourtrack.runtime.track"},
    # the rail on discrete supports: its own Green's functions, beside the continuous track,
    # and the vehicles that roll over it
    # (its stationary random response reads the spectra and the continuous track's result)
    "fourtrack.runtime.sleepers": {"fourtrack.runtime", "fourtrack.runtime.catalog",
                                   "fourtrack.runtime.track", "fourtrack.runtime.vehicle",
                                   "fourtrack.runtime.excitation", "fourtrack.runtime.passage"},
    # contact in time: on the track's receptances (continuous or on sleepers) and the
    # vehicles' matrices
    "fourtrack.runtime.contact": {"fourtrack.runtime", "fourtrack.runtime.catalog",
                                  "fourtrack.runtime.track", "fourtrack.runtime.vehicle",
                                  "fourtrack.runtime.excitation", "fourtrack.runtime.passage",
                                  "fourtrack.runtime.sleepers"},
}
RUNTIME = set(LAYERS)
for _part in RUNTIME:                                 # the generated modules are the runtime's input
    LAYERS[_part] |= {"fourtrack.generated"}
LAYERS |= {
    "fourtrack.generated": set(),
    "fourtrack.derive": {"fourtrack.generated"},
    # the API (lazy), the figures, the progress bar, the derivation cache, the version
    "fourtrack": RUNTIME | {"fourtrack.derive", "fourtrack.generated", "fourtrack.study",
                            "fourtrack.sweeps"},
    "fourtrack.study": RUNTIME | {"fourtrack", "fourtrack.derive", "fourtrack.generated"},
    "fourtrack.sweeps": RUNTIME | {"fourtrack", "fourtrack.study"},
    "fourtrack.cli": RUNTIME | {"fourtrack", "fourtrack.derive", "fourtrack.generated",
                                "fourtrack.study", "fourtrack.sweeps"},
}

MAX_LINES = 400
MAX_MODULES = 12


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = [*FOLDERS[rel.parts[0]].split("."), *rel.parts[1:]]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def imports(source: str, module: str = "", package: bool = False):
    """Every import of a source, also those inside functions, as ``(name, names, relative)``:
    ``import a.b`` gives ``("a.b", (), False)``, ``from a import b, c`` gives
    ``("a", ("b", "c"), False)``; relative imports resolved against ``module``.  Imports under ``if TYPE_CHECKING:`` are
    left out: they never run."""
    skip = set()
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _type_checking(node):
            skip |= {id(n) for child in node.body for n in ast.walk(child)}
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, (), False
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = module.split(".") if package else module.split(".")[:-1]
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            yield base, tuple(a.name for a in node.names), bool(node.level)


def sources() -> dict[str, Path]:
    return {module_name(p): p for folder in ("fourtrack", "runtime", "derive", "generated")
            for p in sorted((ROOT / folder).rglob("*.py"))}


def module_graph(modules: dict[str, str]) -> dict[str, set[str]]:
    """Module -> the fourtrack modules it imports (``from pkg import mod`` counts as ``mod``
    where ``mod`` is a module, else as ``pkg``)."""
    graph = {}
    for name, text in modules.items():
        package = text.startswith("#package\n")
        edges = set()
        for base, names, _ in imports(text, name, package):
            if not base.startswith("fourtrack"):
                continue
            subs = [f"{base}.{n}" for n in names if f"{base}.{n}" in modules]
            edges |= set(subs) if subs else {base}
            if subs and len(subs) < len(names):
                edges.add(base)
        graph[name] = edges - {name}
    return graph


def _read_all() -> dict[str, str]:
    return {name: ("#package\n" if p.name == "__init__.py" else "") + p.read_text("utf-8")
            for name, p in sources().items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of a graph (Tarjan's strongly connected components of two or more
    modules)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layer_violations(graph: dict[str, set[str]], layers: dict[str, set[str]],
                     packages: dict[str, bool]) -> list[str]:
    """Imports that cross from a subpackage into one it may not use.  ``packages`` maps each
    module name to whether it is a package's ``__init__``."""
    bad = []
    for mod, edges in graph.items():
        own = _owner(mod, layers, packages)
        if own is None:
            continue
        for target in edges:
            other = _owner(target, layers, packages)
            if other is None or other == own:
                continue
            if other not in layers[own]:
                bad.append(f"{mod} -> {target} ({own} may not use {other})")
    return sorted(bad)


def _owner(mod: str, layers: dict[str, set[str]], packages: dict[str, bool]) -> str | None:
    # a module belongs to the package that holds it; a package's __init__ to itself
    holder = mod if packages.get(mod) else mod.rpartition(".")[0]
    while holder and holder not in layers:
        holder = holder.rpartition(".")[0]
    return holder or None


def imported(source: str) -> set[str]:
    """Top-level package names a source imports; fourtrack's own as ``fourtrack.<folder>``
    (relative imports stay in their package: not listed)."""
    names = set()
    for base, _, relative in imports(source):
        if relative:
            continue
        parts = base.split(".")
        names.add(".".join(parts[:2]) if parts[0] == "fourtrack" else parts[0])
    return names


def forbidden(folder: str, source: str) -> set[str]:
    packages, subpackages = ALLOWED[folder]
    return {m for m in imported(source)
            if m not in STDLIB and m not in packages and m not in subpackages}


@pytest.mark.parametrize("folder", sorted(ALLOWED))
def test_each_folder_imports_only_what_it_may(folder):
    files = sorted((ROOT / folder).rglob("*.py"))
    assert files
    bad = {str(p.relative_to(ROOT)): sorted(forbidden(folder, p.read_text(encoding="utf-8")))
           for p in files}
    assert not {k: v for k, v in bad.items() if v}


def test_the_rule_sees_a_forbidden_import():
    source = "import numpy as np\nfrom sympy import Symbol\nfrom fourtrack.derive import x\n"
    assert forbidden("runtime", source) == {"sympy", "fourtrack.derive"}
    assert forbidden("generated", "import scipy\n") == {"scipy"}
    assert forbidden("derive", "from fourtrack.runtime import track\n") == {"fourtrack.runtime"}
    # also inside a function
    assert forbidden("runtime", "def f():\n    import sympy\n") == {"sympy"}


def test_no_import_circle():
    found = cycles(module_graph(_read_all()))
    assert not found, "import circles (imports inside functions count):\n" + "\n".join(
        " -> ".join(c) for c in found)


def test_the_circle_check_sees_a_circle_inside_a_function():
    modules = {"fourtrack.runtime.a": "from fourtrack.runtime import b\n",
               "fourtrack.runtime.b": "def f():\n    from fourtrack.runtime.c import g\n",
               "fourtrack.runtime.c": "from fourtrack.runtime.a import h\n",
               "fourtrack.runtime.d": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                      "    from fourtrack.runtime.a import x\n"}
    assert cycles(module_graph(modules)) == [["fourtrack.runtime.a", "fourtrack.runtime.b",
                                              "fourtrack.runtime.c"]]
    modules["fourtrack.runtime.a"] = "from fourtrack.runtime import d\n"
    assert cycles(module_graph(modules)) == []       # annotations only: no circle


def test_every_subpackage_is_in_the_table():
    packages = {name for name, p in sources().items() if p.name == "__init__.py"
                and not name.startswith(("fourtrack.derive.", "fourtrack.generated."))}
    assert packages <= set(LAYERS), packages - set(LAYERS)


def test_subpackages_depend_on_each_other_one_way():
    texts = _read_all()
    packages = {n: t.startswith("#package\n") for n, t in texts.items()}
    bad = layer_violations(module_graph(texts), LAYERS, packages)
    assert not bad, "\n".join(bad)


def test_the_layer_check_sees_a_reverse_import():
    texts = {"fourtrack.runtime.track": "#package\n",
             "fourtrack.runtime.track.stack": "def f():\n"
                                              "    from fourtrack.runtime.passage import fields\n",
             "fourtrack.runtime.passage": "#package\n",
             "fourtrack.runtime.passage.fields": "from fourtrack.runtime.track import stack\n"}
    packages = {n: t.startswith("#package\n") for n, t in texts.items()}
    assert layer_violations(module_graph(texts), LAYERS, packages) == [
        "fourtrack.runtime.track.stack -> fourtrack.runtime.passage.fields "
        "(fourtrack.runtime.track may not use fourtrack.runtime.passage)"]


def long_modules(paths) -> list[str]:
    return [f"{p.relative_to(ROOT)}: {n} lines" for p in paths
            if (n := len(p.read_text("utf-8").splitlines())) > MAX_LINES]


def crowded_folders(folders) -> list[str]:
    out = []
    for d in folders:
        n = len([p for p in d.glob("*.py") if p.name != "__init__.py"])
        if n > MAX_MODULES:
            out.append(f"{d.relative_to(ROOT)}/: {n} modules")
    return out


def _code_files():
    # generated code is exempt (its size follows the declaration), and so are the tests
    return [p for folder in ("fourtrack", "runtime", "derive") for p in (ROOT / folder).rglob("*.py")]


def test_no_module_over_400_lines():
    assert not long_modules(_code_files())


def test_no_folder_over_12_modules():
    folders = {p.parent for p in _code_files()}
    assert not crowded_folders(folders)


def test_the_size_checks_see_a_long_module_and_a_crowded_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "long.py").write_text("x = 1\n" * (MAX_LINES + 1))
    (tmp_path / "short.py").write_text("x = 1\n" * MAX_LINES)
    assert long_modules([tmp_path / "long.py", tmp_path / "short.py"]) == [
        f"long.py: {MAX_LINES + 1} lines"]
    crowd = tmp_path / "crowd"
    crowd.mkdir()
    for i in range(MAX_MODULES + 1):
        (crowd / f"m{i}.py").write_text("")
    (crowd / "__init__.py").write_text("")
    assert crowded_folders([crowd, tmp_path]) == [f"crowd/: {MAX_MODULES + 1} modules"]
