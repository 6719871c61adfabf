"""What an episode leaves for its report besides camera frames: joints, layout and a 3D replay.

Reports are computed from run-directory files only, so the station records, as the episode
runs, the robot's joint positions (a ``VectorLogSink`` on each robot instance's state, with
the joint limits beside them) and, when ``output.replay`` is on, a Drake Meshcat recording
that is saved as one static HTML page (``Meshcat.StaticHtml``: three.js and the animation
inlined, playable offline). Meshcat binds 127.0.0.1 only.

Files written (names are part of the run-directory format)::

    DIR/joints.json   {"t": [...], "joints": [{name, instance, lower, upper, velocity, q}]}
    DIR/layout.json   room size, furniture footprints and objects' initial poses (top-down map)
    DIR/replay.html   the Meshcat recording (only with output.replay)
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydrake.geometry import (
    Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from systems.layout import Layout
from systems.run_directory import RunDirectory
from systems.scenario import OutputConfig, RoomConfig

JOINT_LOG_PERIOD_S = 0.05


@dataclass
class _InstanceLog:
    instance: str
    names: list[str]
    lower: list[float]
    upper: list[float]
    velocity: list[float]
    sink: VectorLogSink


@dataclass
class EpisodeRecording:
    """Joint logs and the optional Meshcat recording of one episode."""

    logs: list[_InstanceLog] = field(default_factory=list)
    meshcat: Meshcat | None = None
    visualizer: MeshcatVisualizer | None = None
    camera: tuple[list[float], list[float]] | None = None

    def start(self) -> None:
        """Begin the Meshcat recording; call before ``Simulator.Initialize``."""
        if self.visualizer is not None:
            self.visualizer.StartRecording(set_transforms_while_recording=False)

    def save(self, run: RunDirectory, root_context: Context | None, layout: Layout,
             room: RoomConfig) -> dict[str, str]:
        """Write joints.json, layout.json and replay.html; returns the files written."""
        files = {"layout": str(run.write_json("layout.json", layout_json(layout, room)).name)}
        if root_context is not None and self.logs:
            files["joints"] = str(run.write_json("joints.json", self._joints(root_context)).name)
        if self.visualizer is not None and self.meshcat is not None:
            self.visualizer.StopRecording()
            self.visualizer.PublishRecording()
            if self.camera is not None:
                self.meshcat.SetCameraPose(*self.camera)
            files["replay"] = str(run.write_text("replay.html", self.meshcat.StaticHtml()).name)
            self.visualizer.DeleteRecording()
        return files

    def _joints(self, root_context: Context) -> dict[str, Any]:
        times: np.ndarray | None = None
        joints = []
        for log in self.logs:
            data = log.sink.FindLog(root_context)
            times = data.sample_times() if times is None else times
            q = data.data()[: len(log.names)]
            for k, name in enumerate(log.names):
                joints.append({"name": name, "instance": log.instance,
                               "lower": _finite(log.lower[k]), "upper": _finite(log.upper[k]),
                               "velocity": _finite(log.velocity[k]),
                               "q": [round(float(v), 5) for v in q[k]]})
        return {"period_s": JOINT_LOG_PERIOD_S,
                "t": [round(float(t), 4) for t in (times if times is not None else [])],
                "joints": joints}


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def layout_json(layout: Layout, room: RoomConfig) -> dict[str, Any]:
    """The resolved world seen from above: what the report's top-down map draws."""
    return {
        "room_size": list(room.size),
        "furniture": [{"name": p.name, "kind": p.kind, "xy": list(p.xy), "yaw": p.yaw,
                       "size": list(p.size)} for p in layout.furniture],
        "objects": [{"name": o.name, "category": o.category, "xyz": list(o.xyz), "yaw": o.yaw,
                     "radius": o.footprint_radius, "surface": o.surface}
                    for o in layout.objects],
    }


def add_recording(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph,
                  instances: list[ModelInstanceIndex], output: OutputConfig,
                  room: RoomConfig) -> EpisodeRecording:
    """Add the joint loggers (always) and a Meshcat visualizer (``output.replay``)."""
    recording = EpisodeRecording()
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    velocity = plant.GetVelocityUpperLimits()
    for instance in instances:
        if plant.num_positions(instance) == 0:
            continue
        # The robot has single-DOF joints only, so positions and velocities pair up.
        names = plant.GetPositionNames(instance, add_model_instance_prefix=False)
        v_limits = list(plant.GetVelocitiesFromArray(instance, velocity))
        sink = LogVectorOutput(plant.get_state_output_port(instance), builder,
                               JOINT_LOG_PERIOD_S)
        recording.logs.append(_InstanceLog(
            instance=plant.GetModelInstanceName(instance),
            names=[_joint_name(n) for n in names],
            lower=list(plant.GetPositionsFromArray(instance, lower)),
            upper=list(plant.GetPositionsFromArray(instance, upper)),
            velocity=v_limits if len(v_limits) == len(names) else [math.inf] * len(names),
            sink=sink))
    if output.replay:
        drake_log = logging.getLogger("drake")
        previous = drake_log.level
        drake_log.setLevel(logging.WARNING)  # "Meshcat listening ..." is not for the user
        try:
            meshcat = Meshcat(MeshcatParams(host="127.0.0.1", show_stats_plot=False))
        finally:
            drake_log.setLevel(previous)
        params = MeshcatVisualizerParams(publish_period=1.0 / output.replay_fps)
        recording.meshcat = meshcat
        recording.visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                                              params)
        sx, sy = room.size
        recording.camera = ([-0.55 * sx, -0.75 * sy, 1.1 * max(sx, sy) + 1.0], [0.0, 0.0, 0.5])
    return recording


def _joint_name(position_name: str) -> str:
    """``base_x_x`` -> ``base_x``: Drake suffixes single-DOF position names (_x prismatic, _q
    revolute)."""
    for suffix in ("_x", "_q"):
        if position_name.endswith(suffix):
            return position_name[: -len(suffix)]
    return position_name
