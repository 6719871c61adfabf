"""SimAff generation throughput at the training resolution.

    .venv/bin/python benchmarks/dataset_throughput.py [--images 400] [--config assets/datasets/simaff_train.yaml]

Generates ``--images`` images with the training config (one scene group, so one object
pool build) into a temporary folder and prints images per second for the whole run, for
rendering + annotation + writing alone, and the pool build time, with the projected time
of the full training set.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import systems.dataset_render as dataset_render  # noqa: E402
from perception.knowledge import load_knowledge_base  # noqa: E402
from systems.dataset_generation import generate_dataset, load_dataset_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=400)
    parser.add_argument("--config", type=Path, default=REPO / "assets" / "datasets" / "simaff_train.yaml")
    args = parser.parse_args()
    full = load_dataset_config(args.config)
    config = load_dataset_config(args.config, f"{{num_images: {args.images}, group_size: {args.images}}}")
    build_times: list[float] = []
    original_build = dataset_render.DatasetSceneRenderer._build

    def timed_build(self) -> None:
        start = time.perf_counter()
        original_build(self)
        build_times.append(time.perf_counter() - start)

    dataset_render.DatasetSceneRenderer._build = timed_build
    kb = load_knowledge_base()
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        generate_dataset(Path(folder), config, kb)
        total = time.perf_counter() - start
    build = sum(build_times)
    rate_all = args.images / total
    rate_render = args.images / max(1e-9, total - build)
    groups = -(-full.num_images // full.group_size)
    projected = full.num_images / rate_render + groups * build / max(1, len(build_times))
    table = Table(title=f"SimAff generation, {config.width}x{config.height}, {args.images} images, 2 cores")
    for column in ("measure", "value"):
        table.add_column(column)
    table.add_row("images / s (whole run)", f"{rate_all:.1f}")
    table.add_row("images / s (render + annotate + write)", f"{rate_render:.1f}")
    table.add_row("object pool build (s)", f"{build:.1f}")
    table.add_row(f"projected: {full.num_images} images in {groups} groups", f"{projected / 60:.1f} min")
    Console().print(table)


if __name__ == "__main__":
    main()
