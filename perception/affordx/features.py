"""On-disk cache of the frozen backbone's multi-scale features and coarse instance masks.

With both encoders frozen, the backbone runs once per image: its stride-8/16/32 maps go into
float16 ``.npy`` memory maps, together with every annotated instance's mask pooled to the
stride-8 grid. The cache directory is keyed by the dataset (seed, config, finished groups),
the split, the backbone and the input resolution, so a different dataset or size never
reuses stale features; a half-built cache (no ``complete`` marker) is rebuilt.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch.nn import functional as F

from perception.affordx.backbone import LEVEL_CHANNELS, load_pretrained_lite0
from perception.affordx.inference import image_features
from perception.datasets.simaff import ImageRecord, RecordStore, rle_to_mask

BACKBONE_NAME = "efficientnet-lite0"
CACHE_VERSION = 1


@dataclass
class CachedGroup:
    """Memory-mapped features of one scene group."""

    levels: dict[int, np.ndarray]  # stride -> [n, C, h, w] float16
    masks: np.ndarray  # [instances, h8, w8] uint8 (coverage x 255)


@dataclass
class CachedSplit:
    """The cached groups of one split and its per-image annotations.

    ``images[i]`` holds image_id, file_name, task, categories, boxes (normalised xyxy), and
    where its rows are: ``group`` (index into ``groups``), ``row`` and ``first`` (its first
    instance mask).
    """

    root: Path
    groups: list[CachedGroup]
    images: list[dict]

    def __len__(self) -> int:
        return len(self.images)

    def features(self, stride: int, indices: list[int]) -> np.ndarray:
        return np.stack([self.groups[self.images[i]["group"]].levels[stride][self.images[i]["row"]]
                         for i in indices])

    def masks(self, index: int) -> np.ndarray:
        image = self.images[index]
        first = image["first"]
        return np.asarray(self.groups[image["group"]].masks[first:first + len(image["categories"])])


def concat_splits(first: CachedSplit, second: CachedSplit) -> CachedSplit:
    """One split over both datasets' cached groups (same backbone and resolution); the images of
    ``second`` come after those of ``first``."""
    offset = len(first.groups)
    images = first.images + [{**image, "group": image["group"] + offset} for image in second.images]
    return CachedSplit(first.root, first.groups + second.groups, images)


def cache_key(data_root: Path, width: int, height: int) -> str:
    meta = json.loads((Path(data_root) / "dataset.json").read_text())
    blob = json.dumps({"seed": meta.get("seed"), "config": meta.get("config"),
                       "backbone": BACKBONE_NAME, "size": [width, height],
                       "version": CACHE_VERSION}, sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def _grid(size: int, stride: int) -> int:
    return -(-size // stride)


def split_groups(data_root: Path, split: str) -> list[int]:
    """Finished scene groups of a split, in order."""
    store = RecordStore(data_root)
    result = []
    for group in sorted(store.completed_groups()):
        with (store.root / f"group_{group:05d}.jsonl").open(encoding="utf-8") as handle:
            first = handle.readline()
        if first.strip() and json.loads(first)["split"] == split:
            result.append(group)
    return result


def load_or_build(data_root: Path, split: str, width: int, height: int, cache_root: Path,
                  device: torch.device, progress: bool = True, max_groups: int = 0,
                  batch_size: int = 16) -> CachedSplit:
    """The split's first ``max_groups`` finished groups (0: all), building missing caches."""
    data_root = Path(data_root)
    groups = split_groups(data_root, split)
    if max_groups:
        groups = groups[:max_groups]
    if not groups:
        raise ValueError(f"{data_root}: no finished images in split {split!r}")
    root = Path(cache_root) / f"{width}x{height}-{cache_key(data_root, width, height)}"
    cached, images = [], []
    for group in groups:
        directory = root / f"group_{group:05d}"
        if not (directory / "complete").is_file():
            build_group(data_root, group, width, height, directory, device, progress, batch_size)
        levels = {s: np.load(directory / f"level_{s}.npy", mmap_mode="r") for s in LEVEL_CHANNELS}
        cached.append(CachedGroup(levels, np.load(directory / "masks.npy", mmap_mode="r")))
        for row, image in enumerate(json.loads((directory / "images.json").read_text())):
            images.append({**image, "group": len(cached) - 1, "row": row})
    return CachedSplit(root, cached, images)


def build_group(data_root: Path, group: int, width: int, height: int, directory: Path,
                device: torch.device, progress: bool, batch_size: int = 16) -> None:
    store = RecordStore(data_root)
    with (store.root / f"group_{group:05d}.jsonl").open(encoding="utf-8") as handle:
        records = [ImageRecord.from_json(json.loads(line)) for line in handle if line.strip()]
    directory.mkdir(parents=True, exist_ok=True)
    n = len(records)
    maps = {s: np.lib.format.open_memmap(directory / f"level_{s}.npy", mode="w+", dtype=np.float16,
                                         shape=(n, c, _grid(height, s), _grid(width, s)))
            for s, c in LEVEL_CHANNELS.items()}
    h8, w8 = _grid(height, 8), _grid(width, 8)
    backbone = load_pretrained_lite0().to(device)
    images, masks = [], []
    bar = _progress(n, f"caching group {group} features", progress)
    for start in range(0, n, batch_size):
        chunk = records[start:start + batch_size]
        pixels = []
        for record in chunk:
            rgb = Image.open(data_root / "images" / record.file_name).convert("RGB")
            if rgb.size != (width, height):
                rgb = rgb.resize((width, height), Image.BILINEAR)
            pixels.append(np.asarray(rgb))
            boxes, categories = [], []
            for annotation in record.annotations:
                x, y, w, h = annotation.bbox
                boxes.append([x / record.width, y / record.height, (x + w) / record.width,
                              (y + h) / record.height])
                categories.append(annotation.category)
                mask = torch.from_numpy(rle_to_mask(annotation.segmentation).astype(np.float32))
                pooled = F.adaptive_avg_pool2d(mask[None, None], (h8, w8))[0, 0]
                masks.append((pooled.numpy() * 255).round().astype(np.uint8))
            images.append({"image_id": record.image_id, "file_name": record.file_name,
                           "split": record.split, "task": record.task, "categories": categories,
                           "boxes": boxes, "first": len(masks) - len(categories)})
        features = image_features(backbone, np.stack(pixels), device)
        for stride, fmap in features.items():
            maps[stride][start:start + len(chunk)] = fmap.cpu().numpy().astype(np.float16)
        bar.update(len(chunk))
    bar.close()
    for fmap in maps.values():
        fmap.flush()
    np.save(directory / "masks.npy", np.stack(masks) if masks else np.zeros((0, h8, w8), np.uint8))
    (directory / "images.json").write_text(json.dumps(images))
    (directory / "complete").write_text("ok\n")


def _progress(total: int, description: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=description, disable=not enabled, unit="img", leave=False)
