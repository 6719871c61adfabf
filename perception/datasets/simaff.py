"""SimAff: our simulated affordance dataset on disk, in COCO format, one annotation set per task.

Layout of a dataset directory::

    dataset.json                       what made it: format and generator versions, seed,
                                       config, categories, tasks and their splits
    images/<split>/<image_id>.png      rendered RGB
    records/group_<g>.jsonl            one image per line, written as images are rendered
    records/group_<g>.done             the group is complete (resuming skips it)
    annotations/<split>/<task>.json    COCO per task and split, assembled from the records

Each COCO annotation carries a visible-instance box and RLE mask, the object's library
category, and two task fields: ``task_rank`` (1 = most preferred category for the task,
0 = does not serve it) and ``preferred`` (rank 1). Images are grouped into scene groups
(one object pool each); a group belongs to one split, so splits never share scenes.
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pycocotools import mask as mask_utils

from perception.files import write_text_atomic

FORMAT_VERSION = 1


def task_slug(task: str) -> str:
    """A file-name-safe form of a task: 'drink water with something' -> 'drink_water_with_something'."""
    return re.sub(r"[^a-z0-9]+", "_", task.lower()).strip("_")


def mask_to_rle(mask: np.ndarray) -> dict[str, Any]:
    """COCO RLE with its counts as a str, so it serialises to JSON."""
    rle = mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))
    return {"size": [int(v) for v in rle["size"]], "counts": rle["counts"].decode("ascii")}


def rle_to_mask(rle: dict[str, Any]) -> np.ndarray:
    encoded = {"size": rle["size"], "counts": rle["counts"].encode("ascii")
               if isinstance(rle["counts"], str) else rle["counts"]}
    return mask_utils.decode(encoded).astype(bool)


def bbox_xywh(mask: np.ndarray) -> list[float]:
    """Tight box around a mask as COCO's [x, y, width, height] in pixels."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return [0.0, 0.0, 0.0, 0.0]
    y0, y1, x0, x1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    return [float(x0), float(y0), float(x1 - x0), float(y1 - y0)]


@dataclass
class ObjectAnnotation:
    """One visible object instance in an image."""

    category: str
    task_rank: int
    bbox: list[float]
    area: int
    segmentation: dict[str, Any]
    variant: int
    held_out_variant: bool
    role: str  # "target" or "distractor" as planned
    label_id: int  # the object's id in the renderer's label image


@dataclass
class ImageRecord:
    """One rendered image with its task and annotations, as one records line."""

    image_id: int
    file_name: str  # relative to images/
    split: str
    group: int
    task: str
    composition: str  # realised (from visible objects)
    planned_composition: str
    width: int
    height: int
    surface: str
    lighting: int
    annotations: list[ObjectAnnotation] = field(default_factory=list)

    @staticmethod
    def from_json(data: dict[str, Any]) -> "ImageRecord":
        annotations = [ObjectAnnotation(**a) for a in data.pop("annotations")]
        return ImageRecord(**data, annotations=annotations)


class RecordStore:
    """Per-group JSONL files with completion markers: the unit of resumption."""

    def __init__(self, root: Path):
        self.root = Path(root) / "records"
        self.root.mkdir(parents=True, exist_ok=True)

    def _jsonl(self, group: int) -> Path:
        return self.root / f"group_{group:05d}.jsonl"

    def _done(self, group: int) -> Path:
        return self.root / f"group_{group:05d}.done"

    def is_done(self, group: int) -> bool:
        return self._done(group).is_file()

    def completed_groups(self) -> set[int]:
        return {int(p.stem.split("_")[1]) for p in self.root.glob("group_*.done")}

    def open_group(self, group: int):
        """Start (or restart: a partial group is redone) writing a group's records."""
        return self._jsonl(group).open("w", encoding="utf-8")

    def finish_group(self, group: int, images: int) -> None:
        self._done(group).write_text(json.dumps({"images": images}) + "\n")

    def records(self) -> list[ImageRecord]:
        """All records of completed groups, in image order."""
        result = []
        for group in sorted(self.completed_groups()):
            with self._jsonl(group).open(encoding="utf-8") as handle:
                result += [ImageRecord.from_json(json.loads(line)) for line in handle if line.strip()]
        return sorted(result, key=lambda r: r.image_id)


def write_record(handle, record: ImageRecord) -> None:
    handle.write(json.dumps(asdict(record), separators=(",", ":")) + "\n")
    handle.flush()


def assemble_coco(root: Path) -> list[Path]:
    """Write annotations/<split>/<task>.json from the completed records; returns the files."""
    root = Path(root)
    meta = json.loads((root / "dataset.json").read_text())
    category_ids = {c["name"]: c["id"] for c in meta["categories"]}
    categories = [{"id": c["id"], "name": c["name"], "supercategory": "object"}
                  for c in meta["categories"]]
    by_file: dict[tuple[str, str], list[ImageRecord]] = {}
    for record in RecordStore(root).records():
        by_file.setdefault((record.split, record.task), []).append(record)
    written = []
    for (split, task), records in sorted(by_file.items()):
        images, annotations = [], []
        for record in records:
            images.append({
                "id": record.image_id, "file_name": record.file_name, "width": record.width,
                "height": record.height, "composition": record.composition,
                "planned_composition": record.planned_composition, "task": task,
            })
            for annotation in record.annotations:
                annotations.append({
                    "id": len(annotations) + 1, "image_id": record.image_id,
                    "category_id": category_ids[annotation.category], "bbox": annotation.bbox,
                    "area": annotation.area, "segmentation": annotation.segmentation,
                    "iscrowd": 0, "task_rank": annotation.task_rank,
                    "preferred": annotation.task_rank == 1,
                })
        path = root / "annotations" / split / f"{task_slug(task)}.json"
        write_text_atomic(path, json.dumps({
            "info": {"description": f"SimAff: {task}", "task": task, "split": split,
                     "format_version": meta["format_version"],
                     "generator_version": meta["generator_version"], "seed": meta["seed"]},
            "images": images, "annotations": annotations, "categories": categories,
        }, separators=(",", ":")))
        written.append(path)
    return written


def dataset_stats(root: Path) -> dict[str, Any]:
    """Counts per split, task, category and composition type."""
    records = RecordStore(Path(root)).records()
    stats: dict[str, Any] = {"images": len(records), "splits": {}, "compositions": {},
                             "tasks": {}, "categories": {}, "instances": 0}
    for record in records:
        stats["splits"][record.split] = stats["splits"].get(record.split, 0) + 1
        stats["compositions"][record.composition] = stats["compositions"].get(record.composition, 0) + 1
        stats["tasks"][record.task] = stats["tasks"].get(record.task, 0) + 1
        for annotation in record.annotations:
            stats["instances"] += 1
            stats["categories"][annotation.category] = stats["categories"].get(annotation.category, 0) + 1
    return stats
