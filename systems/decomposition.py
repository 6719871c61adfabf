"""The scenario's decomposer: built from its ``decomposer`` section, told about its room.

The backends in ``planning.decomposition`` take plain values; this adapter checks the
scenario's settings (bad ones are a ScenarioError naming the field), summarises the room for
them and records each decomposition in the run's ``events.jsonl``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

from planning.decomposition import (
    DecompositionError, DecompositionResult, FurniturePiece, GoalLibraryError, LlmBackend,
    SceneSummary, ScriptedBackend, make_llm_backend, make_scripted_backend,
)
from perception.knowledge import DEFAULT_PATH as KNOWLEDGE_BASE_PATH
from perception.files import write_text_atomic
from perception.llm_client import RESPONSE_FORMATS
from planning.decomposition import SubTask
from planning.decomposition.goal_library import DEFAULT_LIBRARY
from systems.object_assets import default_cache_dir
from systems.errors import ScenarioError
from systems.layout import Layout
from systems.run_directory import RunDirectory
from systems.scenario import LlmDecomposer, Scenario, ScriptedDecomposer

# Bumped when cached decompositions must not be reused (a change of their format or meaning).
DECOMPOSITION_CACHE_VERSION = 1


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


def _file_digest(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    except OSError:
        return ""


def decomposition_cache_key(goal: str, config: ScriptedDecomposer | LlmDecomposer,
                            summary: SceneSummary) -> str:
    """What a decomposition depends on: the goal, the decomposer's settings (its tag and
    fields; the key itself is never among them), the room and the goal library / knowledge
    base files the backends read."""
    scripted = config.fallback if isinstance(config, LlmDecomposer) else config
    library = Path(scripted.library).expanduser() if scripted.library else DEFAULT_LIBRARY
    payload = {
        "version": DECOMPOSITION_CACHE_VERSION, "goal": goal,
        "decomposer": [type(config).__name__, dataclasses.asdict(config)],
        "scene": dataclasses.asdict(summary), "library": _file_digest(library),
        "knowledge_base": _file_digest(KNOWLEDGE_BASE_PATH),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:24]


def _cached_result(path: Path) -> DecompositionResult | None:
    try:
        data = json.loads(path.read_text())
        data["subtasks"] = [SubTask(**s) for s in data["subtasks"]]
        return DecompositionResult(**data)
    except (OSError, ValueError, TypeError, KeyError):
        return None  # a missing or damaged entry is recomputed


def decompose_task(scenario: Scenario, *, source: str = "<scenario>",
                   layout: Layout | None = None, run: RunDirectory | None = None,
                   decomposer: ScriptedBackend | LlmBackend | None = None,
                   cache_dir: Path | None = None, use_cache: bool = True) -> DecompositionResult:
    """Decompose ``scenario.task.goal``; a goal nothing can decompose is a result, not a raise.

    Results the requested backend itself produced are kept in ``<cache>/decompositions/``
    (the object cache's root unless ``cache_dir``) keyed by :func:`decomposition_cache_key`,
    so a second run of the same goal in the same room neither loads the sentence encoder
    nor asks the LLM again; fallbacks and failures are not cached. The result (backend used,
    fallback reason, attempts, latency, sub-tasks, whether it came from the cache) is
    appended to the run's events as ``decomposition``; it never contains the API key.
    """
    goal = scenario.task.goal.strip()
    if not goal:
        raise ScenarioError(source, "task.goal", "is empty: nothing to decompose")
    summary = scene_summary(scenario, layout)
    root = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    entry = root / "decompositions" / f"{decomposition_cache_key(goal, scenario.decomposer, summary)}.json"
    requested = "llm" if isinstance(scenario.decomposer, LlmDecomposer) else "scripted"
    started = time.perf_counter()
    result = _cached_result(entry) if use_cache and decomposer is None else None
    if result is not None:
        if run is not None:
            run.event("decomposition", requested=requested, cached=True,
                      lookup_s=time.perf_counter() - started, **result.to_json())
        return result
    backend = decomposer if decomposer is not None else build_decomposer(scenario.decomposer, source)
    try:
        result = backend.decompose_detailed(goal, summary)
    except DecompositionError as error:
        result = DecompositionResult(goal, [], "none", error=str(error))
    if use_cache and decomposer is None and result.subtasks and not result.fallback_reason \
            and result.backend_used == backend.name:
        write_text_atomic(entry, json.dumps(result.to_json(), indent=1))
    if run is not None:
        run.event("decomposition", requested=backend.name, cached=False, **result.to_json())
    return result
