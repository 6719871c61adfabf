"""``afx decompose "GOAL"``: the sub-tasks a goal becomes, from the scripted or the LLM backend."""

from __future__ import annotations

import json
from contextlib import ExitStack
from enum import Enum
from pathlib import Path

import typer

from afx.console import fail
from planning.decomposition import DecompositionResult, SceneSummary
from planning.decomposition.local_server import LocalLlamaServer, LocalServerError
from systems import ScenarioError, load_scenario
from systems.decomposition import build_decomposer, scene_summary
from systems.scenario import LlmDecomposer, ScriptedDecomposer


class Backend(str, Enum):
    scripted = "scripted"
    llm = "llm"


def _print_result(result: DecompositionResult) -> None:
    how = result.backend_used
    if result.matched_goal:
        how += f", matched '{result.matched_goal}' (similarity {result.similarity:.2f})"
    if result.attempts:
        how += f", {result.attempts} LLM request(s)"
    typer.echo(f"{result.goal}: {how}, {result.latency_s:.2f} s")
    if result.fallback_reason:
        typer.echo(f"fallback: {result.fallback_reason}")
    for i, sub in enumerate(result.subtasks, 1):
        count = f" x{sub.count}" if sub.count else ""
        typer.echo(f"{i:2d}. {sub.task}{count} -> {sub.place}")


def _apply_options(config: ScriptedDecomposer | LlmDecomposer, backend: Backend | None,
                   base_url: str | None, model: str | None, api_key_env: str | None,
                   min_similarity: float | None) -> ScriptedDecomposer | LlmDecomposer:
    """The scenario's (or default) decomposer settings with the command line's on top."""
    if backend is Backend.llm and not isinstance(config, LlmDecomposer):
        config = LlmDecomposer(fallback=config)
    elif backend is Backend.scripted and isinstance(config, LlmDecomposer):
        config = config.fallback
    scripted = config.fallback if isinstance(config, LlmDecomposer) else config
    if min_similarity is not None:
        scripted.min_similarity = min_similarity
    if isinstance(config, LlmDecomposer):
        config.base_url = base_url or config.base_url
        config.model = model if model is not None else config.model
        config.api_key_env = api_key_env if api_key_env is not None else config.api_key_env
    return config


def decompose(
    goal: str = typer.Argument(..., help="The composite goal in words, e.g. 'build up a space for working'."),
    backend: Backend = typer.Option(
        None, "--backend", "-b",
        help="scripted (goal library) or llm (OpenAI-compatible endpoint). Default: the "
             "scenario's decomposer with --scenario, else scripted."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as one JSON object."),
    scenario: Path = typer.Option(
        None, "--scenario", "-s",
        help="Scenario YAML: its decomposer settings and its room (furniture names as places)."),
    base_url: str = typer.Option(None, "--base-url", help="LLM endpoint, e.g. http://127.0.0.1:8080/v1."),
    model: str = typer.Option(None, "--model", help="LLM model name sent with each request."),
    api_key_env: str = typer.Option(None, "--api-key-env", help="Environment variable holding the API key."),
    min_similarity: float = typer.Option(
        None, "--min-similarity", help="Scripted matcher threshold (default 0.55)."),
    local_server: bool = typer.Option(
        False, "--local-server",
        help="Serve the packaged SmolLM2-135M on 127.0.0.1 for this command (needs "
             "`make setup-llm`); implies --backend llm."),
) -> None:
    """Split a composite goal into ordered verb-pronoun sub-tasks with goal places.

    Exit code 2 when no goal of the library matches (the nearest goals are listed) or the
    input is bad; an LLM that fails falls back to the scripted backend and says why.
    """
    summary: SceneSummary | None = None
    config: ScriptedDecomposer | LlmDecomposer = ScriptedDecomposer()
    source = "afx decompose"
    try:
        if scenario is not None:
            source = str(scenario)
            loaded = load_scenario(scenario)
            summary = scene_summary(loaded)
            config = loaded.decomposer
        config = _apply_options(config, Backend.llm if local_server else backend,
                                base_url, model, api_key_env, min_similarity)
    except ScenarioError as error:
        fail(str(error))
    with ExitStack() as stack:
        if local_server:
            try:
                config.base_url = stack.enter_context(LocalLlamaServer()).base_url
            except LocalServerError as error:
                fail(str(error))
        try:
            result = build_decomposer(config, source).decompose_detailed(goal, summary)
        except ValueError as error:  # ScenarioError, DecompositionError, GoalNotMatched
            fail(str(error))
    if not result.subtasks:
        fail(f"{result.error} (LLM: {result.fallback_reason})")
    if as_json:
        typer.echo(json.dumps(result.to_json(), sort_keys=True))
    else:
        _print_result(result)
