"""Which folder may import which (the README's "Where things live"), from the source's imports.

The flow is one way: ``derive/`` writes ``generated/``; ``runtime/`` reads ``generated/`` and
needs numpy and scipy only; ``fourtrack/`` (API, command line, files, plots) may use all.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STDLIB = set(sys.stdlib_module_names) | {"__future__"}

#: Per folder: the third-party packages and the fourtrack subpackages it may import.
ALLOWED = {
    "generated": ({"numpy"}, set()),
    "runtime": ({"numpy", "scipy"}, {"fourtrack.runtime", "fourtrack.generated"}),
    "derive": ({"sympy", "jinja2"}, {"fourtrack.derive", "fourtrack.generated"}),
}


def imported(source: str) -> set[str]:
    """Absolute module names a source imports (relative imports stay in their package:
    not listed); fourtrack's own as ``fourtrack.<subpackage>``, others by their top name."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            mods = [node.module]
        else:
            continue
        for m in mods:
            parts = m.split(".")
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
