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


@dataclass(kw_only=True)
class ObjectOutcome:
    """One object a sub-task brings: its own chain of attempts (the next object after a
    failure), ending with the object placed or the reason it was not."""

    # The object finally chosen (library category and scenario name); empty when none was.
    chosen_object: str = ""
    chosen_category: str = ""
    chosen_score: float = 0.0
    # Success per step (STEPS).
    reasoning: bool = False
    grasp: bool = False
    place: bool = False
    attempts: int = 0  # objects chosen
    # Why it stopped short, e.g. "no_grasp: no candidate survived the filters".
    failure: str = ""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class SubTaskOutcome(ObjectOutcome):
    """One sub-task ("write notes with something") as the executor attempted it: its objects'
    outcomes combined (``combine``). With count 1 the inherited fields are that one object's;
    with count > 1 ``chosen_object`` / ``chosen_category`` list every object's joined by ", ",
    ``chosen_score`` is the lowest, a step holds when it held for each of the count objects
    (one never found fails them all) and ``attempts`` counts objects chosen over all."""

    task: str
    success: bool = False  # all three steps
    phase_times_s: dict[str, float] = field(default_factory=dict)
    # How many objects the sub-task asks for, how many rest on the goal top, and each one's
    # own outcome (ObjectOutcome.to_json(), in the order they were fetched).
    count: int = 1
    placed_count: int = 0
    objects: list[dict[str, Any]] = field(default_factory=list)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "SubTaskOutcome":
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


def combine(outcome: SubTaskOutcome, items: list[ObjectOutcome], count: int) -> None:
    """Fill ``outcome`` from the objects fetched for it (``count`` asked for, in order).

    For count 1 this copies the one object's fields, so the sub-task's fields keep their
    single-object meaning. Fewer than ``count`` objects fetched because nothing else serving
    was found is the typed failure ``not_enough_objects``.
    """
    outcome.count = count
    outcome.objects = [item.to_json() for item in items]
    outcome.placed_count = sum(item.place for item in items)
    chosen = [item for item in items if item.chosen_object]
    outcome.chosen_object = ", ".join(item.chosen_object for item in chosen)
    outcome.chosen_category = ", ".join(item.chosen_category for item in chosen)
    outcome.chosen_score = min((item.chosen_score for item in chosen), default=0.0)
    complete = len(items) == count
    outcome.reasoning = complete and all(item.reasoning for item in items)
    outcome.grasp = complete and all(item.grasp for item in items)
    outcome.place = complete and all(item.place for item in items)
    outcome.success = outcome.reasoning and outcome.grasp and outcome.place
    outcome.attempts = sum(item.attempts for item in items)
    failed = next((k for k, item in enumerate(items) if item.failure), None)
    if failed is None:
        outcome.failure = ("" if complete else
                           f"not_enough_objects: {outcome.placed_count} of {count} placed")
    elif count == 1:
        outcome.failure = items[failed].failure
    elif items[failed].failure.startswith("no_detection") and failed > 0:
        outcome.failure = (f"not_enough_objects: {outcome.placed_count} of {count} placed, "
                           f"no other serving object found ({items[failed].failure})")
    else:
        outcome.failure = f"{items[failed].failure} (object {failed + 1} of {count})"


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
