"""What would a learned backend choose on the executor's own head-camera frames?

    .venv/bin/python benchmarks/affordx_head_frames.py RUNS [--checkpoint CKPT] [--every 5]
        [--threshold 0.7] [--tiles N] [--json OUT]

``RUNS`` is a run directory or a sweep directory (every trial under ``trials/``). Runs record
each head frame with its depth and label images (``frames/head_NNNN.npz``), the task asked at
that frame (``perception`` events) and what every label is (``labels.json``). Every
``--every``-th perceived frame goes through the model again, and its top detection at the
threshold or above goes through the executor's self-filter (``off_the_robot``). That detection
is judged by what the renderer's labels put under its mask: a serving object (the knowledge
base's rank for the frame's task), another object, or furniture, wall or floor. The counts are
binned by the camera's distance to the detection (median depth under its mask). Also counted:
frames with no detection at the threshold although a serving object shows at least 100 px.

For each top detection on an object it also reports how much of that object's pixels the
mask covers, as the model gives it and as the executor mends it for the pick
(``perception/mask_completion.py``: grown from its largest depth-continuous surface, off
furniture, walls, floor and the robot, judged here by the labels), and how many pixels of
anything else but furniture the growth added.

This is the executor's decision problem with the driving taken out, so changes to the model
can be compared on identical frames. The frames come from whatever runs you point it at; do
not tune on the runs you report.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

BANDS = ((0.0, 1.0), (1.0, 1.5), (1.5, 2.0), (2.0, float("inf")))
OUTCOMES = ("serving object", "another object", "furniture, wall or floor")
MIN_VISIBLE = 100  # px of a serving object that count as "it was in view"


def _band(distance: float) -> str:
    for low, high in BANDS:
        if low <= distance < high:
            return f"{low:.1f}-{high:.1f} m" if high != float("inf") else f"over {low:.1f} m"
    return "unknown"


def _trials(root: Path) -> list[Path]:
    if (root / "events.jsonl").is_file():
        return [root]
    trials = sorted(p for p in (root / "trials").glob("*") if (p / "events.jsonl").is_file())
    if not trials:
        raise SystemExit(f"{root}: no run (events.jsonl) and no sweep trials/ under it")
    return trials


def _head_intrinsics(trial: Path):
    from systems import load_scenario
    from systems.cameras import camera_intrinsics

    return camera_intrinsics(load_scenario(trial / "scenario.yaml").cameras["head"])


def judge(model, trials: list[Path], every: int, threshold: float, kb) -> dict:
    import numpy as np

    from perception.affordance import off_the_robot
    from perception.mask_completion import complete_mask
    from perception.pointcloud import depth_to_cloud

    bands: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    totals = collections.Counter()
    coverage: dict[str, list[float]] = {"as given": [], "mended": [], "added elsewhere px": []}
    for trial in trials:
        labels = {int(k): v for k, v in json.loads((trial / "labels.json").read_text()).items()}
        robot_ids = [k for k, v in labels.items() if v["kind"] == "robot"]
        fixed_ids = [k for k, v in labels.items() if v["kind"] in ("furniture", "room")]
        intrinsics = _head_intrinsics(trial)
        tasks = {}
        for line in (trial / "events.jsonl").read_text().splitlines():
            event = json.loads(line)
            if event.get("event") == "perception":
                tasks[event["frame"]] = event["task"]
        frames = sorted(p for p in (trial / "frames").glob("head_*.npz")
                        if int(p.stem.split("_")[1]) in tasks)
        for path in frames[::every]:
            task = tasks[int(path.stem.split("_")[1])]
            data = np.load(path)
            label = data["label"]
            serving = [k for k, v in labels.items()
                       if v["kind"] == "object" and kb.rank(task, v["category"])]
            totals["frames"] += 1
            in_view = any((label == k).sum() >= MIN_VISIBLE for k in serving)
            totals["serving object in view"] += in_view
            detections = [d for d in off_the_robot(model.predict(data["rgb"], task),
                                                   np.isin(label, robot_ids))
                          if d.score >= threshold and d.mask.any()]
            if not detections:
                totals["nothing at the threshold"] += 1
                totals["nothing at the threshold, a serving object in view"] += in_view
                continue
            top = detections[0]
            ids, counts = np.unique(label[top.mask], return_counts=True)
            info = labels.get(int(ids[np.argmax(counts)]), {"kind": "room"})
            if info["kind"] != "object":
                outcome = OUTCOMES[2]
            elif kb.rank(task, info["category"]):
                outcome = OUTCOMES[0]
            else:
                outcome = OUTCOMES[1]
            bands[_band(float(np.median(data["depth"][top.mask])))][outcome] += 1
            if info["kind"] == "object":
                truth = label == int(ids[np.argmax(counts)])
                fixed = np.isin(label, fixed_ids) | np.isin(label, robot_ids)
                points = depth_to_cloud(data["depth"], intrinsics).as_image(*label.shape)
                mended = complete_mask(top.mask, points, ~fixed)
                coverage["as given"].append(float((top.mask & truth).sum() / truth.sum()))
                coverage["mended"].append(float((mended & truth).sum() / truth.sum()))
                coverage["added elsewhere px"].append(int((mended & ~truth & ~fixed
                                                           & ~top.mask).sum()))
    return {"totals": dict(totals), "bands": {k: dict(v) for k, v in bands.items()},
            "mask_coverage": coverage}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--checkpoint", type=Path, default=None, help="default: the shipped one")
    parser.add_argument("--every", type=int, default=5)
    parser.add_argument("--threshold", type=float, default=0.7)
    parser.add_argument("--tiles", type=int, default=1,
                        help="sliced inference: N x N tiles beside the whole frame (1: none)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    import torch
    from rich.console import Console
    from rich.table import Table

    from perception.affordx import DEFAULT_CHECKPOINT, AffordX
    from perception.knowledge import load_knowledge_base

    torch.set_num_threads(1)
    checkpoint = args.checkpoint or DEFAULT_CHECKPOINT
    model = AffordX.from_checkpoint(checkpoint, tiles=max(1, args.tiles))
    result = judge(model, _trials(args.runs), max(1, args.every), args.threshold, load_knowledge_base())
    result["checkpoint"], result["runs"], result["tiles"] = str(checkpoint), str(args.runs), model.tiles
    table = Table(title=f"top detection at {args.threshold} or more, off the robot ({checkpoint}, "
                        f"tiles {model.tiles})")
    table.add_column("camera to detection")
    for outcome in OUTCOMES:
        table.add_column(outcome, justify="right")
    for low, high in BANDS:
        name = _band(low)
        table.add_row(name, *(str(result["bands"].get(name, {}).get(o, 0)) for o in OUTCOMES))
    console = Console()
    console.print(table)
    for key, value in result["totals"].items():
        console.print(f"{key}: {value}")
    import numpy as np

    shares = result["mask_coverage"]
    masks = Table(title=f"share of its object's pixels under the top detection's mask "
                        f"({len(shares['as given'])} detections on an object)")
    for column in ("mask", "median", "10th percentile", "under 80 %",
                   "grew onto anything else (largest, px)"):
        masks.add_column(column, justify="right" if column != "mask" else "left")
    for name in ("as given", "mended"):
        values = np.array(shares[name]) if shares[name] else np.zeros(1)
        grew = [n for n in shares["added elsewhere px"] if n > 0]
        added = f"{len(grew)} ({max(grew, default=0)})" if name == "mended" else "-"
        masks.add_row(name, f"{np.median(values):.2f}", f"{np.percentile(values, 10):.2f}",
                      f"{np.mean(values < 0.8):.0%}", added)
    console.print(masks)
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
