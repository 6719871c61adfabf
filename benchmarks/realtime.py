"""Real-time factor of the station and per-frame render times of the head camera.

    .venv/bin/python benchmarks/realtime.py [--seconds 3] [--repeats 2]

For smoke.yaml and build_workspace.yaml, with only the head camera on at 640x480 and
10 Hz, it simulates a few seconds three ways in one process, side by side: physics only
(no camera), synchronous rendering (``output_delay: 0``, frames rendered when captured)
and asynchronous rendering (``RgbdSensorAsync``, ``output_delay: 0.05``). Render times
per image kind come from the synchronous runs. Each configuration runs ``--repeats``
times in turn and the best is reported, since these machines are shared and noisy.

A second table prices the contact model while the gripper holds something:
tabletop_grasp.yaml (the fixed arm grasps a box and lifts it), physics only, with point
contact everywhere against the default hydroelastic-with-fallback (compliant finger pads
pressing patches into rigid object hulls; every other pair stays point contact).
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from rich.console import Console
from rich.table import Table

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from systems import load_scenario  # noqa: E402
from systems.cameras import head_camera_config  # noqa: E402
from systems.layout import resolve_layout  # noqa: E402
from systems.scenario import Scenario  # noqa: E402
from systems.station import build_station  # noqa: E402

SCENARIOS = ("smoke", "build_workspace")
MODES = ("physics only", "camera sync", "camera async")
CONTACT_MODELS = ("point", "hydroelastic_with_fallback")


def _configure(scenario: Scenario, mode: str, seconds: float) -> Scenario:
    result = copy.deepcopy(scenario)
    result.simulation_duration = seconds
    if mode == "physics only":
        result.cameras = {}
        return result
    camera = head_camera_config(640, 480, 10.0)
    template = scenario.cameras.get("head")
    if template is not None:  # keep the scenario's optics and mounting, force the size/rate
        camera = copy.deepcopy(template)
        camera.width, camera.height, camera.fps = 640, 480, 10.0
    camera.output_delay = 0.05 if mode == "camera async" else 0.0
    result.cameras = {"head": camera}
    return result


def _run_once(scenario: Scenario) -> dict[str, float]:
    layout = resolve_layout(scenario, "benchmark")
    station = build_station(scenario, layout, frame_sink=lambda frame: None)
    simulator = Simulator(station.diagram)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.simulation_duration)
    wall = time.perf_counter() - start
    result = {"rtf": scenario.simulation_duration / wall, "frames": 0.0}
    recorder = station.recorders.get("head")
    if recorder is not None:
        result["frames"] = float(recorder.frames)
        for kind in ("color", "depth", "label"):
            values = getattr(recorder.times, f"{kind}_ms")[1:]  # first frame warms up VTK
            result[f"{kind}_ms"] = float(np.median(values)) if values else float("nan")
    return result


def _grasp_once(contact_model: str) -> dict[str, float]:
    """tabletop_grasp.yaml without cameras under ``contact_model``: its real-time factor
    and how far the box rose."""
    scenario = load_scenario(REPO / "scenarios" / "tabletop_grasp.yaml")
    scenario.cameras = {}
    scenario.plant_config.contact_model = contact_model
    station = build_station(scenario, resolve_layout(scenario, "benchmark"),
                            frame_sink=lambda frame: None)
    simulator = Simulator(station.diagram)
    simulator.Initialize()
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    body = station.object_body("target")
    z0 = station.plant.EvalBodyPoseInWorld(context, body).translation()[2]
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.simulation_duration)
    wall = time.perf_counter() - start
    z1 = station.plant.EvalBodyPoseInWorld(context, body).translation()[2]
    return {"rtf": scenario.simulation_duration / wall, "rise": z1 - z0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=2, help="runs per configuration")
    args = parser.parse_args()
    console = Console()
    best: dict[tuple[str, str], dict[str, float]] = {}
    for name in SCENARIOS:
        base = load_scenario(REPO / "scenarios" / f"{name}.yaml")
        for _ in range(args.repeats):
            for mode in MODES:
                console.log(f"{name}: {mode}")
                run = _run_once(_configure(base, mode, args.seconds))
                key = (name, mode)
                if key not in best or run["rtf"] > best[key]["rtf"]:
                    best[key] = run
    table = Table(title=f"Real-time factor, head camera 640x480 @ 10 Hz, {args.seconds:g} s "
                        f"simulated, best of {args.repeats}")
    for column in ("scenario", "mode", "real-time factor", "frames", "colour ms", "depth ms",
                   "label ms"):
        table.add_column(column, justify="right" if column not in ("scenario", "mode") else "left")
    for (name, mode), run in best.items():
        def ms(kind: str) -> str:
            value = run.get(f"{kind}_ms")
            return "-" if value is None or np.isnan(value) else f"{value:.1f}"

        table.add_row(name, mode, f"{run['rtf']:.2f}", f"{run['frames']:.0f}", ms("color"),
                      ms("depth"), ms("label"))
    console.print(table)
    console.print("Render times are medians over synchronous frames (the first frame, which "
                  "warms up the renderer, is left out).")

    grasp: dict[str, dict[str, float]] = {}
    for _ in range(args.repeats):
        for model in CONTACT_MODELS:
            console.log(f"tabletop_grasp: {model}")
            run = _grasp_once(model)
            if model not in grasp or run["rtf"] > grasp[model]["rtf"]:
                grasp[model] = run
    table = Table(title=f"Contact model while grasping: tabletop_grasp.yaml, physics only, "
                        f"best of {args.repeats}")
    for column in ("contact model", "real-time factor", "box rose (m)", "time vs point"):
        table.add_column(column, justify="left" if column == "contact model" else "right")
    for model, run in grasp.items():
        table.add_row(model, f"{run['rtf']:.2f}", f"{run['rise']:.3f}",
                      f"{grasp['point']['rtf'] / run['rtf']:.2f}x")
    console.print(table)


if __name__ == "__main__":
    main()
