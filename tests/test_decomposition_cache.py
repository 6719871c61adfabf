"""Decompositions are cached on disk: a second run of the same goal in the same room builds
no backend and asks no one; another goal, room or setting is decomposed afresh."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

import systems.decomposition as decomposition
from systems import load_scenario
from systems.run_directory import RunDirectory
from tests.conftest import REPO

WORKSPACE = REPO / "scenarios" / "build_workspace.yaml"


def test_second_decomposition_comes_from_the_cache(tmp_path: Path, monkeypatch) -> None:
    built: list[str] = []
    real_build = decomposition.build_decomposer

    def counting_build(config, source="<scenario>"):
        built.append(type(config).__name__)
        return real_build(config, source)

    monkeypatch.setattr(decomposition, "build_decomposer", counting_build)
    scenario = load_scenario(WORKSPACE)
    cache = tmp_path / "cache"
    tic = time.perf_counter()
    first = decomposition.decompose_task(scenario, cache_dir=cache)
    first_s = time.perf_counter() - tic
    assert first.backend_used == "scripted" and first.subtasks and built == ["ScriptedDecomposer"]
    assert len(list((cache / "decompositions").glob("*.json"))) == 1

    run = RunDirectory(tmp_path / "run")
    tic = time.perf_counter()
    second = decomposition.decompose_task(scenario, cache_dir=cache, run=run)
    second_s = time.perf_counter() - tic
    run.close()
    assert built == ["ScriptedDecomposer"], "the second call built a backend"
    assert second.to_json() == first.to_json()
    event = json.loads((tmp_path / "run" / "events.jsonl").read_text().splitlines()[-1])
    assert event["event"] == "decomposition" and event["cached"] is True
    assert second_s < first_s, (first_s, second_s)
    print(f"decomposition: first {first_s:.3f} s, cached {second_s * 1000:.1f} ms")

    # Another room is another key: decomposed again.
    scenario.task.goal_place = next(f.name for f in scenario.room.furniture
                                    if f.name != scenario.task.goal_place)
    decomposition.decompose_task(scenario, cache_dir=cache)
    assert len(built) == 2
    assert len(list((cache / "decompositions").glob("*.json"))) == 2


def test_failures_are_not_cached(tmp_path: Path) -> None:
    scenario = load_scenario(WORKSPACE, scenario_text="{task: {goal: 'qwzx plorb vench'}}")
    result = decomposition.decompose_task(scenario, cache_dir=tmp_path)
    assert not result.subtasks and result.error
    assert not list(tmp_path.glob("decompositions/*.json"))


@pytest.mark.parametrize("change", ["{decomposer: {min_similarity: 0.6}}", "{task: {goal: 'make a drink'}}"])
def test_keys_follow_settings_and_goal(change: str) -> None:
    base = load_scenario(WORKSPACE)
    other = load_scenario(WORKSPACE, scenario_text=change)
    summary = decomposition.scene_summary(base)
    key = decomposition.decomposition_cache_key(base.task.goal, base.decomposer, summary)
    assert key == decomposition.decomposition_cache_key(base.task.goal, base.decomposer, summary)
    assert key != decomposition.decomposition_cache_key(
        other.task.goal, other.decomposer, decomposition.scene_summary(other))
