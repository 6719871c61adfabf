"""How every ``afx`` command reports errors: one line on stderr and a documented exit code."""

from __future__ import annotations

from typing import NoReturn

import typer
from rich.console import Console
from rich.markup import escape

EXIT_RUN_FAILED = 1  # the work started and failed; partial results are kept
EXIT_BAD_INPUT = 2  # a file, field or option the user can fix

_stderr = Console(stderr=True)


def print_error(message: str) -> None:
    """``error: message`` on stderr; field paths such as ``objects[1]`` are not markup."""
    _stderr.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    print_error(message)
    raise typer.Exit(code)
