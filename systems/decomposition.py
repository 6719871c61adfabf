"""The scenario's decomposer: built from its ``decomposer`` section, told about its room.

The backends in ``planning.decomposition`` take plain values; this adapter checks the
scenario's settings (bad ones are a ScenarioError naming the field), summarises the room for
them and records each decomposition in the run's ``events.jsonl``.
"""

from __future__ import annotations

import math
from pathlib import Path

from planning.decomposition import (
    DecompositionError, DecompositionResult, FurniturePiece, GoalLibraryError, LlmBackend,
    SceneSummary, ScriptedBackend, make_llm_backend, make_scripted_backend,
)
from perception.llm_client import RESPONSE_FORMATS
from systems.errors import ScenarioError
from systems.layout import Layout
from systems.run_directory import RunDirectory
from systems.scenario import LlmDecomposer, Scenario, ScriptedDecomposer


def scene_summary(scenario: Scenario, layout: Layout | None = None) -> SceneSummary:
    """Furniture and object categories of the scenario's room; places default to the task's."""
    furniture = [FurniturePiece(f.name, f.kind) for f in scenario.room.furniture]
    if layout is not None:
        categories = [placed.category for placed in layout.objects]
    else:
        categories = [o.category for o in scenario.objects]
        categories += [c for sample in scenario.sample_objects for c in sample.categories]
    return SceneSummary(furniture, sorted(set(categories)), scenario.task.goal_place)


def knowledge_base_tasks() -> tuple[str, ...] | None:
    """The knowledge base's task names, or None where this tree has no knowledge base."""
    try:
        from perception.knowledge import load_knowledge_base
    except ImportError:
        return None
    return tuple(load_knowledge_base().task_names())


def _scripted(config: ScriptedDecomposer, source: str, path: str) -> ScriptedBackend:
    if not (math.isfinite(config.min_similarity) and 0.0 < config.min_similarity <= 1.0):
        raise ScenarioError(source, f"{path}.min_similarity", "must be in (0, 1]")
    library = None
    if config.library:
        library = Path(config.library).expanduser().resolve()
        if not library.is_file():
            raise ScenarioError(source, f"{path}.library", f"no such goal library {config.library!r}")
    try:
        return make_scripted_backend(config.min_similarity, library)
    except GoalLibraryError as error:
        raise ScenarioError(source, f"{path}.library", str(error)) from None


def build_decomposer(config: ScriptedDecomposer | LlmDecomposer,
                     source: str = "<scenario>") -> ScriptedBackend | LlmBackend:
    """The backend a scenario's ``decomposer`` selects; ScenarioError for bad settings."""
    if isinstance(config, ScriptedDecomposer):
        return _scripted(config, source, "decomposer")
    if not config.base_url.startswith(("http://", "https://")):
        raise ScenarioError(source, "decomposer.base_url", "must start with http:// or https://")
    if not (math.isfinite(config.timeout_s) and config.timeout_s > 0):
        raise ScenarioError(source, "decomposer.timeout_s", "must be a positive number of seconds")
    if not 0 <= config.max_retries <= 10:
        raise ScenarioError(source, "decomposer.max_retries", "must be 0 to 10")
    if config.response_format not in RESPONSE_FORMATS:
        raise ScenarioError(source, "decomposer.response_format",
                            f"must be one of {', '.join(RESPONSE_FORMATS)}")
    fallback = _scripted(config.fallback, source, "decomposer.fallback")
    return make_llm_backend(config.base_url, config.model, config.api_key_env, config.timeout_s,
                            config.max_retries, response_format=config.response_format,
                            fallback=fallback,
                            known_tasks=knowledge_base_tasks() if config.known_tasks_only else None)


def decompose_task(scenario: Scenario, *, source: str = "<scenario>",
                   layout: Layout | None = None, run: RunDirectory | None = None,
                   decomposer: ScriptedBackend | LlmBackend | None = None) -> DecompositionResult:
    """Decompose ``scenario.task.goal``; a goal nothing can decompose is a result, not a raise.

    The result (backend used, fallback reason, attempts, latency, sub-tasks) is appended to
    the run's events as ``decomposition``; it never contains the API key.
    """
    goal = scenario.task.goal.strip()
    if not goal:
        raise ScenarioError(source, "task.goal", "is empty: nothing to decompose")
    backend = decomposer if decomposer is not None else build_decomposer(scenario.decomposer, source)
    summary = scene_summary(scenario, layout)
    try:
        result = backend.decompose_detailed(goal, summary)
    except DecompositionError as error:
        result = DecompositionResult(goal, [], "none", error=str(error))
    if run is not None:
        run.event("decomposition", requested=backend.name, **result.to_json())
    return result
