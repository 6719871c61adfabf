"""Evaluate an affordance backend on a SimAff split: per-task AP@0.5, group means, top-1.

Every image of the split is given to the backend with the image's task; detections become
COCO results entries (one class, "preferred object", plus the image's ``task_id``) and are
matched against the task's positives as TOIST / Afford-X do (see ``metrics``). Tasks are
grouped by the knowledge base's selectors the dataset was made with: seen / unseen tasks
(task scale) and category_seen / category_unseen (tasks served by a held-out category:
category scale). On a three-candidate dataset the top-1 success rate is reported too.

Positives: on ordinary SimAff images, the annotations with ``preferred: true`` (the task's
rank-1 category); on three-candidate scenes, the one object that serves the task.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from PIL import Image

from perception.affordance import DEFAULT_SCORE_THRESHOLD, AffordanceBackend, Detection
from perception.affordx.annotation_oracle import AnnotatedObject, AnnotationOracle
from perception.affordx.metrics import (
    IOU_THRESHOLD,
    MAX_DETECTIONS,
    ImageMatches,
    average_precision,
    box_iou_xywh,
    mask_iou,
    match_image,
    mean_defined,
)
from perception.affordx.three_candidates import PROTOCOL as THREE_CANDIDATES
from perception.affordx.three_candidates import is_three_candidate_config, top1_iou
from perception.datasets.simaff import mask_to_rle, rle_to_mask
from perception.knowledge import SPLIT_SELECTORS, KnowledgeBase, Task
from perception.knowledge.model import default_noun_template

if TYPE_CHECKING:
    from perception.affordx.text import Prompt

PROTOCOLS = ("auto", "coco", THREE_CANDIDATES)
BACKENDS = ("affordx", "oracle")
PROMPTS = ("pronoun", "noun")  # "something" (the student's), or the positives' category named
PREFERRED_CATEGORY_ID = 1  # the single class of every task's evaluation
# Which annotations count as positives, per protocol.
POSITIVES: dict[str, Callable[[dict], bool]] = {
    "coco": lambda a: bool(a["preferred"]),
    THREE_CANDIDATES: lambda a: int(a["task_rank"]) > 0,
}


class TopOne(NamedTuple):
    """One three-candidate image's top-1 outcome."""

    task: str
    hit: bool  # the top detection lies on the serving object (IoU >= 0.5)
    target_held_out: bool  # the serving object's category is held out of training
    confident: bool  # the top score is at or above the executor's threshold
    target_rank: int  # the serving category's preference rank for the task (1: the preferred)


class EvaluationError(ValueError):
    """Bad input to an evaluation (dataset, split, checkpoint), as one line naming the file."""


@dataclass
class EvalImage:
    image_id: int
    file_name: str  # relative to images/
    task: str
    task_id: int
    width: int
    height: int
    annotations: list[dict]


@dataclass
class EvalSet:
    """One split of a dataset, ready to evaluate."""

    root: Path
    split: str
    protocol: str  # "coco" or "three_candidates"
    knowledge_base: KnowledgeBase
    task_ids: dict[str, int]  # task name -> 1-based position in dataset.json's task list
    images: list[EvalImage]


def dataset_knowledge_base(meta: dict[str, Any], source: str = "dataset.json") -> KnowledgeBase:
    """The knowledge base a dataset was generated with, as dataset.json recorded it."""
    tasks = tuple(Task(t["name"], tuple(t["categories"]), tuple(t["ranks"]),
                       default_noun_template(t["name"]), t["split"]) for t in meta["tasks"])
    held = tuple(c["name"] for c in meta["categories"] if c.get("held_out"))
    return KnowledgeBase(tasks, held_out_categories=held, source=source)


def load_eval_set(root: Path, split: str = "test", limit: int | None = None,
                  protocol: str = "auto") -> EvalSet:
    """The images of ``split`` with their tasks and annotations, in image-id order.

    ``limit`` keeps the first N images; ``protocol`` "auto" picks three_candidates when the
    dataset's config makes three-candidate scenes.
    """
    root = Path(root)
    meta_path = root / "dataset.json"
    if not meta_path.is_file():
        raise EvaluationError(f"{root}: not a dataset directory (no dataset.json)")
    if protocol not in PROTOCOLS:
        raise EvaluationError(f"--protocol: unknown protocol {protocol!r} (known: {', '.join(PROTOCOLS)})")
    if limit is not None and limit <= 0:
        raise EvaluationError("--limit: must be > 0")
    meta = json.loads(meta_path.read_text())
    files = sorted((root / "annotations" / split).glob("*.json"))
    if not files:
        have = sorted(p.name for p in (root / "annotations").glob("*") if p.is_dir())
        raise EvaluationError(f"{root / 'annotations' / split}: no annotation files for split "
                              f"{split!r} (this dataset has: {', '.join(have) or 'none'})")
    if protocol == "auto":
        protocol = THREE_CANDIDATES if is_three_candidate_config(meta.get("config", {})) else "coco"
    task_ids = {t["name"]: i + 1 for i, t in enumerate(meta["tasks"])}
    images = []
    for path in files:
        coco = json.loads(path.read_text())
        task = coco["info"]["task"]
        if task not in task_ids:
            raise EvaluationError(f"{path}: info.task: {task!r} is not a task of {meta_path}")
        by_image: dict[int, list[dict]] = {im["id"]: [] for im in coco["images"]}
        for annotation in coco["annotations"]:
            by_image[annotation["image_id"]].append(annotation)
        images += [EvalImage(im["id"], im["file_name"], task, task_ids[task], im["width"],
                             im["height"], by_image[im["id"]]) for im in coco["images"]]
    images.sort(key=lambda im: im.image_id)
    if limit is not None:
        images = images[:limit]
    categories = {c["id"]: c["name"] for c in meta["categories"]}
    for image in images:
        for annotation in image.annotations:
            annotation["category"] = categories[annotation["category_id"]]
    return EvalSet(root, split, protocol, dataset_knowledge_base(meta, str(meta_path)), task_ids, images)


def load_backend(name: str, checkpoint: Path | None, knowledge_base: KnowledgeBase,
                 decode: str = "auto", tiles: int = 1,
                 unseen_neighbours: int | None = None) -> AffordanceBackend:
    """The backend to evaluate: the learned model from a checkpoint (``tiles`` x ``tiles``
    sliced inference beside the whole image when above 1; ``unseen_neighbours`` seen tasks
    give an unseen task its refiner input, None for the default), or the annotation oracle."""
    if name == "oracle":
        return AnnotationOracle(knowledge_base)
    if name != "affordx":
        raise EvaluationError(f"--backend: unknown backend {name!r} (known: {', '.join(BACKENDS)})")
    if checkpoint is None:
        raise EvaluationError("--checkpoint: required for the affordx backend")
    checkpoint = Path(checkpoint)
    if not (checkpoint.is_file() or checkpoint.with_suffix(".safetensors").is_file()):
        raise EvaluationError(f"{checkpoint}: no such checkpoint file")
    from perception.affordx import AffordX, CheckpointError
    from perception.affordx.inference import DECODES, UNSEEN_NEIGHBOURS

    if decode not in DECODES:
        raise EvaluationError(f"--decode: unknown head {decode!r} (known: {', '.join(DECODES)})")
    try:
        return AffordX.from_checkpoint(
            Path(checkpoint), decode=decode, tiles=tiles,
            unseen_neighbours=UNSEEN_NEIGHBOURS if unseen_neighbours is None else unseen_neighbours)
    except CheckpointError as error:
        raise EvaluationError(str(error)) from None
    except ValueError as error:  # a head the checkpoint lacks, tiles below 1, ...
        raise EvaluationError(f"--{error}") from None


def result_entries(image: EvalImage, detections: list[Detection]) -> list[dict]:
    """COCO results entries (bbox and RLE segmentation) of one image's detections."""
    entries = []
    for d in detections:
        if d.mask.shape != (image.height, image.width):
            raise EvaluationError(f"{image.file_name}: backend returned a {d.mask.shape} mask for "
                                  f"a {image.height}x{image.width} image")
        x0, y0, x1, y1 = d.box
        entries.append({"image_id": image.image_id, "category_id": PREFERRED_CATEGORY_ID,
                        "bbox": [x0, y0, x1 - x0, y1 - y0], "score": d.score,
                        "segmentation": mask_to_rle(d.mask), "task_id": image.task_id})
    return entries


@dataclass
class _TaskTally:
    box: list[ImageMatches] = field(default_factory=list)
    mask: list[ImageMatches] = field(default_factory=list)
    positives: int = 0
    detections: int = 0


def _score_image(image: EvalImage, entries: list[dict], masks: list[np.ndarray], positive,
                 tally: _TaskTally, max_dets: int) -> float | None:
    """Match one image for boxes and masks; returns the top-1 IoU with the positives."""
    targets = [a for a in image.annotations if positive(a)]
    gt_boxes = np.array([a["bbox"] for a in targets], dtype=np.float64).reshape(-1, 4)
    shape = (image.height, image.width)
    gt_masks = np.array([rle_to_mask(a["segmentation"]) for a in targets], dtype=bool).reshape(-1, *shape)
    scores = np.array([e["score"] for e in entries], dtype=np.float64)
    det_masks = np.array(masks, dtype=bool).reshape(-1, *shape)
    det_boxes = np.array([e["bbox"] for e in entries], dtype=np.float64).reshape(-1, 4)
    tally.box.append(match_image(image.image_id, scores, box_iou_xywh(det_boxes, gt_boxes),
                                 IOU_THRESHOLD, max_dets))
    tally.mask.append(match_image(image.image_id, scores, mask_iou(det_masks, gt_masks),
                                  IOU_THRESHOLD, max_dets))
    tally.positives += len(targets)
    tally.detections += len(entries)
    return top1_iou(scores, det_masks, gt_masks) if targets else None


def _percent(value: float | None) -> float | None:
    return None if value is None else 100.0 * value


def _noun_prompts(eval_set: EvalSet, chunk: list[EvalImage]) -> list[Prompt]:
    """Each image's task with the category its positives are of named (the task's rank-1
    category where the image has none): the teacher's prompt."""
    from perception.affordx.text import noun_prompt  # loads torch: only for the learned model

    kb, positive = eval_set.knowledge_base, POSITIVES[eval_set.protocol]
    prompts = []
    for image in chunk:
        task = kb.task(image.task)
        named = [a["category"] for a in image.annotations if positive(a)]
        prompts.append(noun_prompt(task, named[0] if named else task.categories[0]))  # best first
    return prompts


def _predictions(eval_set: EvalSet, backend: AffordanceBackend, batch_size: int,
                 prompt: str = "pronoun"):
    """(image, detections) in image order; batched where the backend has ``predict_batch``."""
    def load(image: EvalImage) -> np.ndarray:
        return np.array(Image.open(eval_set.root / "images" / image.file_name).convert("RGB"))

    if isinstance(backend, AnnotationOracle):
        for image in eval_set.images:
            backend.set_objects([AnnotatedObject(a["category"], tuple(a["bbox"]),
                                                 rle_to_mask(a["segmentation"]))
                                 for a in image.annotations])
            yield image, backend.predict(load(image), image.task)
        return
    batched = getattr(backend, "predict_batch", None)
    step = batch_size if batched is not None else 1
    for start in range(0, len(eval_set.images), step):
        chunk = eval_set.images[start:start + step]
        rgbs = [load(image) for image in chunk]
        if prompt == "noun":
            outputs = batched(rgbs, [image.task for image in chunk], _noun_prompts(eval_set, chunk))
        elif batched is not None:
            outputs = batched(rgbs, [image.task for image in chunk])
        else:
            outputs = [backend.predict(rgbs[0], chunk[0].task)]
        yield from zip(chunk, outputs)


def evaluate(eval_set: EvalSet, backend: AffordanceBackend, *, progress: Callable[[int], None] | None = None,
             keep_results: bool = False, max_dets: int = MAX_DETECTIONS,
             batch_size: int = 8, prompt: str = "pronoun") -> tuple[dict, list[dict]]:
    """Run ``backend`` over ``eval_set``: (report, COCO results entries if ``keep_results``).

    Figures in the report are percentages; tasks without any positive have no AP and are
    left out of the means. ``prompt="noun"`` gives the learned model each task with the
    category of the image's positives named instead of "something" (how well a teacher
    grounds names; see ``_noun_prompts``).
    """
    if prompt not in PROMPTS:
        raise EvaluationError(f"--prompt: unknown prompt {prompt!r} (known: {', '.join(PROMPTS)})")
    if prompt == "noun" and not callable(getattr(backend, "predict_batch", None)):
        raise EvaluationError("--prompt noun: only the learned model takes noun prompts")
    positive = POSITIVES[eval_set.protocol]
    tallies: dict[str, _TaskTally] = {}
    results: list[dict] = []
    top1: list[TopOne] = []
    held = set(eval_set.knowledge_base.held_out_categories)
    started = time.perf_counter()
    for image, detections in _predictions(eval_set, backend, batch_size, prompt):
        entries = result_entries(image, detections)
        iou = _score_image(image, entries, [d.mask for d in detections], positive,
                           tallies.setdefault(image.task, _TaskTally()), max_dets)
        if iou is not None:
            targets = [a for a in image.annotations if positive(a)]
            confident = max((e["score"] for e in entries), default=0.0) >= DEFAULT_SCORE_THRESHOLD
            top1.append(TopOne(image.task, iou >= IOU_THRESHOLD,
                               any(a["category"] in held for a in targets), confident,
                               min(int(a["task_rank"]) for a in targets)))
        if keep_results:
            results += entries
        if progress is not None:
            progress(1)
    seconds = time.perf_counter() - started
    kb = eval_set.knowledge_base
    rows = []
    for task, tally in sorted(tallies.items(), key=lambda kv: eval_set.task_ids[kv[0]]):
        rows.append({
            "task_id": eval_set.task_ids[task], "task": task, "split": kb.task(task).split,
            "held_out_category": bool(held & set(kb.task(task).categories)),
            "images": len(tally.box), "positives": tally.positives, "detections": tally.detections,
            "ap50_box": _percent(average_precision(tally.box)),
            "ap50_mask": _percent(average_precision(tally.mask)),
        })
    # Means come from unrounded APs; only what is written is rounded.
    groups = {}
    for selector in SPLIT_SELECTORS:
        names = set(kb.task_names(selector))
        chosen = [r for r in rows if r["task"] in names]
        groups[selector] = {
            "tasks": len(chosen), "tasks_with_positives": sum(r["ap50_box"] is not None for r in chosen),
            "map50_box": _round(mean_defined(r["ap50_box"] for r in chosen)),
            "map50_mask": _round(mean_defined(r["ap50_mask"] for r in chosen)),
        }
    report = {
        "split": eval_set.split, "protocol": eval_set.protocol, "prompt": prompt,
        "positives": "preferred" if eval_set.protocol == "coco" else "serving",
        "iou_threshold": IOU_THRESHOLD, "max_detections": max_dets, "units": "percent",
        "images": len(eval_set.images), "detections": sum(t.detections for t in tallies.values()),
        "tasks": len(rows), "tasks_with_positives": sum(r["ap50_box"] is not None for r in rows),
        "seconds": round(seconds, 3), "images_per_s": round(len(eval_set.images) / max(seconds, 1e-9), 3),
        "map50_box": _round(mean_defined(r["ap50_box"] for r in rows)),
        "map50_mask": _round(mean_defined(r["ap50_mask"] for r in rows)),
        "groups": groups,
        "per_task": rows,
        # What was evaluated (all of the split unless --limit): recomputing elsewhere needs it.
        "image_ids": [image.image_id for image in eval_set.images],
    }
    for row in rows:
        row["ap50_box"], row["ap50_mask"] = _round(row["ap50_box"]), _round(row["ap50_mask"])
    if eval_set.protocol == THREE_CANDIDATES:
        report["top1"] = _top1_table(top1, kb)
        report["top1_threshold"] = DEFAULT_SCORE_THRESHOLD
    return report, results


def _round(value: float | None) -> float | None:
    return None if value is None else round(value, 4)


def _top1_table(top1: list[TopOne], kb: KnowledgeBase) -> dict:
    """Top-1 success (percent of images) overall, per task selector, for held-out targets and
    by the serving object's preference rank; ``success_at_threshold`` also asks the top
    detection to score at least the executor's threshold (0.7, the paper's), as the robot acts
    only on such a detection. The rank rows show whether a serving object that is not the
    task's preferred category can still pass that threshold: a score trained towards
    sqrt(1 / rank) reaches 0.71 at rank 2 and 0.58 at rank 3; ``wrong_at_threshold`` counts
    the images where the robot would act on something else."""
    def rate(items: list[TopOne]) -> dict:
        if not items:
            return {"images": 0, "success": None, "success_at_threshold": None,
                    "wrong_at_threshold": None}
        return {"images": len(items),
                "success": _round(100.0 * sum(t.hit for t in items) / len(items)),
                "success_at_threshold": _round(100.0 * sum(t.hit and t.confident for t in items)
                                               / len(items)),
                # the robot would act on something else: a top detection at the threshold off
                # the serving object (a non-serving candidate, furniture, the room)
                "wrong_at_threshold": _round(100.0 * sum(t.confident and not t.hit for t in items)
                                             / len(items))}

    table = {"all": rate(top1)}
    for selector in SPLIT_SELECTORS:
        names = set(kb.task_names(selector))
        table[selector] = rate([t for t in top1 if t.task in names])
    table["held_out_target"] = rate([t for t in top1 if t.target_held_out])
    table["rank_1_target"] = rate([t for t in top1 if t.target_rank == 1])
    table["rank_2_target"] = rate([t for t in top1 if t.target_rank == 2])
    table["rank_3_plus_target"] = rate([t for t in top1 if t.target_rank >= 3])
    return table


def write_json(path: Path, data: Any) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1 if isinstance(data, dict) else None) + "\n")
    return path
