"""Affordance perception in the diagram: camera image + sub-task in, ranked detections out.

``AffordancePerceptionSystem`` wraps any ``AffordanceBackend`` (Afford-X, the oracle, the
noun-matching baseline) as a Drake ``LeafSystem``, so the executor reads detections from an
output port like any other signal. ``make_backend`` turns the scenario's ``perception``
section into a backend. Docs: docs/perception.md.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    AbstractParameterIndex,
    Context,
    Diagram,
    DiagramBuilder,
    LeafSystem,
)
from pydrake.systems.sensors import ImageLabel16I, ImageRgba8U

from perception.affordance import AffordanceBackend, Detection
from perception.noun_baseline import NounBaseline
from perception.oracle import Oracle
from systems.errors import ScenarioError
from systems.scenario import AffordXPerception, NounPerception, OraclePerception


def label_categories(labels: dict) -> dict[int, str]:
    """Render label -> object category, from ``Station.labels`` (objects only)."""
    return {int(label_id): info.category for label_id, info in labels.items()
            if info.kind == "object" and info.category}


def reads_labels(backend: AffordanceBackend) -> bool:
    """Whether a backend takes the renderer's label image (the oracle, the noun baseline)."""
    return callable(getattr(backend, "set_labels", None))


@dataclass
class LearnedBackend:
    """A learned model (Afford-X) with the scenario's score threshold beside it."""

    model: AffordanceBackend
    score_threshold: float
    name: str = "affordx"
    decision_range: float = 0.0  # m from the camera within which the executor chooses (0: any)

    def predict(self, rgb: np.ndarray, task: str) -> list[Detection]:
        return self.model.predict(rgb, task)


def _affordx_backend(config: AffordXPerception, source: str) -> LearnedBackend:
    try:
        from perception.affordx import DEFAULT_CHECKPOINT, AffordX, CheckpointError
    except ImportError as error:
        raise ScenarioError(source, "perception", f"the Afford-X model cannot be loaded: "
                            f"{error}") from None
    path = Path(config.checkpoint).expanduser() if config.checkpoint else DEFAULT_CHECKPOINT
    try:
        model = AffordX.from_checkpoint(path, decode=config.decode, tiles=config.tiles)
    except CheckpointError as error:
        shipped = "" if config.checkpoint else "the shipped checkpoint (checkpoint: \"\"): "
        raise ScenarioError(source, "perception.checkpoint", f"{shipped}{error}") from None
    except ValueError as error:  # "FIELD: why" (decode: refined without a refiner; tiles below 1)
        field, _, why = str(error).partition(": ")
        raise ScenarioError(source, f"perception.{field}", why) from None
    return LearnedBackend(model, config.score_threshold, decision_range=config.decision_range)


def make_backend(config, label_categories: dict[int, str] | None = None, *,
                 source: str = "<scenario>") -> AffordanceBackend:
    """The backend a scenario's ``perception`` section selects, with its score threshold.

    ``label_categories`` (see :func:`label_categories`) is handed to backends that read the
    label image; ``source`` names the scenario file in errors.
    """
    categories = dict(label_categories or {})
    if isinstance(config, OraclePerception):
        return Oracle(label_categories=categories, min_pixels=config.min_visible_pixels,
                      score_threshold=config.score_threshold)
    if isinstance(config, NounPerception):
        return NounBaseline(label_categories=categories, min_pixels=config.min_visible_pixels,
                            score_threshold=config.score_threshold)
    if isinstance(config, AffordXPerception):
        return _affordx_backend(config, source)
    raise ScenarioError(source, "perception",
                        f"unknown perception backend {type(config).__name__}")


def _digest(array: np.ndarray | None) -> bytes:
    if array is None:
        return b""
    return hashlib.blake2b(np.ascontiguousarray(array).data, digest_size=16).digest()


class AffordancePerceptionSystem(LeafSystem):
    """Runs an affordance backend on the camera's colour image for the current sub-task.

    Input ports: ``rgb_image`` (ImageRgba8U, from an RgbdSensor), ``label_image``
    (ImageLabel16I; only backends that read labels need it connected) and ``task`` (a str;
    when it is not connected the ``task`` parameter is used, see :meth:`set_task`). Output
    port ``detections``: the backend's ranked ``list[Detection]``, empty for an empty task.

    The output is computed only when read and is cached on its inputs and the task parameter;
    on top of Drake's cache the last result is kept by image content and task, so re-reading
    an unchanged frame (a robot standing still re-renders the same pixels) costs no new
    inference. ``predictions`` counts the backend calls actually made.
    """

    def __init__(self, backend: AffordanceBackend, task: str = ""):
        super().__init__()
        self._backend = backend
        self._rgb = self.DeclareAbstractInputPort("rgb_image", AbstractValue.Make(ImageRgba8U()))
        self._label = self.DeclareAbstractInputPort("label_image",
                                                    AbstractValue.Make(ImageLabel16I()))
        self._task_port = self.DeclareAbstractInputPort("task", AbstractValue.Make(""))
        self._task_parameter = self.DeclareAbstractParameter(AbstractValue.Make(str(task)))
        prerequisites = {self.input_port_ticket(p.get_index())
                         for p in (self._rgb, self._label, self._task_port)}
        prerequisites.add(self.abstract_parameter_ticket(AbstractParameterIndex(self._task_parameter)))
        self.DeclareAbstractOutputPort("detections", lambda: AbstractValue.Make([]),
                                       self._calc_detections, prerequisites_of_calc=prerequisites)
        self.predictions = 0
        self._last_key: tuple | None = None
        self._last: list[Detection] = []

    @property
    def backend(self) -> AffordanceBackend:
        return self._backend

    def set_task(self, context: Context, task: str) -> None:
        """Set the sub-task used while the ``task`` input port is not connected."""
        context.get_mutable_abstract_parameter(self._task_parameter).set_value(str(task))

    def current_task(self, context: Context) -> str:
        if self._task_port.HasValue(context):
            return str(self._task_port.Eval(context))
        return str(context.get_abstract_parameter(self._task_parameter).get_value())

    def _calc_detections(self, context: Context, output: AbstractValue) -> None:
        task = self.current_task(context).strip()
        if not task:
            output.set_value([])
            return
        if not self._rgb.HasValue(context):
            raise RuntimeError("AffordancePerceptionSystem: the rgb_image input is not connected")
        rgba = self._rgb.Eval(context).data
        rgb = np.ascontiguousarray(rgba[..., :3])
        labels = None
        if reads_labels(self._backend):
            if not self._label.HasValue(context):
                raise RuntimeError(f"AffordancePerceptionSystem: the {self._backend.name} "
                                   "backend needs the label_image input connected")
            labels = np.asarray(self._label.Eval(context).data)[..., 0]
        key = (task, _digest(rgb), _digest(labels))
        if key != self._last_key:
            if labels is not None:
                self._backend.set_labels(labels)
            self._last = self._backend.predict(rgb, task)
            self._last_key = key
            self.predictions += 1
        output.set_value(list(self._last))


def add_perception(builder: DiagramBuilder, station_diagram: Diagram, backend: AffordanceBackend,
                   *, camera: str = "head", name: str = "perception",
                   task: str = "") -> AffordancePerceptionSystem:
    """Add a perception system beside a built station and feed it ``camera``'s images.

    The label image is connected only for backends that read it; the ``task`` input is left
    free (connect it, or use :meth:`AffordancePerceptionSystem.set_task`).
    """
    system = builder.AddNamedSystem(name, AffordancePerceptionSystem(backend, task))
    builder.Connect(station_diagram.GetOutputPort(f"{camera}.rgb_image"),
                    system.GetInputPort("rgb_image"))
    if reads_labels(backend):
        builder.Connect(station_diagram.GetOutputPort(f"{camera}.label_image"),
                        system.GetInputPort("label_image"))
    return system
