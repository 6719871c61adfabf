"""The LLM decomposer against a real local server: SmolLM2-135M under llama-cpp-python.

The server is started on 127.0.0.1 on a free port, waited for with a bounded timeout and
always stopped. The 135M model is weak: the test accepts either a validated answer from it
or a scripted fallback whose reason is recorded, and checks which one happened is consistent.
Skipped only where the ``llm`` extra (``make setup-llm``) is not installed.
"""

from __future__ import annotations

import json

import pytest

from planning.decomposition import (
    FurniturePiece, LlmBackend, SceneSummary, make_llm_backend, make_scripted_backend,
    subtask_form_problem,
)
from planning.decomposition.llm import build_messages, parse_answer, subtask_schema
from perception.llm_client import ChatClient
from planning.decomposition.local_server import LocalLlamaServer, llama_server_available
from systems.decomposition import knowledge_base_tasks

pytestmark = pytest.mark.skipif(
    not llama_server_available(),
    reason="llama-cpp-python is not installed: `make setup-llm` installs the llm extra",
)

ROOM = SceneSummary(
    [FurniturePiece("desk", "desk"), FurniturePiece("table", "table"),
     FurniturePiece("shelf", "shelf"), FurniturePiece("coffee_table", "coffee_table")],
    ["laptop", "lamp", "notebook", "pen", "mug", "book", "remote", "cushion", "bowl", "glass"],
    default_place="table",  # a scenario's task.goal_place: where goals placed elsewhere go
)


@pytest.fixture(scope="module")
def server():
    with LocalLlamaServer(startup_timeout_s=180.0) as running:
        print(f"\nllama_cpp.server ready in {running.startup_s:.1f} s at {running.base_url}")
        yield running
        assert running._process is not None and running._process.poll() is None, running.log_tail()


# A paraphrase (a fallback must match it by meaning) of a goal other than the prompt's example.
GOAL = "get ready for a cinema evening at home"


def test_schema_constrained_reply_is_json_of_the_schema(server) -> None:
    """The raw reply to the backend's own first request (which then hits the prompt cache)."""
    client = ChatClient(server.base_url, timeout_s=60.0)
    example = LlmBackend(client, make_scripted_backend()).example_for(GOAL)
    assert example is not None and GOAL not in example.phrasings()
    reply = client.chat(build_messages(GOAL, ROOM, example),
                        schema=subtask_schema(ROOM.place_names()), max_tokens=400)
    print(f"reply in {reply.latency_s:.2f} s, {reply.completion_tokens} tokens: {reply.content}")
    data = json.loads(reply.content)  # the grammar allows nothing else
    assert isinstance(data["subtasks"], list) and 1 <= len(data["subtasks"]) <= 8
    for item in data["subtasks"]:
        assert set(item) == {"task", "place", "count"} and item["place"] in ROOM.place_names()
        assert subtask_form_problem(item["task"]) is None
    # The grammar fixes form, places and counts; only a repeated task can still be rejected.
    assert all("listed twice" in p for p in parse_answer(reply.content, ROOM).problems)


def _check(result, goal: str, max_attempts: int, library_goal: str) -> None:
    print(f"{goal!r}: {result.backend_used}, {result.attempts} attempt(s), "
          f"{result.latency_s:.2f} s ({result.llm_latency_s:.2f} s LLM), fallback: {result.fallback_reason or '-'}, subtasks: "
          f"{[(s.task, s.place, s.count) for s in result.subtasks]}")
    assert 1 <= result.attempts <= max_attempts and result.subtasks
    for sub in result.subtasks:
        assert subtask_form_problem(sub.task) is None and sub.place in ROOM.place_names()
    if result.backend_used == "llm":
        assert result.fallback_reason == ""
    else:
        assert result.backend_used == "scripted"
        assert result.fallback_reason.startswith(f"llm gave no valid answer in {result.attempts}")
        assert result.matched_goal == library_goal


def test_llm_backend_answers_or_falls_back_with_reason(server) -> None:
    """As a scenario runs it: answers restricted to the knowledge base's tasks, where present."""
    known = knowledge_base_tasks()
    backend = make_llm_backend(server.base_url, timeout_s=60.0, max_retries=0,
                               fallback=make_scripted_backend(), known_tasks=known)
    result = backend.decompose_detailed(GOAL, ROOM)
    _check(result, GOAL, 1, "set up a movie night")
    if known is not None:
        assert {s.task for s in result.subtasks} <= set(known)


@pytest.mark.slow
@pytest.mark.parametrize("known_tasks_only", [True, False])
@pytest.mark.parametrize("goal, library_goal", [
    ("make a reading corner", "make a reading corner"),
    ("get ready for a cinema evening at home", "set up a movie night"),
    ("prepare hot cocoa", "make hot chocolate"),
    ("clean my desk", "clean the desk"),
    ("wrap up a gift", "wrap a present"),
])
def test_llm_backend_with_retries(server, goal: str, library_goal: str,
                                  known_tasks_only: bool) -> None:
    """The full path with two retries: how often the 135M model passes, and how long it takes."""
    known = knowledge_base_tasks() if known_tasks_only else None
    backend = make_llm_backend(server.base_url, timeout_s=120.0, max_retries=2,
                               fallback=make_scripted_backend(), known_tasks=known)
    _check(backend.decompose_detailed(goal, ROOM), goal, 3, library_goal)


def test_too_short_timeout_against_real_server_falls_back(server) -> None:
    # Few tokens, so that the generation nobody waits for ends before the server is stopped.
    backend = LlmBackend(ChatClient(server.base_url, timeout_s=0.05), make_scripted_backend(),
                         max_retries=0, max_tokens=8)
    result = backend.decompose_detailed("build up a space for working", ROOM)
    assert result.backend_used == "scripted" and result.attempts == 1
    assert "within 0.05 s" in result.fallback_reason
    assert [s.place for s in result.subtasks] == ["desk"] * len(result.subtasks)
