"""What every affordance backend returns, and the interface the executor and evaluation call.

A backend answers "which objects in this colour image serve this task?" with ranked
detections. Afford-X (learned), the oracle (renderer labels + knowledge base: the upper bound)
and the baselines all implement :class:`AffordanceBackend`, so the executor, ``afx evaluate``
and the sweeps compare them through one call.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

# The paper's threshold on s = 1 - P(no-object) for "this object serves the task".
DEFAULT_SCORE_THRESHOLD = 0.7


@dataclass
class Detection:
    """One object that (a backend believes) serves the task.

    ``box`` is (x0, y0, x1, y1) in pixels of the input image, ``mask`` an H x W bool array of
    the same image, ``score`` in [0, 1]. ``category`` and ``label_id`` are filled by backends
    that know them (the oracle, the noun baseline); a learned model leaves them empty.
    """

    box: tuple[float, float, float, float]
    mask: np.ndarray
    score: float
    category: str = ""
    label_id: int | None = None
    extras: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.mask.ndim != 2 or self.mask.dtype != bool:
            raise ValueError(f"Detection.mask must be a 2-D bool array, got {self.mask.dtype}"
                             f" with shape {self.mask.shape}")
        if not 0.0 <= float(self.score) <= 1.0:
            raise ValueError(f"Detection.score must be in [0, 1], got {self.score}")
        self.box = tuple(float(v) for v in self.box)
        self.score = float(self.score)

    @property
    def area(self) -> int:
        return int(self.mask.sum())


@runtime_checkable
class AffordanceBackend(Protocol):
    """``predict(rgb, task)`` -> detections ranked by score, highest first.

    ``rgb`` is an H x W x 3 uint8 image, ``task`` a verb-pronoun task text such as
    "drink water with something". Backends that need more than the colour image (the oracle
    reads the label image) take it through their own setter before ``predict``.
    """

    name: str

    def predict(self, rgb: np.ndarray, task: str) -> list[Detection]: ...


def above_threshold(detections: list[Detection], threshold: float) -> list[Detection]:
    """The detections a decision may use, still ranked."""
    return [d for d in detections if d.score >= threshold]


# A detection with more than this share of its mask on the robot's own body is the robot.
SELF_FILTER_SHARE = 0.5


def off_the_robot(detections: list[Detection], robot_mask: np.ndarray,
                  max_share: float = SELF_FILTER_SHARE) -> list[Detection]:
    """The detections not on the robot itself, still ranked.

    A learned model sees the robot's own arm in the head camera's frames and may call it an
    object. ``robot_mask`` marks the pixels of the robot's own bodies (a real robot renders
    its model at the measured joint state for this, as MoveIt's self-filter does; in the
    simulation it is the label image's robot labels), so no backend can pick itself.
    """
    if detections and robot_mask.shape != detections[0].mask.shape:
        raise ValueError(f"off_the_robot: robot mask {robot_mask.shape} does not match the "
                         f"detections' masks {detections[0].mask.shape}")
    return [d for d in detections
            if (d.mask & robot_mask).sum() <= max_share * max(1, d.area)]
