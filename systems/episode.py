"""One episode: build the station, simulate the scenario's duration, record frames and metrics.

In this release the robot follows the scenario's joint-space motion (or holds its pose);
the task executor replaces that command source in a later release. The function never
raises for a failure during simulation: it records it and returns, so the run directory
keeps what was produced up to that point.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from systems.cameras import CameraFrame
from systems.layout import Layout, resolve_layout
from systems.executor import Executor, build_executor, decomposed_subtasks
from systems.run_directory import RunDirectory
from systems.scenario import Scenario, dump_scenario, runs_executor
from systems.station import Station, build_station

ProgressCallback = Callable[[float, float], None]  # (sim time now, sim time total)
PROGRESS_CHUNK_S = 0.1


@dataclass
class EpisodeResult:
    """What metrics.json holds; field names are part of the run-directory format."""

    status: str  # "ok" or "failed"
    sim_time_s: float
    wall_time_s: float
    build_time_s: float
    real_time_factor: float
    frames: int
    cameras: dict[str, dict[str, float]] = field(default_factory=dict)
    saved_frames: list[dict] = field(default_factory=list)
    objects: int = 0
    error: str = ""
    # The executor's goal outcome (systems.outcomes.GoalOutcome.to_json(); "stopped_at"
    # names the sub-task a failed run stopped in); empty when no executor ran.
    goal: dict = field(default_factory=dict)
    # Joints, layout and replay files written by systems/replay.py (name -> file).
    recorded: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict:
        return asdict(self)


class _FrameSaver:
    """Decides which frames become files: every n-th, or the first and the last."""

    def __init__(self, run: RunDirectory, stride: int):
        self._run = run
        self._stride = stride
        self.saved: list[dict] = []
        self._last: dict[str, CameraFrame] = {}

    def __call__(self, frame: CameraFrame) -> None:
        keep = frame.index == 0 or (self._stride > 0 and frame.index % self._stride == 0)
        if keep:
            self._save(frame)
        else:
            self._last[frame.camera] = frame
        if keep:
            self._last.pop(frame.camera, None)

    def _save(self, frame: CameraFrame) -> None:
        paths = self._run.save_frame(frame)
        record = {"camera": frame.camera, "index": frame.index, "time": frame.time, **paths}
        self.saved.append(record)
        self._run.event("frame", **record)

    def save(self, frame: CameraFrame) -> None:
        """Save this frame whatever its index (the executor's on-demand renders)."""
        self._save(frame)

    def flush(self) -> None:
        for frame in self._last.values():
            self._save(frame)
        self._last.clear()


def write_labels(run: RunDirectory, station: Station) -> None:
    run.write_json("labels.json", {str(k): asdict(v) for k, v in sorted(station.labels.items())})


def _save_recording(run: RunDirectory, station: Station, simulator: Simulator | None,
                    scenario: Scenario) -> dict[str, str]:
    """Joints, layout and replay files; a failure here is an event, never a lost run."""
    try:
        context = simulator.get_context() if simulator is not None else None
        return station.recording.save(run, context, station.layout, scenario.room)
    except Exception as error:
        run.event("error", error=f"recording not saved: {type(error).__name__}: {error}")
        return {}


def run_episode(
    scenario: Scenario,
    out_dir: Path,
    *,
    source: str = "<scenario>",
    layout: Layout | None = None,
    progress: ProgressCallback | None = None,
    cache_dir: Path | None = None,
) -> EpisodeResult:
    """Simulate one episode into ``out_dir``; ScenarioError propagates, sim failures don't."""
    layout = layout if layout is not None else resolve_layout(scenario, source)
    run = RunDirectory(out_dir)
    run.write_text("scenario.yaml", dump_scenario(scenario))
    run.event("episode_start", source=source, duration=scenario.simulation_duration)
    saver = _FrameSaver(run, scenario.output.frame_stride)
    started = time.perf_counter()
    result = EpisodeResult("failed", 0.0, 0.0, 0.0, 0.0, 0, objects=len(layout.objects))
    station: Station | None = None
    simulator: Simulator | None = None
    executor: Executor | None = None
    try:
        executes = runs_executor(scenario)  # frames then render on demand, not at fps
        station = build_station(scenario, layout, frame_sink=None if executes else saver,
                                cache_dir=cache_dir, source=source)
        write_labels(run, station)
        simulator = Simulator(station.diagram)
        ApplySimulatorConfig(scenario.simulator_config, simulator)
        station.recording.start()
        simulator.Initialize()
        result.build_time_s = time.perf_counter() - started
        run.event("station_built", build_time_s=result.build_time_s, objects=len(layout.objects))
        wall_start = time.perf_counter()
        end = scenario.simulation_duration
        try:
            if executes:
                executor = build_executor(scenario, station, simulator, run, source=source,
                                          save_frame=saver.save, progress=progress)
                executor.run(decomposed_subtasks(scenario, run, layout, source))
                result.status = "ok"
            t = simulator.get_context().get_time()
            while not executes and t < end - 1e-9:
                t = min(end, t + PROGRESS_CHUNK_S)
                simulator.AdvanceTo(t)
                if progress is not None:
                    progress(t, end)
            result.status = "ok"
        finally:
            result.wall_time_s = time.perf_counter() - wall_start
            result.sim_time_s = simulator.get_context().get_time()
    except Exception as error:  # recorded, never lost: the run keeps what it produced
        result.error = f"{type(error).__name__}: {error}"
        run.event("error", error=result.error, traceback=traceback.format_exc(limit=8))
    finally:
        saver.flush()
        if station is not None and station.recording is not None:
            result.recorded = _save_recording(run, station, simulator, scenario)
        if result.wall_time_s > 0:
            result.real_time_factor = result.sim_time_s / result.wall_time_s
        if station is not None:
            for name, recorder in station.recorders.items():
                result.cameras[name] = {"frames": recorder.frames, **recorder.times.summary()}
                result.frames += recorder.frames
        result.saved_frames = saver.saved
        if executor is not None:
            result.goal = executor.outcome.to_json()
            if result.status != "ok":
                result.goal["stopped_at"] = executor.stage
            result.frames = executor.frames
        run.write_json("metrics.json", result.to_json())
        run.event("episode_end", status=result.status, sim_time_s=result.sim_time_s,
                  wall_time_s=result.wall_time_s)
        run.close()
    return result
