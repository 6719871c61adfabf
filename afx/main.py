"""Entry point of the ``afx`` console script."""

from __future__ import annotations

import typer

from afx import dataset_command, kb_command, run_command
from afx import decompose_command
from afx import map_command
from afx import report_command, sweep_command
from afx import evaluate as evaluate_command
from afx import predict as predict_command
from afx import train as train_command

app = typer.Typer(
    help="Task-oriented mobile manipulation in a headless Drake simulation (Afford-X).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command("run")(run_command.run)
app.command("decompose")(decompose_command.decompose)
app.command("map")(map_command.map_scenario)
app.command("sweep")(sweep_command.sweep)
app.command("report")(report_command.report)
app.command("evaluate")(evaluate_command.evaluate)
app.command("predict")(predict_command.predict)
app.command("train")(train_command.train)
app.add_typer(dataset_command.app, name="dataset")
app.add_typer(kb_command.app, name="kb")


@app.callback()
def _root() -> None:
    """Run `afx COMMAND --help` for the options of each command."""


def main() -> None:
    app()
