"""Biovision Hierarchy (BVH) files -> joint positions.

A BVH file is a joint hierarchy (``HIERARCHY``: ``ROOT``/``JOINT`` blocks with
an ``OFFSET``, ``CHANNELS`` and nested joints, ``End Site`` leaves) and a motion
block (``MOTION``, ``Frames:``, ``Frame Time:``, then one line of channel values
per frame).  :func:`read_bvh` reads it and runs forward kinematics over all frames
at once (one numpy step per joint).

Conventions, as found in the files in ``shared/data/mocap``:

* **Rotations**: the rotation channels of a joint, in the order listed, compose
  intrinsically: ``Zrotation Xrotation Yrotation`` gives ``R = Rz @ Rx @ Ry``
  (degrees in the file).  Any order and any subset of the three axes is read.
* **Translations**: a joint's local translation is its ``OFFSET``, except that
  each position channel present *replaces* that component of the offset.  That
  is the usual root (whose offset is zero in most files), and it is what the
  Bandai Namco dialect needs, where every joint has six channels whose position
  channels hold the local translation (adding them to the offset would double the
  body).  Translation applies before rotation, wherever the position channels
  stand in the list.  World pose: ``G_j = G_parent @ [R_j | t_j]``.
* **End Sites** are kept, as points named ``"<parent>_end"`` (e.g. ``Head_end``,
  the top of the head) whose parent is the joint they end.
* **Axes**: BVH is y up; points are mapped to wombat's z-up world with
  :data:`~core.mocap._common.Y_UP_TO_Z_UP`, ``(x, y, z)_wombat = (z, x, y)_bvh``.
* **Units**: BVH does not store them.  ``read_bvh(path, unit=...)`` takes metres
  per file unit; without it the unit is guessed from the size of the skeleton
  (see :func:`guess_unit`).  The CMU conversions (``cmu_bvh_131``) come out in
  CMU/Acclaim units, ``0.0254 / 0.45`` m (e.g. the 131 thigh, ``LeftHip`` to
  ``LeftKnee``, is 7.29 units = 0.41 m; read as inches it would be 0.19 m), the
  Bandai Namco files in centimetres (thigh 0.42 m).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import MocapFileError
from core.mocap._common import (INCH, Y_UP_TO_Z_UP, check_finite_positions, compose_rotations, is_count,
                                read_text, to_float)
from core.mocap.motion import MotionData

#: Channel name -> ("p", component) for a position channel, ("r", axis) for a rotation.
CHANNELS = {
    "Xposition": ("p", 0), "Yposition": ("p", 1), "Zposition": ("p", 2),
    "Xrotation": ("r", "x"), "Yrotation": ("r", "y"), "Zrotation": ("r", "z"),
}

#: Length units :func:`guess_unit` chooses from: name -> metres per unit.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": INCH, "CMU/Acclaim (inch / 0.45)": INCH / 0.45}

#: The size :func:`guess_unit` expects of a person, metres (the diagonal of the box around the body).
TYPICAL_SIZE = 1.7


@dataclass
class _Point:
    """A joint or End Site of the hierarchy, as parsed."""

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...] = ()
    column: int = 0  # index of the first channel in a frame line


class _Tokens:
    """The words of the ``HIERARCHY`` section with their line numbers."""

    def __init__(self, lines: list[str], path: Path):
        self.path = path
        self.items: list[tuple[str, int]] = []
        self.pos = 0
        self.motion_line = None  # 0-based index of the MOTION line
        for i, line in enumerate(lines):
            words = line.split()
            if words and words[0] == "MOTION":
                self.motion_line = i
                break
            self.items.extend((w, i + 1) for w in words)
        if self.motion_line is None:
            raise MocapFileError("no MOTION section (truncated file, or not a BVH file)", path)

    def error(self, message: str) -> MocapFileError:
        line = self.items[min(self.pos, len(self.items) - 1)][1] if self.items else 1
        return MocapFileError(f"line {line}: {message}", self.path)

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def next(self, what: str) -> str:
        if self.pos >= len(self.items):
            raise self.error(f"the hierarchy ends before {what}")
        self.pos += 1
        return self.items[self.pos - 1][0]

    def expect(self, word: str) -> None:
        found = self.next(f"'{word}'")
        if found != word:
            self.pos -= 1
            raise self.error(f"expected '{word}', found '{found}'")

    def number(self, what: str) -> float:
        word = self.next(what)
        return to_float(word, self.path, self.items[self.pos - 1][1], what)


def _parse_hierarchy(tokens: _Tokens) -> list[_Point]:
    """Parse ``HIERARCHY ROOT ...`` into points (joints and End Sites), parents first.

    Iterative (a stack of open joints), so that no nesting depth can exhaust Python's recursion.
    """
    points: list[_Point] = []
    open_joints: list[int] = []
    n_columns = 0

    def offset(owner: str) -> np.ndarray:
        tokens.expect("OFFSET")
        return np.array([tokens.number(f"OFFSET of {owner}") for _ in range(3)])

    def open_joint(parent: int) -> None:
        nonlocal n_columns
        name = tokens.next("a joint name")
        if name in ("{", "}"):
            tokens.pos -= 1
            raise tokens.error("a joint has no name")
        tokens.expect("{")
        point = _Point(name, parent, offset(name), column=n_columns)
        if tokens.peek() == "CHANNELS":
            tokens.next("CHANNELS")
            count = tokens.next(f"the channel count of {name}")
            if not is_count(count) or int(count) > len(CHANNELS):
                tokens.pos -= 1
                raise tokens.error(f"channel count of {name}: expected 0 to {len(CHANNELS)}, found '{count}'")
            for _ in range(int(count)):
                channel = tokens.next(f"the channels of {name}")
                if channel not in CHANNELS or channel in point.channels:
                    tokens.pos -= 1
                    problem = "listed twice" if channel in point.channels else "unknown"
                    raise tokens.error(f"channel '{channel}' of {name} is {problem}; expected some of "
                                       f"{', '.join(CHANNELS)}, once each")
                point.channels += (channel,)
            n_columns += len(point.channels)
        points.append(point)
        open_joints.append(len(points) - 1)

    tokens.expect("HIERARCHY")
    while open_joints or tokens.peek() is not None:
        if not open_joints:
            tokens.expect("ROOT")
            open_joint(-1)
            continue
        current = points[open_joints[-1]].name
        word = tokens.next(f"the '}}' that closes {current}")
        if word == "}":
            open_joints.pop()
        elif word == "JOINT":
            open_joint(open_joints[-1])
        elif word == "End":
            tokens.expect("Site")
            tokens.expect("{")
            points.append(_Point(f"{current}_end", open_joints[-1], offset(f"the End Site of {current}")))
            tokens.expect("}")
        else:
            tokens.pos -= 1
            raise tokens.error(f"expected JOINT, End Site or '}}' in {current}, found '{word}'")
    if not points:
        raise tokens.error("the hierarchy has no ROOT")
    duplicates = sorted(n for n, c in Counter(p.name for p in points).items() if c > 1)
    if duplicates:
        raise MocapFileError(f"joint names used twice: {', '.join(duplicates)}", tokens.path)
    if n_columns == 0:
        raise MocapFileError("the hierarchy has no CHANNELS", tokens.path)
    return points


def _header_value(lines: list[str], index: int, label: str, path: Path) -> tuple[str, int]:
    """The word after ``label`` (``"Frames:"`` or ``"Frame Time:"``) on the next non-blank line from ``index``.

    Returns the word and the (1-based) number of its line, which is the index of the line after it.
    """
    while index < len(lines) and not lines[index].strip():
        index += 1
    text = lines[index].strip() if index < len(lines) else ""
    if not text.startswith(label):
        raise MocapFileError(f"line {index + 1}: expected '{label}' in the MOTION header", path)
    words = text[len(label):].split()
    if len(words) != 1:
        raise MocapFileError(f"line {index + 1}: expected one number after '{label}'", path)
    return words[0], index + 1


def _frame_rate(word: str, line: int, path: Path) -> float:
    """Frames per second from the ``Frame Time:`` value.

    Files print the frame time rounded, e.g. ``0.0083333`` for 1/120 s.  When the
    value is ``1/n`` for an integer ``n``, rounded to the decimals printed, the rate
    is ``n`` exactly; otherwise it is ``1 / frame_time``.
    """
    frame_time = to_float(word, path, line, "Frame Time")
    if frame_time <= 0:
        raise MocapFileError(f"line {line}: Frame Time must be positive, found {word}", path)
    fps = 1.0 / frame_time
    if not math.isfinite(fps):
        raise MocapFileError(f"line {line}: Frame Time {word} is too small", path)
    n = round(fps)
    if n >= 1 and "." in word and "e" not in word.lower():
        decimals = len(word.split(".")[1])
        if abs(1.0 / n - frame_time) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9):
            return float(n)
    return fps


def _parse_frames(lines: list[str], first: int, n_frames: int, n_columns: int, path: Path) -> np.ndarray:
    """The channel values, ``(n_frames, n_columns)``, from the lines after the MOTION header."""
    rows = [(i + 1, line.split()) for i, line in enumerate(lines[first:], start=first) if line.strip()]
    if len(rows) < n_frames:
        raise MocapFileError(f"truncated: 'Frames: {n_frames}' but only {len(rows)} frame lines", path)
    if len(rows) > n_frames:
        raise MocapFileError(f"line {rows[n_frames][0]}: more frame lines than 'Frames: {n_frames}'", path)
    for k, (line, words) in enumerate(rows):
        if len(words) != n_columns:
            raise MocapFileError(f"line {line}: frame {k} has {len(words)} values, the hierarchy has "
                                 f"{n_columns} channels", path)
    try:
        values = np.array([words for _, words in rows], dtype=np.float64)
        if np.isfinite(values).all():
            return values
    except ValueError:
        pass
    # slow path, only for a bad file: find the offending value and its line
    return np.array([[to_float(w, path, line, f"frame {k}") for w in words] for k, (line, words) in enumerate(rows)])


def _local_transforms(point: _Point, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations ``(T, 3, 3)`` and translations ``(T, 3)`` of one point over all frames."""
    translation = np.broadcast_to(point.offset, (values.shape[0], 3)).copy()
    axes, columns = "", []
    for k, channel in enumerate(point.channels):
        kind, which = CHANNELS[channel]
        if kind == "p":
            translation[:, which] = values[:, point.column + k]
        else:
            axes += which
            columns.append(point.column + k)
    return compose_rotations(axes, np.radians(values[:, columns])), translation


def _forward_kinematics(points: list[_Point], values: np.ndarray) -> np.ndarray:
    """World positions ``(T, K, 3)``, in file units and axes."""
    n_frames = values.shape[0]
    rotations = np.empty((n_frames, len(points), 3, 3))
    positions = np.empty((n_frames, len(points), 3))
    for j, point in enumerate(points):
        local_r, local_t = _local_transforms(point, values)
        if point.parent < 0:
            rotations[:, j], positions[:, j] = local_r, local_t
        else:
            parent_r = rotations[:, point.parent]
            rotations[:, j] = parent_r @ local_r
            positions[:, j] = positions[:, point.parent] + np.einsum("tab,tb->ta", parent_r, local_t)
    return positions


def guess_unit(positions: np.ndarray, parents: np.ndarray) -> tuple[str, float]:
    """Guess the length unit of a skeleton from its size.

    The size is the median over frames of the diagonal of the box around all
    points but the roots (a root may stay at the origin while the body walks
    away, as in the Bandai Namco files); for a person 1.2 to 2.2 m in any pose.
    The unit chosen is the one of :data:`UNITS` that makes that size closest to
    :data:`TYPICAL_SIZE` on a log scale; neighbouring candidates differ by at least
    a factor 2.2, so any adult body is placed right.  Pass the unit explicitly for
    anything else (a child, an upper body, an animal).

    Parameters
    ----------
    positions : ndarray, shape (T, K, 3)
        Joint positions in file units.
    parents : ndarray of int, shape (K,)
        Parent indices, -1 for roots.

    Returns
    -------
    name : str
        A key of :data:`UNITS`.
    metres_per_unit : float
    """
    body = positions[:, parents >= 0] if np.any(parents >= 0) else positions
    size = float(np.median(np.linalg.norm(body.max(axis=1) - body.min(axis=1), axis=1)))
    if not (math.isfinite(size) and size > 0):
        return "m", 1.0
    return min(UNITS.items(), key=lambda item: abs(math.log(size) + math.log(item[1] / TYPICAL_SIZE)))


def read_bvh(path: str | Path, unit: float | None = None) -> MotionData:
    """Read a BVH file into joint positions (module docstring: conventions).

    Parameters
    ----------
    path : str or Path
        The ``.bvh`` file (UTF-8 or ASCII).
    unit : float, optional
        Metres per file unit (0.01 for centimetres); default: :func:`guess_unit`.

    Returns
    -------
    MotionData
        ``kind="skeleton"``: every joint and End Site (``"<parent>_end"``) in file
        order, metres, z up; fps from ``Frame Time``.

    Raises
    ------
    MocapFileError
        For any file that cannot be read as BVH; the message names the file, the
        line and the problem.
    ValueError
        When ``unit`` is not a positive number.
    """
    if unit is not None and not (math.isfinite(unit) and unit > 0):
        raise ValueError(f"unit must be a positive number of metres, got {unit}")
    path = Path(path)
    lines = read_text(path, "utf-8")
    tokens = _Tokens(lines, path)
    points = _parse_hierarchy(tokens)
    word, line = _header_value(lines, tokens.motion_line + 1, "Frames:", path)
    if not is_count(word) or int(word) < 1:
        raise MocapFileError(f"line {line}: 'Frames:' must be a positive whole number, found '{word}'", path)
    n_frames = int(word)
    word, time_line = _header_value(lines, line, "Frame Time:", path)
    fps = _frame_rate(word, time_line, path)
    n_columns = sum(len(p.channels) for p in points)
    values = _parse_frames(lines, time_line, n_frames, n_columns, path)
    parents = np.array([p.parent for p in points])
    with np.errstate(all="ignore"):
        positions = _forward_kinematics(points, values)
        if unit is None:
            unit = guess_unit(positions, parents)[1]
        positions = unit * positions @ Y_UP_TO_Z_UP.T
    check_finite_positions(positions, path)
    return MotionData(positions, tuple(p.name for p in points), fps, parents, str(path), "skeleton")
