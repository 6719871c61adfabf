"""``afx train``: train Afford-X in stages (teacher, student, distill), resumable."""

from __future__ import annotations

from pathlib import Path

import typer

from afx.console import EXIT_RUN_FAILED, fail


def train(
    config: Path = typer.Option(..., "--config", "-c", help="Training config YAML (see assets/affordx/configs/)."),
    data: Path = typer.Option(..., "--data", "-d", help="SimAff dataset directory (afx dataset generate)."),
    out: Path = typer.Option(..., "--out", "-o", help="Output directory; an existing one resumes."),
    stage: list[str] = typer.Option(None, "--stage", "-s", help="Run only these stages (repeatable)."),
    device: str = typer.Option("auto", "--device", help="auto (GPU when present), cpu or cuda."),
    cache: Path = typer.Option(None, "--cache", help="Feature cache directory (default DATA/cache/affordx)."),
    overrides: str = typer.Option("", "--set", help="YAML merged over the config, e.g. '{seed: 3}'."),
    threads: int = typer.Option(0, "--threads", help="PyTorch CPU threads (0: its default). On a "
                                "loaded 2-core machine 1 thread was 10x faster than 2."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bars."),
) -> None:
    """Cache the frozen encoders' features, then train each stage; writes OUT/final.safetensors."""
    from perception.affordx.config import STAGES, ConfigError, load_train_config
    from perception.affordx.train import Trainer

    try:
        loaded = load_train_config(config, overrides)
    except ConfigError as error:
        fail(str(error))
    for name in stage or []:
        if name not in [s.name for s in loaded.stages]:
            fail(f"--stage: {name!r} is not a stage of {config} (stages: "
                 f"{', '.join(s.name for s in loaded.stages)}; known: {', '.join(STAGES)})")
    if not (data / "dataset.json").is_file():
        fail(f"{data}: not a SimAff dataset (no dataset.json)")
    if threads < 0:
        fail("--threads: must be >= 0")
    if threads:
        import torch

        torch.set_num_threads(threads)
    if device not in ("auto", "cpu", "cuda"):
        fail(f"--device: expected auto, cpu or cuda, got {device!r}")
    try:
        result = Trainer(loaded, data, out, device, cache, not quiet,
                         log=lambda m: typer.echo(m, err=True)).run(stage or None)
    except ValueError as error:
        fail(str(error), EXIT_RUN_FAILED)
    times = ", ".join(f"{k} {v / 60:.1f} min" for k, v in result.stage_seconds.items())
    typer.echo(f"trained ({times or 'nothing to do'}); {result.parameters} trainable parameters; "
               f"model: {result.final}")
