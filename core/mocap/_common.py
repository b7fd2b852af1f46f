"""Helpers shared by the motion-capture readers: text input, numbers, rotations, axes.

Private to :mod:`core.mocap`.  Everything that can fail on a user's file raises
:class:`~core.errors.MocapFileError` naming the file (and the line, where there is one).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from core.errors import MocapFileError
from core.fileio import env_limit, read_regular_bytes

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


#: Largest joint offset or bone length, metres: no bone of a person is 10 m long.
MAX_OFFSET = 10.0
#: Largest distance of a root, marker or joint from the origin along any axis, metres.
MAX_POSITION = 1000.0
#: Frame times accepted, seconds: 10 microseconds to 10 s (100 000 down to 0.1 frames per second).
MIN_FRAME_TIME = 1e-5
MAX_FRAME_TIME = 10.0
#: Most joints (BVH joints and End Sites, ASF bones) a skeleton may have.
MAX_JOINTS = 10_000
#: Lines of a text motion file read as a list of lines (ASF/AMC): a 256 MiB file of very short lines
#: would otherwise take several GiB as Python strings; 10 million lines (~500 MiB of lists at most).
MAX_LINES = 10_000_000
#: Default cap on the memory a motion may take once read, MiB (``WOMBAT_MAX_MOTION_MB`` sets it).
DEFAULT_MAX_MOTION_MB = 1024


def max_motion_bytes() -> int:
    """The cap on the memory of one motion's arrays in bytes (``WOMBAT_MAX_MOTION_MB``, default 1024 MiB)."""
    return int(env_limit("WOMBAT_MAX_MOTION_MB", DEFAULT_MAX_MOTION_MB, "MiB") * 2**20)


def check_motion_size(n_frames: int, n_points: int, path, values_per_frame: int = 0) -> None:
    """Refuse a motion whose arrays would exceed :func:`max_motion_bytes`, before they are made.

    The size counted is ``n_frames * (3 * n_points + values_per_frame)`` float64 values: the
    positions, and whatever else the reader holds per frame (channel values, raw marker data).
    """
    need = int(n_frames) * (3 * int(n_points) + int(values_per_frame)) * 8
    limit = max_motion_bytes()
    if need > limit:
        raise MocapFileError(
            f"{n_frames} frames of {n_points} points would take {need / 2**20:.0f} MiB, over "
            f"the limit of {limit / 2**20:.0f} MiB (set WOMBAT_MAX_MOTION_MB to raise it)",
            path,
        )


def check_frame_time(frame_time: float, path, line: int | None = None, what: str = "frame time") -> None:
    """Refuse a frame time outside :data:`MIN_FRAME_TIME` .. :data:`MAX_FRAME_TIME` seconds."""
    if not MIN_FRAME_TIME <= frame_time <= MAX_FRAME_TIME:
        where = f"line {line}: " if line is not None else ""
        raise MocapFileError(
            f"{where}{what} {frame_time:g} s is outside {MIN_FRAME_TIME:g} to {MAX_FRAME_TIME:g} s "
            f"({1 / MAX_FRAME_TIME:g} to {1 / MIN_FRAME_TIME:g} frames per second)",
            path,
        )


def read_text_string(path: Path, encoding: str, what: str = "file") -> str:
    """Read a text file whole, every line end made ``\n`` (see :func:`read_text`)."""
    data = read_regular_bytes(path, MocapFileError, what)
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise MocapFileError(f"line {line}: binary data (NUL byte), expected a text file", path)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MocapFileError(f"line {line}: byte 0x{data[exc.start]:02x} is not {encoding} text", path) from exc
    del data
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text


def read_text(path: Path, encoding: str, what: str = "file") -> list[str]:
    """Read a text file and return its lines (without line ends).

    Parameters
    ----------
    path : Path
        The file.
    encoding : str
        ``"utf-8"`` (strict; ASCII is a subset) or ``"latin-1"``.
    what : str
        What the file is, for messages (``"BVH file"``).

    Returns
    -------
    list of str
        The lines; ``\r\n``, ``\r`` and ``\n`` all end a line, so line ``i`` of
        the list is line ``i + 1`` of the file as an editor shows it.

    Raises
    ------
    MocapFileError
        When the file is missing, is not a regular file (a FIFO, a device, a
        folder), is larger than :func:`core.fileio.max_file_bytes`, is not text in
        ``encoding``, or holds NUL bytes (a binary or UTF-16 file).
    """
    text = read_text_string(path, encoding, what)
    lines = text.count("\n") + 1
    if lines > MAX_LINES:  # a list of lines costs ~50 bytes a line beyond the text: bounded here
        raise MocapFileError(
            f"the {what} has {lines:,} lines, more than the {MAX_LINES:,} a motion file is read with", path
        )
    return text.split("\n")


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


def frame_chunks(n_frames: int, n_points: int, budget: int = 1 << 21):
    """``slice`` objects over the frames, each small enough that ``(frames, points, 3, 3)`` rotations stay
    within ``budget`` values: forward kinematics runs chunk by chunk, so its temporaries do not grow with
    the length of the take."""
    step = max(1, budget // max(9 * n_points, 1))
    for start in range(0, n_frames, step):
        yield slice(start, min(start + step, n_frames))
