"""Checks shared by the goal library and the LLM backend: the verb-pronoun form, counts, places.

The affordance model is trained on prompts of one form, "<verb phrase> with something", so a
sub-task in any other form would be a prompt it never saw. Everything a backend returns passes
through :func:`validate_subtasks` before a run uses it.
"""

from __future__ import annotations

import re
from collections.abc import Collection
from dataclasses import dataclass

from planning.decomposition.subtask import SceneSummary, SubTask

PRONOUN_SUFFIX = " with something"
MAX_VERB_WORDS = 8  # the knowledge base's longest has 7
MAX_SUBTASKS = 8
MAX_COUNT = 6

_WORD = re.compile(r"^[a-z]+(?:[-'][a-z]+)*$")
# Words a verb phrase cannot start with: it must start with the verb.
_NOT_A_VERB = frozenset(
    "a an the this that these those some any something anything it its my your our their his "
    "her with to of in on at for by from and or but not no".split()
)
# Words a verb phrase cannot end with: "work on building the space for with something" is
# a sentence cut short (a failure mode of small LLMs), not a task.
_NOT_AN_END = frozenset(
    "a an the this that these those some any my your our their his her its to of in on at "
    "for by from and or but using into onto".split()
)
_PLACE = re.compile(r"^[a-z][a-z0-9_]*$")


def subtask_form_problem(task: str) -> str | None:
    """Why ``task`` is not "<verb phrase> with something", or None when it is."""
    if not isinstance(task, str) or not task:
        return "is empty"
    if task != task.strip() or "  " in task:
        return f"'{task}' has stray spaces"
    if task != task.lower():
        return f"'{task}' must be lower case"
    if task == PRONOUN_SUFFIX.strip():
        return f"'{task}' has no verb before 'with something'"
    if not task.endswith(PRONOUN_SUFFIX):
        return f"'{task}' must end with '{PRONOUN_SUFFIX.strip()}'"
    words = task[: -len(PRONOUN_SUFFIX)].split(" ")
    if len(words) > MAX_VERB_WORDS:
        return f"'{task}' has more than {MAX_VERB_WORDS} words before 'with something'"
    for word in words:
        if not _WORD.match(word):
            return f"'{task}' has a word that is not plain letters: '{word}'"
    if words[0] in _NOT_A_VERB:
        return f"'{task}' must start with a verb, not '{words[0]}'"
    if len(words) > 1 and words[-1] in _NOT_AN_END:
        return f"'{task}' is cut short: its verb phrase ends with '{words[-1]}'"
    if "with" in words:
        return f"'{task}' has a second 'with': one tool per step"
    if "something" in words:
        return f"'{task}' names 'something' before its end"
    return None


def place_form_problem(place: str) -> str | None:
    """Why ``place`` cannot be a furniture name or kind, or None."""
    if not isinstance(place, str) or not _PLACE.match(place):
        return f"place {place!r} must be a furniture name (lower case, letters, digits, _)"
    return None


@dataclass
class ValidationOutcome:
    """Sub-tasks with places resolved to the room's furniture names, and what was wrong."""

    subtasks: list[SubTask]
    problems: list[str]

    @property
    def ok(self) -> bool:
        return not self.problems


def validate_subtasks(subtasks: list[SubTask], scene_summary: SceneSummary | None = None,
                      *, known_tasks: Collection[str] | None = None,
                      max_subtasks: int = MAX_SUBTASKS,
                      max_count: int = MAX_COUNT) -> ValidationOutcome:
    """Check form, duplicates, count bounds, (with a scene) that every place is in the room
    and (with ``known_tasks``, the knowledge base's) that every task is a known one.

    A place may be a furniture name or kind; with a scene it is resolved to a name, and one
    not in the room goes to ``scene_summary.default_place`` when that is set.
    """
    problems: list[str] = []
    resolved: list[SubTask] = []
    if not 1 <= len(subtasks) <= max_subtasks:
        problems.append(f"needs 1 to {max_subtasks} sub-tasks, got {len(subtasks)}")
    seen: set[str] = set()
    for i, sub in enumerate(subtasks):
        where = f"subtasks[{i}]"
        form = subtask_form_problem(sub.task)
        if form:
            problems.append(f"{where}.task: {form}")
        elif sub.task in seen:
            problems.append(f"{where}.task: '{sub.task}' is listed twice")
        elif known_tasks is not None and sub.task not in known_tasks:
            problems.append(f"{where}.task: '{sub.task}' is not a task of the knowledge base")
        seen.add(sub.task)
        if sub.count is not None and not (isinstance(sub.count, int)
                                          and not isinstance(sub.count, bool)
                                          and 1 <= sub.count <= max_count):
            problems.append(f"{where}.count: must be 1 to {max_count}, got {sub.count!r}")
        place = sub.place
        problem = place_form_problem(place)
        if problem:
            problems.append(f"{where}.place: {problem}")
        elif scene_summary is not None:
            name = scene_summary.resolve_place(place)
            if name is None and scene_summary.default_place:
                name = scene_summary.resolve_place(scene_summary.default_place)
            if name is None:
                known = ", ".join(scene_summary.place_names()) or "none"
                problems.append(f"{where}.place: '{place}' is not in this room (furniture: {known})")
            else:
                place = name
        resolved.append(SubTask(sub.task, place, sub.count))
    return ValidationOutcome(resolved, problems)
