"""Model and training configuration of Afford-X, as dataclasses loaded from YAML.

Two named model sizes: ``slim`` (the CPU default that we train and ship) and ``paper`` (the
paper's transformer widths and depths; its RoBERTa / ResNet-101 encoders have no weights here,
so it keeps our two packaged encoders). Training configs live in ``assets/affordx/configs``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

STAGES = ("teacher", "student", "distill", "adapt", "refine")
# RefineConfig.affordance_target's kinds (refiner_train.affordance_target)
AFFORDANCE_TARGETS = ("reciprocal_rank", "oracle_score")


class ConfigError(ValueError):
    """A config file or field is wrong; the message names the file and the field."""


@dataclass
class ModelConfig:
    """Sizes and switches of the network (everything the checkpoint needs to rebuild it)."""

    d_model: int = 128
    heads: int = 4
    ffn: int = 256
    encoder_layers: int = 2
    decoder_layers: int = 2
    queries: int = 16
    fusion_layers: int = 1
    dropout: float = 0.0
    max_text_len: int = 24
    contrastive_dim: int = 64
    mask_dim: int = 64
    input_width: int = 320
    input_height: int = 240
    levels: tuple[int, ...] = (32,)  # strides whose tokens enter the transformer
    verb_attention: bool = True
    bi_fusion: bool = True
    two_stage: bool = True  # reference boxes of the queries from the encoder's dense proposals
    # Both encoders stay frozen (their features are cached); only True is supported.
    text_frozen: bool = True
    backbone_frozen: bool = True

    def __post_init__(self) -> None:
        self.levels = tuple(int(v) for v in self.levels)


SIZES: dict[str, ModelConfig] = {
    # stride-16 and stride-32 tokens: most SimAff objects span about one stride-32 cell
    "slim": ModelConfig(levels=(16, 32)),
    "paper": ModelConfig(d_model=256, heads=8, ffn=2048, encoder_layers=6, decoder_layers=6,
                         queries=100, fusion_layers=1, dropout=0.1, max_text_len=32,
                         contrastive_dim=64, mask_dim=128, levels=(8, 16, 32)),
}


@dataclass
class LossConfig:
    """Weights of the loss terms and of the Hungarian matching costs."""

    token: float = 1.0
    l1: float = 5.0
    giou: float = 2.0
    dice: float = 1.0
    mask_focal: float = 2.0
    # Foreground weight of the mask focal loss; it biases the probabilities down (a half-covered
    # pixel is optimal at p = alpha), so inference thresholds mask logits at log(alpha / (1 - alpha)).
    mask_focal_alpha: float = 0.25
    contrastive: float = 1.0
    dense: float = 1.0  # the encoder's dense proposals (one positive per covered token)
    no_object_weight: float = 0.1
    cost_token: float = 1.0
    cost_l1: float = 5.0
    cost_giou: float = 2.0
    temperature: float = 0.07


@dataclass
class DistillConfig:
    """Noun-pronoun distillation: memory bank, clustering and the two losses."""

    mode: str = "cluster"  # "cluster" (the paper) or "direct" (noun feature -> pronoun feature)
    bank_size: int = 32
    clusters: int = 3
    kmeans_iters: int = 20
    cluster_weight: float = 1.0
    soft_target_weight: float = 1.0
    unseen_similarity: float = 0.5  # below it an unseen task keeps its raw pronoun feature
    prefill_batches: int = 40  # teacher batches that fill the bank before distilling (2x after)


@dataclass
class RefinerConfig:
    """The crop refiner's geometry and sizes (perception/affordx/refiner.py; kept in the checkpoint)."""

    side: int = 96  # pixels of the square crop the backbone sees
    context: float = 2.0  # crop window side / the proposal's longer side
    min_window: float = 24.0  # smallest window side in source-image pixels
    proposals: int = 16  # dense proposals re-seen per image (by objectness, after NMS)
    hidden: int = 256
    mask_size: int = 24  # mask logits per crop side
    # A second affordance output beside the preference one: "does this object serve the task
    # at all" (trained to 1 for every serving category, whatever its rank). Set by the refine
    # stage when RefineConfig.serves_weight > 0; inference then thresholds on it and lets the
    # preference output decide only between the serving objects of one frame (inference.py).
    serves_head: bool = False


@dataclass
class RefineConfig:
    """The ``refine`` stage (perception/affordx/refiner_train.py): its crops and loss weights;
    steps and learning rate come from the stage, seed and weight decay from the run."""

    crop: RefinerConfig = field(default_factory=RefinerConfig)
    images: int = 2000  # train images whose crops are cached (the first N of the train split)
    # A second SimAff-format dataset, e.g. the robot's own head-camera views of the rooms
    # (``afx dataset room-views``), whose train images are cropped too; "" for none.
    extra_data: str = ""
    extra_images: int = 0  # the first N of extra_data's train images (0: all of them)
    on_object_iou: float = 0.25  # a crop is on the object it overlaps this much (else on nothing)
    jitter: float = 0.25  # shift and log-scale noise of the jittered annotated boxes
    batch_size: int = 256  # crops per step
    tasks_per_crop: int = 4  # half of them served by the crop's category, when it has any
    # The listwise term (refiner_train.ranking_loss): for up to ranking_anchors crops on an
    # object, one task their category serves is put to every crop of the batch, and a softmax
    # over the batch is fitted to the knowledge base's preference of each crop's category. It
    # teaches which of several objects serves a task best, the decision the executor and the
    # three-candidate scenes make; the per-pair BCE only sees a random task as a negative.
    ranking_weight: float = 0.0  # 0: the BCE alone (the refiners trained before 2026-12-25)
    ranking_anchors: int = 64
    # The affordance head's target for a category of preference rank r that serves the task:
    # "reciprocal_rank" is 1 / r (the refiners trained before 2026-12-25), which leaves every
    # serving object below rank 1 under the paper's 0.7 threshold (sqrt(1 x 1/2) = 0.71 at
    # best); "oracle_score" is the oracle's preference score (perception.oracle.rank_score:
    # 0.99, 0.87, 0.83, ...), so every serving object is meant to pass it, order kept.
    affordance_target: str = "reciprocal_rank"
    # Weight of the serves output's BCE (RefinerConfig.serves_head; 0: no serves output). Its
    # target is 1 for any category that serves the task, 0 otherwise, on the same (crop, task)
    # pairs the preference output sees.
    serves_weight: float = 0.0
    # Where the cached crops (features and targets) are kept between runs ("": not kept). The
    # file is reused only when it was made from the same source checkpoint, images and crop
    # settings, so refiner losses can be compared on the very same crops.
    crop_cache: str = ""
    box_weight: float = 5.0
    giou_weight: float = 2.0
    mask_weight: float = 1.0


@dataclass
class StageConfig:
    """How long one stage runs and at what learning rate."""

    name: str = "teacher"
    steps: int = 1000
    lr: float = 3e-4
    init_from: str = ""  # a finished earlier stage whose weights start this one
    # adapt and refine: a checkpoint file to start from, instead of an earlier stage's
    init_checkpoint: str = ""
    minutes: float = 0.0  # wall-clock cap (0: none); the stage ends early and saves its final


@dataclass
class TrainConfig:
    """A whole training run: data sampling, augmentation, stages, losses, distillation."""

    size: str = "slim"
    model: dict[str, Any] = field(default_factory=dict)  # overrides of the named size
    seed: int = 0
    batch_size: int = 16
    weight_decay: float = 1e-4
    grad_clip: float = 0.1
    warmup_steps: int = 100
    own_task_fraction: float = 0.4  # the task the image was composed for
    serving_task_fraction: float = 0.4  # a seen task some annotated object serves
    # the rest: any seen task (mostly negatives)
    train_groups: int = 0  # use the first N finished train scene groups (0: all)
    # A second SimAff-format dataset for the network's stages, e.g. the robot's own head-camera
    # views of the rooms (``afx dataset room-views``): its train split is cached and drawn from
    # with probability ``extra_fraction`` (the rest from --data); "" for none.
    extra_data: str = ""
    extra_fraction: float = 0.5
    # Which objects are a task's positives: "rank1" (the task's most preferred category, as
    # `afx evaluate` scores: an image holding only lower-ranked servers has none) or "present"
    # (the most preferred serving category present in the image).
    positives: str = "rank1"
    augment: bool = True
    crop_min: float = 0.7  # smallest crop side, as a fraction of the feature map
    min_kept_fraction: float = 0.3  # a cropped object keeps at least this share of its box
    checkpoint_every: int = 200
    log_every: int = 10
    eval_images: int = 200
    stages: list[StageConfig] = field(default_factory=lambda: [
        StageConfig("teacher", 1500, 3e-4), StageConfig("distill", 1500, 2e-4, "teacher")])
    loss: LossConfig = field(default_factory=LossConfig)
    distill: DistillConfig = field(default_factory=DistillConfig)
    refine: RefineConfig = field(default_factory=RefineConfig)
    workers: int = 0

    def model_config(self) -> ModelConfig:
        if self.size not in SIZES:
            raise ConfigError(f"size: unknown model size {self.size!r} (known: {', '.join(SIZES)})")
        return dataclasses.replace(SIZES[self.size], **self.model)


NESTED = {"LossConfig": LossConfig, "DistillConfig": DistillConfig, "RefineConfig": RefineConfig,
          "RefinerConfig": RefinerConfig}


def _build(cls, data: Any, where: str, source: str):
    """Dataclass from a mapping, naming unknown fields and wrong types."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: {where or 'top level'}: expected a mapping")
    known = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in data.items():
        path = f"{where}.{key}" if where else key
        if key not in known:
            raise ConfigError(f"{source}: {path}: unknown field (known fields: "
                              f"{', '.join(sorted(known))})")
        kind = known[key].type
        if kind in NESTED:
            value = _build(NESTED[kind], value, path, source)
        elif kind == "list[StageConfig]":
            if not isinstance(value, list) or not value:
                raise ConfigError(f"{source}: {path}: expected a non-empty list of stages")
            value = [_build(StageConfig, v, f"{path}[{i}]", source) for i, v in enumerate(value)]
        elif kind == "dict[str, Any]" and key == "model":
            model_fields = {f.name for f in dataclasses.fields(ModelConfig)}
            for name in value or {}:
                if name not in model_fields:
                    raise ConfigError(f"{source}: {path}.{name}: unknown field (known fields: "
                                      f"{', '.join(sorted(model_fields))})")
            value = dict(value or {})
        elif kind in ("int", "float") and not isinstance(value, (int, float)):
            raise ConfigError(f"{source}: {path}: expected a number, got {value!r}")
        elif kind == "bool" and not isinstance(value, bool):
            raise ConfigError(f"{source}: {path}: expected true or false, got {value!r}")
        elif kind == "str" and not isinstance(value, str):
            raise ConfigError(f"{source}: {path}: expected a string, got {value!r}")
        kwargs[key] = value
    return cls(**kwargs)


def validate_train_config(config: TrainConfig, source: str) -> TrainConfig:
    model = config.model_config()
    if not (model.text_frozen and model.backbone_frozen):
        raise ConfigError(f"{source}: model.text_frozen / model.backbone_frozen: fine-tuning the "
                          "encoders is not supported (training reads their cached features)")
    names = []
    for i, stage in enumerate(config.stages):
        if stage.name not in STAGES:
            raise ConfigError(f"{source}: stages[{i}].name: unknown stage {stage.name!r} "
                              f"(known: {', '.join(STAGES)})")
        if stage.init_from and stage.init_from not in names:
            raise ConfigError(f"{source}: stages[{i}].init_from: {stage.init_from!r} is not an "
                              f"earlier stage (earlier: {', '.join(names) or 'none'})")
        if stage.name == "distill" and "teacher" not in names:
            raise ConfigError(f"{source}: stages[{i}]: distill needs an earlier teacher stage")
        if stage.init_checkpoint and stage.name not in ("adapt", "refine"):
            raise ConfigError(f"{source}: stages[{i}].init_checkpoint: only the adapt and refine "
                              "stages start from a checkpoint file (the others use init_from)")
        if stage.name == "adapt" and not stage.init_checkpoint:
            raise ConfigError(f"{source}: stages[{i}]: adapt needs init_checkpoint (a distilled "
                              "checkpoint whose memory bank it keeps)")
        if stage.name == "refine" and not (stage.init_from or stage.init_checkpoint):
            raise ConfigError(f"{source}: stages[{i}]: refine needs init_from (an earlier stage) or "
                              "init_checkpoint (a trained checkpoint)")
        if stage.steps <= 0:
            raise ConfigError(f"{source}: stages[{i}].steps: must be positive")
        names.append(stage.name)
    if len(set(names)) != len(names):
        raise ConfigError(f"{source}: stages: each stage may appear once")
    extra = config.refine.extra_data
    if extra and "refine" in names and not (Path(extra).expanduser() / "dataset.json").is_file():
        raise ConfigError(f"{source}: refine.extra_data: {extra} is not a dataset directory "
                          "(no dataset.json; make one with afx dataset room-views)")
    network_stages = [n for n in names if n != "refine"]
    if config.extra_data and network_stages and not (Path(config.extra_data).expanduser()
                                                     / "dataset.json").is_file():
        raise ConfigError(f"{source}: extra_data: {config.extra_data} is not a dataset directory "
                          "(no dataset.json; make one with afx dataset room-views)")
    if not 0.0 <= config.extra_fraction <= 1.0:
        raise ConfigError(f"{source}: extra_fraction: must be within [0, 1], got {config.extra_fraction}")
    if config.refine.extra_images < 0:
        raise ConfigError(f"{source}: refine.extra_images: must be >= 0 (0: all)")
    if config.refine.affordance_target not in AFFORDANCE_TARGETS:
        raise ConfigError(f"{source}: refine.affordance_target: expected one of "
                          f"{', '.join(AFFORDANCE_TARGETS)}, got {config.refine.affordance_target!r}")
    if config.refine.serves_weight < 0:
        raise ConfigError(f"{source}: refine.serves_weight: must be >= 0, got {config.refine.serves_weight}")
    if config.refine.crop.serves_head and config.refine.serves_weight == 0:
        raise ConfigError(f"{source}: refine.crop.serves_head: set refine.serves_weight > 0 instead "
                          "(the stage adds the serves output when it trains one)")
    if config.positives not in ("rank1", "present"):
        raise ConfigError(f"{source}: positives: expected 'rank1' or 'present', got {config.positives!r}")
    if config.distill.mode not in ("cluster", "direct"):
        raise ConfigError(f"{source}: distill.mode: expected 'cluster' or 'direct'")
    if config.distill.clusters < 1:
        raise ConfigError(f"{source}: distill.clusters: must be at least 1")
    return config


def train_config_from_dict(data: dict[str, Any], source: str = "<config>") -> TrainConfig:
    return validate_train_config(_build(TrainConfig, data or {}, "", source), source)


def _merge(base: Any, over: Any) -> Any:
    if isinstance(base, dict) and isinstance(over, dict):
        return {**base, **{k: _merge(base.get(k), v) for k, v in over.items()}}
    return over


def _yaml(text: str, source: str) -> Any:
    try:
        return yaml.safe_load(text) or {}
    except yaml.YAMLError as error:
        raise ConfigError(f"{source}: not valid YAML ({str(error).splitlines()[0]})") from None


def load_train_config(path: str | Path, overrides: str = "") -> TrainConfig:
    """Read a training config YAML (safe loader), merge ``overrides`` (YAML) over it, validate."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such training config file")
    data = _yaml(path.read_text(encoding="utf-8"), str(path))
    if overrides:
        extra = _yaml(overrides, "--set")
        if not isinstance(extra, dict):
            raise ConfigError("--set: expected a YAML mapping such as '{seed: 3}'")
        data = _merge(data, extra)
    return train_config_from_dict(data, str(path))


def config_to_dict(config: Any) -> Any:
    return dataclasses.asdict(config)
