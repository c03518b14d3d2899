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


def rel_err(a, b) -> float:
    """Largest relative difference, scaled by the largest magnitude of the reference."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
