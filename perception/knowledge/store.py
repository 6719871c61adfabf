"""Reading and writing ``assets/knowledge/tasks.yaml`` (``yaml.safe_load`` only)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from perception.knowledge.model import KnowledgeBase, Task, default_noun_template
from perception.knowledge.splits import compute_splits
from perception.knowledge.validate import FORMAT_VERSION, Issue, KnowledgeBaseError, check_knowledge_base

DEFAULT_PATH = Path(__file__).resolve().parents[2] / "assets" / "knowledge" / "tasks.yaml"

# libyaml's safe loader when PyYAML was built with it (same rules as yaml.safe_load, ~7x faster).
_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

HEADER = """\
# Affordance knowledge base: verb-pronoun tasks and the object categories that serve them,
# most preferred first (rank 1). Format and splits: docs/knowledge.md. Check with
# `afx kb validate`; the splits are recomputed from splits.seed by `afx kb split`.
"""


class _Dumper(yaml.SafeDumper):
    """Lists of single words (categories, ranks) on one line, lists of phrases one per line."""


def _represent_list(dumper: yaml.SafeDumper, items: list) -> yaml.Node:
    words = all(isinstance(i, (int, str)) and " " not in str(i) for i in items)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", items, flow_style=words)


_Dumper.add_representer(list, _represent_list)


def read_document(path: str | Path) -> tuple[Any, list[Issue]]:
    """The parsed YAML of ``path``, or the problem that kept it from parsing."""
    path = Path(path)
    if not path.is_file():
        return None, [Issue("", "no such knowledge-base file")]
    try:
        return yaml.load(path.read_text(encoding="utf-8"), Loader=_SafeLoader), []
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else ""
        return None, [Issue(where, f"not valid YAML: {getattr(error, 'problem', None) or error}")]
    except (OSError, UnicodeDecodeError) as error:
        return None, [Issue("", f"cannot read: {error}")]


def validate_file(path: str | Path) -> tuple[KnowledgeBase | None, list[Issue]]:
    """Every problem of the file at ``path`` (empty when it is a valid knowledge base)."""
    data, issues = read_document(path)
    if issues:
        return None, issues
    return check_knowledge_base(data, str(path))


def load_knowledge_base(path: str | Path | None = None) -> KnowledgeBase:
    """Load and validate a knowledge base (default: the shipped ``tasks.yaml``).

    Raises :class:`KnowledgeBaseError` whose message is ``file: field.path: reason``.
    """
    path = DEFAULT_PATH if path is None else Path(path)
    kb, issues = validate_file(path)
    if issues:
        raise KnowledgeBaseError(str(path), issues)
    assert kb is not None
    return kb


def task_entry(task: Task) -> dict[str, Any]:
    """One task as the file stores it; defaults (implied ranks, template) are left out."""
    entry: dict[str, Any] = {"task": task.name, "categories": list(task.categories)}
    if task.ranks != tuple(range(1, len(task.categories) + 1)):
        entry["ranks"] = list(task.ranks)
    if task.noun_template != default_noun_template(task.name):
        entry["noun_template"] = task.noun_template
    entry["split"] = task.split
    return entry


def build_document(
    entries: Sequence[dict[str, Any]],
    *,
    seed: int,
    unseen_task_fraction: float,
    held_out_category_fraction: float,
    always_seen: Sequence[str],
) -> dict[str, Any]:
    """A complete document for task entries (``task``, ``categories``, optional ``ranks`` and
    ``noun_template``), with splits computed from the seed (any ``split`` given is replaced)."""
    assignment = compute_splits(
        [(e["task"], e["categories"]) for e in entries], seed=seed,
        unseen_task_fraction=unseen_task_fraction,
        held_out_category_fraction=held_out_category_fraction, always_seen=always_seen,
    )
    tasks = [{**{k: v for k, v in e.items() if k != "split"}, "split": assignment.task_splits[e["task"]]}
             for e in entries]
    return {
        "format_version": FORMAT_VERSION,
        "splits": {
            "seed": seed,
            "unseen_task_fraction": unseen_task_fraction,
            "held_out_category_fraction": held_out_category_fraction,
            "always_seen": list(always_seen),
            "held_out_categories": list(assignment.held_out_categories),
        },
        "tasks": tasks,
    }


def resplit(kb: KnowledgeBase, seed: int | None = None) -> dict[str, Any]:
    """The document of ``kb`` with its splits recomputed (from ``seed``, default its own)."""
    return build_document(
        [task_entry(t) for t in kb.all_tasks], seed=kb.seed if seed is None else seed,
        unseen_task_fraction=kb.unseen_task_fraction,
        held_out_category_fraction=kb.held_out_category_fraction, always_seen=kb.always_seen,
    )


def write_document(document: dict[str, Any], path: str | Path) -> KnowledgeBase:
    """Validate ``document`` and write it to ``path``; nothing is written when it is invalid."""
    path = Path(path)
    kb, issues = check_knowledge_base(document, str(path))
    if issues:
        raise KnowledgeBaseError(str(path), issues)
    text = yaml.dump(document, Dumper=_Dumper, sort_keys=False, width=100)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + text, encoding="utf-8")
    assert kb is not None
    return kb
