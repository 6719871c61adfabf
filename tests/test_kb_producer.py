"""``afx kb produce`` against a real HTTP server on 127.0.0.1 that plays the LLM.

The server is a real ``http.server`` in a thread speaking the OpenAI chat-completions format;
its canned answers stand in for the model's text, so our client, the answer parsing, the
inspector pass, the validator and the merge all run for real.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from typer.testing import CliRunner

from afx.main import app
from perception.knowledge import load_knowledge_base
from perception.knowledge.producer import LlmEndpoint, LlmError, chat_json

KEY = "sk-test-not-a-real-key-7f3a"


class FakeLlm:
    """A chat-completions endpoint answering from a queue; records every request."""

    def __init__(self) -> None:
        self.answers: list[tuple[int, object]] = []  # (HTTP status, message content or raw body)
        self.requests: list[dict] = []
        owner = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:  # noqa: N802 (http.server's name)
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                owner.requests.append({"path": self.path, "headers": dict(self.headers), "body": body})
                status, content = owner.answers.pop(0) if owner.answers else (500, "no canned answer left")
                if status == 200:
                    payload = {"id": "x", "object": "chat.completion",
                               "choices": [{"index": 0, "finish_reason": "stop",
                                            "message": {"role": "assistant", "content": content}}]}
                else:  # an error body that echoes the key, as a careless proxy might
                    payload = {"error": f"{content}; Authorization: {self.headers.get('Authorization')}"}
                data = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, *args) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/v1"

    def answer(self, content: object, status: int = 200) -> None:
        self.answers.append((status, json.dumps(content) if isinstance(content, dict) else content))


@pytest.fixture
def llm() -> Iterator[FakeLlm]:
    fake = FakeLlm()
    thread = threading.Thread(target=fake.server.serve_forever, daemon=True)
    thread.start()
    yield fake
    fake.server.shutdown()
    fake.server.server_close()
    thread.join(timeout=5)


@pytest.fixture(autouse=True)
def _no_endpoint_from_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("AFX_LLM_BASE_URL", raising=False)
    monkeypatch.delenv("AFX_LLM_MODEL", raising=False)


PROPOSALS = {"tasks": [
    {"task": "Grate  cheese with something.", "categories": ["knife", "cutting_board"]},
    {"task": "water the plants with something", "categories": ["pitcher"]},        # duplicate
    {"task": "use a mug to drink", "categories": ["mug"]},                           # bad form
    {"task": "juggle with something", "categories": ["bowl"]},                       # inspector no
    {"task": "serve tea with something", "categories": ["cup", "mugg"]},             # bad category
    {"task": "scoop rice with something", "categories": ["spoon", "Paper Cup"]},
    {"task": "fold laundry with something"},                                         # malformed
]}
VERDICTS = {"verdicts": [
    {"task": "grate cheese with something", "accept": True, "categories": ["knife"], "reason": "board only holds"},
    {"task": "water the plants with something", "accept": True, "categories": ["pitcher"], "reason": "ok"},
    {"task": "use a mug to drink", "accept": True, "categories": ["mug"], "reason": "ok"},
    {"task": "juggle with something", "accept": False, "categories": [], "reason": "not a household task"},
    {"task": "serve tea with something", "accept": True, "categories": ["cup", "mugg"], "reason": "ok"},
    {"task": "scoop rice with something", "accept": True,
     "categories": ["paper_cup", "spoon", "laptop"], "reason": "a cup scoops more"},
]}


def _produce(out: Path, url: str, *extra: str):
    return CliRunner().invoke(app, ["kb", "produce", "--base-url", url, "--model", "smol",
                                    "--n", "2", "--out", str(out), *extra])


def test_produce_accepts_only_inspected_valid_new_tasks(llm: FakeLlm, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("AFX_TEST_KEY", KEY)
    llm.answer(PROPOSALS)
    llm.answer(VERDICTS)
    out = tmp_path / "grown.yaml"
    result = _produce(out, llm.url, "--api-key-env", "AFX_TEST_KEY")
    assert result.exit_code == 0, result.output
    assert "accepted 2 new tasks" in result.stdout

    base = load_knowledge_base()
    grown = load_knowledge_base(out)
    assert len(grown) == len(base) + 2
    assert grown.categories_serving("grate cheese with something") == ("knife",)
    # the inspector reordered and could not add 'laptop'; names were normalised
    assert grown.categories_serving("scoop rice with something") == ("paper_cup", "spoon")
    for rejected in ("use a mug to drink", "juggle with something", "serve tea with something"):
        assert rejected not in grown
    assert grown.task_names()[: len(base)] == base.task_names()
    assert grown.held_out_categories and grown.tasks("unseen")

    stages = result.stderr
    assert "duplicate" in stages and "not a household task" in stages
    assert "unknown category 'mugg'" in stages and "is not of the form" in stages
    assert "'task' text and a 'categories' list" in stages

    propose, inspect = llm.requests
    assert propose["path"] == "/v1/chat/completions"
    assert propose["headers"]["Authorization"] == f"Bearer {KEY}"
    assert propose["body"]["model"] == "smol"
    fmt = propose["body"]["response_format"]
    assert fmt["type"] == "json_object" and "cutting_board" in fmt["schema"]["properties"]["tasks"]["items"][
        "properties"]["categories"]["items"]["enum"]
    assert "verdicts" in inspect["body"]["response_format"]["schema"]["properties"]
    assert "grate cheese with something" in inspect["body"]["messages"][1]["content"]
    assert KEY not in result.output and KEY not in out.read_text()


def test_junk_answer_is_survived_by_the_next_round(llm: FakeLlm, tmp_path: Path) -> None:
    llm.answer("* * * * *")  # what a tiny model says when unconstrained
    llm.answer({"tasks": [{"task": "grate cheese with something", "categories": ["knife"]}]})
    llm.answer({"verdicts": [{"task": "grate cheese with something", "accept": True,
                              "categories": ["knife"], "reason": "ok"}]})
    out = tmp_path / "grown.yaml"
    result = _produce(out, llm.url, "--max-rounds", "3", "--response-format", "json_schema")
    assert result.exit_code == 0, result.output
    assert "round 1: the model's answer is not JSON" in result.stderr
    assert "grate cheese with something" in load_knowledge_base(out)
    # round 3 asked for the second task and got HTTP 500: a warning, and the one task is kept
    assert len(llm.requests) == 4 and "round 3:" in result.stderr and "accepted 1 new tasks" in result.stdout
    fmt = llm.requests[0]["body"]["response_format"]
    assert fmt["type"] == "json_schema" and fmt["json_schema"]["name"] == "tasks"


def test_server_errors_fail_without_leaking_the_key(llm: FakeLlm, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("AFX_TEST_KEY", KEY)
    out = tmp_path / "grown.yaml"
    result = _produce(out, llm.url, "--api-key-env", "AFX_TEST_KEY", "--max-rounds", "2")
    assert result.exit_code == 1
    assert "answered HTTP 500" in result.stderr and "***" in result.stderr
    assert KEY not in result.output
    assert "not written" in result.stderr and not out.exists()


def test_no_endpoint_configured_exits_2(tmp_path: Path, monkeypatch) -> None:
    result = CliRunner().invoke(app, ["kb", "produce", "--out", str(tmp_path / "x.yaml")])
    assert result.exit_code == 2
    assert "no LLM endpoint configured" in result.stderr
    monkeypatch.setenv("AFX_LLM_BASE_URL", "http://127.0.0.1:9/v1")
    monkeypatch.setenv("AFX_LLM_MODEL", "smol")
    missing = CliRunner().invoke(app, ["kb", "produce", "--out", str(tmp_path / "x.yaml"),
                                       "--api-key-env", "AFX_SURELY_UNSET_KEY"])
    assert missing.exit_code == 2 and "AFX_SURELY_UNSET_KEY, which is not set" in missing.stderr
    bad_url = CliRunner().invoke(app, ["kb", "produce", "--out", str(tmp_path / "x.yaml"),
                                       "--base-url", "ftp://example/v1"])
    assert bad_url.exit_code == 2 and "must start with http://" in bad_url.stderr


def test_unreachable_endpoint_is_a_clear_error() -> None:
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    endpoint = LlmEndpoint(f"http://127.0.0.1:{port}/v1", "smol", timeout_s=5)
    with pytest.raises(LlmError, match=f"cannot reach http://127.0.0.1:{port}/v1/chat/completions"):
        chat_json(endpoint, "s", "u", name="tasks", schema={}, temperature=0.0)
