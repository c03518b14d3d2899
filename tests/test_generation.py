"""`fourtrack generate`: reproducible output, stale/extra detection, runtime isolation."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from fourtrack.derive import generate


def test_generated_folder_is_up_to_date():
    assert generate.check() == []


def test_check_reports_stale_and_extra_files(tmp_path):
    folder = tmp_path / "generated"
    shutil.copytree(generate.generated_dir(), folder,
                    ignore=shutil.ignore_patterns("__pycache__"))
    target = folder / "tracks" / "rail_euler.py"
    target.write_text(target.read_text().replace("k_support", "k_SUPPORT", 1))
    (folder / "tracks" / "leftover.py").write_text("x = 1\n")
    (folder / "registry.py").unlink()
    problems = generate.check(folder)
    text = "\n".join(problems)
    assert "stale: generated/tracks/rail_euler.py" in text and '-    "k_SUPPORT"' in text
    assert "extra file (not produced by the catalog): generated/tracks/leftover.py" in text
    assert "missing: generated/registry.py" in text


@pytest.mark.parametrize("seed", ["1", "987"])
def test_output_does_not_depend_on_hash_seed(seed, tmp_path):
    """Set iteration order changes with PYTHONHASHSEED; the generated text must not."""
    code = (
        "import sys, json; from fourtrack.derive import generate;"
        "json.dump(generate.render_all(), sys.stdout)"
    )
    env = {**os.environ, "PYTHONHASHSEED": seed}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout
    import json

    assert json.loads(out) == generate.render_all()


def test_runtime_and_generated_do_not_import_sympy_or_jinja2():
    code = (
        "import sys\n"
        "import fourtrack.runtime, fourtrack.generated, fourtrack.generated.registry\n"
        "import fourtrack.runtime.catalog.parameters, fourtrack.runtime.catalog.models\n"
        "from fourtrack.generated.tracks import slab_track, ballasted_track\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('sympy', 'jinja2')\n"
        "             or m.startswith('fourtrack.derive.'))\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_cli_check_exit_code(tmp_path):
    from fourtrack.cli import main

    assert main(["generate", "--check"]) == 0
    assert main(["generate", "--out", str(tmp_path)]) == 2


def test_generated_lines_fit_the_column_limit():
    """Every line of every generated file fits in ``codegen.WIDTH`` columns (reviewable
    diffs); before line breaking the catalog had lines of 3,000 characters."""
    from pathlib import Path

    from fourtrack.derive.codegen import WIDTH

    root = Path(generate.generated_dir())
    long = [(p.relative_to(root), n, len(line)) for p in sorted(root.rglob("*.py"))
            for n, line in enumerate(p.read_text().splitlines(), 1) if len(line) > WIDTH]
    assert not long, long[:5]


def test_line_breaking_keeps_the_code():
    """``wrap`` breaks only inside brackets and outside strings: same syntax tree, every line
    within the limit where a break exists, a string with spaces and brackets kept whole."""
    import ast

    from fourtrack.derive.codegen import wrap

    terms = " + ".join(f"_t{i}*k**{i}" for i in range(60))
    text = (f"def f(k):\n    x = {terms}\n    y = ('a (b c) d' + 'e, f'"
            f" + {terms})\n    return (x, y, [{terms}])\n")
    out = wrap(text, width=60)
    assert ast.dump(ast.parse(out)) == ast.dump(ast.parse(text))
    assert max(len(line) for line in out.splitlines()) <= 60
    assert "'a (b c) d'" in out and "'e, f'" in out
    assert not any(line.rstrip().endswith(("+", "-")) for line in out.splitlines())
    # negative control: the same text unbroken is over the limit
    assert max(len(line) for line in text.splitlines()) > 60
