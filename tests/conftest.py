"""Shared fixtures: one object-mesh cache per test session, kept out of the user's home."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((REPO / "scenarios").glob("*.yaml"))


@pytest.fixture(scope="session", autouse=True)
def object_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cache = tmp_path_factory.mktemp("afx_cache")
    previous = os.environ.get("AFX_CACHE_DIR")
    os.environ["AFX_CACHE_DIR"] = str(cache)
    yield cache
    if previous is None:
        os.environ.pop("AFX_CACHE_DIR", None)
    else:
        os.environ["AFX_CACHE_DIR"] = previous
