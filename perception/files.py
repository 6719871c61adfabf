"""Atomic file writes, shared by every layer (perception is the lowest package).

A reader (a resumed run, a sweep driver, a second process sharing a cache) must never see
half a file: write to a uniquely named temporary file beside the target, then rename.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` (creating its folder) so that it appears whole or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False, suffix=".tmp",
                                     prefix=f".{path.name}.", encoding="utf-8") as handle:
        handle.write(text)
        temp = handle.name
    os.replace(temp, path)
    return path
