"""Per-sub-task and per-episode outcomes: what metrics.json's ``subtasks`` and ``goal`` hold.

The executor fills these as an episode runs; evaluation (sweeps, reports) reads them back from
``metrics.json`` with :meth:`SubTaskOutcome.from_json`. Field names are part of the
run-directory format: add fields, do not rename them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

# The paper's cumulative steps, in order: a later step only counts when the earlier ones did.
STEPS: tuple[str, ...] = ("reasoning", "grasp", "place")
# Executor phases whose wall time is recorded per sub-task.
PHASES: tuple[str, ...] = ("perceive", "viewpoint", "grasp_planning", "motion_planning",
                           "execution", "place")


@dataclass
class SubTaskOutcome:
    """One sub-task ("write notes with something") as the executor attempted it."""

    task: str
    # The object finally chosen (library category and scenario name); empty when none was.
    chosen_object: str = ""
    chosen_category: str = ""
    chosen_score: float = 0.0
    # Success per step (STEPS) and overall (all three).
    reasoning: bool = False
    grasp: bool = False
    place: bool = False
    success: bool = False
    attempts: int = 0
    # Why it stopped short, e.g. "no_grasp: no candidate survived the filters".
    failure: str = ""
    phase_times_s: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "SubTaskOutcome":
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


@dataclass
class GoalOutcome:
    """The composite goal: every sub-task's outcome and the method that produced them."""

    goal: str = ""
    perception: str = ""
    grasp_mode: str = ""
    subtasks: list[SubTaskOutcome] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return bool(self.subtasks) and all(s.success for s in self.subtasks)

    def to_json(self) -> dict[str, Any]:
        return {"goal": self.goal, "perception": self.perception, "grasp_mode": self.grasp_mode,
                "success": self.success, "subtasks": [s.to_json() for s in self.subtasks]}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "GoalOutcome":
        return cls(goal=data.get("goal", ""), perception=data.get("perception", ""),
                   grasp_mode=data.get("grasp_mode", ""),
                   subtasks=[SubTaskOutcome.from_json(s) for s in data.get("subtasks", [])])
