"""`afx evaluate`: the oracle scores ~100, figures equal pycocotools on PRED.json, top-1, errors.

Most tests use small SimAff-format datasets written here (real dataset.json, records and COCO
files from the dataset writer, synthetic pictures), so they run in seconds; one renders a few
three-candidate scenes with the real generator.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval
from typer.testing import CliRunner

from afx.main import app
from perception.affordance import Detection
from perception.affordx.annotation_oracle import AnnotationOracle
from perception.affordx.evaluate import EvaluationError, evaluate, load_eval_set
from perception.datasets.simaff import (
    ImageRecord,
    ObjectAnnotation,
    RecordStore,
    assemble_coco,
    bbox_xywh,
    mask_to_rle,
    task_slug,
    write_record,
)
from perception.knowledge import load_knowledge_base, noun_phrase
from systems.dataset_generation import DatasetConfig, load_dataset_config, write_metadata
from tests.conftest import REPO

H, W = 48, 64
THREE_CANDIDATES = {"composition_ratios": {"MCMO": 0.0, "SCMO": 0.0, "SCSO": 1.0, "none": 0.0},
                    "distractors": [2, 2], "max_instances": 1}


def _tasks(kb):
    """Two seen tasks, one unseen, one served by a held-out category (all with 2+ categories)."""
    held = set(kb.held_out_categories)
    seen = [t for t in kb.tasks("seen") if len(t.categories) >= 2 and not held & set(t.categories)][:2]
    unseen = [t for t in kb.tasks("unseen") if len(t.categories) >= 2][:1]
    held_out = [t for t in kb.tasks("category_unseen") if len(t.categories) >= 2][:1]
    return seen + unseen + held_out


def _write_dataset(root: Path, images_per_task: int = 5, seed: int = 0, **config) -> Path:
    """A SimAff dataset in the real on-disk format with rectangles for objects."""
    kb = load_knowledge_base()
    write_metadata(root, DatasetConfig(num_images=100, group_size=100, width=W, height=H,
                                       **config), kb, ["test"])
    rng = np.random.default_rng(seed)
    three = bool(config)
    categories = kb.categories
    (root / "images" / "test").mkdir(parents=True)
    store = RecordStore(root)
    image_id = 0
    with store.open_group(0) as handle:
        for task in _tasks(kb):
            for i in range(images_per_task):
                if three:
                    chosen = [str(rng.choice(task.categories))]
                else:  # 0-2 serving objects; the first image always shows the preferred one
                    chosen = list(rng.choice(task.categories, size=int(rng.integers(0, 3)), replace=True))
                    chosen = [task.categories[0]] * (i == 0) + chosen
                others = [c for c in categories if c not in task.categories]
                chosen += list(rng.choice(others, size=2 if three else int(rng.integers(1, 3)), replace=False))
                annotations = []
                for k, category in enumerate(chosen):
                    mask = np.zeros((H, W), dtype=bool)
                    x, y = 4 + 20 * (k % 3) + int(rng.integers(0, 3)), 4 + 22 * (k // 3) + int(rng.integers(0, 3))
                    mask[y:y + int(rng.integers(8, 18)), x:x + int(rng.integers(8, 16))] = True
                    annotations.append(ObjectAnnotation(
                        category, task.rank(category) or 0, bbox_xywh(mask), int(mask.sum()),
                        mask_to_rle(mask), 0, False, "target" if task.rank(category) else "distractor", k + 1))
                name = f"test/{image_id:07d}.png"
                Image.fromarray(rng.integers(0, 255, (H, W, 3), dtype=np.uint8)).save(root / "images" / name)
                write_record(handle, ImageRecord(image_id, name, "test", 0, task.name, "x", "x", W, H,
                                                 "table", 0, annotations))
                image_id += 1
    store.finish_group(0, image_id)
    assemble_coco(root)
    return root


class NoisyOracle(AnnotationOracle):
    """Imperfect on purpose: every object, shifted masks, jittered boxes, tied random scores."""

    name = "noisy"

    def __init__(self, knowledge_base, seed: int = 0) -> None:
        super().__init__(knowledge_base)
        self.rng = np.random.default_rng(seed)

    def predict(self, rgb, task):
        detections = []
        for obj in self._objects:
            if self.rng.random() < 0.15:
                continue  # a miss
            shift = self.rng.integers(-5, 6, 2)
            mask = np.roll(obj.mask, tuple(int(s) for s in shift), axis=(0, 1))
            x, y, w, h = np.array(obj.bbox) + self.rng.normal(0, 2.0, 4)
            score = float(self.rng.integers(1, 8)) / 8
            detections.append(Detection((x, y, x + abs(w), y + abs(h)), mask, score))
        return detections  # unranked: evaluation must not rely on the backend's order


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return _write_dataset(tmp_path_factory.mktemp("simaff_eval"))


@pytest.fixture(scope="module")
def three_dataset(tmp_path_factory) -> Path:
    return _write_dataset(tmp_path_factory.mktemp("three_eval"), seed=1, **THREE_CANDIDATES)


def _pycocotools_ap(root: Path, task: str, predictions: list[dict], task_id: int, iou_type: str,
                    positive: str = "preferred") -> float | None:
    """The recipe of docs/affordx_evaluation.md: one task, preferred objects as class 1."""
    gt = json.loads((root / "annotations" / "test" / f"{task_slug(task)}.json").read_text())
    keep = (lambda a: a["preferred"]) if positive == "preferred" else (lambda a: a["task_rank"] > 0)
    gt["annotations"] = [dict(a, category_id=1) for a in gt["annotations"] if keep(a)]
    gt["categories"] = [{"id": 1, "name": "preferred"}]
    dets = [p for p in predictions if p["task_id"] == task_id]
    if not gt["annotations"]:
        return None
    if not dets:
        return 0.0
    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO()
        coco.dataset = gt
        coco.createIndex()
        evaluator = COCOeval(coco, coco.loadRes(dets), iou_type)
        evaluator.params.iouThrs = np.array([0.5])
        evaluator.evaluate()
        evaluator.accumulate()
        evaluator.summarize()
    return 100.0 * evaluator.stats[0]


def test_oracle_scores_100_on_every_task_and_group(dataset: Path) -> None:
    eval_set = load_eval_set(dataset)
    assert eval_set.protocol == "coco" and len(eval_set.images) == 20
    report, results = evaluate(eval_set, AnnotationOracle(eval_set.knowledge_base), keep_results=True)
    assert report["tasks"] == report["tasks_with_positives"] == 4
    assert report["map50_box"] == report["map50_mask"] == 100.0
    for name in ("seen", "unseen", "category_unseen"):
        assert report["groups"][name]["tasks_with_positives"] >= 1, name
        assert report["groups"][name]["map50_mask"] == 100.0
    assert {r["split"] for r in report["per_task"]} == {"seen", "unseen"}
    assert any(r["held_out_category"] for r in report["per_task"])
    # Every serving object is returned (the oracle also ranks non-preferred ones lower).
    serving = sum(a["task_rank"] > 0 for im in eval_set.images for a in im.annotations)
    assert len(results) == serving == report["detections"]


def test_figures_equal_pycocotools_on_the_written_predictions(dataset: Path, tmp_path: Path) -> None:
    eval_set = load_eval_set(dataset)
    report, results = evaluate(eval_set, NoisyOracle(eval_set.knowledge_base), keep_results=True)
    predictions = json.loads(json.dumps(results))  # what PRED.json holds
    checked = 0
    for row in report["per_task"]:
        for iou_type, key in (("bbox", "ap50_box"), ("segm", "ap50_mask")):
            reference = _pycocotools_ap(dataset, row["task"], predictions, row["task_id"], iou_type)
            if reference is None:
                assert row[key] is None
                continue
            assert row[key] == pytest.approx(reference, abs=1e-3), (row["task"], iou_type)
            checked += 1
    assert checked >= 6
    assert 5.0 < report["map50_mask"] < 99.0  # the noise really costs something


def test_three_candidate_protocol_is_recognised_and_scores_top1(three_dataset: Path) -> None:
    eval_set = load_eval_set(three_dataset)
    assert eval_set.protocol == "three_candidates"
    assert all(len(im.annotations) == 3 and sum(a["task_rank"] > 0 for a in im.annotations) == 1
               for im in eval_set.images)
    oracle = AnnotationOracle(eval_set.knowledge_base)
    report, _ = evaluate(eval_set, oracle)
    assert report["positives"] == "serving" and report["map50_box"] == 100.0
    assert report["top1"]["all"] == {"images": 20, "success": 100.0, "success_at_threshold": 100.0,
                                     "wrong_at_threshold": 0.0}
    assert report["top1"]["unseen"]["images"] == 5

    class Contrary(AnnotationOracle):
        """Ranks a distractor first on every other image."""

        calls = 0

        def predict(self, rgb, task):
            Contrary.calls += 1
            objects = sorted(self._objects, key=lambda o: self.knowledge_base.rank(task, o.category) is None)
            if Contrary.calls % 2 == 0:
                objects = objects[::-1]
            return [Detection((o.bbox[0], o.bbox[1], o.bbox[0] + o.bbox[2], o.bbox[1] + o.bbox[3]),
                              o.mask, 1.0 - 0.1 * i) for i, o in enumerate(objects)]

    report, _ = evaluate(eval_set, Contrary(eval_set.knowledge_base))
    assert report["top1"]["all"]["success"] == 50.0
    assert report["top1"]["all"]["success_at_threshold"] == 50.0  # its scores are 1.0 at the top
    assert report["top1"]["all"]["wrong_at_threshold"] == 50.0  # the distractor, at 1.0
    assert report["map50_mask"] < 100.0

    class Timid(AnnotationOracle):
        """Right every time, but the serving object scores under the robot's 0.7 on odd images."""

        calls = 0

        def predict(self, rgb, task):
            Timid.calls += 1
            top = 0.6 if Timid.calls % 2 else 0.9
            return [Detection(d.box, d.mask, top * d.score) for d in super().predict(rgb, task)]

    report, _ = evaluate(eval_set, Timid(eval_set.knowledge_base))
    assert report["top1"]["all"]["success"] == 100.0
    assert report["top1"]["all"]["success_at_threshold"] == 50.0 and report["top1_threshold"] == 0.7
    assert report["top1"]["all"]["wrong_at_threshold"] == 0.0  # timid, never wrong

    class ReciprocalRank(AnnotationOracle):
        """Right every time, scoring the serving object sqrt(1 / rank): the refiner's best
        under 1 / rank targets, so only ranks 1 and 2 reach 0.7."""

        def predict(self, rgb, task):
            return [Detection(d.box, d.mask, (1.0 / self.knowledge_base.rank(task, d.category)) ** 0.5,
                              d.category) for d in super().predict(rgb, task)]

    ranks = [next(a["task_rank"] for a in im.annotations if a["task_rank"] > 0) for im in eval_set.images]
    report, _ = evaluate(eval_set, ReciprocalRank(eval_set.knowledge_base))
    rows = report["top1"]
    assert (rows["rank_1_target"]["images"], rows["rank_2_target"]["images"],
            rows["rank_3_plus_target"]["images"]) == (ranks.count(1), ranks.count(2),
                                                      sum(r >= 3 for r in ranks))
    assert rows["rank_3_plus_target"]["images"] > 0
    assert rows["rank_3_plus_target"]["success"] == 100.0
    assert rows["rank_3_plus_target"]["success_at_threshold"] == 0.0
    for name in ("rank_1_target", "rank_2_target"):
        assert rows[name]["success_at_threshold"] in (None, 100.0), name
    # The same dataset read as an ordinary one scores preferred objects only.
    assert load_eval_set(three_dataset, protocol="coco").protocol == "coco"


def test_limit_and_bad_inputs(dataset: Path, tmp_path: Path) -> None:
    assert len(load_eval_set(dataset, limit=3).images) == 3
    with pytest.raises(EvaluationError, match="no dataset.json"):
        load_eval_set(tmp_path / "missing")
    with pytest.raises(EvaluationError, match="split 'val'"):
        load_eval_set(dataset, split="val")
    with pytest.raises(EvaluationError, match="--protocol"):
        load_eval_set(dataset, protocol="voc")


def test_cli_writes_figures_and_predictions(dataset: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    out, pred = tmp_path / "eval.json", tmp_path / "pred.json"
    result = runner.invoke(app, ["evaluate", "--backend", "oracle", "--data", str(dataset),
                                 "--json", str(out), "--predictions", str(pred), "-q"])
    assert result.exit_code == 0, result.output
    figures = json.loads(out.read_text())
    assert figures["map50_box"] == figures["map50_mask"] == 100.0 and figures["backend"] == "oracle"
    entries = json.loads(pred.read_text())
    assert entries and set(entries[0]) == {"image_id", "category_id", "bbox", "score", "segmentation", "task_id"}
    for args, message in (
        (["--data", str(tmp_path / "nowhere")], "no dataset.json"),
        (["--data", str(dataset), "--split", "train"], "no annotation files for split 'train'"),
        (["--data", str(dataset), "--checkpoint", str(tmp_path / "none.safetensors")], "no such checkpoint"),
        (["--data", str(dataset)], "--checkpoint: required"),
    ):
        result = runner.invoke(app, ["evaluate", *args, "--json", str(tmp_path / "x.json")])
        assert result.exit_code == 2, (args, result.output)
        assert message in result.output and len(result.output.strip().splitlines()) == 1


def test_three_candidate_config_renders_three_visible_candidates(tmp_path: Path) -> None:
    """The shipped config through the real generator: SCSO + two visible distractors, test only."""
    from systems.dataset_generation import generate_dataset

    config = load_dataset_config(REPO / "assets" / "datasets" / "simaff_three_candidates.yaml",
                                 "{num_images: 4, group_size: 4, width: 160, height: 120, "
                                 "min_visible_pixels: 10, categories: [mug, cup, bottle, bowl, "
                                 "book, pen, laptop, lamp, box, sponge]}")
    generate_dataset(tmp_path, config, load_knowledge_base())
    eval_set = load_eval_set(tmp_path)
    assert eval_set.protocol == "three_candidates" and len(eval_set.images) == 4
    for image in eval_set.images:
        ranks = sorted(a["task_rank"] > 0 for a in image.annotations)
        assert ranks == [False, False, True]
    report, _ = evaluate(eval_set, AnnotationOracle(eval_set.knowledge_base))
    assert report["top1"]["all"]["success"] == 100.0 and report["map50_mask"] == 100.0


def test_single_instance_pools_are_only_allowed_without_scmo_or_mcmo(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("max_instances: 1\n")
    with pytest.raises(Exception, match="max_instances: must be at least 2"):
        load_dataset_config(bad)
    config = load_dataset_config(REPO / "assets" / "datasets" / "simaff_three_candidates.yaml")
    assert config.max_instances == 1 and config.require_visible_distractors
    assert {k for k, v in config.split_ratios.items() if v > 0} == {"test"}


@pytest.fixture(scope="module")
def random_checkpoint(tmp_path_factory) -> Path:
    """A small untrained Afford-X: the real inference path, whatever its figures."""
    import torch

    from perception.affordx.checkpoint import Checkpoint, save_checkpoint
    from perception.affordx.config import ModelConfig
    from perception.affordx.model import AffordXNet

    config = ModelConfig(d_model=32, heads=2, ffn=64, encoder_layers=1, decoder_layers=1, queries=6,
                         contrastive_dim=16, mask_dim=16, input_width=160, input_height=120)
    torch.manual_seed(0)
    path, _ = save_checkpoint(tmp_path_factory.mktemp("ckpt") / "random.safetensors",
                              Checkpoint(config, AffordXNet(config).state_dict(), {}))
    return path


def test_cli_evaluates_a_checkpoint(dataset: Path, random_checkpoint: Path, tmp_path: Path) -> None:
    out, pred = tmp_path / "eval.json", tmp_path / "pred.json"
    result = CliRunner().invoke(app, ["evaluate", "--checkpoint", str(random_checkpoint), "--data",
                                      str(dataset), "--json", str(out), "--predictions", str(pred),
                                      "--limit", "10", "-q"])
    assert result.exit_code == 0, result.output
    figures = json.loads(out.read_text())
    assert figures["backend"] == "affordx" and figures["images"] == 10
    assert figures["image_ids"] == list(range(10))  # --limit: the first 10 by id
    entries = json.loads(pred.read_text())
    assert len(entries) == figures["detections"] > 0
    assert {e["image_id"] for e in entries} <= set(range(10))
    assert 0.0 <= figures["map50_mask"] <= 100.0
    tiled = tmp_path / "tiled.json"
    result = CliRunner().invoke(app, ["evaluate", "--checkpoint", str(random_checkpoint), "--data",
                                      str(dataset), "--json", str(tiled), "--limit", "2", "--tiles", "2",
                                      "--unseen-neighbours", "0", "-q"])
    assert result.exit_code == 0, result.output
    tiled_figures = json.loads(tiled.read_text())
    assert tiled_figures["tiles"] == 2 and tiled_figures["unseen_neighbours"] == 0
    assert figures["unseen_neighbours"] == 5  # the default
    broken = tmp_path / "broken.safetensors"
    broken.write_bytes(b"not a checkpoint")
    (tmp_path / "broken.json").write_text("{}")
    result = CliRunner().invoke(app, ["evaluate", "--checkpoint", str(broken), "--data", str(dataset),
                                      "--json", str(out)])
    assert result.exit_code == 2 and "broken" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_noun_prompts_name_the_category_of_each_images_positives(dataset: Path,
                                                                 random_checkpoint: Path) -> None:
    """``prompt="noun"``: the teacher's view, each task with its positives' category named
    ("drink water with a mug"), without the memory bank; the oracle takes no prompts."""
    from perception.affordx import AffordX

    eval_set = load_eval_set(dataset, limit=6)
    model = AffordX.from_checkpoint(random_checkpoint)
    seen = []
    original = model.predict_batch

    def spy(images, tasks, prompts=None):
        seen.extend(zip(tasks, prompts))
        return original(images, tasks, prompts)

    model.predict_batch = spy
    report, _ = evaluate(eval_set, model, prompt="noun")
    assert report["prompt"] == "noun" and len(seen) == 6
    kb = eval_set.knowledge_base
    for image, (task, prompt) in zip(eval_set.images, seen):
        named = [a["category"] for a in image.annotations if a["preferred"]]
        category = named[0] if named else kb.task(task).categories[0]
        assert prompt.text == kb.noun_prompt(task, category)
        assert "something" not in prompt.text
        assert prompt.text[prompt.object_start:prompt.object_end] == noun_phrase(category)
    with pytest.raises(EvaluationError, match="only the learned model"):
        evaluate(eval_set, AnnotationOracle(kb), prompt="noun")
    with pytest.raises(EvaluationError, match="--prompt"):
        evaluate(eval_set, model, prompt="teacher")


def test_cli_predict_writes_an_overlay(random_checkpoint: Path, tmp_path: Path) -> None:
    image = tmp_path / "scene.png"
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)).save(image)
    out = tmp_path / "overlay.png"
    runner = CliRunner()
    result = runner.invoke(app, ["predict", "--checkpoint", str(random_checkpoint), str(image),
                                 "drink water with something", "--out", str(out), "--threshold", "0"])
    assert result.exit_code == 0, result.output
    overlay = np.array(Image.open(out))
    # Upscaled to >= 640 px wide with a banner on top; every detection drawn at threshold 0.
    assert overlay.shape[1] == 640 and overlay.shape[0] > 480
    assert re.search(r"(\d+) of \1 detections >= 0.00", result.output)
    result = runner.invoke(app, ["predict", "--checkpoint", str(random_checkpoint), str(image),
                                 "drink water with something", "--out", str(out), "--tiles", "2"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["predict", "--checkpoint", str(tmp_path / "none.safetensors"),
                                 str(image), "drink water with something"])
    assert result.exit_code == 2 and "no such checkpoint" in result.output
    result = runner.invoke(app, ["predict", "--checkpoint", str(random_checkpoint), str(tmp_path / "x.png"),
                                 "drink water with something"])
    assert result.exit_code == 2 and "no such image" in result.output
