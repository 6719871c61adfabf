"""Errors a user can fix by editing a file: they carry the file and the field path."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario that cannot be run, located as ``file: field.path: reason``.

    The CLI prints ``str(error)`` as one line and exits with code 2, so the message must
    name what to edit, never dump a traceback or a secret.
    """

    def __init__(self, source: str, field_path: str, reason: str):
        self.source = source
        self.field_path = field_path
        self.reason = " ".join(str(reason).split())
        where = f"{source}: {field_path}" if field_path else source
        super().__init__(f"{where}: {self.reason}")
