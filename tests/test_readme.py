"""The Python examples of the README and of the docs' Python API page run as written (from
the repository root), and say what they claim."""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _run_first_python_block(path: Path) -> dict:
    text = path.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, f"{path.name} has a Python example"
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        scope: dict = {}
        exec(compile(blocks[0], str(path.relative_to(ROOT)), "exec"), scope)
    finally:
        os.chdir(cwd)
    return scope


def test_readme_python_example_runs():
    sim = _run_first_python_block(ROOT / "README.md")["sim"]
    assert sim.contact_residual < 1e-4 * 1e-3   # the default tolerance times the depth
    assert sim.contact_force.shape[1] == 2


def test_python_api_page_example_runs():
    scope = _run_first_python_block(ROOT / "docs" / "guide" / "python_api.md")
    sim, ds, rnd = scope["sim"], scope["ds"], scope["rnd"]
    assert sim.contact_residual < 1e-4 * 1e-3
    assert set(ds.speed.values) == {40.0, 80.0} and "receptance_real" in ds
    assert rnd.rms["contact_force"].shape == (2,)
