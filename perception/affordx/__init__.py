"""Afford-X: the affordance model, its losses, noun-pronoun distillation, training, inference.

Public surface: ``AffordX`` (``from_checkpoint(path).predict(rgb, task)``), ``CheckpointError``,
``DEFAULT_CHECKPOINT`` (the shipped slim model), the configs and ``train`` (used by
``afx train``). Metrics and evaluation live in ``metrics`` / ``evaluate``.
"""

from perception.affordx.checkpoint import CheckpointError
from perception.affordx.config import ConfigError, ModelConfig, TrainConfig, load_train_config
from perception.affordx.inference import DEFAULT_CHECKPOINT, AffordX

__all__ = [
    "DEFAULT_CHECKPOINT",
    "AffordX",
    "CheckpointError",
    "ConfigError",
    "ModelConfig",
    "TrainConfig",
    "load_train_config",
]
