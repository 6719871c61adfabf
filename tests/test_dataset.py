"""SimAff generation: COCO files load, masks match label images, splits, determinism, resume."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pycocotools.coco import COCO
from typer.testing import CliRunner

from afx.main import app
from perception.datasets.composition import COMPOSITIONS, TaskTargets, plan_scene
from perception.datasets.simaff import RecordStore, rle_to_mask
from perception.knowledge import load_knowledge_base
from perception.objects import CATEGORIES
from systems.dataset_generation import generate_dataset, group_splits, load_dataset_config
from tests.conftest import REPO

SMOKE_CONFIG = REPO / "assets" / "datasets" / "simaff_smoke.yaml"


@pytest.fixture(scope="module")
def smoke_dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("simaff")
    config = load_dataset_config(SMOKE_CONFIG, "{save_label_images: true}")
    generate_dataset(root, config, load_knowledge_base())
    return root


def test_every_annotation_file_loads_with_pycocotools(smoke_dataset: Path) -> None:
    files = sorted((smoke_dataset / "annotations").glob("*/*.json"))
    assert files
    images = 0
    for path in files:
        coco = COCO(str(path))
        images += len(coco.getImgIds())
        for annotation in coco.loadAnns(coco.getAnnIds()):
            mask = coco.annToMask(annotation)
            assert mask.sum() == annotation["area"] > 0
    assert images == 60


def test_masks_agree_with_label_images(smoke_dataset: Path) -> None:
    checked = 0
    for record in RecordStore(smoke_dataset).records():
        label = np.array(Image.open(smoke_dataset / "labels" / record.file_name))
        for annotation in record.annotations:
            mask = rle_to_mask(annotation.segmentation)
            np.testing.assert_array_equal(mask, label == annotation.label_id)
            x, y, w, h = annotation.bbox
            rows, cols = np.nonzero(mask)
            assert (cols.min(), rows.min(), cols.max() + 1, rows.max() + 1) == (x, y, x + w, y + h)
            checked += 1
    assert checked > 60


def test_splits_respect_task_and_category_holdouts(smoke_dataset: Path) -> None:
    kb = load_knowledge_base()
    held_out = set(kb.held_out_categories)
    unseen = set(kb.task_names("unseen"))
    for record in RecordStore(smoke_dataset).records():
        categories = {a.category for a in record.annotations}
        if record.split in ("train", "val"):
            assert record.task not in unseen
            assert not categories & held_out
            assert not any(a.held_out_variant for a in record.annotations)
        # Planned targets are all visible, so the realised composition is the planned one.
        assert record.composition == record.planned_composition
        serving = [a for a in record.annotations if a.task_rank > 0]
        assert bool(serving) == (record.composition != "none")
        for a in record.annotations:
            assert a.task_rank == (kb.rank(record.task, a.category) or 0)


def test_generation_is_deterministic_and_resumes_without_duplicates(tmp_path: Path) -> None:
    kb = load_knowledge_base()
    config = load_dataset_config(SMOKE_CONFIG, "{num_images: 12, group_size: 4}")
    whole = tmp_path / "whole"
    generate_dataset(whole, config, kb)

    class Killed(Exception):
        pass

    def kill_after_first(group: int) -> None:
        raise Killed

    resumed = tmp_path / "resumed"
    with pytest.raises(Killed):
        generate_dataset(resumed, config, kb, on_group=kill_after_first)
    store = RecordStore(resumed)
    assert len(store.completed_groups()) == 1
    marker = next((resumed / "records").glob("*.done"))
    stamp = marker.stat().st_mtime_ns
    generate_dataset(resumed, config, kb)
    assert marker.stat().st_mtime_ns == stamp  # the finished group was not redone
    ids = [r.image_id for r in store.records()]
    assert ids == sorted(set(ids)) == list(range(12))
    for a, b in zip(RecordStore(whole).records(), store.records()):
        assert json.dumps(a.__dict__, default=lambda o: o.__dict__) == \
            json.dumps(b.__dict__, default=lambda o: o.__dict__)
        assert (whole / "images" / a.file_name).read_bytes() == \
            (resumed / "images" / b.file_name).read_bytes()


def test_a_different_config_in_the_same_directory_is_refused(tmp_path: Path) -> None:
    kb = load_knowledge_base()
    generate_dataset(tmp_path, load_dataset_config(SMOKE_CONFIG, "{num_images: 4, group_size: 4}"), kb)
    result = CliRunner().invoke(app, ["dataset", "generate", "--config", str(SMOKE_CONFIG),
                                      "--out", str(tmp_path), "--set", "{seed: 5}", "--quiet"])
    assert result.exit_code == 2
    assert "dataset.json: seed: differs" in " ".join(result.output.split())


def test_planned_composition_ratios_match_the_paper() -> None:
    kb = load_knowledge_base()
    tasks = [TaskTargets(t.name, tuple(c for c in t.categories if c in CATEGORIES)) for t in kb.tasks()]
    tasks = [t for t in tasks if t.categories]
    rng = np.random.default_rng(0)
    counts = Counter(plan_scene(tasks, list(CATEGORIES), rng).composition for _ in range(4000))
    for kind, ratio in COMPOSITIONS.items():
        assert abs(counts[kind] / 4000 - ratio) < 0.03, (kind, counts)


def test_group_splits_cover_every_split() -> None:
    config = load_dataset_config(REPO / "assets" / "datasets" / "simaff_train.yaml")
    splits = group_splits(config)
    assert Counter(splits) == {"train": 16, "val": 2, "test": 2}


def test_cli_stats_and_show(smoke_dataset: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["dataset", "stats", str(smoke_dataset), "--json"])
    assert result.exit_code == 0, result.output
    counts = json.loads(result.output)
    assert counts["images"] == 60 and sum(counts["splits"].values()) == 60
    assert (smoke_dataset / "stats.png").is_file()
    task = next(iter(counts["tasks"]))
    result = runner.invoke(app, ["dataset", "show", str(smoke_dataset), "--task", task, "--limit", "2"])
    assert result.exit_code == 0, result.output
    assert all(Path(line).is_file() for line in result.output.split())
    result = runner.invoke(app, ["dataset", "show", str(smoke_dataset), "--task", "fly with something"])
    assert result.exit_code == 2 and "no annotations for task" in result.output


def test_bad_dataset_config_names_the_field(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("num_imagez: 3\n")
    result = CliRunner().invoke(app, ["dataset", "generate", "--config", str(bad), "--out",
                                      str(tmp_path / "out")])
    assert result.exit_code == 2
    assert f"{bad}: num_imagez: unknown field" in " ".join(result.output.split())


@pytest.mark.slow
def test_composition_ratios_over_1000_rendered_images(tmp_path: Path) -> None:
    config = load_dataset_config(SMOKE_CONFIG, "{num_images: 1000, group_size: 250}")
    generate_dataset(tmp_path, config, load_knowledge_base())
    counts = Counter(r.composition for r in RecordStore(tmp_path).records())
    for kind, ratio in COMPOSITIONS.items():
        assert abs(counts[kind] / 1000 - ratio) <= 0.03, (kind, counts)
