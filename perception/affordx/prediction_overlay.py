"""One image's detections drawn for a person: masks, boxes, scores and the task text."""

from __future__ import annotations

import cv2
import numpy as np

from perception.affordance import Detection
from perception.datasets.overlay import draw_annotations

MIN_WIDTH = 640  # smaller images are upscaled (by a whole factor) so the labels stay legible
BANNER = (20, 20, 20)


def draw_prediction(rgb: np.ndarray, task: str, detections: list[Detection],
                    threshold: float) -> np.ndarray:
    """The image with every detection scoring >= ``threshold`` and a banner naming the task."""
    k = max(1, MIN_WIDTH // rgb.shape[1])
    image = cv2.resize(rgb, (rgb.shape[1] * k, rgb.shape[0] * k), interpolation=cv2.INTER_LINEAR) if k > 1 else rgb
    shown = [d for d in detections if d.score >= threshold]
    items = []
    for rank, d in enumerate(shown, start=1):
        x0, y0, x1, y1 = (v * k for v in d.box)
        mask = np.repeat(np.repeat(d.mask, k, axis=0), k, axis=1) if k > 1 else d.mask
        label = f"#{rank} {d.score:.2f}" + (f" {d.category}" if d.category else "")
        items.append({"mask": mask, "bbox": [x0, y0, x1 - x0, y1 - y0], "text": label, "serving": True})
    out = draw_annotations(image, items)
    hidden = len(detections) - len(shown)
    note = f"{len(shown)} >= {threshold:.2f}"
    if hidden:
        note += f", {hidden} below (best {max(d.score for d in detections if d.score < threshold):.2f})"
    banner = np.zeros((26, out.shape[1], 3), dtype=np.uint8)
    banner[:] = BANNER
    cv2.putText(banner, f"{task}  [{note}]", (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (255, 255, 255), 1, cv2.LINE_AA)
    return np.concatenate([banner, out], axis=0)
