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


class _FileError(WombatError, ValueError):
    """A file that cannot be read: the message names the file and the problem."""

    def __init__(self, message: str, path=None):
        self.path = None if path is None else str(path)
        self.reason = message
        super().__init__(f"{path}: {message}" if path is not None else message)


class VolumeFileError(_FileError):
    """A volume grid or sequence file (HDF5 sequence, plain .npz) that cannot be read or written."""


class MocapFileError(_FileError):
    """A motion-capture file (BVH, ASF/AMC, C3D, joint .npz) that cannot be read."""


class RigFileError(_FileError):
    """A camera rig file (OpenCV YAML, .npz) that cannot be read."""


class ProjectFileError(_FileError):
    """A project file that cannot be read or whose references are broken."""


class ResultFileError(_FileError):
    """A tracking result file that cannot be read."""


class StateError(WombatError, ValueError):
    """A state vector of the wrong size or with values the body cannot take."""
