"""Shared fixtures: one object-mesh cache per test session, kept out of the user's home."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

def _is_sweep(path: Path) -> bool:
    """Sweep files (afx sweep) sit beside the scenarios; they have top-level axes."""
    return any(line.startswith("axes:") for line in path.read_text().splitlines())


SCENARIOS = sorted(p for p in (REPO / "scenarios").glob("*.yaml") if not _is_sweep(p))
SWEEP_FILES = sorted(p for p in (REPO / "scenarios").glob("*.yaml") if _is_sweep(p))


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
