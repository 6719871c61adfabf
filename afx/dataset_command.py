"""``afx dataset generate | stats | show``: the SimAff affordance dataset."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from afx.console import fail
from evaluation.dataset_plots import plot_dataset_stats, write_task_overlays
from systems import ScenarioError
from systems.dataset_generation import generate_dataset, load_dataset_config
from systems.room_views import generate_room_views, load_room_view_config

app = typer.Typer(help="Generate and inspect the simulated affordance dataset (SimAff, COCO format).",
                  no_args_is_help=True)


def _knowledge_base(path: str):
    from perception.knowledge import KnowledgeBaseError, load_knowledge_base

    try:
        return load_knowledge_base(Path(path) if path else None)
    except KnowledgeBaseError as error:
        fail(str(error))


@app.command("generate")
def generate(
    config: Path = typer.Option(..., "--config", "-c", help="Dataset config YAML (see assets/datasets/)."),
    out: Path = typer.Option(..., "--out", "-o", help="Dataset directory (created; an existing one resumes)."),
    num_images: int = typer.Option(None, "--num-images", "-n", help="Override the config's num_images."),
    overrides: str = typer.Option("{}", "--set", help="YAML merged over the config, e.g. '{seed: 3}'."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Render images and write COCO annotations per task; deterministic for a seed, resumable."""
    try:
        loaded = load_dataset_config(config, overrides)
    except ScenarioError as error:
        fail(str(error))
    if num_images is not None:
        if num_images <= 0:
            fail("--num-images: must be > 0")
        loaded.num_images = num_images
    kb = _knowledge_base(loaded.knowledge_base)
    console = Console(stderr=True, quiet=quiet)
    columns = (TextColumn("rendering"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=console, disable=quiet) as progress:
        task = progress.add_task("images", total=loaded.num_images)
        try:
            files = generate_dataset(out, loaded, kb, progress=lambda n: progress.advance(task, n))
        except ScenarioError as error:
            fail(str(error))
    console.print(f"{loaded.num_images} images, {len(files)} annotation files in {out}")


@app.command("room-views")
def room_views(
    config: Path = typer.Option(..., "--config", "-c", help="Room-view config YAML (assets/datasets/room_views.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Dataset directory (created; an existing one resumes)."),
    overrides: str = typer.Option("{}", "--set", help="YAML merged over the config, e.g. '{scenes: 10}'."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Render the robot's head-camera views of the scenario rooms in SimAff's format; resumable."""
    try:
        loaded = load_room_view_config(config, overrides)
    except ScenarioError as error:
        fail(str(error))
    kb = _knowledge_base(loaded.knowledge_base)
    console = Console(stderr=True, quiet=quiet)
    total = loaded.scenes * loaded.views_per_scene
    columns = (TextColumn("rendering room views"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=console, disable=quiet) as progress:
        task = progress.add_task("views", total=total)
        try:
            files = generate_room_views(out, loaded, kb, progress=lambda n: progress.advance(task, n))
        except ScenarioError as error:
            fail(str(error))
    console.print(f"{loaded.scenes} scenes, {len(files)} annotation files in {out}")


@app.command("stats")
def stats(
    directory: Path = typer.Argument(..., help="Dataset directory."),
    as_json: bool = typer.Option(False, "--json", help="Print the counts as JSON."),
) -> None:
    """Counts per split, composition type, task and category; writes DIR/stats.png."""
    from perception.datasets.simaff import dataset_stats

    if not (directory / "dataset.json").is_file():
        fail(f"{directory}: not a dataset directory (no dataset.json)")
    counts = dataset_stats(directory)
    meta = json.loads((directory / "dataset.json").read_text())
    counts["task_splits"] = {}
    for t in meta["tasks"]:
        counts["task_splits"][t["split"]] = counts["task_splits"].get(t["split"], 0) + 1
    counts["held_out_categories"] = [c["name"] for c in meta["categories"] if c["held_out"]]
    plot = plot_dataset_stats(counts, directory / "stats.png")
    if as_json:
        typer.echo(json.dumps(counts, indent=2, sort_keys=True))
        return
    console = Console()
    table = Table(title=f"{directory}: {counts['images']} images, {counts['instances']} instances")
    table.add_column("what")
    table.add_column("counts")
    table.add_row("splits (images)", ", ".join(f"{k} {v}" for k, v in sorted(counts["splits"].items())))
    total = max(1, counts["images"])
    table.add_row("compositions", ", ".join(
        f"{k} {v} ({100 * v / total:.1f} %)" for k, v in sorted(counts["compositions"].items())))
    table.add_row("tasks with images", str(len(counts["tasks"])))
    table.add_row("task splits (knowledge base)",
                  ", ".join(f"{k} {v}" for k, v in sorted(counts["task_splits"].items())))
    table.add_row("held-out categories", ", ".join(counts["held_out_categories"]) or "none")
    busiest = sorted(counts["categories"].items(), key=lambda kv: -kv[1])[:8]
    table.add_row("most frequent categories", ", ".join(f"{k} {v}" for k, v in busiest))
    console.print(table)
    console.print(f"plot: {plot}")


@app.command("show")
def show(
    directory: Path = typer.Argument(..., help="Dataset directory."),
    task: str = typer.Option(..., "--task", "-t", help="Task text, e.g. 'drink water with something'."),
    split: str = typer.Option(None, "--split", help="Only this split (train, val, test)."),
    limit: int = typer.Option(8, "--limit", help="Images to draw."),
    out: Path = typer.Option(None, "--out", help="Folder for the PNGs (default DIR/show/<task>)."),
) -> None:
    """Overlay PNGs of a task's images: serving objects green with their rank, others red."""
    if not (directory / "dataset.json").is_file():
        fail(f"{directory}: not a dataset directory (no dataset.json)")
    try:
        written = write_task_overlays(directory, task, split=split, limit=limit, out=out)
    except KeyError as error:
        fail(str(error.args[0]))
    typer.echo("\n".join(str(p) for p in written))
