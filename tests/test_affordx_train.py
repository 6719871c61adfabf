"""``afx train`` on the smoke dataset: stages, files, resume reproducing, config errors."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file
from typer.testing import CliRunner

from afx.main import app
from perception.affordx import AffordX
from perception.affordx.config import ConfigError, load_train_config
from perception.affordx.train import Trainer
from perception.knowledge import load_knowledge_base
from systems.dataset_generation import generate_dataset, load_dataset_config
from tests.conftest import REPO
from tests.affordx_support import one_thread  # noqa: F401 (autouse fixture)

SMOKE = REPO / "assets" / "datasets" / "simaff_smoke.yaml"
SLIM = REPO / "assets" / "affordx" / "configs" / "slim.yaml"
TINY = ("{model: {d_model: 32, heads: 2, ffn: 64, encoder_layers: 1, decoder_layers: 2, "
        "queries: 6, contrastive_dim: 16, mask_dim: 16, input_width: 160, input_height: 120}, "
        "batch_size: 2, warmup_steps: 2, checkpoint_every: 2, train_groups: 0, "
        "distill: {bank_size: 4, clusters: 2, prefill_batches: 2}, ")


@pytest.fixture(scope="module")
def smoke(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("simaff")
    generate_dataset(root, load_dataset_config(SMOKE), load_knowledge_base())
    return root


def _stages(*stages: str) -> str:
    return TINY + "stages: [" + ", ".join(stages) + "]}"


def test_three_stages_write_checkpoints_logs_and_a_usable_model(smoke: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    overrides = _stages("{name: teacher, steps: 3}", "{name: student, steps: 2, init_from: teacher}",
                        "{name: distill, steps: 3, init_from: teacher}")
    args = ["train", "--config", str(SLIM), "--data", str(smoke), "--out", str(out), "--quiet",
            "--cache", str(tmp_path / "cache"), "--set", overrides]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    for stage, steps in (("teacher", 3), ("student", 2), ("distill", 3)):
        rows = [json.loads(line) for line in (out / stage / "log.jsonl").read_text().splitlines()]
        assert [r["step"] for r in rows] == list(range(1, steps + 1))
        assert all(np.isfinite(r["total"]) for r in rows)
        assert (out / stage / "final.safetensors").is_file()
    assert "cluster" in rows[0] and "soft_target" in rows[0]
    assert (out / "loss_curves.png").stat().st_size > 1000
    meta = json.loads((out / "final.json").read_text())
    assert meta["stage"] == "distill" and meta["prompt"] == "pronoun" and meta["bank"]["tasks"]
    model = AffordX.from_checkpoint(out / "final.safetensors")
    detections = model.predict(np.zeros((120, 160, 3), np.uint8), "drink water with something")
    assert all(d.mask.shape == (120, 160) for d in detections)
    # running it again finds every stage finished
    again = CliRunner().invoke(app, args)
    assert again.exit_code == 0 and "nothing to do" not in again.output


def test_resume_reproduces_an_uninterrupted_run(smoke: Path, tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    straight = load_train_config(SLIM, _stages("{name: teacher, steps: 4}"))
    Trainer(straight, smoke, tmp_path / "a", "cpu", cache, False, log=lambda m: None).run()
    first = load_train_config(SLIM, _stages("{name: teacher, steps: 2}"))
    Trainer(first, smoke, tmp_path / "b", "cpu", cache, False, log=lambda m: None).run()
    (tmp_path / "b" / "teacher" / "final.safetensors").unlink()  # as if killed after step 2
    messages = []
    Trainer(straight, smoke, tmp_path / "b", "cpu", cache, False, log=messages.append).run()
    assert any("resuming at step 2" in m for m in messages)
    a = load_file(str(tmp_path / "a" / "final.safetensors"))
    b = load_file(str(tmp_path / "b" / "final.safetensors"))
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=1e-6)


def test_the_refine_stage_adds_a_crop_refiner_that_inference_uses(smoke: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    # extra_data: a second dataset's train images cropped too (here the same smoke set)
    overrides = (TINY + "refine: {images: 3, batch_size: 8, crop: {side: 64, proposals: 4, hidden: 32, "
                 f"mask_size: 8}}, extra_data: '{smoke}', extra_images: 2}}, "
                 "stages: [{name: teacher, steps: 2}, "
                 "{name: refine, steps: 3, lr: 1.0e-3, init_from: teacher}]}")
    args = ["train", "--config", str(SLIM), "--data", str(smoke), "--out", str(out), "--quiet",
            "--cache", str(tmp_path / "cache"), "--set", overrides]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (out / "refine" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2, 3] and all(np.isfinite(r["total"]) for r in rows)
    meta = json.loads((out / "final.json").read_text())
    assert meta["stage"] == "refine" and meta["refiner"]["config"]["side"] == 64
    from perception.knowledge import load_knowledge_base

    assert meta["refiner"]["tasks"] == list(load_knowledge_base().task_names("seen"))
    training = meta["refiner"]["training"]
    assert training["images"] == 3 and training["extra_images"] == 2 and training["crops"] > 5
    assert training["extra_data"] == str(smoke)
    source = out / "teacher" / "final.safetensors"
    assert training["source_sha256"] == hashlib.sha256(source.read_bytes()).hexdigest()
    teacher = load_file(str(source))
    refined = load_file(str(out / "final.safetensors"))
    assert {k for k in refined if not k.startswith("refiner.")} == set(teacher)  # the network as it was
    assert any(k.startswith("refiner.") for k in refined)
    model = AffordX.from_checkpoint(out / "final.safetensors")
    assert model.decode == "refined"
    detections = model.predict(np.zeros((120, 160, 3), np.uint8), "drink water with something")
    assert all(d.mask.shape == (120, 160) for d in detections)


def test_adapt_trains_a_distilled_checkpoint_on_a_second_dataset_and_keeps_its_bank(
        smoke: Path, tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    source_run = tmp_path / "source"
    distilled = load_train_config(SLIM, _stages("{name: teacher, steps: 2}",
                                                "{name: distill, steps: 2, init_from: teacher}"))
    Trainer(distilled, smoke, source_run, "cpu", cache, False, log=lambda m: None).run()
    source = source_run / "final.safetensors"
    # extra_data: the smoke set again, cached under its own directory
    extra = tmp_path / "extra"
    extra.symlink_to(smoke, target_is_directory=True)
    adapt = load_train_config(SLIM, TINY + f"extra_data: '{extra}', extra_fraction: 1.0, "
                              f"stages: [{{name: adapt, steps: 3, init_checkpoint: '{source}'}}]}}")
    trainer = Trainer(adapt, smoke, tmp_path / "adapted", "cpu", cache, False, log=lambda m: None)
    sampler = trainer.sampler()
    assert sampler.extra_start == len(sampler.split) // 2
    indices = [i for i, _ in sampler.draw(np.random.default_rng(0), 50)]
    assert min(indices) >= sampler.extra_start  # extra_fraction 1: only the second dataset
    trainer.run()
    rows = [json.loads(line) for line in (tmp_path / "adapted" / "adapt" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [1, 2, 3] and all(np.isfinite(r["total"]) for r in rows)
    assert "cluster" in rows[0] and "soft_target" not in rows[0]
    before, after = load_file(str(source)), load_file(str(tmp_path / "adapted" / "final.safetensors"))
    assert before.keys() == after.keys()
    for key in ("bank.centres", "bank.centre_counts", "bank.counts"):
        torch.testing.assert_close(after[key], before[key])  # the bank is frozen
    assert any(not torch.equal(after[k], before[k]) for k in before if k.startswith("net."))
    meta = json.loads((tmp_path / "adapted" / "final.json").read_text())
    assert meta["stage"] == "adapt" and meta["prompt"] == "pronoun"
    assert meta["training"]["extra_dataset_seed"] == 0
    assert meta["training"]["init_checkpoint_sha256"] == hashlib.sha256(source.read_bytes()).hexdigest()
    model = AffordX.from_checkpoint(tmp_path / "adapted" / "final.safetensors")
    detections = model.predict(np.zeros((120, 160, 3), np.uint8), "drink water with something")
    assert all(d.mask.shape == (120, 160) for d in detections)
    # a teacher (noun prompts, no bank) cannot be adapted
    teacher = load_train_config(SLIM, TINY + "stages: [{name: adapt, steps: 1, init_checkpoint: "
                                f"'{source_run / 'teacher' / 'final.safetensors'}'}}]}}")
    with pytest.raises(ValueError, match="adapt needs a distilled checkpoint"):
        Trainer(teacher, smoke, tmp_path / "t", "cpu", cache, False, log=lambda m: None).run()


def test_bad_config_fields_exit_2_with_one_line(tmp_path: Path, smoke: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("stages: [{name: teacher, steps: 3, lr: fast}]\n")
    result = CliRunner().invoke(app, ["train", "--config", str(bad), "--data", str(smoke),
                                      "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "bad.yaml: stages[0].lr: expected a number" in result.output
    with pytest.raises(ConfigError, match=r"distill needs an earlier teacher stage"):
        load_train_config(SLIM, "{stages: [{name: distill, steps: 3}]}")
    with pytest.raises(ConfigError, match=r"model.widht: unknown field"):
        load_train_config(SLIM, "{model: {widht: 3}}")
    with pytest.raises(ConfigError, match=r"stages\[0\]: refine needs init_from"):
        load_train_config(SLIM, "{stages: [{name: refine, steps: 3}]}")
    with pytest.raises(ConfigError, match=r"stages\[0\].init_checkpoint: only the adapt and refine"):
        load_train_config(SLIM, "{stages: [{name: teacher, steps: 3, init_checkpoint: x.safetensors}]}")
    with pytest.raises(ConfigError, match=r"refine.affordance_target: expected one of reciprocal_rank, oracle_score"):
        load_train_config(SLIM, "{refine: {affordance_target: softmax}}")
    with pytest.raises(ConfigError, match=r"stages\[0\]: adapt needs init_checkpoint"):
        load_train_config(SLIM, "{stages: [{name: adapt, steps: 3}]}")
    with pytest.raises(ConfigError, match=r": extra_data: .* is not a dataset directory"):
        load_train_config(SLIM, f"{{extra_data: '{tmp_path}'}}")
    with pytest.raises(ConfigError, match=r"extra_fraction: must be within"):
        load_train_config(SLIM, "{extra_fraction: 1.5}")
    with pytest.raises(ConfigError, match=r"refine.extra_data: .* is not a dataset directory"):
        load_train_config(SLIM, f"{{refine: {{extra_data: '{tmp_path}'}}}}")
    with pytest.raises(ConfigError, match=r"refine.crop.sides: unknown field"):
        load_train_config(SLIM, "{refine: {crop: {sides: 3}}}")
