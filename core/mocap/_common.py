"""Helpers shared by the motion-capture readers: text input, numbers, rotations, axes.

Private to :mod:`core.mocap`.  Everything that can fail on a user's file raises
:class:`~core.errors.MocapFileError` naming the file (and the line, where there is one).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from core.errors import MocapFileError

#: Metres per inch.  Acclaim (ASF/AMC) and the CMU BVH conversions count lengths in
#: inches divided by the ASF ``:units length`` multiplier (0.45 for CMU and HDM05).
INCH = 0.0254

#: ``p_wombat = Y_UP_TO_Z_UP @ p_yup`` for the y-up formats (BVH, ASF/AMC):
#: ``(x, y, z)_wombat = (z, x, y)_yup``, a cyclic permutation, hence a proper
#: rotation (right-handed to right-handed).  With it, the AMC of the HDM05 pair
#: (exported by Vicon from a z-up lab) lands in the lab frame of its own C3D: it
#: undoes Vicon's z-up to y-up export.  A BVH or ASF character facing +z with its
#: left at +x (the usual rest pose) faces +x in wombat with its left at +y.
Y_UP_TO_Z_UP = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def read_text(path: Path, encoding: str) -> list[str]:
    """Read a text file and return its lines (without line ends).

    Parameters
    ----------
    path : Path
        The file.
    encoding : str
        ``"utf-8"`` (strict; ASCII is a subset) or ``"latin-1"``.

    Returns
    -------
    list of str
        The lines; ``\\r\\n``, ``\\r`` and ``\\n`` all end a line, so line ``i`` of
        the list is line ``i + 1`` of the file as an editor shows it.

    Raises
    ------
    MocapFileError
        When the file cannot be read, is not text in ``encoding``, or holds NUL
        bytes (a binary or UTF-16 file).
    """
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MocapFileError(f"cannot read the file ({exc.strerror or exc})", path) from exc
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise MocapFileError(f"line {line}: binary data (NUL byte), expected a text file", path)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MocapFileError(f"line {line}: byte 0x{data[exc.start]:02x} is not {encoding} text", path) from exc
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def is_count(word: str) -> bool:
    """Whether ``word`` is a whole number written with ASCII digits (``str.isdigit`` also takes ``"²"``)."""
    return word.isascii() and word.isdigit()


def to_float(token: str, path: Path, line: int, what: str) -> float:
    """Parse one finite number, or raise :class:`MocapFileError` naming ``what`` and the line."""
    try:
        value = float(token)
    except ValueError:
        raise MocapFileError(f"line {line}: {what}: {token!r} is not a number", path) from None
    if not math.isfinite(value):
        raise MocapFileError(f"line {line}: {what}: {token!r} is not a finite number", path)
    return value


def to_floats(tokens: list[str], count: int, path: Path, line: int, what: str) -> np.ndarray:
    """Parse exactly ``count`` finite numbers (see :func:`to_float`) into a float64 array."""
    if len(tokens) != count:
        raise MocapFileError(f"line {line}: {what}: expected {count} numbers, found {len(tokens)}", path)
    return np.array([to_float(t, path, line, what) for t in tokens])


def axis_rotations(axis: str, angles: np.ndarray) -> np.ndarray:
    """Rotations about one coordinate axis.

    Parameters
    ----------
    axis : {"x", "y", "z"}
        The axis.
    angles : ndarray, shape (T,)
        Angles in radians (right-hand rule).

    Returns
    -------
    ndarray, shape (T, 3, 3)
    """
    c, s = np.cos(angles), np.sin(angles)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    out = np.zeros(np.shape(angles) + (3, 3))
    out[..., 3 - i - j, 3 - i - j] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def compose_rotations(axes: str, angles: np.ndarray) -> np.ndarray:
    """``R = R_a0(angles[:, 0]) @ R_a1(angles[:, 1]) @ ...`` for the axis letters in ``axes``.

    This is the *intrinsic* reading of an Euler sequence (each rotation about the
    already rotated axes), as BVH channel lists are read; an extrinsic sequence
    (first listed applied first about fixed axes) is the same call with both the
    letters and the angles reversed.

    Parameters
    ----------
    axes : str
        Axis letters, e.g. ``"zxy"``; empty gives identities.
    angles : ndarray, shape (T, len(axes))
        Radians.

    Returns
    -------
    ndarray, shape (T, 3, 3)
    """
    out = np.broadcast_to(np.eye(3), (angles.shape[0], 3, 3)).copy()
    for k, axis in enumerate(axes):
        out = out @ axis_rotations(axis, angles[:, k])
    return out


def check_finite_positions(positions: np.ndarray, path: Path) -> None:
    """Raise :class:`MocapFileError` when forward kinematics overflowed (huge numbers in the file)."""
    if not np.isfinite(positions).all():
        raise MocapFileError("numbers too large: the joint positions are not finite", path)
