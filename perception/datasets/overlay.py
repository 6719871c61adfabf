"""Masks, boxes and task ranks drawn over an image, for people checking a dataset or a model."""

from __future__ import annotations

import cv2
import numpy as np

SERVING = (40, 200, 60)  # green: serves the task
OTHER = (200, 60, 60)  # red: does not


def draw_annotations(rgb: np.ndarray, items: list[dict], alpha: float = 0.45) -> np.ndarray:
    """``items``: dicts with ``mask`` (bool HxW), ``bbox`` [x, y, w, h], ``text``, ``serving``.

    Serving objects are tinted green and the rest red; each box is labelled with its text.
    """
    out = rgb.astype(np.float32).copy()
    for item in items:
        color = np.array(SERVING if item["serving"] else OTHER, dtype=np.float32)
        mask = item["mask"]
        out[mask] = (1 - alpha) * out[mask] + alpha * color
    out = out.clip(0, 255).astype(np.uint8)
    for item in items:
        x, y, w, h = (int(round(v)) for v in item["bbox"])
        color = SERVING if item["serving"] else OTHER
        cv2.rectangle(out, (x, y), (x + w - 1, y + h - 1), color, 1)
        text = item["text"]
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.35, 1)
        top = max(0, y - th - 3)
        cv2.rectangle(out, (x, top), (x + tw + 2, top + th + 3), color, -1)
        cv2.putText(out, text, (x + 1, top + th + 1), cv2.FONT_HERSHEY_SIMPLEX, 0.35,
                    (255, 255, 255), 1, cv2.LINE_AA)
    return out
