"""``afx run SCENARIO --out DIR``: one episode and its report."""

from __future__ import annotations

import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from afx.console import EXIT_RUN_FAILED, fail
from evaluation import write_run_report
from systems import ScenarioError, load_scenario
from systems.episode import run_episode
from systems.layout import resolve_layout


def run(
    scenario: Path = typer.Argument(..., help="Scenario YAML file (see scenarios/)."),
    out: Path = typer.Option(..., "--out", "-o", help="Run directory to write (created)."),
    scenario_text: str = typer.Option(
        "{}", "--scenario-text", help="YAML applied on top of the file, e.g. '{simulation_duration: 1}'."
    ),
    scenario_name: str = typer.Option(
        None, "--scenario-name", help="Top-level key of the scenario when a file holds several."
    ),
    cache_dir: Path = typer.Option(
        None, "--cache-dir", help="Folder for generated object meshes (default: $AFX_CACHE_DIR or ~/.cache/afx)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Simulate a scenario headless and write its run directory and report.html."""
    console = Console(stderr=True, quiet=quiet)
    try:
        loaded = load_scenario(scenario, scenario_text=scenario_text, scenario_name=scenario_name)
        layout = resolve_layout(loaded, str(scenario), cache_dir)
    except ScenarioError as error:
        fail(str(error))
    for warning in layout.warnings:
        Console(stderr=True).print(f"warning: {warning}", markup=False, highlight=False)

    console.print(f"[bold]{scenario}[/]: {len(layout.objects)} objects, "
                  f"{len(layout.furniture)} furniture pieces, "
                  f"{loaded.simulation_duration:g} s simulated -> {out}")
    with Progress(TextColumn("[progress.description]{task.description}"), BarColumn(),
                  TextColumn("{task.completed:.1f}/{task.total:.1f} s sim"),
                  TimeElapsedColumn(), console=console, disable=quiet) as progress:
        task = progress.add_task("simulating", total=loaded.simulation_duration)
        result = run_episode(
            loaded, out, source=str(scenario), layout=layout, cache_dir=cache_dir,
            progress=lambda t, total: progress.update(task, completed=t),
        )
    report = write_run_report(out)
    if result.status != "ok":
        fail(f"run failed after {result.sim_time_s:.2f} s: {result.error} "
             f"(partial results in {out})", EXIT_RUN_FAILED)
    console.print(
        f"done: {result.sim_time_s:.2f} s simulated in {result.wall_time_s:.2f} s "
        f"(real-time factor {result.real_time_factor:.2f}), {result.frames} frames; "
        f"report: {report}"
    )
    sys.stdout.flush()
