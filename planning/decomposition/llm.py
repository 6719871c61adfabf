"""The LLM decomposer: a chat model asked for JSON, checked, retried, else the scripted answer.

The model gets the sub-task form, the room's furniture and one worked example from the goal
library, and must answer with JSON that a schema constrains (servers that turn schemas into
grammars, like llama-cpp-python's, cannot produce anything else). Whatever comes back is
validated (form, counts, places in the room); a rejected answer is retried with the reasons,
up to ``max_retries`` times. When no attempt passes, the scripted backend answers and
``fallback_reason`` says why, so a run never stops because a model misbehaved.
"""

from __future__ import annotations

import json
import time
from collections.abc import Collection

from planning.decomposition.goal_library import Goal
from perception.llm_client import ChatClient, LlmRequestError
from planning.decomposition.matcher import normalise_goal_text
from planning.decomposition.scripted import ScriptedBackend
from planning.decomposition.subtask import (
    DecompositionError, DecompositionResult, SceneSummary, SubTask,
)
from planning.decomposition.validation import (
    MAX_COUNT, MAX_SUBTASKS, MAX_VERB_WORDS, ValidationOutcome, validate_subtasks,
)

_REASON_LIMIT = 600
_TASK_PATTERN = (r"^[a-z]{1,15}( [a-z]{1,15}){0,%d} with something$" % (MAX_VERB_WORDS - 1))


def subtask_schema(places: list[str] | None = None, max_subtasks: int = MAX_SUBTASKS,
                   tasks: Collection[str] | None = None) -> dict:
    """JSON schema of an answer; with ``places`` the place is one of them, with ``tasks``
    the task is one of them (else any text of the verb-pronoun form)."""
    place: dict = {"type": "string", "enum": list(places)} if places else {
        "type": "string", "pattern": r"^[a-z][a-z0-9_]{0,30}$"}
    task: dict = {"type": "string", "enum": sorted(tasks)} if tasks else {
        "type": "string", "pattern": _TASK_PATTERN}
    return {
        "type": "object",
        "properties": {
            "subtasks": {
                "type": "array", "minItems": 1, "maxItems": max_subtasks,
                "items": {
                    "type": "object",
                    "properties": {
                        "task": task,
                        "place": place,
                        # An enum, not minimum/maximum: llama.cpp's grammars ignore bounds.
                        "count": {"type": "integer", "enum": list(range(1, MAX_COUNT + 1))},
                    },
                    "required": ["task", "place", "count"],
                    "additionalProperties": False,
                },
            },
        },
        "required": ["subtasks"],
        "additionalProperties": False,
    }


def _example_json(goal: Goal, scene_summary: SceneSummary | None) -> str:
    def place(name: str) -> str:
        return (scene_summary.resolve_place(name) or name) if scene_summary else name
    return json.dumps({"subtasks": [{"task": s.task, "place": place(s.place),
                                     "count": s.count or 1} for s in goal.subtasks]})


def build_messages(goal: str, scene_summary: SceneSummary | None, example: Goal | None) -> list[dict]:
    """The system and user messages of the first attempt."""
    lines = [
        "You split a household goal into the ordered steps a robot does to reach it.",
        "Each step names what an object is used for, as a short verb phrase ending in "
        "'with something', e.g. 'write notes with something' or 'drink water with something'.",
        "Each step also gives the furniture where that object must be brought (place) and how "
        f"many such objects are needed (count, 1 to {MAX_COUNT}).",
        f"Give 1 to {MAX_SUBTASKS} steps. Answer with JSON only, in the form "
        '{"subtasks": [{"task": "...", "place": "...", "count": 1}]}.',
    ]
    if scene_summary is not None and scene_summary.furniture:
        furniture = ", ".join(f"{p.name} ({p.kind})" for p in scene_summary.furniture)
        lines.append(f"Furniture in the room (use these names as places): {furniture}.")
        if scene_summary.object_categories:
            lines.append("Objects in the room: "
                         + ", ".join(sorted(set(scene_summary.object_categories))) + ".")
    if example is not None:
        lines.append(f"Example. Goal: {example.name}. Answer: {_example_json(example, scene_summary)}")
    return [{"role": "system", "content": "\n".join(lines)},
            {"role": "user", "content": f"Goal: {goal}"}]


def _strip_to_json(content: str) -> str:
    """The JSON object in a reply that may wrap it in prose or a code fence."""
    start, end = content.find("{"), content.rfind("}")
    return content[start:end + 1] if 0 <= start < end else content


def _normalise_task(text: str) -> str:
    return " ".join(text.split()).lower().rstrip(".")


def parse_answer(content: str, scene_summary: SceneSummary | None,
                 known_tasks: Collection[str] | None = None) -> ValidationOutcome:
    """Reply text -> validated sub-tasks; problems say what was wrong, for a retry."""
    try:
        data = json.loads(_strip_to_json(content))
    except ValueError as error:
        return ValidationOutcome([], [f"the reply is not JSON ({error.__class__.__name__}: "
                                      f"{' '.join(str(error).split())[:80]})"])
    items = data.get("subtasks") if isinstance(data, dict) else None
    if not isinstance(items, list):
        return ValidationOutcome([], ["the reply has no 'subtasks' list"])
    subtasks: list[SubTask] = []
    problems: list[str] = []
    for i, item in enumerate(items):
        if not isinstance(item, dict) or not isinstance(item.get("task"), str) \
                or not isinstance(item.get("place"), str):
            problems.append(f"subtasks[{i}]: needs a string task and a string place")
            continue
        count = item.get("count")
        subtasks.append(SubTask(_normalise_task(item["task"]), item["place"].strip(), count))
    if problems:
        return ValidationOutcome(subtasks, problems)
    return validate_subtasks(subtasks, scene_summary, known_tasks=known_tasks)


def copies_example(subtasks: list[SubTask], example: Goal | None) -> bool:
    """True when every step is one of the prompt example's: small models copy instead of
    decomposing (SmolLM2-135M answered "type with something" for a movie night)."""
    if example is None:
        return False
    return {s.task for s in subtasks} <= {s.task for s in example.subtasks}


class LlmBackend:
    name = "llm"

    def __init__(self, client: ChatClient, fallback: ScriptedBackend | None,
                 max_retries: int = 2, *, known_tasks: Collection[str] | None = None,
                 max_tokens: int = 400):
        """``known_tasks`` (the knowledge base's) restricts answers to tasks the perception
        stage can serve and score; the schema then offers only those."""
        if max_retries < 0:
            raise ValueError("max_retries must be >= 0")
        self.known_tasks = frozenset(known_tasks) if known_tasks is not None else None
        self.client = client
        self.fallback = fallback
        self.max_retries = max_retries
        self.max_tokens = max_tokens

    def example_for(self, goal: str) -> Goal | None:
        """The worked example of the prompt: the library's first goal (its second when asked
        for the first in its own words, which the model would only copy).

        Fixed rather than the nearest goal by meaning: choosing needs no encoder, and the
        same prompt prefix lets the server reuse its cache across goals.
        """
        if self.fallback is None:
            return None
        asked = normalise_goal_text(goal)
        for candidate in self.fallback.library.goals:
            if asked not in candidate.phrasings():
                return candidate
        return None

    def _ask(self, goal: str, scene_summary: SceneSummary | None,
             errors: list[str], waited: list[float]) -> tuple[list[SubTask] | None, int]:
        """Up to 1 + max_retries requests; the sub-tasks of the first valid answer, if any.

        Failures are appended to ``errors``, each request's wall time to ``waited``."""
        places = scene_summary.place_names() if scene_summary and scene_summary.furniture else None
        schema = subtask_schema(places, tasks=self.known_tasks)
        example = self.example_for(goal)
        messages = build_messages(goal, scene_summary, example)
        attempts = 0
        for attempt in range(1 + self.max_retries):
            attempts += 1
            sent = time.perf_counter()
            try:
                reply = self.client.chat(messages, schema=schema, schema_name="decomposition",
                                         strict=True, max_tokens=self.max_tokens,
                                         temperature=0.0 if attempt == 0 else 0.7,
                                         seed=attempt)
            except LlmRequestError as error:
                errors.append(f"attempt {attempts}: {error}")
                continue
            finally:
                waited.append(time.perf_counter() - sent)
            outcome = parse_answer(reply.content, scene_summary, self.known_tasks)
            if outcome.ok and copies_example(outcome.subtasks, example):
                outcome.problems.append(
                    f"it only repeats the example's steps; decompose the goal '{goal}' itself")
            if outcome.ok:
                return outcome.subtasks, attempts
            errors.append(f"attempt {attempts}: " + "; ".join(outcome.problems[:3]))
            messages = messages[:2] + [
                {"role": "assistant", "content": reply.content[:2000]},
                {"role": "user", "content": "That answer was rejected: "
                 + "; ".join(outcome.problems[:5]) + ". Answer again with JSON only."},
            ]
        return None, attempts

    def decompose_detailed(self, goal: str,
                           scene_summary: SceneSummary | None = None) -> DecompositionResult:
        """Never raises for a misbehaving model or server: see ``fallback_reason`` and ``error``."""
        started = time.perf_counter()
        errors: list[str] = []
        waited: list[float] = []
        attempts = 0
        try:
            subtasks, attempts = self._ask(goal, scene_summary, errors, waited)
        except Exception as error:  # a bug must not end a run; it is recorded instead
            subtasks = None
            errors.append(f"unexpected {error.__class__.__name__}: {error}")
        if subtasks is not None:
            return DecompositionResult(goal, subtasks, self.name, attempts=attempts,
                                       latency_s=time.perf_counter() - started,
                                       llm_latency_s=sum(waited))
        reason = f"llm gave no valid answer in {attempts} attempt(s): " + " | ".join(errors)
        reason = " ".join(reason.split())[:_REASON_LIMIT]
        try:
            if self.fallback is None:
                raise DecompositionError("no fallback backend configured")
            result = self.fallback.decompose_detailed(goal, scene_summary)
        except Exception as error:  # no match, or the encoder missing: recorded, not raised
            message = str(error) if isinstance(error, DecompositionError) else \
                f"{error.__class__.__name__}: {error}"
            result = DecompositionResult(goal, [], "none",
                                         error=f"scripted fallback failed: {' '.join(message.split())}")
        result.fallback_reason = reason
        result.attempts = attempts
        result.latency_s = time.perf_counter() - started
        result.llm_latency_s = sum(waited)
        return result

    def decompose(self, goal: str, scene_summary: SceneSummary | None = None) -> list[SubTask]:
        result = self.decompose_detailed(goal, scene_summary)
        if not result.subtasks:
            raise DecompositionError(f"{result.fallback_reason}; {result.error}")
        return result.subtasks
