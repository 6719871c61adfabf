"""``afx predict``: which objects in one image serve a task, drawn as an overlay PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from PIL import Image, UnidentifiedImageError

from afx.console import fail
from perception.affordance import DEFAULT_SCORE_THRESHOLD


def predict(
    image: Path = typer.Argument(..., help="RGB image (PNG, JPEG)."),
    task: str = typer.Argument(..., help="Task text, e.g. 'drink water with something'."),
    checkpoint: Path = typer.Option(None, "--checkpoint", help="Afford-X checkpoint (default: the shipped assets/affordx/slim.safetensors)."),
    out: Path = typer.Option(None, "--out", "-o", help="Overlay PNG to write (default: IMAGE_affordx.png in the current folder)."),
    threshold: float = typer.Option(DEFAULT_SCORE_THRESHOLD, "--threshold", help="Draw detections scoring at least this."),
    tiles: int = typer.Option(1, "--tiles", min=1, max=4, help="Sliced inference: N x N overlapping tiles beside the whole image (2 for a room-sized head frame, as the executor runs it)."),
) -> None:
    """Run Afford-X on one image and write the overlay (masks, boxes, scores, task)."""
    if not 0.0 <= threshold <= 1.0:
        fail("--threshold: must be in [0, 1]")
    if not image.is_file():
        fail(f"{image}: no such image file")
    try:
        rgb = np.array(Image.open(image).convert("RGB"))
    except (UnidentifiedImageError, OSError) as error:
        fail(f"{image}: not a readable image ({error})")
    # Imported here: perception.affordx loads torch, which other afx commands do not need.
    from perception.affordx import DEFAULT_CHECKPOINT
    from perception.affordx.evaluate import EvaluationError, load_backend
    from perception.affordx.prediction_overlay import draw_prediction
    from perception.knowledge import KnowledgeBase

    try:
        model = load_backend("affordx", checkpoint or DEFAULT_CHECKPOINT, KnowledgeBase(()), tiles=tiles)
    except EvaluationError as error:
        fail(str(error))
    detections = model.predict(rgb, task)
    out = out or Path(f"{image.stem}_affordx.png")
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(draw_prediction(rgb, task, detections, threshold)).save(out)
    for rank, d in enumerate(detections[:10], start=1):
        x0, y0, x1, y1 = d.box
        mark = "*" if d.score >= threshold else " "
        typer.echo(f"{mark} #{rank} score {d.score:.3f} box ({x0:.0f}, {y0:.0f}, {x1:.0f}, {y1:.0f}) "
                   f"{d.area} px")
    typer.echo(f"{sum(d.score >= threshold for d in detections)} of {len(detections)} detections "
               f">= {threshold:.2f}; overlay: {out}")
