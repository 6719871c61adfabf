"""``afx kb``: validate, describe, re-split and grow the affordance knowledge base."""

from __future__ import annotations

import json
import os
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape

from afx.console import EXIT_BAD_INPUT, EXIT_RUN_FAILED, fail, print_error
from perception.knowledge import DEFAULT_PATH, KnowledgeBaseError, validate_file
from perception.knowledge.producer import LlmEndpoint, produce
from perception.knowledge.stats import knowledge_base_stats
from perception.knowledge.store import resplit, write_document

app = typer.Typer(help="The affordance knowledge base (assets/knowledge/tasks.yaml).", no_args_is_help=True)
_err = Console(stderr=True)


def _load(path: Path | None):
    path = DEFAULT_PATH if path is None else path
    kb, issues = validate_file(path)
    if issues:
        for issue in issues:
            print_error(issue.format(str(path)))
        raise typer.Exit(EXIT_BAD_INPUT)
    return kb


def validate(path: Path = typer.Argument(None, help="Knowledge-base YAML (default: the shipped one).")) -> None:
    """Check a knowledge-base file; prints every problem, one line each, and exits 2 on any."""
    kb = _load(path)
    print(f"{kb.source}: ok: {len(kb)} tasks ({len(kb.tasks('seen'))} seen, {len(kb.tasks('unseen'))} unseen), "
          f"{len(kb.categories)} categories, held out: {', '.join(kb.held_out_categories)}")


def stats(
    path: Path = typer.Argument(None, help="Knowledge-base YAML (default: the shipped one)."),
    as_json: bool = typer.Option(False, "--json", help="Print the counts as JSON."),
) -> None:
    """Counts per split and per category, and how many categories the tasks have."""
    from perception.objects import CATEGORIES

    s = knowledge_base_stats(_load(path), library=CATEGORIES)
    if as_json:
        print(json.dumps(s, indent=2))
        return
    print(f"{s['source']}: {s['tasks']} tasks, {s['categories_used']} categories, seed {s['seed']}")
    print("splits: " + ", ".join(f"{k} {v}" for k, v in s["splits"].items()))
    print("held-out categories: " + ", ".join(s["held_out_categories"]))
    print("tasks with n categories: " + ", ".join(f"{k}: {v}" for k, v in s["categories_per_task"].items()))
    print(f"{'category':<14} {'tasks':>5} {'rank1':>5} {'seen':>5} {'unseen':>6}")
    for cat, c in sorted(s["per_category"].items(), key=lambda kv: -kv[1]["tasks"]):
        mark = "  held out" if c["held_out"] else ""
        print(f"{cat:<14} {c['tasks']:>5} {c['rank1']:>5} {c['seen_tasks']:>5} {c['unseen_tasks']:>6}{mark}")
    if s["missing_from_library"]:
        print("not yet in the object library: " + ", ".join(s["missing_from_library"]))


def split(
    path: Path = typer.Argument(None, help="Knowledge-base YAML (default: the shipped one)."),
    seed: int = typer.Option(None, "--seed", help="Split seed (default: the file's splits.seed)."),
    out: Path = typer.Option(None, "--out", "-o", help="File to write (default: PATH itself)."),
) -> None:
    """Recompute the seen / unseen and held-out-category splits from the seed and write them."""
    kb = _load(path)
    target = out or Path(kb.source)
    try:
        new = write_document(resplit(kb, seed), target)
    except KnowledgeBaseError as error:
        fail(str(error))
    moved = sum(1 for a, b in zip(kb.all_tasks, new.all_tasks) if a.split != b.split)
    print(f"{target}: {len(new.tasks('unseen'))} of {len(new)} tasks unseen ({moved} changed), "
          f"held out: {', '.join(new.held_out_categories)}")


def produce_command(
    out: Path = typer.Option(..., "--out", "-o", help="Where to write the merged knowledge base."),
    n: int = typer.Option(10, "--n", min=1, help="How many new tasks to accept."),
    base_url: str = typer.Option(None, "--base-url", envvar="AFX_LLM_BASE_URL",
                                 help="OpenAI-compatible endpoint, up to /v1 (env AFX_LLM_BASE_URL)."),
    model: str = typer.Option(None, "--model", envvar="AFX_LLM_MODEL", help="Model name (env AFX_LLM_MODEL)."),
    api_key_env: str = typer.Option(None, "--api-key-env",
                                    help="Name of the environment variable holding the API key."),
    base: Path = typer.Option(None, "--base", help="Knowledge base to extend (default: the shipped one)."),
    max_rounds: int = typer.Option(3, "--max-rounds", min=1, help="Proposal requests at most."),
    batch: int = typer.Option(10, "--batch", min=1, help="Tasks asked for per request."),
    response_format: str = typer.Option("json_object", "--response-format",
                                        help="json_object (llama-cpp-python: with a schema) or json_schema (OpenAI)."),
    timeout_s: float = typer.Option(120.0, "--timeout", help="Seconds to wait for one answer."),
    seed: int = typer.Option(0, "--seed", help="Seed for the examples shown to the model."),
) -> None:
    """Ask an LLM for new tasks, inspect them with a second prompt, validate, merge and write."""
    if not base_url or not model:
        fail("no LLM endpoint configured: pass --base-url URL and --model NAME "
                    "(or set AFX_LLM_BASE_URL and AFX_LLM_MODEL)")
    api_key = None
    if api_key_env:
        api_key = os.environ.get(api_key_env)
        if not api_key:
            fail(f"--api-key-env names {api_key_env}, which is not set in the environment")
    if out.exists() and out.is_dir():
        fail(f"{out}: --out is a directory, not a file")
    kb = _load(base)
    try:
        endpoint = LlmEndpoint(base_url, model, api_key=api_key, timeout_s=timeout_s,
                               response_format=response_format)
    except ValueError as error:
        fail(str(error))

    result = produce(endpoint, kb, n, max_rounds=max_rounds, batch=batch, seed=seed)
    for message in result.errors:
        _err.print(f"[yellow]warning:[/] {escape(message)}", highlight=False, soft_wrap=True)
    for d in result.decisions:
        line = f"{d.stage:<9} {d.task!r} {list(d.categories)}" + (f": {d.reason}" if d.reason else "")
        _err.print(escape(line), highlight=False, soft_wrap=True)
    if result.document is None:
        fail(f"no proposal was accepted in {result.rounds} rounds; {out} not written", EXIT_RUN_FAILED)
    try:
        merged = write_document(result.document, out)
    except KnowledgeBaseError as error:
        fail(f"the merged knowledge base does not validate: {error}", EXIT_RUN_FAILED)
    print(f"{out}: accepted {len(result.accepted)} new tasks of {len(result.decisions)} proposals in "
          f"{result.rounds} rounds; {len(merged)} tasks, {len(result.resplit_tasks)} existing tasks changed split")


app.command("validate")(validate)
app.command("stats")(stats)
app.command("split")(split)
app.command("produce")(produce_command)
