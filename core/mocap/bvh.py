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
* **Limits** (:mod:`core.mocap._common`), checked in metres after the unit, each
  refused with its line: a root's OFFSET and position channels within
  ``MAX_POSITION`` (1 km) of the origin, any other OFFSET (or position channels
  standing for it) at most ``MAX_OFFSET`` (10 m) long, ``Frame Time`` from
  ``MIN_FRAME_TIME`` to ``MAX_FRAME_TIME`` (1e-5 to 10 s), ``Frames:`` exactly the
  frame lines there are, at most ``MAX_JOINTS`` joints and End Sites, and the
  motion within the memory cap (``WOMBAT_MAX_MOTION_MB``), checked before its
  arrays are made.  The frame lines are parsed by numpy from the text, never
  split into a list, and forward kinematics runs in chunks of frames.
"""

from __future__ import annotations

import math
import re
import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from core.errors import MocapFileError
from core.mocap._common import (
    INCH,
    MAX_JOINTS,
    MAX_OFFSET,
    MAX_POSITION,
    Y_UP_TO_Z_UP,
    check_finite_positions,
    check_frame_time,
    check_motion_size,
    compose_rotations,
    frame_chunks,
    is_count,
    read_text_string,
    to_float,
)
from core.mocap.motion import MotionData

#: Channel name -> ("p", component) for a position channel, ("r", axis) for a rotation.
CHANNELS = {
    "Xposition": ("p", 0),
    "Yposition": ("p", 1),
    "Zposition": ("p", 2),
    "Xrotation": ("r", "x"),
    "Yrotation": ("r", "y"),
    "Zrotation": ("r", "z"),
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
    line: int = 0  # line of the OFFSET


#: the MOTION line: a line whose first word is MOTION
_MOTION = re.compile(r"^[^\S\n]*MOTION(?=[^\S\n]|$)", re.MULTILINE)
#: one non-blank line (from its first non-blank character to its end)
_NONBLANK = re.compile(r"\S[^\n]*")


class _Tokens:
    """The words of the ``HIERARCHY`` section with their line numbers, read lazily from its text.

    Only the words read so far are kept, so a huge or malformed hierarchy costs no more memory than
    the part of it that parses.
    """

    def __init__(self, text: str, path: Path):
        self.path = path
        self.items: list[tuple[str, int]] = []
        self.pos = 0
        self._words = self._generate(text)

    @staticmethod
    def _generate(text: str) -> Iterator[tuple[str, int]]:
        number, start = 1, 0
        while start <= len(text):
            end = text.find("\n", start)
            end = len(text) if end < 0 else end
            for word in text[start:end].split():
                yield word, number
            number, start = number + 1, end + 1

    def _fill(self) -> bool:
        """Read one more word into :attr:`items`; False at the end of the hierarchy."""
        item = next(self._words, None)
        if item is None:
            return False
        self.items.append(item)
        return True

    def error(self, message: str) -> MocapFileError:
        if self.pos >= len(self.items):
            self._fill()
        line = self.items[min(self.pos, len(self.items) - 1)][1] if self.items else 1
        return MocapFileError(f"line {line}: {message}", self.path)

    def peek(self) -> str | None:
        if self.pos >= len(self.items) and not self._fill():
            return None
        return self.items[self.pos][0]

    def next(self, what: str) -> str:
        if self.peek() is None:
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

    @property
    def line(self) -> int:
        """The line of the word read last."""
        return self.items[self.pos - 1][1] if self.pos else 1


def _parse_hierarchy(tokens: _Tokens) -> list[_Point]:
    """Parse ``HIERARCHY ROOT ...`` into points (joints and End Sites), parents first.

    Iterative (a stack of open joints), so that no nesting depth can exhaust Python's recursion.
    """
    points: list[_Point] = []
    open_joints: list[int] = []
    n_columns = 0

    def offset(owner: str) -> tuple[np.ndarray, int]:
        tokens.expect("OFFSET")
        return np.array([tokens.number(f"OFFSET of {owner}") for _ in range(3)]), tokens.line

    def add(point: _Point) -> None:
        if len(points) >= MAX_JOINTS:
            raise tokens.error(f"the hierarchy has more than {MAX_JOINTS} joints and End Sites")
        points.append(point)

    def open_joint(parent: int) -> None:
        nonlocal n_columns
        name = tokens.next("a joint name")
        if name in ("{", "}"):
            tokens.pos -= 1
            raise tokens.error("a joint has no name")
        tokens.expect("{")
        vector, line = offset(name)
        point = _Point(name, parent, vector, column=n_columns, line=line)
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
                    raise tokens.error(
                        f"channel '{channel}' of {name} is {problem}; expected some of {', '.join(CHANNELS)}, once each"
                    )
                point.channels += (channel,)
            n_columns += len(point.channels)
        add(point)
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
            vector, line = offset(f"the End Site of {current}")
            add(_Point(f"{current}_end", open_joints[-1], vector, line=line))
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


def _header_value(text: str, start: int, line: int, label: str, path: Path) -> tuple[str, int, int]:
    """The word after ``label`` (``"Frames:"`` or ``"Frame Time:"``) on the next non-blank line.

    ``start`` is the position in ``text`` where line number ``line`` begins. Returns the word, the
    number of its line and the position where the line after it begins.
    """
    while True:
        end = text.find("\n", start)
        end = len(text) if end < 0 else end
        content = text[start:end].strip()
        if content or end >= len(text):
            break
        start, line = end + 1, line + 1
    if not content.startswith(label):
        raise MocapFileError(f"line {line}: expected '{label}' in the MOTION header", path)
    words = content[len(label) :].split()
    if len(words) != 1:
        raise MocapFileError(f"line {line}: expected one number after '{label}'", path)
    return words[0], line, end + 1


def _frame_rate(word: str, line: int, path: Path) -> float:
    """Frames per second from the ``Frame Time:`` value.

    Files print the frame time rounded, e.g. ``0.0083333`` for 1/120 s.  When the
    value is ``1/n`` for an integer ``n``, rounded to the decimals printed, the rate
    is ``n`` exactly; otherwise it is ``1 / frame_time``.
    """
    frame_time = to_float(word, path, line, "Frame Time")
    if frame_time <= 0:
        raise MocapFileError(f"line {line}: Frame Time must be positive, found {word}", path)
    check_frame_time(frame_time, path, line, "Frame Time")
    fps = 1.0 / frame_time
    n = round(fps)
    if n >= 1 and "." in word and "e" not in word.lower():
        decimals = len(word.split(".")[1])
        if abs(1.0 / n - frame_time) <= 0.5 * 10.0**-decimals * (1 + 1e-9):
            return float(n)
    return fps


class _FrameBlock:
    """The frame lines of a BVH file: the text after the ``Frame Time`` line, never split into a list."""

    def __init__(self, text: str, start: int, first_line: int, path: Path):
        self.text, self.start, self.first_line, self.path = text, start, first_line, path

    def rows(self) -> Iterator[tuple[int, str]]:
        """``(line number, line)`` of every non-blank line, lazily."""
        line, at = self.first_line, self.start
        for match in _NONBLANK.finditer(self.text, self.start):
            line += self.text.count("\n", at, match.start())
            at = match.start()
            yield line, match.group()

    def count(self) -> int:
        return sum(1 for _ in _NONBLANK.finditer(self.text, self.start))

    def line_of(self, frame: int) -> int:
        """The line of frame ``frame`` (0-based)."""
        for k, (line, _) in enumerate(self.rows()):
            if k == frame:
                return line
        raise IndexError(frame)

    def check_count(self, n_frames: int) -> None:
        """Refuse a block that does not hold exactly ``n_frames`` non-blank lines (before anything is made)."""
        rows = self.count()
        if rows < n_frames:
            raise MocapFileError(f"truncated: 'Frames: {n_frames}' but only {rows} frame lines", self.path)
        if rows > n_frames:
            raise MocapFileError(
                f"line {self.line_of(n_frames)}: more frame lines than 'Frames: {n_frames}'", self.path
            )

    def values(self, n_frames: int, n_columns: int) -> np.ndarray:
        """The channel values, ``(n_frames, n_columns)``, finite; MocapFileError with the line otherwise.

        The block must hold ``n_frames`` lines (:meth:`check_count`).
        """
        try:  # numpy's own parser, reading the lines one by one
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                values = np.loadtxt((line for _, line in self.rows()), dtype=np.float64, comments=None, ndmin=2)
            if values.shape == (n_frames, n_columns) and np.isfinite(values).all():
                return values
        except ValueError:
            pass
        # slow path, only for a bad file: find the offending line and value
        values = np.empty((n_frames, n_columns))
        for k, (line, text) in enumerate(self.rows()):
            words = text.split()
            if len(words) != n_columns:
                raise MocapFileError(
                    f"line {line}: frame {k} has {len(words)} values, the hierarchy has {n_columns} channels", self.path
                )
            values[k] = [to_float(w, self.path, line, f"frame {k}") for w in words]
        return values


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
    """World positions ``(T, K, 3)``, in file units and axes (computed in chunks of frames)."""
    n_frames = values.shape[0]
    positions = np.empty((n_frames, len(points), 3))
    for chunk in frame_chunks(n_frames, len(points)):
        part = values[chunk]
        rotations = np.empty((part.shape[0], len(points), 3, 3))
        for j, point in enumerate(points):
            local_r, local_t = _local_transforms(point, part)
            if point.parent < 0:
                rotations[:, j], positions[chunk, j] = local_r, local_t
            else:
                parent_r = rotations[:, point.parent]
                rotations[:, j] = parent_r @ local_r
                positions[chunk, j] = positions[chunk, point.parent] + np.einsum("tab,tb->ta", parent_r, local_t)
    return positions


def _check_ranges(points: list[_Point], values: np.ndarray, unit: float, block: _FrameBlock, path: Path) -> None:
    """Refuse offsets and position channels no person can have, at their line.

    A root's OFFSET and position channels place it in the world: at most :data:`MAX_POSITION`
    along each axis; any other joint's OFFSET (or the position channels that replace it) is a
    bone: at most :data:`MAX_OFFSET` long.  Checked in metres, after the unit.
    """
    for point in points:
        limit, what = (MAX_POSITION, "from the origin") if point.parent < 0 else (MAX_OFFSET, "long")
        size = float(np.abs(point.offset).max()) if point.parent < 0 else math.hypot(*point.offset)
        if not size * unit <= limit:
            raise MocapFileError(
                f"line {point.line}: OFFSET of {point.name} is {size * unit:.3g} m {what} "
                f"(at {unit:g} m per file unit); at most {limit:g} m is allowed",
                path,
            )
    for point in points:
        limit = MAX_POSITION if point.parent < 0 else MAX_OFFSET
        for k, channel in enumerate(point.channels):
            if CHANNELS[channel][0] != "p":
                continue
            column = values[:, point.column + k]
            bad = np.flatnonzero(~(np.abs(column) * unit <= limit))
            if len(bad):
                frame = int(bad[0])
                raise MocapFileError(
                    f"line {block.line_of(frame)}: frame {frame}: {channel} of {point.name} is "
                    f"{column[frame] * unit:.3g} m (at {unit:g} m per file unit); at most "
                    f"{limit:g} m is allowed",
                    path,
                )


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

    :func:`read_bvh_with_unit` also says which unit was used.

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
    return read_bvh_with_unit(path, unit)[0]


def read_bvh_with_unit(path: str | Path, unit: float | None = None) -> tuple[MotionData, float, bool]:
    """:func:`read_bvh`, and the unit: ``(motion, metres per file unit, whether it was guessed)``."""
    if unit is not None and not (math.isfinite(unit) and unit > 0):
        raise ValueError(f"unit must be a positive number of metres, got {unit}")
    path = Path(path)
    guessed = unit is None
    text = read_text_string(path, "utf-8", "BVH file")
    motion = _MOTION.search(text)
    if motion is None:
        raise MocapFileError("no MOTION section (truncated file, or not a BVH file)", path)
    tokens = _Tokens(text[: motion.start()], path)
    points = _parse_hierarchy(tokens)
    motion_line = text.count("\n", 0, motion.start()) + 1
    after = text.find("\n", motion.end())
    after = len(text) if after < 0 else after + 1
    word, line, after = _header_value(text, after, motion_line + 1, "Frames:", path)
    if not is_count(word) or int(word) < 1:
        raise MocapFileError(f"line {line}: 'Frames:' must be a positive whole number, found '{word}'", path)
    n_frames = int(word)
    word, time_line, after = _header_value(text, after, line + 1, "Frame Time:", path)
    fps = _frame_rate(word, time_line, path)
    n_columns = sum(len(p.channels) for p in points)
    block = _FrameBlock(text, after, time_line + 1, path)
    block.check_count(n_frames)
    check_motion_size(n_frames, len(points), path, values_per_frame=n_columns)
    values = block.values(n_frames, n_columns)
    parents = np.array([p.parent for p in points])
    with np.errstate(all="ignore"):
        positions = _forward_kinematics(points, values)
        if unit is None:
            unit = guess_unit(positions, parents)[1]
    _check_ranges(points, values, unit, block, path)
    with np.errstate(all="ignore"):
        positions = unit * positions @ Y_UP_TO_Z_UP.T
    check_finite_positions(positions, path)
    return MotionData(positions, tuple(p.name for p in points), fps, parents, str(path), "skeleton"), unit, guessed
