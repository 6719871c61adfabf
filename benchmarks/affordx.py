"""Afford-X inference cost on 2 CPU cores: parameters, frames per second and peak RSS of predict.

    .venv/bin/python benchmarks/affordx.py [--checkpoint CKPT] [--frames 30] [--image PNG] [--json OUT]

Measures ``AffordX.predict(rgb, task)`` at the head camera's 640x480 (the resolution the runs
use; the model resizes to its input and its masks back) and at the model's own input size.
Each resolution runs in a fresh subprocess with ``torch.set_num_threads(2)``, so its peak RSS
(``ru_maxrss``) is that of loading the model and predicting, nothing else. A third run with one
thread reports CPU time per frame, which on a shared machine says what an idle core does
(wall time there includes waiting for a core). Without the shipped
checkpoint (assets/affordx/slim.safetensors) the slim config is built with random weights,
and the table says so: speed and memory do not depend on the weights' values, but a random
model keeps a different number of detections above its score floor.
A last run times sliced inference (2 x 2 tiles beside the whole frame, ``perception.tiles: 2``).
Targets (issue 4): >= 10 FPS, <= 30M trainable parameters, <= 1.5 GB peak RSS.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

TASK = "drink water with something"
HEAD_CAMERA = (640, 480)
TARGETS = {"fps": 10.0, "trainable_params_m": 30.0, "peak_rss_gb": 1.5}


def _test_image(path: Path | None, width: int, height: int):
    """A rendered three-candidate scene if one is around (resized), else a synthetic gradient."""
    import numpy as np
    from PIL import Image

    candidates = [path] if path else sorted((REPO / "data" / "three_candidates").glob("images/test/*.png"))[:1]
    for candidate in candidates:
        if candidate and candidate.is_file():
            return np.asarray(Image.open(candidate).convert("RGB").resize((width, height), Image.BILINEAR)), str(candidate)
    y, x = np.mgrid[0:height, 0:width]
    rgb = np.stack([x * 255 // width, y * 255 // height, (x + y) * 127 // (width + height)], -1)
    return rgb.astype(np.uint8), "synthetic gradient"


def _random_checkpoint(folder: Path) -> Path:
    """The slim config with random weights, saved the way training saves checkpoints."""
    import torch

    from perception.affordx.checkpoint import Checkpoint, save_checkpoint
    from perception.affordx.config import SIZES
    from perception.affordx.model import AffordXNet

    torch.manual_seed(0)
    net = AffordXNet(SIZES["slim"])
    path, _ = save_checkpoint(folder / "random_slim", Checkpoint(SIZES["slim"], net.state_dict(), {}))
    return path


def worker(checkpoint: Path, width: int, height: int, frames: int, image: Path | None,
           threads: int, decode: str = "auto", tiles: int = 1) -> dict:
    """Runs in the fresh subprocess: load, warm up, time ``frames`` predictions."""
    import torch

    torch.set_num_threads(threads)
    from perception.affordx import AffordX

    started = time.perf_counter()
    model = AffordX.from_checkpoint(checkpoint, decode=decode, tiles=tiles)
    load_s = time.perf_counter() - started
    rgb, source = _test_image(image, width, height)
    for _ in range(3):
        model.predict(rgb, TASK)
    times, cpu, kept = [], [], 0
    for _ in range(frames):
        t0, c0 = time.perf_counter(), time.process_time()
        kept = len(model.predict(rgb, TASK))
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    net = model.net
    refiner = sum(p.numel() for p in model.refiner.parameters()) if model.refiner is not None else 0
    trainable = sum(p.numel() for p in net.parameters() if p.requires_grad) + refiner
    frozen = {"backbone": sum(p.numel() for p in model.backbone.parameters()),
              "text": sum(p.numel() for p in model.text._model.parameters())}
    if not model.config.backbone_frozen:
        trainable += frozen["backbone"]
    if not model.config.text_frozen:
        trainable += frozen["text"]
    median = sorted(times)[len(times) // 2]
    return {
        "width": width, "height": height, "frames": frames, "image": source,
        "fps_median": 1.0 / median, "fps_mean": frames / sum(times), "ms_median": 1000 * median,
        # CPU seconds per frame. With one thread this is the work of a frame, whatever else
        # runs on the machine (with two, idle OpenMP threads spin and inflate it).
        "cpu_ms_median": 1000 * sorted(cpu)[len(cpu) // 2],
        "detections": kept, "load_s": load_s,
        "trainable_params": trainable,
        "total_params": sum(p.numel() for p in net.parameters()) + refiner + frozen["backbone"] + frozen["text"],
        "frozen_params": frozen,
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2,
        "threads": torch.get_num_threads(),
        "input_size": [model.config.input_width, model.config.input_height],
        "decode": model.decode, "has_refiner": model.refiner is not None, "tiles": tiles,
    }


def _run_worker(checkpoint: Path, width: int, height: int, frames: int, image: Path | None,
                threads: int = 2, decode: str = "auto", tiles: int = 1) -> dict:
    command = [sys.executable, __file__, "--worker", "--checkpoint", str(checkpoint),
               "--width", str(width), "--height", str(height), "--frames", str(frames),
               "--threads", str(threads), "--decode", decode, "--tiles", str(tiles)]
    if image:
        command += ["--image", str(image)]
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), MKL_NUM_THREADS=str(threads), HF_HUB_OFFLINE="1")
    result = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    if result.returncode != 0:
        raise SystemExit(f"benchmark worker failed ({width}x{height}):\n{result.stderr[-2000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", type=Path, default=None,
                        help="default: the shipped checkpoint, or random slim weights if absent")
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--image", type=Path, default=None, help="picture to predict on (resized)")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--width", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--height", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--threads", type=int, default=2, help=argparse.SUPPRESS)
    parser.add_argument("--decode", default="auto", help=argparse.SUPPRESS)
    parser.add_argument("--tiles", type=int, default=1, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args.checkpoint, args.width, args.height, args.frames, args.image,
                                args.threads, args.decode, args.tiles)))
        return

    from rich.console import Console
    from rich.table import Table

    from perception.affordx.inference import DEFAULT_CHECKPOINT

    with tempfile.TemporaryDirectory() as folder:
        checkpoint, weights = args.checkpoint, "given checkpoint"
        if checkpoint is not None and checkpoint.resolve() == DEFAULT_CHECKPOINT.resolve():
            weights = "shipped checkpoint"
        elif checkpoint is None and DEFAULT_CHECKPOINT.is_file():
            checkpoint, weights = DEFAULT_CHECKPOINT, "shipped checkpoint"
        elif checkpoint is None:
            checkpoint, weights = _random_checkpoint(Path(folder)), "RANDOM slim weights (no shipped checkpoint yet)"
        runs = []
        for size in (HEAD_CAMERA, None):
            if size is None:
                input_size = tuple(runs[0]["input_size"])
                if input_size == HEAD_CAMERA:
                    break
                size = input_size
            runs.append(_run_worker(checkpoint, size[0], size[1], args.frames, args.image))
        # The machine is shared: one thread's CPU time per frame says what an idle core does.
        single = _run_worker(checkpoint, *HEAD_CAMERA, args.frames, args.image, threads=1)
        # with the refiner, the cost of its second look: the dense decode in the same run
        dense = (_run_worker(checkpoint, *HEAD_CAMERA, args.frames, args.image, decode="dense")
                 if runs[0]["has_refiner"] else None)
        # sliced inference as the executor can run it (perception.tiles: 2): 5 passes a frame
        tiled = _run_worker(checkpoint, *HEAD_CAMERA, max(3, args.frames // 3), args.image, tiles=2)
    load = os.getloadavg()[0]
    first = runs[0]
    table = Table(title=f"Afford-X predict ({first['decode']} decode), {weights}, {first['threads']} threads, "
                        f"load average {load:.1f} on {os.cpu_count()} cores")
    for column in ("measure", "value", "target"):
        table.add_column(column)
    table.add_row("trainable parameters", f"{first['trainable_params'] / 1e6:.2f} M",
                  f"<= {TARGETS['trainable_params_m']:.0f} M")
    table.add_row("total parameters (incl. frozen encoders)", f"{first['total_params'] / 1e6:.2f} M "
                  f"(backbone {first['frozen_params']['backbone'] / 1e6:.2f} M, text "
                  f"{first['frozen_params']['text'] / 1e6:.2f} M)", "")
    for run in runs:
        label = f"{run['width']}x{run['height']}"
        table.add_row(f"FPS at {label} (median of {run['frames']}; mean)",
                      f"{run['fps_median']:.1f} ({run['fps_mean']:.1f}); {run['ms_median']:.0f} ms",
                      f">= {TARGETS['fps']:.0f}")
        table.add_row(f"peak RSS at {label}", f"{run['peak_rss_gb']:.2f} GB",
                      f"<= {TARGETS['peak_rss_gb']} GB")
    table.add_row(f"1 thread at {HEAD_CAMERA[0]}x{HEAD_CAMERA[1]}: CPU time per frame",
                  f"{single['cpu_ms_median']:.0f} ms (one idle core: {1000 / single['cpu_ms_median']:.1f} FPS; "
                  f"wall {single['ms_median']:.0f} ms here)", f">= {TARGETS['fps']:.0f} FPS")
    if dense is not None:
        table.add_row(f"dense decode at {HEAD_CAMERA[0]}x{HEAD_CAMERA[1]} (no refiner; same run)",
                      f"{dense['fps_median']:.1f} FPS; {dense['ms_median']:.0f} ms "
                      f"(the refiner adds {first['ms_median'] - dense['ms_median']:.0f} ms)", "")
    table.add_row(f"2 x 2 tiles + whole frame at {HEAD_CAMERA[0]}x{HEAD_CAMERA[1]} (perception.tiles: 2)",
                  f"{tiled['fps_median']:.1f} FPS; {tiled['ms_median']:.0f} ms; peak RSS "
                  f"{tiled['peak_rss_gb']:.2f} GB", "")
    table.add_row("image", f"{first['image']}; {first['detections']} detections kept", "")
    Console().print(table)
    if args.json:
        args.json.write_text(json.dumps({"weights": weights, "checkpoint": str(checkpoint),
                                         "load_average": load, "runs": runs, "single_thread": single,
                                         "dense_decode": dense, "tiled": tiled},
                                        indent=1) + "\n")


if __name__ == "__main__":
    main()
