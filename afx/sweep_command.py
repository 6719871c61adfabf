"""``afx sweep SWEEP.yaml --out DIR``: run a grid of trials, resumable, and report it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from afx.console import fail
from evaluation.executors import EXECUTORS, SweepLocked, run_sweep
from evaluation.report import write_report
from evaluation.sweep import load_sweep
from systems import ScenarioError
from systems.outcomes import STEPS

EXIT_INTERRUPTED = 130  # as a shell reports SIGINT


def sweep(
    sweep_file: Path = typer.Argument(..., help="Sweep YAML (see scenarios/grasp_trials.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Sweep directory (created; rerun to resume)."),
    workers: int = typer.Option(1, "--workers", "-j", min=1, help="Trials run at once."),
    executor: str = typer.Option("local", "--executor", help="local (worker processes) or ray."),
    address: str = typer.Option(None, "--address", help="Ray cluster address (executor ray); "
                                "none starts a local Ray on 127.0.0.1."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Run failed trials again."),
    limit: int = typer.Option(0, "--limit", min=0, help="Run at most this many unfinished "
                              "trials (0: all), e.g. to time a slice."),
    only: list[str] = typer.Option([], "--only", help="AXIS=VALUE: run only trials with this "
                                   "label (repeat; values of one axis are alternatives)."),
    cache_dir: Path = typer.Option(
        None, "--cache-dir", help="Folder for generated object meshes (default: $AFX_CACHE_DIR or ~/.cache/afx)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Run every trial of a sweep not finished yet; results append to DIR/results.jsonl.

    A killed sweep resumes where it stopped when run again with the same --out. A trial that
    crashes or times out is recorded as failed and the sweep goes on (exit code 0: failed
    trials are results; 2 for bad input). DIR/report.html, with
    summary.json and CSV files, is written at the end (or by `afx report DIR`).
    """
    console = Console(stderr=True, quiet=quiet)
    if executor not in EXECUTORS:
        fail(f"--executor: unknown executor {executor!r} (expected {' or '.join(EXECUTORS)})")
    if address and executor != "ray":
        fail("--address: only used with --executor ray")
    if cache_dir is not None:
        os.environ["AFX_CACHE_DIR"] = str(cache_dir.resolve())  # workers inherit it
    try:
        loaded = load_sweep(sweep_file, out.resolve())
    except ScenarioError as error:
        fail(str(error))
    selected: dict[str, set[str]] = {}
    axes_values = {a.name: {v.name for v in a.values} for a in loaded.config.axes}
    for item in only:
        axis, _, value = item.partition("=")
        if axis not in axes_values or value not in axes_values[axis]:
            fail(f"--only {item}: expected AXIS=VALUE with an axis and value of {sweep_file} "
                 f"(axes: {', '.join(axes_values)})")
        selected.setdefault(axis, set()).add(value)
    axes = " x ".join(f"{len(a.values)} {a.name}" for a in loaded.config.axes) or "1 trial"
    console.print(f"[bold]{sweep_file}[/]: {axes} = {len(loaded.trials)} trials -> {out} "
                  f"({executor}, {workers} worker{'s' if workers > 1 else ''})")
    with Progress(TextColumn("[progress.description]{task.description}"), BarColumn(),
                  MofNCompleteColumn(), TextColumn("failed {task.fields[failed]}"),
                  TimeElapsedColumn(), console=console, disable=quiet) as progress:
        bar = progress.add_task("trials", total=len(loaded.trials), failed=0)
        failed = {"n": 0}

        def done(spec, record) -> None:
            failed["n"] += record.get("status") != "ok"
            progress.update(bar, advance=1, failed=failed["n"])

        try:
            summary = run_sweep(loaded, out, executor=executor, workers=workers, address=address,
                                retry_failed=retry_failed, limit=limit, only=selected,
                                on_done=done,
                                on_skip=lambda n: progress.update(bar, advance=n))
        except SweepLocked as error:
            fail(str(error))
        except KeyboardInterrupt:
            fail(f"interrupted; finished trials are kept in {out / 'results.jsonl'}: rerun the "
                 "same command to resume", EXIT_INTERRUPTED)
    report = write_report(out)
    _print_rates(console, out)
    console.print(f"done: {summary.ran} trials run ({summary.failed} failed), {summary.skipped} "
                  f"already finished, in {summary.wall_time_s:.1f} s; report: {report}")


def _print_rates(console: Console, out: Path) -> None:
    """Cumulative step success per method (or overall), as summary.json has it."""
    data = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    groups = data["by_axis"].get("method") or {"all trials": data["overall"]}
    table = Table("method", "finished", *STEPS, box=None)
    for name, rates in groups.items():
        table.add_row(name, str(rates["finished"]), *(
            "—" if rates[f"{s}_rate"] is None else f"{100 * rates[f'{s}_rate']:.0f}%"
            for s in STEPS))
    console.print(table)
    subtasks = data.get("by_subtask", {})
    if any(len(tasks) > 1 for tasks in subtasks.values()):  # a trial of several sub-tasks
        table = Table("method", "sub-task", "n", *STEPS, box=None, title="per sub-task")
        for name, tasks in subtasks.items():
            for task, rates in tasks.items():
                table.add_row(name, task, str(rates["subtasks"]), *(
                    f"{100 * rates[f'{s}_rate']:.0f}%" for s in STEPS))
        console.print(table)
