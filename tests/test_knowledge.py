"""The shipped knowledge base, each validator rule on a crafted bad file, splits and prompts."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from afx.main import app
from perception.knowledge import (
    DEFAULT_PATH,
    EXPECTED_CATEGORIES,
    TRIAL_TASKS,
    KnowledgeBaseError,
    UnknownTaskError,
    compute_splits,
    load_knowledge_base,
    noun_phrase,
    validate_file,
)
from perception.objects import CATEGORIES

SUBTASKS = (
    "write notes", "light up the desk", "type", "drink water", "hold pens", "cut paper",
    "read a story", "sit comfortably", "carry books", "pour tea", "boil water", "eat soup",
    "serve food", "cut vegetables", "wipe the table", "clean the dishes", "brush teeth",
    "store snacks", "carry things", "decorate the table", "watch a movie", "make a call",
    "measure a line", "staple papers", "tape a box", "hang a picture", "tighten a screw",
    "dry hands",
)


def _dump(doc: dict) -> str:
    return yaml.dump(doc, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)


@pytest.fixture(scope="module")
def kb():
    return load_knowledge_base()


@pytest.fixture(scope="module")
def document() -> dict:
    return yaml.safe_load(DEFAULT_PATH.read_text())


def test_shipped_file_is_valid_and_large(kb) -> None:
    assert kb.source == str(DEFAULT_PATH)
    assert len(kb) >= 300
    assert all(1 <= len(t.categories) <= 6 for t in kb.tasks())
    assert all(t.name.endswith(" with something") and t.verb_phrase for t in kb.tasks())
    assert set(kb.categories) <= set(EXPECTED_CATEGORIES)
    assert len(EXPECTED_CATEGORIES) == 47 and set(kb.categories) == set(EXPECTED_CATEGORIES)


def test_categories_exist_in_the_object_library(kb) -> None:
    present = set(kb.categories) & set(CATEGORIES)
    assert present, "the object library shares no category with the knowledge base"
    assert present <= set(EXPECTED_CATEGORIES)
    missing = sorted(set(kb.categories) - set(CATEGORIES))
    if missing:
        pytest.skip(f"object library lacks {len(missing)} knowledge-base categories: {', '.join(missing)}")


def test_paper_trial_tasks_keep_the_papers_categories_first(kb) -> None:
    for name, paper in TRIAL_TASKS.items():
        task = kb.task(name)
        assert task.categories[: len(paper)] == paper
        assert task.split == "seen"
    assert kb.categories_serving("stream video with something") == ("laptop", "phone")


def test_decomposition_subtasks_are_present_and_seen(kb) -> None:
    for verb_phrase in SUBTASKS:
        assert kb.task(f"{verb_phrase} with something").split == "seen"


def test_noun_and_pronoun_prompts(kb) -> None:
    assert kb.noun_prompt("drink water with something") == "drink water with a mug"
    assert kb.noun_prompt("drink water with something", "glass") == "drink water with a glass"
    assert kb.pronoun_prompt("drink water with something") == "drink water with something"
    assert kb.noun_prompt("protect items from rain with something") == "protect items from rain with an umbrella"
    assert kb.noun_prompt("cut paper with something") == "cut paper with a pair of scissors"
    assert kb.noun_prompt("hold pens with something") == "hold pens in a pencil cup"  # own template
    assert kb.noun_prompt("stir the chocolate with something", "spatula") == "stir the chocolate with a spatula"
    assert noun_phrase("paper_cup") == "a paper cup" and noun_phrase("umbrella") == "an umbrella"
    with pytest.raises(ValueError, match="does not serve"):
        kb.noun_prompt("drink water with something", "hammer")
    for task in kb.tasks():  # every noun form renders for every serving category
        for cat in task.categories:
            text = task.noun_prompt(cat)
            assert "something" not in text.split() and "{" not in text and cat.split("_")[0] in text


def test_lookups_ranks_and_ties(kb) -> None:
    assert kb.rank("drink water with something", "mug") == 1
    assert kb.rank("drink water with something", "hammer") is None
    assert kb.task("  Drink WATER with something ").name == "drink water with something"
    table = kb.task("set a place at the table with something")
    assert table.rank("plate") == 1 and table.rank("fork") == table.rank("knife") == table.rank("spoon") == 2
    served = kb.tasks_served_by("umbrella")
    assert served and all("umbrella" in t.categories for t in served)
    ranks = [t.rank("umbrella") for t in served]
    assert ranks == sorted(ranks) and ranks[0] == 1
    with pytest.raises(UnknownTaskError, match="did you mean: 'drink water with something'"):
        kb.task("drink watr with something")


def test_task_split_is_stratified(kb) -> None:
    seen, unseen = kb.tasks("seen"), kb.tasks("unseen")
    assert len(seen) + len(unseen) == len(kb)
    assert abs(len(unseen) / len(kb) - 0.2) < 0.01
    seen_categories = {c for t in seen for c in t.categories}
    assert {c for t in unseen for c in t.categories} <= seen_categories


def test_category_split(kb) -> None:
    held = set(kb.held_out_categories)
    assert len(held) == round(0.15 * 47) == 7
    assert all(held & set(t.categories) for t in kb.tasks("category_unseen"))
    assert not any(held & set(t.categories) for t in kb.tasks("category_seen"))
    assert len(kb.tasks("category_seen")) + len(kb.tasks("category_unseen")) == len(kb)
    with pytest.raises(ValueError, match="unknown split"):
        kb.tasks("train")


def test_stored_splits_are_the_seeded_computation(kb) -> None:
    result = compute_splits([(t.name, t.categories) for t in kb.tasks()], seed=kb.seed,
                            always_seen=kb.always_seen)
    assert result.task_splits == {t.name: t.split for t in kb.tasks()}
    assert result.held_out_categories == kb.held_out_categories
    other = compute_splits([(t.name, t.categories) for t in kb.tasks()], seed=kb.seed + 1)
    assert other.task_splits != result.task_splits


def test_split_command_reproduces_the_shipped_file(tmp_path: Path) -> None:
    out = tmp_path / "tasks.yaml"
    result = CliRunner().invoke(app, ["kb", "split", str(DEFAULT_PATH), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "(0 changed)" in result.stdout
    assert out.read_text() == DEFAULT_PATH.read_text()


# ----------------------------------------------------------------- every rule rejects a bad file
def _bad(document: dict, tmp_path: Path, edit) -> str:
    doc = copy.deepcopy(document)
    edit(doc)
    path = tmp_path / "tasks.yaml"
    path.write_text(_dump(doc))
    with pytest.raises(KnowledgeBaseError) as info:
        load_knowledge_base(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    return message.removeprefix(f"{path}: ")


def _unseen_index(doc: dict) -> int:
    return next(i for i, t in enumerate(doc["tasks"]) if t["split"] == "unseen")


def _set(doc, i, key, value):
    doc["tasks"][i][key] = value


CASES = [
    ("unknown category",
     lambda d: d["tasks"][13]["categories"].__setitem__(1, "mugg"),
     "tasks[13].categories[1]: unknown category 'mugg' (did you mean 'mug'?)"),
    ("duplicate category",
     lambda d: _set(d, 3, "categories", ["laptop", "phone", "laptop"]),
     "tasks[3].categories[2]: duplicate of tasks[3].categories[0] ('laptop')"),
    ("no category", lambda d: _set(d, 5, "categories", []),
     "tasks[5].categories: a task needs at least one serving category"),
    ("too many categories",
     lambda d: _set(d, 5, "categories", ["mug", "cup", "glass", "bottle", "bowl", "pot", "pan"]),
     "tasks[5].categories: at most 6 categories, got 7"),
    ("duplicate task (case and spaces)",
     lambda d: _set(d, 40, "task", "Drink  WATER with something"),
     "tasks[40].task: duplicate of tasks[0] ('drink water with something')"),
    ("not verb-pronoun form", lambda d: _set(d, 7, "task", "use a mug to drink tea"),
     "tasks[7].task: 'use a mug to drink tea' is not of the form '<verb phrase> with something'"),
    ("pronoun twice", lambda d: _set(d, 7, "task", "fill something with something"),
     "tasks[7].task: 'fill something with something' names the pronoun 'something' more than once"),
    ("ranks skip", lambda d: _set(d, 0, "ranks", [1, 3, 3, 4, 5]),
     "tasks[0].ranks[1]: rank 3 breaks the order"),
    ("ranks do not start at 1", lambda d: _set(d, 0, "ranks", [2, 2, 3, 4, 5]),
     "tasks[0].ranks[0]: rank 2 breaks the order"),
    ("ranks length", lambda d: _set(d, 0, "ranks", [1, 2]),
     "tasks[0].ranks: needs one rank per category: 5 categories, 2 ranks"),
    ("template without placeholder", lambda d: _set(d, 2, "noun_template", "protect items from rain"),
     "tasks[2].noun_template: must contain {object} exactly once"),
    ("template that does not render", lambda d: _set(d, 2, "noun_template", "protect {object} with {thing}"),
     "tasks[2].noun_template: 'protect {object} with {thing}' does not render"),
    ("bad split value", lambda d: _set(d, 9, "split", "test"),
     "tasks[9].split: must be 'seen' or 'unseen', got 'test'"),
    ("missing field", lambda d: d["tasks"][9].pop("categories"), "tasks[9].categories: missing"),
    ("unknown field", lambda d: _set(d, 9, "rank", [1]),
     "tasks[9].rank: unknown field (known fields: task, categories, ranks, noun_template, split)"),
    ("pinned task unseen", lambda d: _set(d, 0, "split", "unseen"),
     "tasks[0].split: 'drink water with something' is pinned seen by splits.always_seen[0]"),
    ("unknown pinned task", lambda d: d["splits"]["always_seen"].append("juggle with something"),
     "splits.always_seen[33]: unknown task 'juggle with something'"),
    ("unknown held-out category", lambda d: d["splits"]["held_out_categories"].__setitem__(0, "cupp"),
     "splits.held_out_categories[0]: unknown category 'cupp'"),
    ("held-out count", lambda d: d["splits"]["held_out_categories"].pop(),
     "splits.held_out_categories: holds 6 categories, held_out_category_fraction 0.15 of 47 asks for 7"),
    ("unseen fraction", lambda d: [t.__setitem__("split", "seen") for t in d["tasks"]],
     "tasks: 0 of 419 tasks are unseen (0.00); splits.unseen_task_fraction is 0.2"),
    ("format version", lambda d: d.__setitem__("format_version", 2), "format_version: must be 1, got 2"),
]


@pytest.mark.parametrize("name,edit,expected", CASES, ids=[c[0] for c in CASES])
def test_validator_rule_rejects_bad_file(document: dict, tmp_path: Path, name, edit, expected) -> None:
    if name == "unseen fraction":
        expected = expected.replace("419", str(len(document["tasks"])))
    assert _bad(document, tmp_path, edit).startswith(expected)


def test_unseen_task_category_must_be_served_by_a_seen_task(document: dict, tmp_path: Path) -> None:
    def edit(doc):
        doc["tasks"][_unseen_index(doc)]["categories"] = ["mug"]
        for t in doc["tasks"]:  # the only seen servers of 'mug' become unseen-free of it
            if t["split"] == "seen" and "mug" in t["categories"] and t["task"] not in doc["splits"]["always_seen"]:
                t["categories"] = [c for c in t["categories"] if c != "mug"] or ["cup"]
        for t in doc["tasks"]:
            if t["task"] in doc["splits"]["always_seen"] and "mug" in t["categories"]:
                t["categories"] = [c for c in t["categories"] if c != "mug"]
    i = _unseen_index(document)
    message = _bad(document, tmp_path, edit)
    assert f"tasks[{i}].categories[0]: unseen task's category 'mug' is served by no seen task" in message


def test_every_problem_is_reported_and_yaml_errors_are_located(document: dict, tmp_path: Path) -> None:
    doc = copy.deepcopy(document)
    doc["tasks"][1]["categories"][0] = "knifee"
    doc["tasks"][4]["split"] = "maybe"
    path = tmp_path / "two.yaml"
    path.write_text(_dump(doc))
    _, issues = validate_file(path)
    assert [i.field_path for i in issues] == ["tasks[1].categories[0]", "tasks[4].split"]

    broken = tmp_path / "broken.yaml"
    broken.write_text("format_version: 1\ntasks: [\n")
    with pytest.raises(KnowledgeBaseError, match=r"broken.yaml: line \d+: not valid YAML"):
        load_knowledge_base(broken)
    with pytest.raises(KnowledgeBaseError, match="no such knowledge-base file"):
        load_knowledge_base(tmp_path / "absent.yaml")


def test_cli_validate_and_stats(document: dict, tmp_path: Path) -> None:
    runner = CliRunner()
    ok = runner.invoke(app, ["kb", "validate"])
    assert ok.exit_code == 0 and "ok: " in ok.stdout

    doc = copy.deepcopy(document)
    doc["tasks"][13]["categories"][1] = "mugg"
    bad = tmp_path / "tasks.yaml"
    bad.write_text(_dump(doc))
    result = runner.invoke(app, ["kb", "validate", str(bad)])
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {bad}: tasks[13].categories[1]: unknown category 'mugg' (did you mean 'mug'?)"

    stats = runner.invoke(app, ["kb", "stats", "--json"])
    assert stats.exit_code == 0
    s = json.loads(stats.stdout)
    assert s["tasks"] == len(document["tasks"])
    assert s["splits"]["seen"] + s["splits"]["unseen"] == s["tasks"]
    assert sum(s["categories_per_task"].values()) == s["tasks"]
    assert s["per_category"]["mug"]["tasks"] == sum("mug" in t["categories"] for t in document["tasks"])
    assert set(s["missing_from_library"]) == set(EXPECTED_CATEGORIES) - set(CATEGORIES)
    table = runner.invoke(app, ["kb", "stats"])
    assert table.exit_code == 0 and "held out" in table.stdout
