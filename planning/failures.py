"""Typed planning failures, returned (never raised) so that one bad request cannot end a run.

Every planner returns either its result or a :class:`PlanningFailure`; the executor logs the
kind and the reason and moves on (another grasp, another viewpoint, the next sub-task).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

FailureKind = Literal["no_grasp", "unreachable", "no_path", "timing", "bad_input"]
FAILURE_KINDS: tuple[str, ...] = ("no_grasp", "unreachable", "no_path", "timing", "bad_input")


@dataclass(frozen=True)
class PlanningFailure:
    """Why a planning request could not be served.

    ``kind`` is one of: ``no_grasp`` (no candidate survived the filters), ``unreachable``
    (no inverse-kinematics solution or no free base pose), ``no_path`` (no collision-free
    path within the budget), ``timing`` (TOPPRA found no feasible parametrisation) and
    ``bad_input`` (empty clouds, NaNs, mismatched sizes).
    """

    kind: FailureKind
    reason: str

    def __post_init__(self) -> None:
        if self.kind not in FAILURE_KINDS:
            raise ValueError(f"unknown planning failure kind {self.kind!r}")

    def __str__(self) -> str:
        return f"{self.kind}: {self.reason}"
