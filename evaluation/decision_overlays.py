"""Pictures of the executor's decisions, drawn from the run directory's files.

Each ``perception`` event names the head-camera frame it used and the candidates above the
threshold with the backend's scores; the ``choice`` event after it names the object taken.
The frame's raw label image gives each candidate's object mask, so the picture outlines
every candidate (the chosen one in green) with the backend's score beside it. The outlines
are the objects' true masks: a learned backend's own masks are shown only where the executor
saved them as images (events with an ``overlay`` field, see run_report).
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

CHOSEN = (40, 200, 60)
OTHER = (255, 200, 0)
MAX_DECISIONS = 30


@dataclass
class Decision:
    """One perception step: its frame, the candidates with scores, the object chosen."""

    event: dict
    frame: dict | None
    candidates: list[dict] = field(default_factory=list)
    chosen: str = ""


def decisions(events: list[dict]) -> list[Decision]:
    """Perception events paired with their frames and the choice that followed."""
    frames = {e.get("index"): e for e in events if e.get("event") == "frame"
              and e.get("camera") == "head"}
    out: list[Decision] = []
    for event in events:
        kind = event.get("event")
        if kind == "perception":
            candidates = [c for c in event.get("candidates", []) if isinstance(c, dict)]
            out.append(Decision(event, frames.get(event.get("frame")), candidates))
        elif kind == "choice" and out and not out[-1].chosen:
            out[-1].chosen = str(event.get("object", ""))
    return out[:MAX_DECISIONS]


def _outline(mask: np.ndarray, width: int = 2) -> np.ndarray:
    inner = mask.copy()
    for _ in range(width):
        shrunk = inner.copy()
        shrunk[1:, :] &= inner[:-1, :]
        shrunk[:-1, :] &= inner[1:, :]
        shrunk[:, 1:] &= inner[:, :-1]
        shrunk[:, :-1] &= inner[:, 1:]
        inner = shrunk
    return mask & ~inner


def overlay_png(run_dir: Path, decision: Decision, label_ids: dict[str, int]) -> bytes | None:
    """The decision's frame with candidate outlines and scores, as PNG bytes (None: no frame)."""
    if decision.frame is None or "raw" not in decision.frame:
        return None
    raw = Path(run_dir) / decision.frame["raw"]
    if not raw.is_file():
        return None
    data = np.load(raw)
    rgb = np.array(data["rgb"][..., :3], dtype=np.uint8)
    label = data["label"]
    boxes = []
    for candidate in decision.candidates:
        name = str(candidate.get("object", ""))
        if name not in label_ids:
            continue
        mask = label == label_ids[name]
        if not mask.any():
            continue
        color = CHOSEN if name == decision.chosen else OTHER
        rgb[_outline(mask, 3 if name == decision.chosen else 2)] = color
        ys, xs = np.nonzero(mask)
        boxes.append((int(xs.min()), int(ys.min()), f"{name} {float(candidate.get('score', 0)):.2f}",
                      color))
    image = Image.fromarray(rgb)
    draw = ImageDraw.Draw(image)
    for x, y, text, color in boxes:
        top = max(0, y - 12)
        width = draw.textlength(text)
        draw.rectangle([x, top, x + width + 4, top + 11], fill=(0, 0, 0))
        draw.text((x + 2, top), text, fill=color)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue()
