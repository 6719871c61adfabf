"""The goal library: composite goals with their ordered sub-tasks, loaded from YAML and checked.

The file (``assets/decomposition/goals.yaml``) is read with ``yaml.safe_load`` into plain
dataclasses; every mistake is reported as ``file: field.path: reason`` so it can be fixed in
one edit. Places are furniture kinds (desk, table, side_table, coffee_table, counter, shelf)
or names; a scene summary resolves them to the furniture of the room at hand.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from planning.decomposition.subtask import SubTask
from planning.decomposition.validation import (
    MAX_COUNT, MAX_SUBTASKS, place_form_problem, subtask_form_problem,
)

LIBRARY_VERSION = 1
DEFAULT_LIBRARY = Path(__file__).resolve().parents[2] / "assets" / "decomposition" / "goals.yaml"


class GoalLibraryError(ValueError):
    """A goal library that cannot be used, located as ``file: field.path: reason``."""

    def __init__(self, source: str, field_path: str, reason: str):
        self.source, self.field_path = source, field_path
        self.reason = " ".join(str(reason).split())  # one line, whatever YAML said
        super().__init__(": ".join(part for part in (source, field_path, self.reason) if part))


@dataclass(frozen=True)
class Goal:
    """A composite goal: its canonical words, other phrasings of it, and its sub-tasks."""

    name: str
    place: str
    subtasks: tuple[SubTask, ...]
    aliases: tuple[str, ...] = ()

    def phrasings(self) -> list[str]:
        return [self.name, *self.aliases]


@dataclass
class GoalLibrary:
    goals: list[Goal]
    source: str = ""
    _by_name: dict[str, Goal] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._by_name = {goal.name: goal for goal in self.goals}

    def names(self) -> list[str]:
        return [goal.name for goal in self.goals]

    def get(self, name: str) -> Goal:
        return self._by_name[name]

    def task_texts(self) -> list[str]:
        """Every distinct sub-task text the library uses, in first-use order."""
        return list(dict.fromkeys(s.task for goal in self.goals for s in goal.subtasks))


_GOAL_KEYS = {"name", "aliases", "place", "subtasks"}
_SUBTASK_KEYS = {"task", "place", "count"}


def _phrase(value: object) -> str:
    return " ".join(value.split()).lower() if isinstance(value, str) else ""


def _check_keys(data: dict, allowed: set[str], source: str, path: str) -> None:
    for key in data:
        if key not in allowed:
            raise GoalLibraryError(source, f"{path}.{key}" if path else str(key),
                                   f"unknown field (known fields: {', '.join(sorted(allowed))})")


def _parse_subtask(raw: object, goal_place: str, source: str, path: str) -> SubTask:
    if not isinstance(raw, dict):
        raise GoalLibraryError(source, path, "must be a mapping with task (and place, count)")
    _check_keys(raw, _SUBTASK_KEYS, source, path)
    task = raw.get("task")
    problem = subtask_form_problem(task) if isinstance(task, str) else "must be a string"
    if problem:
        raise GoalLibraryError(source, f"{path}.task", problem)
    place = raw.get("place", goal_place)
    problem = place_form_problem(place)
    if problem:
        raise GoalLibraryError(source, f"{path}.place", problem)
    count = raw.get("count")
    if count is not None and (isinstance(count, bool) or not isinstance(count, int)
                              or not 1 <= count <= MAX_COUNT):
        raise GoalLibraryError(source, f"{path}.count", f"must be an integer 1 to {MAX_COUNT}")
    return SubTask(task, place, count)


def _parse_goal(raw: object, source: str, path: str) -> Goal:
    if not isinstance(raw, dict):
        raise GoalLibraryError(source, path, "must be a mapping with name, place, subtasks")
    _check_keys(raw, _GOAL_KEYS, source, path)
    name = _phrase(raw.get("name"))
    if not name:
        raise GoalLibraryError(source, f"{path}.name", "every goal needs a name (its words)")
    place = raw.get("place")
    problem = place_form_problem(place)
    if problem:
        raise GoalLibraryError(source, f"{path}.place", problem)
    aliases_raw = raw.get("aliases", [])
    if not isinstance(aliases_raw, list):
        raise GoalLibraryError(source, f"{path}.aliases", "must be a list of phrasings")
    aliases = []
    for j, alias in enumerate(aliases_raw):
        words = _phrase(alias)
        if not words:
            raise GoalLibraryError(source, f"{path}.aliases[{j}]", "must be a non-empty string")
        aliases.append(words)
    subtasks_raw = raw.get("subtasks")
    if not isinstance(subtasks_raw, list) or not 1 <= len(subtasks_raw) <= MAX_SUBTASKS:
        raise GoalLibraryError(source, f"{path}.subtasks",
                               f"must list 1 to {MAX_SUBTASKS} sub-tasks")
    subtasks = []
    for j, item in enumerate(subtasks_raw):
        sub = _parse_subtask(item, place, source, f"{path}.subtasks[{j}]")
        if any(s.task == sub.task for s in subtasks):
            raise GoalLibraryError(source, f"{path}.subtasks[{j}].task",
                                   f"'{sub.task}' is listed twice in this goal")
        subtasks.append(sub)
    return Goal(name, place, tuple(subtasks), tuple(aliases))


def parse_goal_library(data: object, source: str) -> GoalLibrary:
    """Validate already-parsed YAML data; ``source`` names the file in errors."""
    if not isinstance(data, dict):
        raise GoalLibraryError(source, "", "must be a mapping with version and goals")
    _check_keys(data, {"version", "goals"}, source, "")
    if data.get("version") != LIBRARY_VERSION:
        raise GoalLibraryError(source, "version",
                               f"must be {LIBRARY_VERSION}, got {data.get('version')!r}")
    raw_goals = data.get("goals")
    if not isinstance(raw_goals, list) or not raw_goals:
        raise GoalLibraryError(source, "goals", "must be a non-empty list of goals")
    goals: list[Goal] = []
    owner: dict[str, str] = {}  # phrasing -> goal name, so that no phrasing is ambiguous
    for i, raw in enumerate(raw_goals):
        goal = _parse_goal(raw, source, f"goals[{i}]")
        for j, words in enumerate(goal.phrasings()):
            where = f"goals[{i}].name" if j == 0 else f"goals[{i}].aliases[{j - 1}]"
            if words in owner:
                raise GoalLibraryError(source, where,
                                       f"'{words}' is already a phrasing of '{owner[words]}'")
            owner[words] = goal.name
        goals.append(goal)
    return GoalLibrary(goals, source)


def load_goal_library(path: str | Path | None = None) -> GoalLibrary:
    """Load and check a goal library file (default: the one shipped in assets/)."""
    path = Path(path) if path is not None else DEFAULT_LIBRARY
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise GoalLibraryError(source, "", f"cannot read: {error.__class__.__name__}: {error}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else ""
        raise GoalLibraryError(source, where,
                               f"not valid YAML: {getattr(error, 'problem', None) or error}") from None
    return parse_goal_library(data, source)


def check_against_knowledge_base(library: GoalLibrary,
                                 task_names: Iterable[str]) -> list[tuple[str, str]]:
    """(goal, sub-task) pairs whose sub-task the knowledge base does not know; empty is good.

    The affordance stage looks sub-tasks up in the knowledge base, so a goal that names an
    unknown task would fail at run time; this check finds it at authoring time.
    """
    known = set(task_names)
    return [(goal.name, sub.task) for goal in library.goals for sub in goal.subtasks
            if sub.task not in known]
