"""Pictures of a SimAff dataset: count plots and annotation overlays."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from perception.datasets.overlay import draw_annotations  # noqa: E402
from perception.datasets.simaff import rle_to_mask, task_slug  # noqa: E402


def plot_dataset_stats(counts: dict, path: Path) -> Path:
    """Bars of images per composition and split, and instances per category."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5), gridspec_kw={"width_ratios": [1, 1, 4]})
    for axis, key, title in ((axes[0], "compositions", "images per composition"),
                             (axes[1], "splits", "images per split")):
        items = sorted(counts[key].items())
        axis.bar([k for k, _ in items], [v for _, v in items], color="#4a7ab5")
        axis.set_title(title)
    items = sorted(counts["categories"].items(), key=lambda kv: -kv[1])
    axes[2].bar([k for k, _ in items], [v for _, v in items], color="#6aa84f")
    axes[2].set_title("visible instances per category")
    axes[2].tick_params(axis="x", rotation=90, labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_task_overlays(root: Path, task: str, *, split: str | None = None, limit: int = 8,
                        out: Path | None = None) -> list[Path]:
    """Overlay PNGs for the first ``limit`` images of a task; KeyError names a missing task."""
    root = Path(root)
    files = sorted((root / "annotations").glob(f"*/{task_slug(task)}.json"))
    if split is not None:
        files = [f for f in files if f.parent.name == split]
    if not files:
        raise KeyError(f"{root}: no annotations for task {task!r}"
                       + (f" in split {split!r}" if split else ""))
    out = Path(out) if out is not None else root / "show" / task_slug(task)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for path in files:
        coco = json.loads(path.read_text())
        names = {c["id"]: c["name"] for c in coco["categories"]}
        by_image: dict[int, list[dict]] = {}
        for a in coco["annotations"]:
            by_image.setdefault(a["image_id"], []).append(a)
        for image in coco["images"]:
            if len(written) >= limit:
                return written
            rgb = np.array(Image.open(root / "images" / image["file_name"]).convert("RGB"))
            items = [{
                "mask": rle_to_mask(a["segmentation"]), "bbox": a["bbox"],
                "serving": a["task_rank"] > 0,
                "text": f"{names[a['category_id']]}" + (f" #{a['task_rank']}" if a["task_rank"] else ""),
            } for a in by_image.get(image["id"], [])]
            target = out / f"{path.parent.name}_{image['id']:07d}.png"
            Image.fromarray(draw_annotations(rgb, items)).save(target)
            written.append(target)
    return written
