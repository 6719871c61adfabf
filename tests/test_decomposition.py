"""Task decomposition: goal library, verb-pronoun form, MiniLM goal matching, LLM fallback, CLI.

The paraphrase set below is the acceptance test of the scripted backend: every goal of the
shipped library, at least three other wordings each, must map to that goal, and sentences
about something else must match nothing.
"""

from __future__ import annotations

import importlib.util
import json
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from afx.main import app
from planning.decomposition import (
    DecompositionError, FurniturePiece, GoalLibraryError, GoalNotMatched, SceneSummary, SubTask,
    check_against_knowledge_base, load_goal_library, make_llm_backend, make_scripted_backend,
    subtask_form_problem, validate_subtasks,
)
from planning.decomposition.llm import (
    LlmBackend, build_messages, copies_example, parse_answer, subtask_schema,
)
from perception.llm_client import ChatClient
from planning.decomposition.scripted import DEFAULT_MIN_SIMILARITY
from systems import ScenarioError, load_scenario
from systems.decomposition import build_decomposer, decompose_task, scene_summary
from systems.run_directory import RunDirectory
from systems.scenario import LlmDecomposer, ScriptedDecomposer
from tests.conftest import REPO

PARAPHRASES = {
    "build up a space for working": [
        "set up my office desk so i can work", "arrange a work area for me",
        "make a place where i can get some work done", "get my home office ready",
        "prepare my desk for a day of work"],
    "set the table for dinner": [
        "put out plates and cutlery for dinner", "lay out the dinner things on the table",
        "get the table set for tonight's meal", "get the table ready so we can eat dinner"],
    "prepare a picnic": [
        "get a picnic ready", "pack lunch for an outdoor meal in the park",
        "prepare food to eat outside on a blanket", "organise an outdoor lunch on the grass"],
    "make a reading corner": [
        "set up a comfortable place to read a book", "arrange a cosy reading nook",
        "create a little library corner to read in", "make a cosy place for reading"],
    "pack a school bag": [
        "put my school supplies in my backpack", "get my bag ready for school tomorrow",
        "pack the satchel for class", "get my schoolbag packed"],
    "set up a tea break": [
        "get things ready for a tea break", "prepare a pot of tea and some biscuits",
        "set out tea for two", "organise a short break with tea"],
    "clean the desk": [
        "wipe my desk clean", "clean up my work table", "get the dust and crumbs off the desk",
        "clean my desk"],
    "cook dinner": [
        "make dinner on the stove", "cook an evening meal",
        "prepare tonight's supper in the kitchen", "make the evening meal"],
    "make breakfast": [
        "fix breakfast", "prepare something to eat in the morning",
        "make a morning meal with cereal and coffee", "get the breakfast on the table"],
    "get ready to go out in the rain": [
        "get ready to go outside while it is raining", "prepare to leave the house in the rain",
        "get my things for walking in the rain", "prepare for going out in rainy weather"],
    "set up a movie night": [
        "set up for watching a movie", "prepare a film night in the living room",
        "get ready for a cinema evening at home", "organise a film night with popcorn"],
    "tidy up the living room": [
        "clean up the mess in the living room", "tidy the lounge",
        "put the sitting room back in order", "make the living room neat"],
    "fix a wobbly shelf": [
        "repair a shaky shelf", "fix the loose bookshelf", "do some diy repairs on the shelf",
        "repair the wobbly shelf on the wall"],
    "wrap a present": [
        "gift wrap a present", "wrap up a gift", "get a birthday present wrapped",
        "wrap the gift for my sister"],
    "water the plants": [
        "give water to the plants", "water my houseplants",
        "take care of the plants by watering them", "give my plants a drink"],
    "get ready for bed": [
        "prepare for bedtime", "get ready to go to sleep", "wind down before sleeping",
        "get ready to sleep"],
    "do office paperwork": [
        "handle the paperwork", "sort through my documents and bills",
        "do some admin work with papers", "file my paperwork"],
    "wash the dishes": [
        "wash up the dishes", "clean the dirty dishes", "do the dishes after dinner",
        "wash the plates and glasses"],
    "make hot chocolate": [
        "make a cup of hot chocolate", "prepare hot cocoa", "make a chocolate drink",
        "make some cocoa"],
    "get ready for grocery shopping": [
        "get ready to go grocery shopping", "prepare to buy groceries",
        "get ready for a trip to the supermarket", "get ready for a trip to the grocery store"],
}
UNRELATED = [
    "what is the capital of france", "tell me a joke", "the stock market fell sharply today",
    "how tall is mount everest", "play some jazz music", "the weather will be sunny tomorrow",
    "solve the equation for x", "translate this sentence into german",
    "who won the football match", "install the latest operating system update",
    "the train leaves at nine", "write a python function", "what time is it",
    "my favourite colour is blue", "call an ambulance",
]
WORKSPACE = REPO / "scenarios" / "build_workspace.yaml"


@pytest.fixture(scope="module")
def scripted():
    return make_scripted_backend()


def _closed_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


# --------------------------------------------------------------------------- library and form
def test_shipped_library_is_valid_and_large_enough() -> None:
    library = load_goal_library()
    assert len(library.goals) >= 15
    assert set(PARAPHRASES) == set(library.names())  # the paraphrase set covers every goal
    for goal in library.goals:
        assert len(goal.subtasks) >= 3
        for sub in goal.subtasks:
            assert subtask_form_problem(sub.task) is None
    assert "write notes with something" in library.task_texts()


@pytest.mark.parametrize("task", [
    "type with something", "write notes with something", "light up the desk with something",
    "protect items from rain with something", "wipe your mouth with something",
    "sit cross-legged on the floor with something",
])
def test_verb_pronoun_form_accepts(task: str) -> None:
    assert subtask_form_problem(task) is None


@pytest.mark.parametrize("task, reason", [
    ("Write notes with something", "lower case"),
    ("write notes", "must end with"),
    ("with something", "no verb"),
    ("the cup with something", "must start with a verb"),
    ("write something with something", "'something' before"),
    ("write  notes with something", "stray spaces"),
    ("write notes 2 with something", "plain letters"),
    ("go and get the big thing from over there with something", "more than 8 words"),
    ("work on building the space for with something", "cut short"),
    ("prepare hot cocoa with a cup with something", "second 'with'"),
    ("", "empty"),
])
def test_verb_pronoun_form_rejects(task: str, reason: str) -> None:
    problem = subtask_form_problem(task)
    assert problem is not None and reason in problem


@pytest.mark.parametrize("text, field, reason", [
    ("version: 2\ngoals: []\n", "version", "must be 1"),
    ("version: 1\ngoals:\n  - {name: a goal, place: desk, subtasks: [{task: write notes}]}\n",
     "goals[0].subtasks[0].task", "must end with"),
    ("version: 1\ngoals:\n  - {name: a goal, place: desk, colour: red, subtasks: []}\n",
     "goals[0].colour", "unknown field"),
    ("version: 1\ngoals:\n  - {name: a goal, place: desk, subtasks: [{task: type with something, count: 9}]}\n",
     "goals[0].subtasks[0].count", "1 to 6"),
    ("version: 1\ngoals:\n  - {name: a goal, place: Desk!, subtasks: [{task: type with something}]}\n",
     "goals[0].place", "furniture name"),
    ("version: 1\ngoals:\n  - {name: a goal, place: desk, subtasks: [{task: type with something}]}\n"
     "  - {name: other, aliases: [A  Goal], place: desk, subtasks: [{task: type with something}]}\n",
     "goals[1].aliases[0]", "already a phrasing of 'a goal'"),
    ("version: 1\ngoals: [\n", "line", "not valid YAML"),
])
def test_bad_library_names_file_and_field(tmp_path: Path, text: str, field: str, reason: str) -> None:
    path = tmp_path / "goals.yaml"
    path.write_text(text)
    with pytest.raises(GoalLibraryError) as caught:
        load_goal_library(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {field}") and reason in message and "\n" not in message


def test_check_against_knowledge_base_lists_unknown_tasks() -> None:
    library = load_goal_library()
    everything = library.task_texts()
    assert check_against_knowledge_base(library, everything) == []
    missing = check_against_knowledge_base(library, everything[1:])
    assert missing and all(task == everything[0] for _, task in missing)


@pytest.mark.skipif(importlib.util.find_spec("perception.knowledge") is None,
                    reason="perception.knowledge (the affordance knowledge base) is not in this tree yet")
def test_every_library_subtask_is_in_the_knowledge_base() -> None:
    from perception.knowledge import load_knowledge_base

    names = load_knowledge_base().task_names()
    missing = check_against_knowledge_base(load_goal_library(), names)
    assert missing == [], f"sub-tasks the knowledge base lacks: {missing}"
    # The two agree on the form: every knowledge-base task passes the decomposer's check.
    assert [n for n in names if subtask_form_problem(n)] == []


def test_scenario_default_threshold_is_the_measured_one() -> None:
    assert ScriptedDecomposer().min_similarity == DEFAULT_MIN_SIMILARITY


# --------------------------------------------------------------------------- matching
def test_paraphrases_map_to_their_goal(scripted) -> None:
    wrong = []
    for goal, phrasings in PARAPHRASES.items():
        assert len(phrasings) >= 3
        for text in phrasings:
            try:
                matched, similarity = scripted.match_goal(text)
            except GoalNotMatched as error:
                wrong.append(f"{text!r}: {error}")
                continue
            if matched.name != goal:
                wrong.append(f"{text!r} -> {matched.name!r} ({similarity:.2f}), expected {goal!r}")
    assert not wrong, "\n".join(wrong)


def test_unrelated_sentences_match_nothing_and_list_nearest(scripted) -> None:
    for text in UNRELATED:
        with pytest.raises(GoalNotMatched) as caught:
            scripted.match_goal(text)
        error = caught.value
        assert error.best < DEFAULT_MIN_SIMILARITY and len(error.nearest) == 3
        assert "nearest goals:" in str(error) and error.nearest[0][0] in str(error)


def test_exact_phrasing_needs_no_encoder() -> None:
    def refuse(texts):
        raise AssertionError("the encoder must not be called for an exact phrasing")

    backend = make_scripted_backend(encode=refuse)
    result = backend.decompose_detailed("  Build up a space for WORKING. ")
    assert result.matched_goal == "build up a space for working" and result.similarity == 1.0
    assert [s.task for s in result.subtasks][:3] == [
        "type with something", "write notes with something", "light up the desk with something"]


def test_encoder_gives_unit_vectors_and_caches() -> None:
    from perception.text_embedding import EMBEDDING_DIM, shared_encoder

    encoder = shared_encoder()
    first = encoder.encode(["drink water with something", "make breakfast"])
    assert first.shape == (2, EMBEDDING_DIM) and first.dtype == np.float32
    assert np.allclose(np.linalg.norm(first, axis=1), 1.0, atol=1e-5)
    started = time.perf_counter()
    again = encoder.encode(["make breakfast"])
    assert time.perf_counter() - started < 0.01 and np.array_equal(again[0], first[1])
    tokens = encoder.token_features(["drink water with something"])
    assert tokens.features.shape[2] == EMBEDDING_DIM and tokens.tokens[0][0] == "[CLS]"


# --------------------------------------------------------------------------- places
def test_places_resolve_to_the_room(scripted) -> None:
    room = SceneSummary([FurniturePiece("work_desk", "desk"), FurniturePiece("t1", "table")])
    assert {s.place for s in scripted.decompose("build up a space for working", room)} == {"work_desk"}
    no_desk = SceneSummary([FurniturePiece("t1", "table")], default_place="t1")
    assert {s.place for s in scripted.decompose("clean the desk", no_desk)} == {"t1"}
    with pytest.raises(DecompositionError, match="not in this room"):
        scripted.decompose("clean the desk", SceneSummary([FurniturePiece("t1", "table")]))


def test_validate_subtasks_bounds_and_duplicates() -> None:
    room = SceneSummary([FurniturePiece("desk", "desk")])
    ok = validate_subtasks([SubTask("type with something", "desk", 2)], room)
    assert ok.ok and ok.subtasks[0].place == "desk"
    bad = validate_subtasks([SubTask("type with something", "desk", 0),
                             SubTask("type with something", "sofa", None)], room)
    text = " | ".join(bad.problems)
    assert "count: must be 1 to 6" in text and "listed twice" in text and "'sofa' is not in this room" in text
    assert not validate_subtasks([], room).ok
    assert not validate_subtasks([SubTask("type with something", "desk", True)]).ok


def test_parse_answer_checks_model_output() -> None:
    room = SceneSummary([FurniturePiece("desk", "desk")])
    good = parse_answer('Sure: {"subtasks": [{"task": "Type with something.", "place": "desk", '
                        '"count": 1}]}', room)
    assert good.ok and good.subtasks == [SubTask("type with something", "desk", 1)]
    assert "not JSON" in parse_answer('{"subtasks": [* * *]}', room).problems[0]
    assert "no 'subtasks' list" in parse_answer('{"steps": []}', room).problems[0]
    assert not parse_answer('{"subtasks": [{"task": "desk", "place": "desk"}]}', room).ok
    schema = subtask_schema(["desk"])
    assert schema["properties"]["subtasks"]["items"]["properties"]["place"]["enum"] == ["desk"]
    known = {"type with something", "drink water with something"}
    task_schema = subtask_schema(["desk"], tasks=known)["properties"]["subtasks"]["items"]
    assert task_schema["properties"]["task"]["enum"] == sorted(known)
    answer = '{"subtasks": [{"task": "write notes with something", "place": "desk", "count": 1}]}'
    assert parse_answer(answer, room).ok
    assert "not a task of the knowledge base" in parse_answer(answer, room, known).problems[0]


def test_prompt_example_is_never_the_goal_asked_for(scripted) -> None:
    backend = LlmBackend(ChatClient("http://127.0.0.1:1/v1"), scripted)
    first = scripted.library.goals[0]
    assert backend.example_for("make breakfast") is first
    assert backend.example_for(first.name.upper()) is scripted.library.goals[1]
    room = SceneSummary([FurniturePiece("work_desk", "desk")], ["laptop"])
    system = build_messages("make breakfast", room, first)[0]["content"]
    assert "work_desk (desk)" in system and '"place": "work_desk"' in system
    copied = [SubTask(s.task, "work_desk") for s in first.subtasks[:2]]
    assert copies_example(copied, first)
    assert not copies_example(copied + [SubTask("eat cereal with something", "work_desk")], first)


# --------------------------------------------------------------------------- LLM failures
def test_unreachable_llm_falls_back_with_reason(scripted) -> None:
    port = _closed_port()
    backend = make_llm_backend(f"http://127.0.0.1:{port}/v1", "m", timeout_s=2.0, max_retries=1,
                               fallback=scripted)
    result = backend.decompose_detailed("make breakfast")
    assert result.backend_used == "scripted" and result.attempts == 2
    assert result.fallback_reason.startswith("llm gave no valid answer in 2 attempt(s)")
    assert "cannot reach" in result.fallback_reason
    assert result.matched_goal == "make breakfast" and result.subtasks


def test_silent_llm_times_out_within_bound(scripted) -> None:
    """A server that accepts and never answers costs timeout_s per attempt, not forever."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(4)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        listener.settimeout(0.2)
        while not stop.is_set():
            try:
                held.append(listener.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        port = listener.getsockname()[1]
        backend = make_llm_backend(f"http://127.0.0.1:{port}/v1", timeout_s=0.5, max_retries=1,
                                   fallback=scripted)
        started = time.perf_counter()
        result = backend.decompose_detailed("wash the dishes")
        elapsed = time.perf_counter() - started
    finally:
        stop.set()
        thread.join()
        for conn in held:
            conn.close()
        listener.close()
    assert elapsed < 3.0
    assert result.backend_used == "scripted" and "within 0.5 s" in result.fallback_reason


def test_llm_and_scripted_both_failing_is_a_result_not_a_crash(scripted) -> None:
    backend = make_llm_backend(f"http://127.0.0.1:{_closed_port()}/v1", timeout_s=1.0,
                               max_retries=0, fallback=scripted)
    result = backend.decompose_detailed("what is the capital of france")
    assert result.backend_used == "none" and result.subtasks == []
    assert "scripted fallback failed" in result.error and result.fallback_reason
    with pytest.raises(DecompositionError):
        backend.decompose("what is the capital of france")


# --------------------------------------------------------------------------- scenario adapter
def test_scenario_adapter_records_event_without_secret(tmp_path: Path, monkeypatch) -> None:
    secret = "sk-test-123456789"
    monkeypatch.setenv("AFX_TEST_KEY", secret)
    scenario = load_scenario(WORKSPACE, scenario_text=(
        "{decomposer: !LlmDecomposer {base_url: 'http://127.0.0.1:%d/v1', api_key_env: AFX_TEST_KEY,"
        " timeout_s: 1.0, max_retries: 0}}" % _closed_port()))
    summary = scene_summary(scenario)
    assert "desk" in summary.place_names() and summary.default_place == scenario.task.goal_place
    run = RunDirectory(tmp_path / "run")
    result = decompose_task(scenario, source=str(WORKSPACE), run=run)
    run.close()
    assert result.backend_used == "scripted" and result.subtasks
    events = (tmp_path / "run" / "events.jsonl").read_text()
    event = json.loads(events.splitlines()[-1])
    assert event["event"] == "decomposition" and event["requested"] == "llm"
    assert event["fallback_reason"] and event["subtasks"][0]["place"] in summary.place_names()
    assert secret not in events


def test_scenario_adapter_rejects_bad_settings() -> None:
    with pytest.raises(ScenarioError, match="decomposer.min_similarity"):
        build_decomposer(ScriptedDecomposer(min_similarity=1.5), "s.yaml")
    with pytest.raises(ScenarioError, match="decomposer.fallback.library: no such goal library"):
        build_decomposer(LlmDecomposer(fallback=ScriptedDecomposer(library="/nope.yaml")), "s.yaml")
    with pytest.raises(ScenarioError, match="decomposer.response_format"):
        build_decomposer(LlmDecomposer(response_format="xml"), "s.yaml")


def test_llm_decomposer_keeps_to_knowledge_base_tasks() -> None:
    assert build_decomposer(LlmDecomposer(known_tasks_only=False)).known_tasks is None
    backend = build_decomposer(LlmDecomposer())
    if importlib.util.find_spec("perception.knowledge") is None:
        assert backend.known_tasks is None
    else:
        assert "drink water with something" in backend.known_tasks
        assert set(load_goal_library().task_texts()) <= backend.known_tasks


# --------------------------------------------------------------------------- CLI
def test_cli_decompose_text_and_json() -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["decompose", "get my home office ready", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["matched_goal"] == "build up a space for working" and data["backend_used"] == "scripted"
    assert data["subtasks"][0] == {"task": "type with something", "place": "desk", "count": None}
    text = runner.invoke(app, ["decompose", "set the table for dinner", "--scenario", str(WORKSPACE)])
    assert text.exit_code == 0 and "set a place at the table with something x2 -> table" in text.stdout


def test_cli_no_match_exits_2_with_nearest_goals() -> None:
    result = CliRunner().invoke(app, ["decompose", "tell me a joke"])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: no goal in the library matches")
    assert "nearest goals:" in lines[0]


def test_cli_llm_backend_falls_back_and_says_why() -> None:
    url = f"http://127.0.0.1:{_closed_port()}/v1"
    result = CliRunner().invoke(app, ["decompose", "wrap a present", "--backend", "llm",
                                      "--base-url", url])
    assert result.exit_code == 0, result.output
    assert "fallback: llm gave no valid answer" in result.stdout
    assert "wrap a gift with something -> table" in result.stdout
