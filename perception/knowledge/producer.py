"""The paper's LLM pipeline for growing the knowledge base: propose, inspect, validate, merge.

An OpenAI-compatible chat endpoint (a local ``llama_cpp.server``, or any hosted one) is asked,
with JSON-constrained output, for new verb-pronoun tasks over our categories with ranked
serving categories. A second prompt asks the model to inspect each proposal (accept or reject,
drop or reorder categories, never add). What survives then passes the same validator the
shipped file does, is de-duplicated against the knowledge base and the other proposals, and is
merged with splits recomputed from the knowledge base's seed.

The API key, when one is needed, is read from the environment by the caller and only ever goes
into the ``Authorization`` header; error messages are scrubbed of it.
"""

from __future__ import annotations

import json
import random
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from perception.knowledge.categories import EXPECTED_CATEGORIES
from perception.knowledge.model import PRONOUN, KnowledgeBase, normalize_task
from perception.knowledge.store import build_document, task_entry
from perception.knowledge.validate import MAX_CATEGORIES, check_categories, check_task_text
from perception.llm_client import ChatClient, LlmRequestError

ResponseFormat = Literal["json_object", "json_schema"]

PROPOSAL_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "tasks": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "task": {"type": "string"},
                    "categories": {"type": "array", "items": {"type": "string", "enum": list(EXPECTED_CATEGORIES)},
                                   "minItems": 1, "maxItems": MAX_CATEGORIES},
                },
                "required": ["task", "categories"],
            },
        },
    },
    "required": ["tasks"],
}

VERDICT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "verdicts": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "task": {"type": "string"},
                    "accept": {"type": "boolean"},
                    "categories": {"type": "array", "items": {"type": "string", "enum": list(EXPECTED_CATEGORIES)}},
                    "reason": {"type": "string"},
                },
                "required": ["task", "accept", "categories", "reason"],
            },
        },
    },
    "required": ["verdicts"],
}

_PROPOSER_SYSTEM = (
    "You write an affordance knowledge base for a household robot. A task is a short everyday "
    f"activity written as a lower-case verb phrase ending in ' with {PRONOUN}', for example "
    f"'drink water with {PRONOUN}' or 'cut paper with {PRONOUN}'. For each task list the object "
    "categories that can really serve it, most suitable first, 1 to {max} of them, chosen only "
    "from: {cats}. Answer with JSON only."
)
_PROPOSER_USER = (
    "Examples of existing tasks:\n{examples}\n\nPropose {n} new, different tasks that are not "
    "in this list: {avoid}.\nAnswer as {{\"tasks\": [{{\"task\": \"...\", \"categories\": [...]}}]}}."
)
_INSPECTOR_SYSTEM = (
    "You inspect proposed entries of an affordance knowledge base for a household robot. For "
    "each proposal decide whether it is a sensible everyday task and whether every listed object "
    "category can really serve it. You may drop categories that do not serve it and reorder the "
    "rest so the most suitable comes first; never add categories. Reject tasks that are not "
    f"written as '<verb phrase> with {PRONOUN}'. Answer with JSON only."
)
_INSPECTOR_USER = (
    "Proposals:\n{proposals}\n\nAnswer as {{\"verdicts\": [{{\"task\": \"...\", \"accept\": true, "
    "\"categories\": [...], \"reason\": \"...\"}}]}} with one verdict per proposal."
)


class LlmError(RuntimeError):
    """The endpoint could not be reached or did not answer in the OpenAI chat format."""


@dataclass(frozen=True)
class LlmEndpoint:
    """Where and how to ask: ``base_url`` ends before ``/chat/completions`` (e.g. ``.../v1``).

    ``response_format`` picks the JSON constraint: ``json_object`` with a ``schema`` (what
    llama-cpp-python's server reads) or OpenAI's ``json_schema``.
    """

    base_url: str
    model: str
    api_key: str | None = field(default=None, repr=False)
    timeout_s: float = 120.0
    response_format: ResponseFormat = "json_object"
    max_tokens: int = 2048

    def __post_init__(self) -> None:
        if not self.base_url.startswith(("http://", "https://")):
            raise ValueError(f"base URL must start with http:// or https://, got {self.base_url!r}")
        if self.response_format not in ("json_object", "json_schema"):
            raise ValueError(f"response format must be json_object or json_schema, got {self.response_format!r}")

    @property
    def url(self) -> str:
        return self.base_url.rstrip("/") + "/chat/completions"


def _parse_json_text(content: str) -> Any:
    text = content.strip()
    if text.startswith("```"):  # some servers fence JSON even when asked not to
        text = text.strip("`").removeprefix("json").strip()
    return json.loads(text)


def chat_json(endpoint: LlmEndpoint, system: str, user: str, *, name: str, schema: dict[str, Any],
              temperature: float) -> Any:
    """One chat completion constrained to ``schema``; returns the parsed JSON of the answer."""
    client = ChatClient(endpoint.base_url, endpoint.model, endpoint.api_key or "",
                        endpoint.timeout_s, endpoint.response_format)
    messages = [{"role": "system", "content": system}, {"role": "user", "content": user}]
    try:
        content = client.chat(messages, schema=schema, schema_name=name, temperature=temperature,
                              max_tokens=endpoint.max_tokens).content
    except LlmRequestError as error:
        raise LlmError(str(error)) from None
    if not content:
        raise LlmError(f"{endpoint.url} answered without message content")
    try:
        return _parse_json_text(content)
    except ValueError:
        raise LlmError(f"the model's answer is not JSON: {' '.join(content.split())[:120]!r}") from None


@dataclass(frozen=True)
class Proposal:
    """One task the model proposed, normalised (lower case, single spaces, category names)."""

    task: str
    categories: tuple[str, ...]


@dataclass(frozen=True)
class Decision:
    """What became of one proposal: ``stage`` is where it stopped, or ``accepted``."""

    task: str
    categories: tuple[str, ...]
    stage: Literal["parse", "inspector", "validator", "duplicate", "surplus", "accepted"]
    reason: str = ""

    @property
    def accepted(self) -> bool:
        return self.stage == "accepted"


@dataclass
class ProduceResult:
    """Accepted entries, every decision, the merged document and how the splits moved."""

    accepted: list[dict[str, Any]]
    decisions: list[Decision]
    rounds: int
    errors: list[str]
    document: dict[str, Any] | None = None
    resplit_tasks: list[str] = field(default_factory=list)


def _category_name(value: object) -> object:
    return "_".join(value.strip().lower().split()) if isinstance(value, str) else value


def parse_proposals(data: Any) -> tuple[list[Proposal], list[Decision]]:
    """Proposals out of the model's JSON; malformed items become ``parse`` decisions."""
    items = data.get("tasks") if isinstance(data, dict) else None
    if not isinstance(items, list):
        return [], [Decision("", (), "parse", "answer has no 'tasks' list")]
    proposals, rejected = [], []
    for item in items:
        if not isinstance(item, dict) or not isinstance(item.get("task"), str) \
                or not isinstance(item.get("categories"), list):
            rejected.append(Decision(str(item)[:80], (), "parse", "item needs 'task' text and a 'categories' list"))
            continue
        task = " ".join(item["task"].split()).lower().rstrip(".")
        proposals.append(Proposal(task, tuple(_category_name(c) for c in item["categories"])))
    return proposals, rejected


def apply_verdicts(proposals: Sequence[Proposal], data: Any) -> tuple[list[Proposal], list[Decision]]:
    """Keep the proposals the inspector accepted, with its dropped / reordered categories."""
    items = data.get("verdicts") if isinstance(data, dict) else None
    verdicts: dict[str, dict] = {}
    for item in items if isinstance(items, list) else []:
        if isinstance(item, dict) and isinstance(item.get("task"), str):
            verdicts.setdefault(normalize_task(item["task"]), item)
    kept, rejected = [], []
    for p in proposals:
        verdict = verdicts.get(normalize_task(p.task))
        if verdict is None:
            rejected.append(Decision(p.task, p.categories, "inspector", "no verdict for this proposal"))
            continue
        reason = str(verdict.get("reason", "")).strip()
        if verdict.get("accept") is not True:
            rejected.append(Decision(p.task, p.categories, "inspector", reason or "rejected"))
            continue
        revised = verdict.get("categories")
        if isinstance(revised, list) and revised:
            names = [_category_name(c) for c in revised]
            cats = tuple(dict.fromkeys(c for c in names if c in p.categories))  # never adds
            if not cats:
                rejected.append(Decision(p.task, p.categories, "inspector", "kept none of the proposed categories"))
                continue
        else:
            cats = p.categories
        kept.append(Proposal(p.task, cats))
    return kept, rejected


def screen(proposals: Sequence[Proposal], known: set[str], limit: int) -> tuple[list[Proposal], list[Decision]]:
    """The validator's task rules and de-duplication, keeping at most ``limit``; ``known``
    (normalised names) grows by what is kept."""
    kept, decisions = [], []
    for p in proposals:
        problem = check_task_text(p.task)
        issues = check_categories(list(p.categories), "categories")
        if problem or issues:
            why = problem or "; ".join(f"{i.field_path}: {i.reason}" for i in issues)
            decisions.append(Decision(p.task, p.categories, "validator", why))
        elif normalize_task(p.task) in known:
            decisions.append(Decision(p.task, p.categories, "duplicate", "already in the knowledge base"))
        elif len(kept) >= limit:
            decisions.append(Decision(p.task, p.categories, "surplus", "beyond the number asked for"))
        else:
            known.add(normalize_task(p.task))
            kept.append(p)
            decisions.append(Decision(p.task, p.categories, "accepted"))
    return kept, decisions


def _examples(kb: KnowledgeBase, rng: random.Random, count: int) -> str:
    picked = rng.sample(list(kb.all_tasks), min(count, len(kb.all_tasks)))
    return "\n".join(json.dumps({"task": t.name, "categories": list(t.categories)}) for t in picked)


def produce(endpoint: LlmEndpoint, kb: KnowledgeBase, n: int, *, max_rounds: int = 3,
            batch: int = 10, seed: int = 0) -> ProduceResult:
    """Ask for tasks until ``n`` are accepted or ``max_rounds`` requests were made.

    Transport and format failures of one round are recorded in ``errors`` and the next round
    runs; the result's ``document`` is the merged knowledge base (None when nothing passed).
    """
    rng = random.Random(seed)
    known = {normalize_task(t.name) for t in kb.all_tasks}
    result = ProduceResult(accepted=[], decisions=[], rounds=0, errors=[])
    cats = ", ".join(EXPECTED_CATEGORIES)
    while len(result.accepted) < n and result.rounds < max_rounds:
        result.rounds += 1
        want = min(batch, n - len(result.accepted))
        avoid = "; ".join(rng.sample(sorted(known), min(40, len(known))))
        try:
            answer = chat_json(
                endpoint, _PROPOSER_SYSTEM.replace("{max}", str(MAX_CATEGORIES)).replace("{cats}", cats),
                _PROPOSER_USER.format(examples=_examples(kb, rng, 6), n=want, avoid=avoid),
                name="tasks", schema=PROPOSAL_SCHEMA, temperature=0.7,
            )
            proposals, rejected = parse_proposals(answer)
            result.decisions += rejected
            if not proposals:
                continue
            listing = "\n".join(json.dumps({"task": p.task, "categories": list(p.categories)}) for p in proposals)
            verdicts = chat_json(endpoint, _INSPECTOR_SYSTEM, _INSPECTOR_USER.format(proposals=listing),
                                 name="verdicts", schema=VERDICT_SCHEMA, temperature=0.0)
        except LlmError as error:
            result.errors.append(f"round {result.rounds}: {error}")
            continue
        inspected, rejected = apply_verdicts(proposals, verdicts)
        result.decisions += rejected
        kept, decisions = screen(inspected, known, limit=n - len(result.accepted))
        result.decisions += decisions
        result.accepted += [{"task": p.task, "categories": list(p.categories)} for p in kept]
    if result.accepted:
        before = {t.name: t.split for t in kb.all_tasks}
        result.document = build_document(
            [task_entry(t) for t in kb.all_tasks] + result.accepted, seed=kb.seed,
            unseen_task_fraction=kb.unseen_task_fraction,
            held_out_category_fraction=kb.held_out_category_fraction, always_seen=kb.always_seen,
        )
        result.resplit_tasks = [e["task"] for e in result.document["tasks"]
                                if e["task"] in before and before[e["task"]] != e["split"]]
    return result
