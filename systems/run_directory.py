"""The run directory: the one place a run writes, and the format reports read.

Layout::

    DIR/scenario.yaml     the resolved scenario (reloadable with ``afx run``)
    DIR/events.jsonl      one JSON object per line, appended as things happen
    DIR/metrics.json      summary numbers, written at the end (also after a failure)
    DIR/labels.json       render label -> what it stands for
    DIR/images/*.png      camera frames: colour, depth (colour-mapped), labels (colour-mapped)
    DIR/frames/*.npz      the same frames raw: rgb uint8, depth metres, label int16

Everything is appended or written atomically, so a run that dies midway keeps what it wrote.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from PIL import Image

from perception.files import write_text_atomic

from systems.cameras import CameraFrame

LABEL_EMPTY = 32766  # Drake's RenderLabel::kEmpty: no geometry
LABEL_DONT_CARE = 32764


def depth_to_rgb(depth: np.ndarray, near: float = 0.1, far: float = 6.0) -> np.ndarray:
    """Depth in metres to a turbo colour map; no return (inf, 0) is black."""
    valid = np.isfinite(depth) & (depth > 0)
    scaled = np.clip((np.where(valid, depth, far) - near) / (far - near), 0.0, 1.0)
    rgb = (colormaps["turbo"](scaled)[..., :3] * 255).astype(np.uint8)
    rgb[~valid] = 0
    return rgb


def label_to_rgb(label: np.ndarray) -> np.ndarray:
    """A stable, distinct colour per label id; empty background is black."""
    ids = label.astype(np.int64)
    golden = (ids * 0.61803398875) % 1.0
    rgb = (colormaps["hsv"](golden)[..., :3] * 255).astype(np.uint8)
    shade = (0.55 + 0.45 * ((ids * 7919) % 5) / 4.0)[..., None]
    rgb = (rgb * shade).astype(np.uint8)
    rgb[(ids == LABEL_EMPTY) | (ids == LABEL_DONT_CARE)] = 0
    return rgb


class RunDirectory:
    """Writes one run's outputs under ``root``, and nowhere else."""

    def __init__(self, root: Path):
        self.root = Path(root).resolve()
        self.images = self.root / "images"
        self.frames = self.root / "frames"
        for folder in (self.root, self.images, self.frames):
            folder.mkdir(parents=True, exist_ok=True)
        self._events = (self.root / "events.jsonl").open("a", encoding="utf-8")

    def close(self) -> None:
        self._events.close()

    def write_text(self, name: str, text: str) -> Path:
        path = self.root / name
        write_text_atomic(path, text)
        return path

    def write_json(self, name: str, data: Any) -> Path:
        return self.write_text(name, json.dumps(data, indent=2, sort_keys=True) + "\n")

    def event(self, kind: str, **fields: Any) -> None:
        self._events.write(json.dumps({"event": kind, **fields}, sort_keys=True) + "\n")
        self._events.flush()

    def save_frame_image(self, frame: CameraFrame, kind: str, rgb: np.ndarray) -> str:
        """``images/<camera>_<index>_<kind>.png``; returns its path relative to the root."""
        path = self.images / f"{frame.camera}_{frame.index:04d}_{kind}.png"
        Image.fromarray(np.ascontiguousarray(rgb)).save(path)
        return str(path.relative_to(self.root))

    def save_frame(self, frame: CameraFrame) -> dict[str, str]:
        """PNGs for people and an npz for programs; returns paths relative to the root."""
        paths = {"color": self.save_frame_image(frame, "color", frame.color[..., :3]),
                 "depth": self.save_frame_image(frame, "depth", depth_to_rgb(frame.depth)),
                 "label": self.save_frame_image(frame, "label", label_to_rgb(frame.label))}
        raw = self.frames / f"{frame.camera}_{frame.index:04d}.npz"
        np.savez_compressed(raw, rgb=frame.color[..., :3], depth=frame.depth, label=frame.label,
                            time=frame.time)
        paths["raw"] = str(raw.relative_to(self.root))
        return paths
