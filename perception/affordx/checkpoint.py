"""Checkpoints: tensors in safetensors, everything else in a JSON file beside it.

``NAME.safetensors`` holds the trainable weights (``net.*``) and the frozen memory bank
(``bank.*``); ``NAME.json`` holds the format version, the model config, the bank's task names
and shape, the prompt kind and the training record. Neither file can run code when loaded.
The frozen encoders are not stored: they come from their packages.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from perception.affordx.config import ModelConfig

FORMAT = "affordx-checkpoint"
FORMAT_VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint is missing, corrupt or does not fit this code; one line, naming the file."""


@dataclass
class Checkpoint:
    model: ModelConfig
    weights: dict[str, torch.Tensor]  # net state dict (without the "net." prefix)
    bank: dict[str, torch.Tensor]  # bank.* tensors
    bank_tasks: list[str] = field(default_factory=list)
    prompt: str = "pronoun"  # the prompt kind the model was trained on
    meta: dict[str, Any] = field(default_factory=dict)  # stage, training record, distill options
    # the crop refiner's state dict (without the "refiner." prefix); its RefinerConfig is
    # meta["refiner"]["config"]. Empty: a checkpoint without the second stage.
    refiner: dict[str, torch.Tensor] = field(default_factory=dict)


def checkpoint_paths(path: str | Path) -> tuple[Path, Path]:
    """(tensors, metadata) for a path given as NAME, NAME.safetensors or NAME.json."""
    path = Path(path)
    if path.suffix in (".safetensors", ".json"):
        path = path.with_suffix("")
    return path.with_suffix(".safetensors"), path.with_suffix(".json")


def save_checkpoint(path: str | Path, checkpoint: Checkpoint) -> tuple[Path, Path]:
    tensors_path, meta_path = checkpoint_paths(path)
    tensors_path.parent.mkdir(parents=True, exist_ok=True)
    tensors = {f"net.{k}": v.detach().cpu().contiguous() for k, v in checkpoint.weights.items()}
    tensors |= {k: v.detach().cpu().contiguous() for k, v in checkpoint.bank.items()}
    tensors |= {f"refiner.{k}": v.detach().cpu().contiguous() for k, v in checkpoint.refiner.items()}
    temp = tensors_path.with_suffix(".safetensors.tmp")
    save_file(tensors, str(temp))
    temp.replace(tensors_path)
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION,
            "model_config": dataclasses.asdict(checkpoint.model), "prompt": checkpoint.prompt,
            "bank": {"tasks": checkpoint.bank_tasks,
                     "shapes": {k: list(v.shape) for k, v in checkpoint.bank.items()}},
            **checkpoint.meta}
    temp = meta_path.with_suffix(".json.tmp")
    temp.write_text(json.dumps(meta, indent=1))
    temp.replace(meta_path)
    return tensors_path, meta_path


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read and check both files; every problem is one ``CheckpointError`` line."""
    tensors_path, meta_path = checkpoint_paths(path)
    for file in (tensors_path, meta_path):
        if not file.is_file():
            raise CheckpointError(f"{file}: checkpoint file not found")
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise CheckpointError(f"{meta_path}: not valid JSON ({error})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{meta_path}: not an Afford-X checkpoint (format field "
                              f"{meta.get('format') if isinstance(meta, dict) else None!r})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"{meta_path}: format_version {meta.get('format_version')!r} is not "
                              f"supported (this code reads {FORMAT_VERSION})")
    raw = meta.get("model_config")
    known = {f.name for f in dataclasses.fields(ModelConfig)}
    if not isinstance(raw, dict) or set(raw) - known:
        extra = sorted(set(raw) - known) if isinstance(raw, dict) else raw
        raise CheckpointError(f"{meta_path}: model_config has fields this code does not know: {extra}")
    try:
        model = ModelConfig(**raw)
    except TypeError as error:
        raise CheckpointError(f"{meta_path}: model_config: {error}") from None
    try:
        tensors = load_file(str(tensors_path))
    except (SafetensorError, OSError, ValueError) as error:
        raise CheckpointError(f"{tensors_path}: unreadable safetensors file ({error})") from None
    weights = {k[4:]: v for k, v in tensors.items() if k.startswith("net.")}
    bank = {k: v for k, v in tensors.items() if k.startswith("bank.")}
    refiner = {k[len("refiner."):]: v for k, v in tensors.items() if k.startswith("refiner.")}
    if refiner and not isinstance(meta.get("refiner", {}).get("config"), dict):
        raise CheckpointError(f"{meta_path}: refiner tensors without a refiner.config field")
    tasks = meta.get("bank", {}).get("tasks", [])
    if bank and any(len(v) != len(tasks) for v in bank.values()):
        raise CheckpointError(f"{meta_path}: the memory bank has {len(tasks)} task names but "
                              f"tensors of {sorted({len(v) for v in bank.values()})} rows")
    rest = {k: v for k, v in meta.items()
            if k not in ("format", "format_version", "model_config", "prompt", "bank")}
    return Checkpoint(model, weights, bank, list(tasks), meta.get("prompt", "pronoun"), rest, refiner)


def load_weights(net: torch.nn.Module, checkpoint: Checkpoint, source: str | Path) -> None:
    """Load ``checkpoint.weights`` strictly, with a one-line error on any mismatch."""
    expected = net.state_dict()
    missing = sorted(set(expected) - set(checkpoint.weights))
    unexpected = sorted(set(checkpoint.weights) - set(expected))
    if missing or unexpected:
        raise CheckpointError(f"{source}: weights do not fit the model config ({len(missing)} "
                              f"missing, e.g. {missing[:2]}; {len(unexpected)} unexpected, e.g. "
                              f"{unexpected[:2]})")
    for key, value in checkpoint.weights.items():
        if tuple(value.shape) != tuple(expected[key].shape):
            raise CheckpointError(f"{source}: tensor net.{key} has shape {tuple(value.shape)}, "
                                  f"the model config needs {tuple(expected[key].shape)}")
    net.load_state_dict(checkpoint.weights, strict=True)


def load_refiner(checkpoint: Checkpoint, source: str | Path):
    """The checkpoint's crop refiner (None when it has none), with one-line errors."""
    from perception.affordx.refiner import CropRefiner, RefinerConfig

    if not checkpoint.refiner:
        return None
    raw = checkpoint.meta["refiner"]["config"]
    known = {f.name for f in dataclasses.fields(RefinerConfig)}
    if set(raw) - known:
        raise CheckpointError(f"{source}: refiner.config has fields this code does not know: "
                              f"{sorted(set(raw) - known)}")
    refiner = CropRefiner(RefinerConfig(**raw))
    try:
        refiner.load_state_dict({k: v.float() for k, v in checkpoint.refiner.items()}, strict=True)
    except RuntimeError as error:  # missing, unexpected or misshapen tensors
        detail = " ".join(line.strip() for line in str(error).splitlines()[1:3])
        raise CheckpointError(f"{source}: refiner weights do not fit refiner.config ({detail})") from None
    return refiner
