"""``afx report DIR``: rebuild report.html (and its JSON / CSV) from a run or sweep directory."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from afx.console import fail
from evaluation.report import write_report


def report(
    directory: Path = typer.Argument(..., help="A run directory (afx run) or a sweep directory (afx sweep)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Write DIR/report.html, summary.json, trials.csv and subtasks.csv from DIR's files alone."""
    if not directory.is_dir():
        fail(f"{directory}: no such directory")
    try:
        path = write_report(directory)
    except FileNotFoundError as error:
        fail(str(error))
    Console(stderr=True, quiet=quiet).print(f"report: {path}")
