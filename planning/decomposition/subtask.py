"""What every decomposer returns, and the scene it may be told about.

A decomposer turns a composite goal ("build up a space for working") into an ordered list of
:class:`SubTask`: a verb-pronoun task in the knowledge base's form ("write notes with
something"), the furniture where the serving object goes, and how many of them. Backends
(scripted, LLM) implement :class:`Decomposer`; runs use ``decompose_detailed`` so that which
backend answered, a fallback and its reason reach the run's event log.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Protocol


@dataclass(frozen=True)
class SubTask:
    """One step: find an object that affords ``task`` and bring ``count`` of them to ``place``."""

    task: str
    place: str
    count: int | None = None  # None: the goal does not say (one is enough)

    def to_json(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class FurniturePiece:
    name: str
    kind: str


@dataclass
class SceneSummary:
    """What a decomposer may know of the room: furniture (name, kind) and object categories.

    ``default_place`` is where sub-tasks go when the goal's own place is not in this room
    (a scenario's ``task.goal_place``); empty means such a sub-task is an error.
    """

    furniture: list[FurniturePiece] = field(default_factory=list)
    object_categories: list[str] = field(default_factory=list)
    default_place: str = ""

    def place_names(self) -> list[str]:
        return [piece.name for piece in self.furniture]

    def resolve_place(self, place: str) -> str | None:
        """The furniture name meant by ``place`` (a name or a kind), or None if absent."""
        for piece in self.furniture:
            if piece.name == place:
                return piece.name
        for piece in self.furniture:
            if piece.kind == place:
                return piece.name
        return None


class DecompositionError(ValueError):
    """A goal that cannot be decomposed; the message is one line a user can act on."""


class GoalNotMatched(DecompositionError):
    """No goal of the library is close enough to the words given."""

    def __init__(self, goal: str, best: float, threshold: float,
                 nearest: list[tuple[str, float]]):
        self.goal = goal
        self.best = best
        self.threshold = threshold
        self.nearest = nearest
        listing = ", ".join(f"'{name}' ({score:.2f})" for name, score in nearest)
        super().__init__(
            f"no goal in the library matches '{goal}' (best similarity {best:.2f} < "
            f"{threshold:.2f}); nearest goals: {listing}"
        )


@dataclass
class DecompositionResult:
    """A decomposition and how it came about, in a form ``events.jsonl`` records as is."""

    goal: str
    subtasks: list[SubTask]
    backend_used: str  # "scripted", "llm", or "none" when every backend failed
    fallback_reason: str = ""  # why the requested backend's answer was not used
    attempts: int = 0  # LLM requests made (0 for the scripted backend)
    latency_s: float = 0.0  # wall time of the whole decomposition
    llm_latency_s: float = 0.0  # of which waiting for LLM requests
    matched_goal: str = ""  # the library goal the scripted backend used
    similarity: float | None = None  # its cosine similarity to the words given
    error: str = ""  # set only when no backend produced sub-tasks

    def to_json(self) -> dict:
        data = asdict(self)
        data["subtasks"] = [s.to_json() for s in self.subtasks]
        return data


class Decomposer(Protocol):
    """Goal in words -> ordered sub-tasks."""

    name: str

    def decompose(self, goal: str, scene_summary: SceneSummary | None = None) -> list[SubTask]:
        ...

    def decompose_detailed(self, goal: str,
                           scene_summary: SceneSummary | None = None) -> DecompositionResult:
        ...
