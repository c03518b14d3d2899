"""The README's Python API example runs as written (from the repository root)."""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_python_example_runs():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has a Python example"
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        scope: dict = {}
        exec(compile(blocks[0], "README.md", "exec"), scope)
    finally:
        os.chdir(cwd)
    sim, ds, rnd = scope["sim"], scope["ds"], scope["rnd"]
    assert sim.contact_residual < 1e-4 * 1e-3   # the default tolerance times the depth
    assert set(ds.speed.values) == {40.0, 80.0} and "receptance_real" in ds
    assert rnd.rms["contact_force"].shape == (2,)
