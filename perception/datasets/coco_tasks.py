"""Reader of COCO-Tasks annotation files (Sawatzky et al., CVPR 2019; also what TOIST trains on).

COCO-Tasks ships one COCO-format JSON per task and split, ``task_<k>_<split>.json``. Each
annotation is a COCO object (box, polygon or RLE mask, ``COCO_category_id`` = its COCO class)
whose ``category_id`` says whether the object is *preferred* for the task in that image (1) or
not (0). The reader turns a file into :class:`AffordanceSample` records, the in-memory form our
own dataset uses too: per image the task text and every object with its box, mask, category,
preference and rank (COCO-Tasks has one preference level, so preferred objects get rank 1 and
the others none).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pycocotools.mask as mask_utils

# The 14 tasks of COCO-Tasks, numbered as in its file names.
COCO_TASKS: dict[int, str] = {
    1: "step on something",
    2: "sit comfortably on something",
    3: "place flowers in something",
    4: "get potatoes out of fire with something",
    5: "water plant with something",
    6: "get lemon out of tea with something",
    7: "dig hole with something",
    8: "open bottle of beer with something",
    9: "open parcel with something",
    10: "serve wine with something",
    11: "pour sugar with something",
    12: "smear butter with something",
    13: "extinguish fire with something",
    14: "pound carpet with something",
}

# COCO 2014/2017 object classes by id (the ids skip numbers), what COCO_category_id refers to.
COCO_CLASSES: dict[int, str] = dict(enumerate((
    "person", "bicycle", "car", "motorcycle", "airplane", "bus", "train", "truck", "boat",
    "traffic light", "fire hydrant", None, "stop sign", "parking meter", "bench", "bird", "cat",
    "dog", "horse", "sheep", "cow", "elephant", "bear", "zebra", "giraffe", None, "backpack",
    "umbrella", None, None, "handbag", "tie", "suitcase", "frisbee", "skis", "snowboard",
    "sports ball", "kite", "baseball bat", "baseball glove", "skateboard", "surfboard",
    "tennis racket", "bottle", None, "wine glass", "cup", "fork", "knife", "spoon", "bowl",
    "banana", "apple", "sandwich", "orange", "broccoli", "carrot", "hot dog", "pizza", "donut",
    "cake", "chair", "couch", "potted plant", "bed", None, "dining table", None, None, "toilet",
    None, "tv", "laptop", "mouse", "remote", "keyboard", "cell phone", "microwave", "oven",
    "toaster", "sink", "refrigerator", None, "book", "clock", "vase", "scissors", "teddy bear",
    "hair drier", "toothbrush",
), start=1))
COCO_CLASSES = {k: v for k, v in COCO_CLASSES.items() if v is not None}

_FILE_NAME = re.compile(r"^task_(\d+)_([a-z]+)\.json$")

Polygons = tuple[tuple[float, ...], ...]


class CocoTasksError(ValueError):
    """An annotation file that cannot be read, as one line ``file: field.path: reason``."""

    def __init__(self, source: str, field_path: str, reason: str) -> None:
        self.source, self.field_path, self.reason = source, field_path, reason
        super().__init__(f"{source}: {field_path}: {reason}" if field_path else f"{source}: {reason}")


@dataclass(frozen=True)
class AffordanceAnnotation:
    """One object in an image: box (x0, y0, x1, y1 pixels), mask, class, preference for the task.

    The mask is kept as given: ``polygons`` (COCO polygon lists) or ``rle`` (compressed COCO RLE,
    ``counts`` as text), or neither when the file has no segmentation for the object.
    """

    annotation_id: int
    bbox_xyxy: tuple[float, float, float, float]
    category: str | None
    preferred: bool
    rank: int | None
    polygons: Polygons | None = None
    rle: dict[str, Any] | None = None
    iscrowd: bool = False

    def mask(self, height: int, width: int) -> np.ndarray | None:
        """The (height, width) bool mask, None when the object has no segmentation."""
        if self.polygons:
            rle = mask_utils.merge(mask_utils.frPyObjects([list(p) for p in self.polygons], height, width))
        elif self.rle is not None:
            rle = {"size": list(self.rle["size"]), "counts": self.rle["counts"].encode("ascii")}
        else:
            return None
        return mask_utils.decode(rle).astype(bool)


@dataclass(frozen=True)
class AffordanceSample:
    """One image of one task and all annotated objects in it."""

    image_id: int
    file_name: str
    width: int
    height: int
    task: str
    annotations: tuple[AffordanceAnnotation, ...]

    @property
    def preferred(self) -> tuple[AffordanceAnnotation, ...]:
        return tuple(a for a in self.annotations if a.preferred)


def _number(value: object) -> bool:
    return type(value) in (int, float) and math.isfinite(value)


def _require(cond: bool, source: str, where: str, reason: str) -> None:
    if not cond:
        raise CocoTasksError(source, where, reason)


def _segmentation(seg: object, image: dict, source: str, where: str) -> tuple[Polygons | None, dict | None]:
    if seg is None or seg == []:
        return None, None
    if isinstance(seg, list):
        for k, poly in enumerate(seg):
            _require(isinstance(poly, list) and len(poly) >= 6 and len(poly) % 2 == 0
                     and all(_number(v) for v in poly), source, f"{where}[{k}]",
                     "a polygon is a flat list of at least 3 x, y pairs")
        return tuple(tuple(float(v) for v in poly) for poly in seg), None
    _require(isinstance(seg, dict) and "size" in seg and "counts" in seg, source, where,
             "must be a list of polygons or an RLE mapping with size and counts")
    _require(list(seg["size"]) == [image["height"], image["width"]], source, f"{where}.size",
             f"RLE size {seg['size']} is not the image's [height, width] "
             f"[{image['height']}, {image['width']}]")
    counts = seg["counts"]
    if isinstance(counts, list):  # uncompressed RLE: compress it
        _require(all(type(c) is int and c >= 0 for c in counts) and sum(counts) == image["height"] * image["width"],
                 source, f"{where}.counts", "uncompressed RLE counts must be non-negative and sum to height * width")
        rle = mask_utils.frPyObjects(seg, image["height"], image["width"])
        return None, {"size": [image["height"], image["width"]], "counts": rle["counts"].decode("ascii")}
    _require(isinstance(counts, str) and counts != "", source, f"{where}.counts",
             "compressed RLE counts must be a non-empty string")
    return None, {"size": [image["height"], image["width"]], "counts": counts}


def task_of_file(path: str | Path) -> int | None:
    """The COCO-Tasks task number in a file name such as ``task_3_train.json``."""
    match = _FILE_NAME.match(Path(path).name)
    return int(match.group(1)) if match else None


def load_coco_tasks_file(path: str | Path, task: str | None = None) -> list[AffordanceSample]:
    """Read one annotation file; ``task`` overrides the task taken from the file name."""
    path = Path(path)
    source = str(path)
    if task is None:
        number = task_of_file(path)
        _require(number in COCO_TASKS, source, "",
                 "file name is not task_<1..14>_<split>.json, so pass the task text")
        task = COCO_TASKS[number]
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CocoTasksError(source, "", "no such annotation file") from None
    except (ValueError, OSError) as error:
        raise CocoTasksError(source, "", f"not valid JSON: {error}") from None
    _require(isinstance(data, dict), source, "", "must be a JSON object with images and annotations")
    for key in ("images", "annotations"):
        _require(isinstance(data.get(key), list), source, key, "missing or not a list")

    images: dict[int, dict] = {}
    for i, image in enumerate(data["images"]):
        where = f"images[{i}]"
        _require(isinstance(image, dict), source, where, "must be an object")
        for key in ("id", "width", "height"):
            _require(type(image.get(key)) is int and image[key] >= (0 if key == "id" else 1),
                     source, f"{where}.{key}", f"must be a positive integer, got {image.get(key)!r}")
        _require(isinstance(image.get("file_name"), str), source, f"{where}.file_name", "must be a string")
        _require(image["id"] not in images, source, f"{where}.id", f"duplicate image id {image['id']}")
        images[image["id"]] = image

    per_image: dict[int, list[AffordanceAnnotation]] = {i: [] for i in images}
    for j, ann in enumerate(data["annotations"]):
        where = f"annotations[{j}]"
        _require(isinstance(ann, dict), source, where, "must be an object")
        image = images.get(ann.get("image_id"))
        _require(image is not None, source, f"{where}.image_id", f"no image with id {ann.get('image_id')!r}")
        bbox = ann.get("bbox")
        _require(isinstance(bbox, list) and len(bbox) == 4 and all(_number(v) for v in bbox)
                 and bbox[2] >= 0 and bbox[3] >= 0, source, f"{where}.bbox",
                 f"must be [x, y, width, height] with non-negative size, got {bbox!r}")
        preference = ann.get("category_id")
        _require(preference in (0, 1) and type(preference) is int, source, f"{where}.category_id",
                 f"must be 0 (not preferred) or 1 (preferred), got {preference!r}")
        coco_id = ann.get("COCO_category_id")
        _require(coco_id is None or coco_id in COCO_CLASSES, source, f"{where}.COCO_category_id",
                 f"unknown COCO class id {coco_id!r}")
        polygons, rle = _segmentation(ann.get("segmentation"), image, source, f"{where}.segmentation")
        x, y, w, h = (float(v) for v in bbox)
        per_image[image["id"]].append(AffordanceAnnotation(
            annotation_id=int(ann.get("id", j)), bbox_xyxy=(x, y, x + w, y + h),
            category=COCO_CLASSES.get(coco_id), preferred=preference == 1,
            rank=1 if preference == 1 else None, polygons=polygons, rle=rle,
            iscrowd=bool(ann.get("iscrowd", 0)),
        ))
    return [AffordanceSample(image_id=i, file_name=images[i]["file_name"], width=images[i]["width"],
                             height=images[i]["height"], task=task, annotations=tuple(per_image[i]))
            for i in images]


def load_coco_tasks(root: str | Path, split: str = "train", tasks: Iterable[int] | None = None) -> list[AffordanceSample]:
    """All samples of ``split`` under ``root`` (or ``root/annotations``), tasks in number order."""
    root = Path(root)
    folder = root / "annotations" if (root / "annotations").is_dir() else root
    numbers = sorted(COCO_TASKS) if tasks is None else sorted(tasks)
    samples: list[AffordanceSample] = []
    for k in numbers:
        _require(k in COCO_TASKS, str(root), "", f"COCO-Tasks has tasks 1..14, not {k}")
        samples += load_coco_tasks_file(folder / f"task_{k}_{split}.json")
    return samples
