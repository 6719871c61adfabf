"""Training of Afford-X in stages: teacher (noun prompts), student (pronoun prompts), distill.

Layout of an output directory::

    config.yaml                    the resolved training config
    <stage>/last.safetensors/.json the latest weights (every ``checkpoint_every`` steps)
    <stage>/last_state.pt          optimizer state and step, for resuming
    <stage>/final.safetensors/.json the finished stage
    <stage>/log.jsonl              one line of losses per step
    final.safetensors/.json        the last stage's final model: what inference loads
    loss_curves.png                all stages' loss curves

Running the same command again resumes: finished stages are skipped and an unfinished one
continues from its last checkpoint. Batch ``step`` of stage ``s`` depends only on (seed, s,
step), so a resumed run draws the same batches as an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
import yaml

from perception.affordx.checkpoint import Checkpoint, load_checkpoint, load_weights, save_checkpoint
from perception.affordx.config import STAGES, StageConfig, TrainConfig, config_to_dict
from perception.affordx.data import Sampler, prompts_for
from perception.affordx.distill import (MemoryBank, cluster_loss, soft_binary_target_loss)
from perception.affordx.features import concat_splits, load_or_build, split_groups
from perception.affordx.inference import resolve_device
from perception.affordx.losses import criterion
from perception.affordx.model import AffordXNet, count_parameters
from perception.affordx.text import shared_prompt_encoder
from perception.knowledge import KnowledgeBase, load_knowledge_base

@dataclass
class TrainResult:
    final: Path
    stage_seconds: dict[str, float]
    last_losses: dict[str, float]
    parameters: int


class Trainer:
    def __init__(self, config: TrainConfig, data: Path, out: Path, device: str = "auto",
                 cache: Path | None = None, progress: bool = True,
                 kb: KnowledgeBase | None = None, log: Callable[[str], None] = print):
        self.config = config
        self.model_config = config.model_config()
        self.data = Path(data)
        self.out = Path(out)
        self.device = resolve_device(device)
        self.cache = Path(cache) if cache else self.data / "cache" / "affordx"
        self.progress = progress
        self.kb = kb or load_knowledge_base()
        self.log = log
        self.text = shared_prompt_encoder(self.model_config.max_text_len, "cpu")
        self._sampler: Sampler | None = None
        # the adapt stage's source, read once: its refiner and record go into every save
        self._adapt_refiner: dict[str, torch.Tensor] = {}
        self._adapt_record: dict = {}

    # -- data --

    def sampler(self) -> Sampler:
        if self._sampler is None:
            cfg, model = self.config, self.model_config
            split = load_or_build(self.data, "train", model.input_width, model.input_height,
                                  self.cache, self.device, self.progress, cfg.train_groups)
            self.log(f"train split: {len(split)} images, features cached in {split.root}")
            extra_start = 0
            if cfg.extra_data:
                extra_root = Path(cfg.extra_data).expanduser()
                extra = load_or_build(extra_root, "train", model.input_width, model.input_height,
                                      extra_root / "cache" / "affordx", self.device, self.progress)
                self.log(f"extra_data train split: {len(extra)} images, drawn "
                         f"{cfg.extra_fraction:.0%} of the time, features cached in {extra.root}")
                extra_start, split = len(split), concat_splits(split, extra)
            self.text.encode(prompts_for(self.kb))
            self._sampler = Sampler(split, self.kb, self.text, model.max_text_len,
                                    cfg.own_task_fraction, cfg.serving_task_fraction, cfg.augment,
                                    cfg.crop_min, cfg.min_kept_fraction, self.device, model.levels,
                                    cfg.positives, extra_start, cfg.extra_fraction)
        return self._sampler

    def rng(self, stage_index: int, step: int) -> np.random.Generator:
        return np.random.default_rng([self.config.seed, stage_index, step])

    # -- stages --

    def run(self, only: list[str] | None = None) -> TrainResult:
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "config.yaml").write_text(yaml.safe_dump(config_to_dict(self.config), sort_keys=False))
        seconds, last = {}, {}
        net = None
        for index, stage in enumerate(self.config.stages):
            if only and stage.name not in only:
                continue
            start = time.time()
            net, last = self.run_stage(index, stage)
            seconds[stage.name] = time.time() - start
        final_stage = self.config.stages[-1].name
        final = self.out / final_stage / "final.safetensors"
        if final.is_file():
            for suffix in (".safetensors", ".json"):
                shutil.copyfile(final.with_suffix(suffix), (self.out / "final").with_suffix(suffix))
        self.plot()
        params = count_parameters(net) if net is not None else 0
        if final.is_file():  # the refiner's heads are trained weights too
            params += sum(v.numel() for v in load_checkpoint(final).refiner.values())
        return TrainResult(self.out / "final.safetensors", seconds, last, params)

    def _load_net(self, path: Path) -> AffordXNet:
        checkpoint = load_checkpoint(path)
        net = AffordXNet(checkpoint.model)
        load_weights(net, checkpoint, path)
        return net.to(self.device)

    def run_stage(self, index: int, stage: StageConfig) -> tuple[AffordXNet, dict]:
        cfg = self.config
        directory = self.out / stage.name
        directory.mkdir(parents=True, exist_ok=True)
        if (directory / "final.safetensors").is_file():
            self.log(f"stage {stage.name}: already finished, skipped")
            return self._load_net(directory / "final.safetensors"), {}
        if stage.name == "refine":
            return self.run_refine(stage, directory)
        sampler = self.sampler()
        torch.manual_seed(cfg.seed + index)
        bank = MemoryBank(cfg.distill.bank_size, self.model_config.d_model)
        if stage.name == "adapt":
            net, bank = self._load_distilled(Path(stage.init_checkpoint))
        elif stage.init_from:
            net = self._load_net(self.out / stage.init_from / "final.safetensors")
        else:
            net = AffordXNet(self.model_config).to(self.device)
        optimizer = torch.optim.AdamW(net.parameters(), lr=stage.lr, weight_decay=cfg.weight_decay)
        teacher = None
        if stage.name == "distill":
            teacher = self._load_net(self.out / "teacher" / "final.safetensors").eval()
            for parameter in teacher.parameters():
                parameter.requires_grad_(False)
        step = 0
        if (directory / "last_state.pt").is_file() and (directory / "last.safetensors").is_file():
            step, bank = self._resume(directory, net, optimizer, bank)
            self.log(f"stage {stage.name}: resuming at step {step}")
        elif teacher is not None:
            self._prefill(bank, teacher, sampler, index, cfg.distill.prefill_batches)
        from tqdm import tqdm

        bar = tqdm(total=stage.steps, initial=step, desc=stage.name, disable=not self.progress)
        log_file = (directory / "log.jsonl").open("a", encoding="utf-8")
        net.train()
        terms: dict[str, float] = {}
        started = time.time()
        while step < stage.steps and not (stage.minutes and time.time() - started > 60 * stage.minutes):
            for group in optimizer.param_groups:
                group["lr"] = self.learning_rate(stage, step)
            batch = sampler.batch(self.rng(index, step), cfg.batch_size)
            total, terms = self.loss(stage.name, net, teacher, bank, batch, index, step)
            optimizer.zero_grad(set_to_none=True)
            total.backward()
            if cfg.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(net.parameters(), cfg.grad_clip)
            optimizer.step()
            step += 1
            bar.update(1)
            if step % cfg.log_every == 0 or step == stage.steps:
                bar.set_postfix(loss=f"{terms['total']:.3f}")
            log_file.write(json.dumps({"step": step, "lr": self.learning_rate(stage, step - 1),
                                       "time": round(time.time() - started, 2), **terms}) + "\n")
            log_file.flush()
            if step % cfg.checkpoint_every == 0 or step == stage.steps:
                self._save(directory / "last", net, bank, stage, step)
                torch.save({"step": step, "optimizer": optimizer.state_dict()},
                           directory / "last_state.pt")
                self.plot()
        bar.close()
        log_file.close()
        if step < stage.steps:
            self.log(f"stage {stage.name}: stopped at step {step} of {stage.steps} "
                     f"(the {stage.minutes} min cap)")
        if teacher is not None:
            self._prefill(bank, teacher, sampler, index,
                          batches=cfg.distill.prefill_batches * 2, offset=3 * 10**6)
        self._save(directory / "final", net, bank, stage, step)
        return net, terms

    def run_refine(self, stage: StageConfig, directory: Path) -> tuple[AffordXNet, dict]:
        """The second stage: crops around a finished network's proposals, then the refiner's
        heads on their cached features. Not resumable mid-way (a rerun starts it again)."""
        from perception.affordx.inference import AffordX
        from perception.affordx.refiner_train import (AffordanceTable, build_crop_set, concat_crop_sets,
                                                     load_crop_set, save_crop_set, train_refiner)
        from perception.datasets.simaff import RecordStore

        source = Path(stage.init_checkpoint) if stage.init_checkpoint else \
            self.out / stage.init_from / "final.safetensors"
        model = AffordX.from_checkpoint(source, device=str(self.device), decode="dense")
        refine, started = self.config.refine, time.time()
        groups = split_groups(self.data, "train")
        if self.config.train_groups:
            groups = groups[: self.config.train_groups]
        records = [r for r in RecordStore(self.data).records() if r.split == "train" and r.group in groups]
        records = records[: refine.images]
        if not records:
            raise ValueError(f"{self.data}: no finished train scene groups to crop for the refine stage")
        sources = [(self.data, records)]
        extra = Path(refine.extra_data).expanduser() if refine.extra_data else None
        if extra is not None:
            extra_records = [r for r in RecordStore(extra).records() if r.split == "train"]
            extra_records = extra_records[: refine.extra_images or None]
            if not extra_records:
                raise ValueError(f"refine.extra_data: {extra} has no finished train images")
            sources.append((extra, extra_records))

        def propose(rgb: np.ndarray, task: str) -> torch.Tensor:
            return model.proposals(rgb, task, refine.crop.proposals)

        cache = Path(refine.crop_cache).expanduser() if refine.crop_cache else None
        # what the crops depend on: the source's weights, the images, the crop settings, the seed
        cache_key = {"source_sha256": _sha256(source), "seed": self.config.seed,
                     "images": [[str(root), [r.file_name for r in chosen]] for root, chosen in sources],
                     # (the serves output is a head, not a crop setting: caches made before it stay good)
                     "crop": {k: v for k, v in dataclasses.asdict(refine.crop).items() if k != "serves_head"},
                     "on_object_iou": refine.on_object_iou,
                     "jitter": refine.jitter}
        crops = load_crop_set(cache, cache_key) if cache is not None else None
        if crops is not None:
            self.log(f"refine: {len(crops)} cached crops from {cache}")
        else:
            crop_sets = []
            for root, chosen in sources:
                crop_sets.append(build_crop_set(chosen, root / "images", propose, model.backbone, refine,
                                                self.config.seed, self.progress))
                self.log(f"refine: {len(crop_sets[-1])} crops of {len(chosen)} images of {root} "
                         f"({float(crop_sets[-1].on_object.float().mean()):.0%} on an object), "
                         f"{time.time() - started:.0f} s")
            crops = concat_crop_sets(crop_sets)
            if cache is not None:
                save_crop_set(cache, crops, cache_key)
                self.log(f"refine: crops cached in {cache}")
        table = AffordanceTable(self.kb, model.text.sentence_embeddings, refine.affordance_target)
        refiner, last = train_refiner(crops, table, refine, stage.steps, stage.lr, self.config.seed,
                                      self.config.weight_decay, directory / "log.jsonl", self.progress)
        checkpoint = load_checkpoint(source)
        checkpoint.refiner = refiner.state_dict()
        checkpoint.meta["refiner"] = {
            "config": dataclasses.asdict(refiner.config),
            # the tasks its affordance head learnt (an unseen task's text input is built from
            # them at inference: AffordX.seen_neighbourhood)
            "tasks": list(table.tasks),
            "training": {"source": str(source), "source_sha256": cache_key["source_sha256"],
                         "images": len(records), "crops": len(crops),
                         **({"extra_data": refine.extra_data, "extra_dataset_seed": _dataset_seed(extra),
                             "extra_images": len(sources[1][1])} if extra is not None else {}),
                         "steps": stage.steps, "lr": stage.lr, "seconds": round(time.time() - started, 1),
                         "last_losses": {k: round(v, 4) for k, v in last.items()},
                         "settings": dataclasses.asdict(refine), "data": str(self.data),
                         "dataset_seed": _dataset_seed(self.data)}}
        checkpoint.meta["stage"] = stage.name
        save_checkpoint(directory / "final", checkpoint)
        return model.net, last

    def learning_rate(self, stage: StageConfig, step: int) -> float:
        """Linear warm-up, then cosine decay to a tenth of the stage's rate."""
        warm = self.config.warmup_steps
        if step < warm:
            return stage.lr * (step + 1) / warm
        progress = (step - warm) / max(stage.steps - warm, 1)
        return stage.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * min(progress, 1.0))))

    def loss(self, stage: str, net: AffordXNet, teacher: AffordXNet | None, bank: MemoryBank,
             batch, stage_index: int, step: int) -> tuple[torch.Tensor, dict[str, float]]:
        cfg = self.config
        if stage == "teacher":
            out = net(batch.features, **batch.teacher_text)
            total, terms, _ = criterion(out, batch.teacher_targets, cfg.loss)
            return total, {"total": float(total.detach()), **terms}
        if stage == "student":
            out = net(batch.features, **batch.student_text)
            total, terms, _ = criterion(out, batch.student_targets, cfg.loss)
            return total, {"total": float(total.detach()), **terms}
        if stage == "adapt":
            return self._adapt_loss(net, bank, batch)
        with torch.no_grad():
            teacher_out = teacher(batch.features, **batch.teacher_text)
        for i in torch.nonzero(batch.has_positive).flatten().tolist():
            bank.insert(batch.tasks[i], teacher_out["object_feature"][i])
        if step % 50 == 0:
            bank.update_centres(cfg.distill.clusters, cfg.distill.kmeans_iters, cfg.seed + step)
        chosen: dict[str, torch.Tensor] = {}

        def select(feature: torch.Tensor):
            centre, found = bank.select(batch.tasks, feature)
            chosen["centre"], chosen["found"] = centre, found
            return centre, found

        mode = cfg.distill.mode
        out = net(batch.features, **batch.student_text, select=select if mode == "cluster" else None)
        total, terms, _ = criterion(out, batch.student_targets, cfg.loss)
        if mode == "cluster":
            pull = cluster_loss(out["object_feature"], chosen["centre"], chosen["found"])
        else:
            pull = cluster_loss(out["object_feature"], teacher_out["object_feature"], batch.has_positive)
        soft = soft_binary_target_loss(out, teacher_out, cfg.loss.cost_l1, cfg.loss.cost_giou)
        total = total + cfg.distill.cluster_weight * pull + cfg.distill.soft_target_weight * soft
        return total, {"total": float(total.detach()), **terms, "cluster": float(pull.detach()),
                       "soft_target": float(soft.detach())}

    def _adapt_loss(self, net: AffordXNet, bank: MemoryBank, batch) -> tuple[torch.Tensor, dict[str, float]]:
        """The student on pronoun prompts through its frozen bank's cluster selector, as at
        inference: the detection losses on the new images, and the cluster loss keeps its
        pronoun feature near the centres it selects. No teacher, and the bank never changes."""
        chosen: dict[str, torch.Tensor] = {}

        def select(feature: torch.Tensor):
            centre, found = bank.select(batch.tasks, feature)
            chosen["centre"], chosen["found"] = centre, found
            return centre, found

        out = net(batch.features, **batch.student_text, select=select)
        total, terms, _ = criterion(out, batch.student_targets, self.config.loss)
        pull = cluster_loss(out["object_feature"], chosen["centre"], chosen["found"])
        total = total + self.config.distill.cluster_weight * pull
        return total, {"total": float(total.detach()), **terms, "cluster": float(pull.detach())}

    def _load_distilled(self, path: Path) -> tuple[AffordXNet, MemoryBank]:
        """A distilled checkpoint's network and its memory bank, for the adapt stage."""
        checkpoint = load_checkpoint(path)
        if not checkpoint.bank or checkpoint.prompt != "pronoun":
            raise ValueError(f"{path}: adapt needs a distilled checkpoint (pronoun prompts and a "
                             "memory bank); this one has none")
        if checkpoint.model != self.model_config:
            raise ValueError(f"{path}: its model config differs from the training config's size / "
                             "model (set them to the checkpoint's)")
        net = AffordXNet(checkpoint.model)
        load_weights(net, checkpoint, path)
        bank = MemoryBank.from_tensors(checkpoint.bank_tasks, checkpoint.bank,
                                       self.config.distill.bank_size, self.model_config.d_model)
        # the source's refiner reads crops, not this network's features: it comes along
        self._adapt_refiner = checkpoint.refiner
        self._adapt_record = {"refiner": {**checkpoint.meta["refiner"], "carried_from": str(path)}
                              if checkpoint.refiner else None,
                              # the source file may be replaced later (the shipped one was
                              # adapted in place)
                              "sha256": _sha256(path)}
        return net.to(self.device), bank

    @torch.no_grad()
    def _prefill(self, bank: MemoryBank, teacher: AffordXNet, sampler: Sampler, index: int,
                 batches: int, offset: int = 2 * 10**6) -> None:
        """Fill the memory bank with teacher noun features before (and after) distilling."""
        for b in range(batches):
            batch = sampler.batch(self.rng(index, offset + b), self.config.batch_size)
            out = teacher(batch.features, **batch.teacher_text)
            for i in torch.nonzero(batch.has_positive).flatten().tolist():
                bank.insert(batch.tasks[i], out["object_feature"][i])
        bank.update_centres(self.config.distill.clusters, self.config.distill.kmeans_iters,
                            self.config.seed)

    # -- checkpoints --

    def _save(self, path: Path, net: AffordXNet, bank: MemoryBank, stage: StageConfig, step: int) -> None:
        k = self.config.distill.clusters
        names, tensors = bank.to_tensors(k, half=path.name == "final") if bank.features else ([], {})
        if names:
            tensors["bank.task_embeddings"] = torch.from_numpy(
                self.text.sentence_embeddings(list(names))).half()
        meta = {"stage": stage.name, "step": step, "steps": stage.steps,
                "distill": dataclasses.asdict(self.config.distill),
                "training": {"config": config_to_dict(self.config), "data": str(self.data),
                             "dataset_seed": _dataset_seed(self.data),
                             **({"extra_dataset_seed": _dataset_seed(Path(self.config.extra_data).expanduser())}
                                if self.config.extra_data else {}),
                             "device": str(self.device)}}
        refiner = {}
        if stage.name == "adapt":
            refiner = self._adapt_refiner
            if self._adapt_record["refiner"]:
                meta["refiner"] = self._adapt_record["refiner"]
            meta["training"]["init_checkpoint_sha256"] = self._adapt_record["sha256"]
        save_checkpoint(path, Checkpoint(self.model_config, net.state_dict(), tensors, names,
                                         "noun" if stage.name == "teacher" else "pronoun", meta,
                                         refiner))

    def _resume(self, directory: Path, net: AffordXNet, optimizer, bank: MemoryBank):
        checkpoint = load_checkpoint(directory / "last.safetensors")
        load_weights(net, checkpoint, directory / "last.safetensors")
        state = torch.load(directory / "last_state.pt", map_location=self.device, weights_only=True)
        optimizer.load_state_dict(state["optimizer"])
        if checkpoint.bank:
            bank = MemoryBank.from_tensors(checkpoint.bank_tasks, checkpoint.bank,
                                           self.config.distill.bank_size, self.model_config.d_model)
        # the log keeps only the lines of steps that the checkpoint holds
        log = directory / "log.jsonl"
        if log.is_file():
            lines = [line for line in log.read_text().splitlines()
                     if line.strip() and json.loads(line)["step"] <= state["step"]]
            log.write_text("".join(line + "\n" for line in lines))
        return int(state["step"]), bank

    def plot(self) -> Path | None:
        return plot_losses(self.out)


def _sha256(path: Path) -> str:
    tensors = path if path.suffix == ".safetensors" else path.with_suffix(".safetensors")
    return hashlib.sha256(tensors.read_bytes()).hexdigest()


def _dataset_seed(root: Path):
    try:
        return json.loads((root / "dataset.json").read_text()).get("seed")
    except (OSError, json.JSONDecodeError):
        return None


def read_log(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def plot_losses(out: Path) -> Path | None:
    """loss_curves.png: per stage, the total and main terms (a running mean of 20 steps)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    logs = {s: read_log(out / s / "log.jsonl") for s in STAGES}
    logs = {s: rows for s, rows in logs.items() if rows}
    if not logs:
        return None
    figure, axes = plt.subplots(1, len(logs), figsize=(5 * len(logs), 3.6), squeeze=False)
    for axis, (stage, rows) in zip(axes[0], logs.items()):
        steps = np.array([r["step"] for r in rows])
        for key in ("total", "token", "l1", "giou", "dice", "dense", "cluster", "soft_target",
                    "objectness", "mask", "affordance", "ranking"):
            if key in rows[0]:
                values = np.array([r[key] for r in rows])
                window = min(20, len(values))
                smooth = np.convolve(values, np.ones(window) / window, mode="valid")
                axis.plot(steps[window - 1:], smooth, label=key)
        axis.set_yscale("log")
        axis.set_title(stage)
        axis.set_xlabel("step")
        axis.legend(fontsize=7)
    figure.tight_layout()
    path = out / "loss_curves.png"
    figure.savefig(path, dpi=90)
    plt.close(figure)
    return path
