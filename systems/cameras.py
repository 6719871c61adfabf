"""Headless RGB-D-label cameras from Drake ``CameraConfig`` and a recorder of their frames.

We build ``RgbdSensor`` systems ourselves instead of ``ApplyCameraConfig`` so that no LCM
publisher is created and frames stay in-process. Rendering uses ``RenderEngineVtk``, which
needs no display (EGL). The recorder captures at each camera's ``fps`` and times every
colour, depth and label render separately, which is what the benchmark reports.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from perception.pointcloud import CameraIntrinsics
from pydrake.common.schema import Transform
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    LightParameter,
    MakeRenderEngineVtk,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ScopedName
from pydrake.systems.framework import Context, DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.sensors import (
    CameraConfig,
    ImageDepth32F,
    ImageLabel16I,
    ImageRgba8U,
    RgbdSensor,
    RgbdSensorAsync,
)

HEAD_CAMERA_FRAME = "afx_base::head_camera_link"


@dataclass
class CameraFrame:
    """One captured frame: RGBA uint8, depth in metres (inf = no return), label int16."""

    camera: str
    index: int
    time: float
    color: np.ndarray
    depth: np.ndarray
    label: np.ndarray


@dataclass
class RenderTimes:
    """Wall-clock milliseconds per render, per image kind."""

    color_ms: list[float] = field(default_factory=list)
    depth_ms: list[float] = field(default_factory=list)
    label_ms: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float]:
        return {
            f"{kind}_ms_mean": float(np.mean(values)) if values else 0.0
            for kind, values in (("color", self.color_ms), ("depth", self.depth_ms),
                                 ("label", self.label_ms))
        }


def resolve_frame(plant: MultibodyPlant, name: str | None):
    """A plant frame from a (possibly scoped) name such as ``afx_base::head_camera_link``."""
    if not name or name == "world":
        return plant.world_frame()
    scoped = ScopedName.Parse(name)
    if scoped.get_namespace():
        instance = plant.GetModelInstanceByName(scoped.get_namespace())
        return plant.GetFrameByName(scoped.get_element(), instance)
    return plant.GetFrameByName(name)


def room_lighting() -> RenderEngineVtkParams:
    """A dim headlight plus two world lights, so walls seen at grazing angles aren't black."""
    params = RenderEngineVtkParams()
    params.lights = [
        LightParameter(type="directional", frame="camera", intensity=0.45,
                       direction=[0.0, 0.0, 1.0]),
        LightParameter(type="directional", frame="world", intensity=0.55,
                       direction=[0.3, 0.2, -1.0]),
        LightParameter(type="directional", frame="world", intensity=0.35,
                       direction=[-0.5, -0.7, -0.4]),
    ]
    return params


def add_renderers(scene_graph: SceneGraph, cameras: dict[str, CameraConfig]) -> None:
    """One VTK render engine per distinct renderer name (our lighting unless configured)."""
    for config in cameras.values():
        if scene_graph.HasRenderer(config.renderer_name):
            continue
        params = config.renderer_class
        if not isinstance(params, RenderEngineVtkParams):
            params = room_lighting()
        scene_graph.AddRenderer(config.renderer_name, MakeRenderEngineVtk(params))


def add_camera(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph,
               name: str, config: CameraConfig) -> RgbdSensor | RgbdSensorAsync:
    """A sensor mounted on the frame named by ``config.X_PB.base_frame``.

    As in Drake's own camera config, ``output_delay > 0`` selects ``RgbdSensorAsync``:
    rendering runs on a worker thread while physics goes on, and each frame appears on
    the output ports ``output_delay`` seconds after its capture. Otherwise images render
    synchronously when they are read.
    """
    frame = resolve_frame(plant, config.X_PB.base_frame)
    X_FB = config.X_PB.GetDeterministicValue()
    X_BodyB = frame.GetFixedPoseInBodyFrame() @ X_FB
    parent_id = plant.GetBodyFrameIdOrThrow(frame.body().index())
    color_camera, depth_camera = config.MakeCameras()
    if config.output_delay > 0:
        system = RgbdSensorAsync(scene_graph, parent_id, X_BodyB, config.fps,
                                 config.capture_offset, config.output_delay, color_camera,
                                 depth_camera, render_label_image=True)
    else:
        system = RgbdSensor(parent_id, X_BodyB, color_camera, depth_camera)
    sensor = builder.AddNamedSystem(f"camera_{name}", system)
    builder.Connect(scene_graph.get_query_output_port(), sensor.GetInputPort("geometry_query"))
    return sensor


def head_camera_config(width: int = 640, height: int = 480, fps: float = 10.0) -> CameraConfig:
    """The head camera as the scenarios write it (optical frame: z forward, x right)."""
    config = CameraConfig(width=width, height=height, fps=fps)
    config.name = "head"
    config.X_PB = Transform(RigidTransform())
    config.X_PB.base_frame = HEAD_CAMERA_FRAME
    return config


FrameSink = Callable[[CameraFrame], None]


class FrameRecorder(LeafSystem):
    """Captures colour, depth and label at a fixed rate and hands each frame to a sink."""

    def __init__(self, camera: str, config: CameraConfig, sink: FrameSink):
        super().__init__()
        self._camera = camera
        self._sink = sink
        self.times = RenderTimes()
        self.frames = 0
        self._color = self.DeclareAbstractInputPort("color", _abstract(ImageRgba8U))
        self._depth = self.DeclareAbstractInputPort("depth", _abstract(ImageDepth32F))
        self._label = self.DeclareAbstractInputPort("label", _abstract(ImageLabel16I))
        # An asynchronous sensor shows a capture output_delay after taking it.
        self._delay = max(0.0, config.output_delay)
        self.asynchronous = self._delay > 0
        self.DeclarePeriodicPublishEvent(1.0 / config.fps, config.capture_offset + self._delay,
                                         self._capture)

    def _capture(self, context: Context) -> EventStatus:
        start = time.perf_counter()
        color = np.array(self._color.Eval(context).data, copy=True)
        after_color = time.perf_counter()
        depth = np.array(self._depth.Eval(context).data, copy=True)[..., 0]
        after_depth = time.perf_counter()
        label = np.array(self._label.Eval(context).data, copy=True)[..., 0]
        after_label = time.perf_counter()
        if not self.asynchronous:  # asynchronous renders happen elsewhere: not timed here
            self.times.color_ms.append(1e3 * (after_color - start))
            self.times.depth_ms.append(1e3 * (after_depth - after_color))
            self.times.label_ms.append(1e3 * (after_label - after_depth))
        captured_at = context.get_time() - self._delay
        self._sink(CameraFrame(self._camera, self.frames, captured_at, color, depth, label))
        self.frames += 1
        return EventStatus.Succeeded()


def _abstract(image_type) -> AbstractValue:
    return AbstractValue.Make(image_type())


def connect_recorder(builder: DiagramBuilder, sensor: RgbdSensor | RgbdSensorAsync,
                     recorder: FrameRecorder) -> None:
    builder.Connect(sensor.color_image_output_port(), recorder.get_input_port(0))
    builder.Connect(sensor.depth_image_32F_output_port(), recorder.get_input_port(1))
    builder.Connect(sensor.label_image_output_port(), recorder.get_input_port(2))


def export_camera_ports(builder: DiagramBuilder, name: str,
                        sensor: RgbdSensor | RgbdSensorAsync) -> None:
    """Expose a camera's images on the station diagram, named as Drake's hardware station does
    (``head.rgb_image``, ``head.depth_image``, ``head.label_image``), so systems added around
    the built station (perception, the executor) can read them."""
    builder.ExportOutput(sensor.color_image_output_port(), f"{name}.rgb_image")
    builder.ExportOutput(sensor.depth_image_32F_output_port(), f"{name}.depth_image")
    builder.ExportOutput(sensor.label_image_output_port(), f"{name}.label_image")


def reported_intrinsics(config: CameraConfig) -> CameraIntrinsics:
    """The depth camera's intrinsics exactly as Drake's CameraInfo reports them."""
    _, depth_camera = config.MakeCameras()
    info = depth_camera.core().intrinsics()
    return CameraIntrinsics(info.width(), info.height(), info.focal_x(), info.focal_y(),
                            info.center_x(), info.center_y())


def camera_intrinsics(config: CameraConfig) -> CameraIntrinsics:
    """Intrinsics that deproject the rendered depth exactly, for perception code.

    Measured against ray-cast depth of a walled room: RenderEngineVtk (drake 1.51) renders
    as if the principal point were half a pixel up and left of the one CameraInfo reports
    (``center_x() - 0.5``, ``center_y() - 0.5``); with the reported one a wall 4 m away lands
    9 mm off and a level floor tilts by 0.13 deg (tests/test_mapping_system.py).
    """
    k = reported_intrinsics(config)
    return CameraIntrinsics(k.width, k.height, k.fx, k.fy, k.cx - 0.5, k.cy - 0.5)
