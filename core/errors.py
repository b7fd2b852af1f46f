"""Error classes, one per area of files a user can hand us.

Each message names the file (when there is one), the line or field, and what was
expected, so that the user can fix the file without reading a traceback.
"""

from __future__ import annotations


class WombatError(Exception):
    """Base class of all errors wombat raises on purpose."""


class ModelError(WombatError, ValueError):
    """An inconsistent body model (built in code or in the editor)."""


class ModelFileError(ModelError):
    """A model file that cannot be read: names the file, the line and the problem."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        self.path = path
        self.line = line
        self.reason = message
        where = ""
        if path is not None:
            where = f"{path}"
            if line is not None:
                where += f", line {line}"
            where += ": "
        super().__init__(where + message)


class StateError(WombatError, ValueError):
    """A state vector of the wrong size or with values the body cannot take."""
