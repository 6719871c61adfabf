"""How well do the frozen EfficientNet-Lite0 features tell SimAff's categories apart?

    .venv/bin/python benchmarks/affordx_feature_probe.py --data data/simaff [--train-groups 4]
        [--sizes 320x240,640x480] [--crop-sides 96,128] [--per-group 500] [--json OUT]

Afford-X's backbone is frozen, so whatever its features cannot separate, the small transformer
on top has to recover from context or not at all. This probe measures that ceiling without any
detector in the way: every annotated instance's features are averaged under its ground-truth
mask at strides 8, 16 and 32 (40 + 112 + 320 channels), and a linear classifier over the
categories is trained on the instances of the first ``--train-groups`` train scene groups and
scored on the first val group. SimAff draws new shapes and colours for every scene group, so
val accuracy is accuracy on object instances never seen in training. Each ``--sizes`` entry is
the backbone's input size (SimAff renders 320x240; 640x480 is the same image upsampled, and the
head camera's native size). Accuracy is reported overall and by instance area in pixels of the
dataset image, since small objects suffer most from coarse features.

``--crop-sides 96,128`` adds the crop refiner's view (perception/affordx/refiner.py): every
instance cropped from the dataset image (a square of 1.3x its box's longer side) and resampled
to S x S, probed twice: features under the crop's mask (strides 8, 16, 32 and the 1280-channel
ImageNet head) and the stride-32 mean without a mask (what a second stage that knows only the
box can use).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

AREA_BUCKETS = ((0, 500), (500, 1500), (1500, 4000), (4000, None))
LEVELS = (8, 16, 32)


def _records(data: Path, group: int, limit: int):
    from perception.datasets.simaff import ImageRecord

    path = data / "records" / f"group_{group:05d}.jsonl"
    with path.open(encoding="utf-8") as handle:
        return [ImageRecord.from_json(json.loads(line)) for line in handle if line.strip()][:limit]


def pooled_instances(data: Path, groups: list[int], size: tuple[int, int], limit: int):
    """(features [N, 472], categories, areas) of every instance in the groups' first images."""
    import numpy as np
    import torch
    from PIL import Image
    from torch.nn import functional as F

    from perception.affordx.backbone import load_pretrained_lite0
    from perception.affordx.inference import image_features
    from perception.datasets.simaff import rle_to_mask

    backbone = load_pretrained_lite0()
    features, categories, areas = [], [], []
    for group in groups:
        records = _records(data, group, limit)
        for start in range(0, len(records), 4):  # small batches: big activations page-fault
            chunk = records[start:start + 4]
            pixels = np.stack([np.asarray(Image.open(data / "images" / r.file_name).convert("RGB")
                                          .resize(size, Image.BILINEAR)) for r in chunk])
            maps = image_features(backbone, pixels, torch.device("cpu"))
            for k, record in enumerate(chunk):
                if not record.annotations:
                    continue
                masks = torch.from_numpy(np.stack([rle_to_mask(a.segmentation) for a in record.annotations])
                                         .astype(np.float32))[:, None]
                parts = []
                for stride in LEVELS:
                    fmap = maps[stride][k]  # [C, h, w]
                    weights = F.adaptive_avg_pool2d(masks, fmap.shape[-2:])[:, 0]  # [n, h, w]
                    weights = torch.where(weights.sum((1, 2), keepdim=True) > 0, weights, torch.ones_like(weights))
                    parts.append(torch.einsum("chw,nhw->nc", fmap, weights) / weights.sum((1, 2))[:, None])
                features.append(torch.cat(parts, 1))
                categories += [a.category for a in record.annotations]
                areas += [a.area for a in record.annotations]
    return torch.cat(features), categories, np.array(areas)


CROP_CONTEXT = 1.3


def pooled_crops(data: Path, groups: list[int], side: int, limit: int):
    """({"masked": [N, 1752], "mean32": [N, 320]}, categories, areas) of every instance's crop."""
    import numpy as np
    import torch
    from PIL import Image
    from torch.nn import functional as F

    from perception.affordx.backbone import EfficientNetLite0, load_pretrained_lite0
    from perception.datasets.simaff import rle_to_mask

    backbone = load_pretrained_lite0()
    masked, mean32, categories, areas = [], [], [], []
    for group in groups:
        for record in _records(data, group, limit):
            if not record.annotations:
                continue
            image = Image.open(data / "images" / record.file_name).convert("RGB")
            crops, masks = [], []
            for annotation in record.annotations:
                x, y, w, h = annotation.bbox
                half = max(w, h) * CROP_CONTEXT / 2 + 2
                window = tuple(int(round(v)) for v in (x + w / 2 - half, y + h / 2 - half,
                                                       x + w / 2 + half, y + h / 2 + half))
                crops.append(np.asarray(image.crop(window).resize((side, side), Image.BILINEAR)))
                mask = Image.fromarray(rle_to_mask(annotation.segmentation).astype(np.uint8) * 255)
                masks.append(np.asarray(mask.crop(window).resize((side, side), Image.BILINEAR)) / 255.0)
            weights = torch.from_numpy(np.stack(masks)).float()[:, None]
            with torch.inference_mode():
                maps = backbone.features(EfficientNetLite0.normalize(
                    torch.from_numpy(np.stack(crops)).permute(0, 3, 1, 2)))
                maps["head"] = F.relu6(backbone._bn1(backbone._conv_head(maps[32])))

                def under_mask(fmap):
                    w = F.adaptive_avg_pool2d(weights, fmap.shape[-2:])[:, 0] + 1e-6
                    return torch.einsum("nchw,nhw->nc", fmap, w) / w.sum((1, 2))[:, None]

                masked.append(torch.cat([under_mask(maps[k]) for k in (8, 16, 32, "head")], 1))
                mean32.append(maps[32].mean((2, 3)))
            categories += [a.category for a in record.annotations]
            areas += [a.area for a in record.annotations]
    return {"masked": torch.cat(masked), "mean32": torch.cat(mean32)}, categories, np.array(areas)


def linear_probe(train, test, iterations: int = 500, weight_decay: float = 1e-4):
    """Train accuracy, and test predictions against test labels, of a softmax classifier."""
    import torch
    from torch.nn import functional as F

    x_train, y_train = train
    x_test, y_test = test
    names = sorted(set(y_train) | set(y_test))
    index = {c: i for i, c in enumerate(names)}
    labels_train = torch.tensor([index[c] for c in y_train])
    labels_test = torch.tensor([index[c] for c in y_test])
    mean, std = x_train.mean(0), x_train.std(0) + 1e-5
    x_train, x_test = (x_train - mean) / std, (x_test - mean) / std
    torch.manual_seed(0)
    classifier = torch.nn.Linear(x_train.shape[1], len(names))
    optimiser = torch.optim.Adam(classifier.parameters(), 1e-2, weight_decay=weight_decay)
    for _ in range(iterations):
        optimiser.zero_grad()
        F.cross_entropy(classifier(x_train), labels_train).backward()
        optimiser.step()
    with torch.no_grad():
        train_accuracy = float((classifier(x_train).argmax(1) == labels_train).float().mean())
        correct = (classifier(x_test).argmax(1) == labels_test).numpy()
    return train_accuracy, correct


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO / "data" / "simaff")
    parser.add_argument("--train-groups", type=int, default=4)
    parser.add_argument("--per-group", type=int, default=500, help="Images read per scene group.")
    parser.add_argument("--sizes", default="320x240,640x480")
    parser.add_argument("--crop-sides", default="", help="Also probe instance crops at these sides, e.g. 96,128.")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()

    import torch
    from rich.console import Console
    from rich.table import Table

    from perception.affordx.features import split_groups

    torch.set_num_threads(1)
    train_groups = split_groups(args.data, "train")[:args.train_groups]
    val_groups = split_groups(args.data, "val")[:1]
    if not train_groups or not val_groups:
        sys.exit(f"error: {args.data}: needs finished train and val scene groups (afx dataset generate)")
    results = []

    def record(label: str, train, val, area, started: float) -> None:
        train_accuracy, correct = linear_probe(train, val)
        buckets = {}
        for low, high in AREA_BUCKETS:
            chosen = (area >= low) & (area < (high or float("inf")))
            name = f"{low}-{high}" if high else f">={low}"
            buckets[name] = {"instances": int(chosen.sum()),
                             "accuracy": float(correct[chosen].mean()) if chosen.any() else None}
        results.append({"input": label, "train_groups": train_groups, "val_group": val_groups[0],
                        "train_instances": len(train[1]), "val_instances": len(val[1]),
                        "train_accuracy": train_accuracy, "val_accuracy": float(correct.mean()),
                        "val_by_area": buckets, "seconds": round(time.perf_counter() - started, 1)})

    for text in filter(None, args.sizes.split(",")):
        width, height = (int(v) for v in text.lower().split("x"))
        started = time.perf_counter()
        train = pooled_instances(args.data, train_groups, (width, height), args.per_group)
        x_val, y_val, area = pooled_instances(args.data, val_groups, (width, height), args.per_group)
        record(f"{width}x{height}", train[:2], (x_val, y_val), area, started)
    for text in filter(None, args.crop_sides.split(",")):
        side, started = int(text), time.perf_counter()
        train, y_train, _ = pooled_crops(args.data, train_groups, side, args.per_group)
        val, y_val, area = pooled_crops(args.data, val_groups, side, args.per_group)
        for kind in ("masked", "mean32"):
            record(f"crop {side}x{side}, {kind}", (train[kind], y_train), (val[kind], y_val), area, started)

    table = Table(title=f"Linear probe on frozen features (train groups {train_groups}, "
                        f"val group {val_groups[0]})")
    for column in ("backbone input", "train inst.", "train acc.", "val inst.", "val acc.",
                   *(f"val, area {b}" for b in results[0]["val_by_area"]), "s"):
        table.add_column(column, justify="right")
    for row in results:
        table.add_row(row["input"], str(row["train_instances"]), f"{100 * row['train_accuracy']:.1f} %",
                      str(row["val_instances"]), f"{100 * row['val_accuracy']:.1f} %",
                      *(f"{100 * b['accuracy']:.1f} % ({b['instances']})" if b["accuracy"] is not None else "-"
                        for b in row["val_by_area"].values()), f"{row['seconds']:.0f}")
    Console(width=160).print(table)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
