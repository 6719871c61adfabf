"""``afx evaluate``: AP@0.5 per task (boxes and masks) of a checkpoint or the oracle on a split."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from afx.console import fail

BACKENDS = ("affordx", "oracle")  # as perception.affordx.evaluate.BACKENDS, imported lazily
PROTOCOLS = ("auto", "coco", "three_candidates")


def _figure(value) -> str:
    return "-" if value is None else f"{value:.1f}"


def evaluate(
    checkpoint: Path = typer.Option(None, "--checkpoint", help="Afford-X checkpoint (.safetensors)."),
    data: Path = typer.Option(..., "--data", help="Dataset directory (afx dataset generate)."),
    split: str = typer.Option("test", "--split", help="Split to evaluate (train, val, test)."),
    json_out: Path = typer.Option(..., "--json", help="Write the figures here (JSON)."),
    predictions: Path = typer.Option(None, "--predictions", help="Also write every detection here, COCO results format with task_id."),
    limit: int = typer.Option(None, "--limit", help="Only the first N images of the split (by image id)."),
    backend: str = typer.Option("affordx", "--backend", help=f"One of {', '.join(BACKENDS)}; oracle = the annotations (upper bound)."),
    protocol: str = typer.Option("auto", "--protocol", help=f"One of {', '.join(PROTOCOLS)}; auto = three_candidates for a three-candidate dataset."),
    prompt: str = typer.Option("pronoun", "--prompt", help="pronoun (the task as written) or noun (the category of the image's positives named, as a teacher is trained)."),
    decode: str = typer.Option("auto", "--decode", help="Afford-X's output head: auto (refined when the checkpoint has the crop refiner, else dense), refined (the refiner's second look at the dense proposals), dense (the encoder's proposals) or queries (the decoder's, as in the paper)."),
    tiles: int = typer.Option(1, "--tiles", min=1, max=4, help="Afford-X sliced inference: 1 sees each image whole; N adds N x N overlapping tiles at the network's resolution (small objects; N*N+1 passes per image)."),
    unseen_neighbours: int = typer.Option(None, "--unseen-neighbours", min=0, help="Afford-X's refiner reads an unseen task as the weighted mean of its N nearest seen tasks' embeddings (default 5; 0: the task's own embedding)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar or table."),
) -> None:
    """Run a backend on every image of a split with the image's task and score it per task.

    Figures in percent: mAP@0.5 of boxes and masks over tasks, the same per task group (seen, unseen, category_seen, category_unseen = tasks of held-out categories), a per-task table, and top-1 success on three-candidate datasets.
    """
    # Imported here: perception.affordx loads torch, which other afx commands do not need.
    from perception.affordx.evaluate import EvaluationError, evaluate as run_evaluation
    from perception.affordx.evaluate import load_backend, load_eval_set, write_json

    try:
        eval_set = load_eval_set(data, split, limit, protocol)
        model = load_backend(backend, checkpoint, eval_set.knowledge_base, decode, tiles,
                             unseen_neighbours)
    except EvaluationError as error:
        fail(str(error))
    console = Console(stderr=True, quiet=quiet)
    out = Console(quiet=quiet)
    columns = (TextColumn(f"evaluating {backend}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=console, disable=quiet) as progress:
        bar = progress.add_task("images", total=len(eval_set.images))
        try:
            report, results = run_evaluation(eval_set, model, keep_results=predictions is not None,
                                             progress=lambda n: progress.advance(bar, n),
                                             prompt=prompt)
        except EvaluationError as error:
            fail(str(error))
    report = {"backend": backend, "checkpoint": str(checkpoint) if backend == "affordx" else None,
              "decode": getattr(model, "decode", None) if backend == "affordx" else None,
              "tiles": tiles if backend == "affordx" else None,
              "unseen_neighbours": getattr(model, "unseen_neighbours", None),
              "data": str(data), **report}
    write_json(json_out, report)
    if predictions is not None:
        write_json(predictions, results)
    table = Table(title=f"{data} ({split}, {report['protocol']}): {report['images']} images, "
                        f"{report['tasks_with_positives']} scored tasks")
    for column in ("tasks", "scored", "mAP@0.5 box", "mAP@0.5 mask"):
        table.add_column(column, justify="right" if column != "tasks" else "left")
    table.add_row("all", str(report["tasks_with_positives"]), _figure(report["map50_box"]),
                  _figure(report["map50_mask"]))
    for name, group in report["groups"].items():
        table.add_row(name, str(group["tasks_with_positives"]), _figure(group["map50_box"]),
                      _figure(group["map50_mask"]))
    out.print(table)
    if "top1" in report:
        out.print("top-1 success: " + ", ".join(
            f"{name} {_figure(row['success'])} % ({row['images']})" for name, row in report["top1"].items()))
        out.print(f"  with the top detection at {report['top1_threshold']} or more (what the robot acts on): " +
                  ", ".join(f"{name} {_figure(row['success_at_threshold'])} %"
                            for name, row in report["top1"].items()))
        out.print(f"  the top detection at {report['top1_threshold']} or more but off the serving object "
                  "(the robot would act on something else): " +
                  ", ".join(f"{name} {_figure(row['wrong_at_threshold'])} %"
                            for name, row in report["top1"].items()))
    out.print(f"figures: {json_out}" + (f", predictions: {predictions}" if predictions else ""))
