"""``afx map SCENARIO --out DIR``: drive the scenario's tour, map the room, score the map."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from afx.console import EXIT_RUN_FAILED, fail
from evaluation.mapping_report import write_mapping_run
from systems import ScenarioError, load_scenario
from systems.layout import resolve_layout
from systems.mapping import run_mapping_tour, slam_settings


def map_scenario(
    scenario: Path = typer.Argument(..., help="Scenario YAML with `mapping: !SlamMapping` (see scenarios/mapping_tour.yaml)."),
    out: Path = typer.Option(..., "--out", "-o", help="Run directory to write (created)."),
    scenario_text: str = typer.Option(
        "{}", "--scenario-text", help="YAML applied on top of the file, e.g. '{simulation_duration: 10}'."
    ),
    cache_dir: Path = typer.Option(
        None, "--cache-dir", help="Folder for generated object meshes (default: $AFX_CACHE_DIR or ~/.cache/afx)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Map a room: KISS-ICP + wheel odometry + loop closures in a GTSAM pose graph.

    Writes metrics.json (trajectory errors of wheel odometry, KISS-ICP alone and the fused
    graph; occupancy IoU; throughput), map.ply, occupancy.png and plots under images/.
    """
    console = Console(stderr=True, quiet=quiet)
    try:
        loaded = load_scenario(scenario, scenario_text=scenario_text)
        slam_settings(loaded, str(scenario))
        layout = resolve_layout(loaded, str(scenario))
    except ScenarioError as error:
        fail(str(error))
    console.print(f"[bold]{scenario}[/]: mapping a {loaded.simulation_duration:g} s tour -> {out}")
    with Progress(TextColumn("[progress.description]{task.description}"), BarColumn(),
                  TextColumn("{task.completed:.1f}/{task.total:.1f} s sim"),
                  TimeElapsedColumn(), console=console, disable=quiet) as progress:
        task = progress.add_task("mapping", total=loaded.simulation_duration)
        try:
            tour = run_mapping_tour(loaded, source=str(scenario), layout=layout, cache_dir=cache_dir,
                                    progress=lambda t, total: progress.update(task, completed=t))
        except ScenarioError as error:
            fail(str(error))
    metrics = write_mapping_run(out, tour, str(scenario))
    if tour.status != "ok":
        fail(f"mapping failed after {tour.sim_time_s:.2f} s: {tour.error} "
             f"(partial results in {out})", EXIT_RUN_FAILED)
    ate = metrics.get("ate_rmse_m", {})
    drift = metrics.get("drift_percent", {})
    console.print(
        f"done: {metrics['frames']} frames, {metrics.get('path_length_m', 0):.1f} m; ATE wheel "
        f"{100 * ate.get('wheel_odometry', float('nan')):.1f} cm, KISS-ICP "
        f"{100 * ate.get('kiss_icp', float('nan')):.1f} cm, fused {100 * ate.get('fused', float('nan')):.2f} cm "
        f"(drift {drift.get('fused', float('nan')):.2f} %); occupancy IoU "
        f"{metrics.get('occupancy_iou', float('nan')):.3f}; {metrics.get('mapping_frames_per_s', 0):.1f} "
        f"frames/s; {out / 'metrics.json'}", highlight=False)
