"""Shared fixtures and helpers of the fourtrack test-suite."""

from __future__ import annotations

import os

import numpy as np
import pytest


@pytest.fixture(autouse=True, scope="session")
def derivation_cache(tmp_path_factory):
    """Derived user modules go to a fresh cache, not the user's (subprocesses inherit it)."""
    folder = tmp_path_factory.mktemp("fourtrack-cache")
    old = os.environ.get("FOURTRACK_CACHE")
    os.environ["FOURTRACK_CACHE"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("FOURTRACK_CACHE", None)
    else:
        os.environ["FOURTRACK_CACHE"] = old


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


DIP = '[irregularity]\ntype = "cosine_dip"\nstart = -2.0\nlength = 5.0\ndepth = 1.0e-3'


def small_scenario(motion: str = "speed = 60.0", irregularity: str = DIP,
                   output: str = "points = [0.0]", tolerance: str = "1.0e-3") -> str:
    """A study that runs in a fraction of a second: the Euler-Bernoulli rail on its pads
    (Table 1), the quarter car (Table 2), a 1 mm, 5 m dip."""
    return (f'[track]\nmodel = "rail_euler"\nparameters = "rail_euler_paper"\n'
            f'[[vehicles]]\nmodel = "quarter_car_3dof"\nparameters = "quarter_car_3dof_paper"\n'
            f'position = 0.0\n[motion]\n{motion}\n{irregularity}\n[output]\n{output}\n'
            f'tolerance = {tolerance}\n')


def rel_err(a, b) -> float:
    """Largest relative difference, scaled by the largest magnitude of the reference."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
