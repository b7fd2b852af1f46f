"""Acclaim skeleton (ASF) and motion (AMC) files -> joint positions.

The ASF gives the bones (``:bonedata``: direction and length in the rest pose,
a local ``axis`` frame, the rotational ``dof``), the root (``:root``) and the tree
(``:hierarchy``); an AMC gives, frame by frame, the root translation and rotation
and each bone's angles in the order of its ``dof`` line.

Conventions (checked on the CMU and HDM05 files in ``shared/data/mocap``):

* **Rotations** are extrinsic in the order listed: ``axis a b c XYZ`` is
  ``C = Rz(c) @ Ry(b) @ Rx(a)`` (angle ``a`` about the first letter);
  ``dof rx ry rz`` with values ``(x, y, z)`` is ``M = Rz(z) @ Ry(y) @ Rx(x)``,
  likewise any other order (``dof rz rx`` gives ``Rx @ Rz``).  A bone's world
  rotation is ``G = G_parent @ C @ M @ C^T``; the root's ``C`` comes from
  ``orientation`` and ``axis`` of ``:root``, its ``M`` from the rotations of ``order``.
* **Positions**: a bone starts at its parent's end and ends at
  ``start + length * G @ direction``; the root is at the AMC translation (which
  replaces the ASF root ``position``, the rest value).
* **Units**: ``:units length L`` means file lengths are inches divided by ``L``:
  metres = value × 0.0254 / L (0.45 in the CMU and HDM05 files: the HDM05
  femur, 6.69 units, is 0.38 m, its tibia 0.44 m).  ``angle deg`` or ``rad``;
  an AMC ``:DEGREES`` / ``:RADIANS`` line overrides it.  ``mass`` is not used.
* **Axes**: the files are y up; see :data:`~core.mocap._common.Y_UP_TO_Z_UP`
  for the mapping to wombat's z up.
* **Encoding**: ASF is read as UTF-8 (ASCII), AMC as latin-1 (the HDM05 AMC
  names its source path in ISO-8859-1).
* **Limits** (:mod:`core.mocap._common`), each refused with its line: bone
  lengths at most ``MAX_OFFSET`` (10 m), AMC root translations within
  ``MAX_POSITION`` (1 km), at most ``MAX_JOINTS`` bones; the AMC's frames are
  counted first and the motion must fit the memory cap (``WOMBAT_MAX_MOTION_MB``)
  before its arrays are made.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import MocapFileError
from core.mocap._common import (
    INCH,
    MAX_FRAME_TIME,
    MAX_JOINTS,
    MAX_OFFSET,
    MAX_POSITION,
    MIN_FRAME_TIME,
    Y_UP_TO_Z_UP,
    check_finite_positions,
    check_motion_size,
    compose_rotations,
    frame_chunks,
    is_count,
    read_text,
    to_float,
    to_floats,
)
from core.mocap.motion import MotionData

#: Rotational degrees of freedom a bone may list; translations and ``l`` are not supported.
BONE_DOFS = ("rx", "ry", "rz")

#: Degrees of freedom the root ``order`` line may list.
ROOT_DOFS = ("tx", "ty", "tz", "rx", "ry", "rz")


@dataclass(frozen=True, eq=False)
class AsfBone:
    """One bone of an ASF skeleton.

    Parameters
    ----------
    name : str
        Bone name.
    parent : str
        Name of the parent bone, or ``"root"``.
    direction : ndarray, shape (3,)
        Unit vector along the bone in the rest pose, ASF (y-up) axes.
    length : float
        Length in metres.
    axis : ndarray, shape (3, 3)
        The rotation ``C`` of the bone's local frame (module docstring).
    dofs : tuple of str
        The bone's rotations, in the order the AMC lists their values.
    """

    name: str
    parent: str
    direction: np.ndarray
    length: float
    axis: np.ndarray
    dofs: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class AsfSkeleton:
    """An ASF skeleton, ready to pose with AMC frames.

    Parameters
    ----------
    bones : tuple of AsfBone
        Parents before children (depth first in ``:hierarchy`` order).
    root_order : tuple of str
        The root's degrees of freedom in AMC order, e.g. ``("tx", "ty", "tz", "rx", "ry", "rz")``.
    root_axis : ndarray, shape (3, 3)
        The root's ``C`` (from ``orientation`` and ``axis``).
    length_unit : float
        Metres per file length unit, ``0.0254 / L``.
    angle_unit : float
        Radians per file angle unit (``pi / 180`` for ``deg``).
    source : str
        The ASF file.
    """

    bones: tuple[AsfBone, ...]
    root_order: tuple[str, ...]
    root_axis: np.ndarray
    length_unit: float
    angle_unit: float
    source: str

    @property
    def names(self) -> tuple[str, ...]:
        """``("root",)`` followed by the bone names: the points :func:`read_amc` gives."""
        return ("root",) + tuple(b.name for b in self.bones)


def _axis_matrix(angles: np.ndarray, order: str, angle_unit: float) -> np.ndarray:
    """``C`` for ``axis a b c ORDER``: angle ``a`` about the first letter of ``ORDER``, applied first, …"""
    return compose_rotations(order.lower()[::-1], angles[None, ::-1] * angle_unit)[0]


def _is_axis_order(word: str) -> bool:
    return len(word) == 3 and sorted(word.upper()) == ["X", "Y", "Z"]


class _AsfParser:
    """Line-by-line reader of an ASF file's sections."""

    def __init__(self, path: Path):
        self.path = path
        self.sections: dict[str, list[tuple[int, list[str]]]] = {}  # name -> (line, words) of its lines
        current = None
        for i, line in enumerate(read_text(path, "utf-8", "ASF file")):
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            if words[0].startswith(":"):
                current = words[0][1:].lower()
                if current in self.sections:
                    raise self.error(i + 1, f"section :{current} appears twice")
                self.sections[current] = [(i + 1, words[1:])] if len(words) > 1 else []
            elif current is None:
                raise self.error(i + 1, "expected a ':keyword' section line (is this an ASF file?)")
            else:
                self.sections[current].append((i + 1, words))

    def error(self, line: int, message: str) -> MocapFileError:
        return MocapFileError(f"line {line}: {message}", self.path)

    def section(self, name: str) -> list[tuple[int, list[str]]]:
        if name not in self.sections:
            raise MocapFileError(f"no :{name} section", self.path)
        return self.sections[name]

    def units(self) -> tuple[float, float]:
        """(metres per length unit, radians per angle unit); defaults: inches, degrees."""
        length, angle = INCH, math.pi / 180.0
        for line, words in self.sections.get("units", []):
            if len(words) != 2:
                raise self.error(line, "expected 'mass X', 'length X' or 'angle deg|rad' in :units")
            key, value = words[0].lower(), words[1]
            if key == "length":
                multiplier = to_float(value, self.path, line, "length unit")
                if not (multiplier > 0 and math.isfinite(INCH / multiplier)):
                    raise self.error(line, f"length unit must be a positive number, found {value}")
                length = INCH / multiplier
            elif key == "angle":
                if value.lower() not in ("deg", "rad"):
                    raise self.error(line, f"angle unit must be 'deg' or 'rad', found '{value}'")
                angle = math.pi / 180.0 if value.lower() == "deg" else 1.0
            elif key == "mass":
                to_float(value, self.path, line, "mass unit")
            else:
                raise self.error(line, f"unknown unit '{words[0]}'; expected mass, length or angle")
        return length, angle

    def root(self, angle_unit: float) -> tuple[tuple[str, ...], np.ndarray]:
        """The root's dof order and its axis matrix."""
        fields = {}
        for line, words in self.section("root"):
            fields[words[0].lower()] = (line, words[1:])
        for key in ("order", "axis", "orientation"):
            if key not in fields:
                raise MocapFileError(f":root has no '{key}' line", self.path)
        line, order = fields["order"]
        order = tuple(w.lower() for w in order)
        if not order or any(d not in ROOT_DOFS for d in order) or len(set(order)) != len(order):
            raise self.error(line, f"root order must list some of {' '.join(ROOT_DOFS)} once each")
        line, axis = fields["axis"]
        if len(axis) != 1 or not _is_axis_order(axis[0]):
            raise self.error(line, "root axis must be an order such as XYZ")
        line, orientation = fields["orientation"]
        angles = to_floats(orientation, 3, self.path, line, "root orientation")
        return order, _axis_matrix(angles, axis[0], angle_unit)

    def bones(self, length_unit: float, angle_unit: float) -> dict[str, tuple[int, dict]]:
        """Bone name -> (line of its ``name``, the :class:`AsfBone` fields but its parent)."""
        bones: dict[str, tuple[int, dict]] = {}
        block = None
        for line, words in self.section("bonedata"):
            key = words[0].lower()
            if key == "begin":
                if block is not None:
                    raise self.error(line, "'begin' inside a bone; a previous bone lacks its 'end'")
                block = {"line": line}
            elif key == "end":
                if block is None:
                    raise self.error(line, "'end' without 'begin'")
                name, bone = self._bone(block, length_unit, angle_unit)
                if name in bones or name == "root":
                    raise self.error(bone[0], f"bone name '{name}' used twice")
                if len(bones) >= MAX_JOINTS:
                    raise self.error(bone[0], f":bonedata has more than {MAX_JOINTS} bones")
                bones[name] = bone
                block = None
            elif block is None:
                raise self.error(line, f"expected 'begin' in :bonedata, found '{words[0]}'")
            elif key in ("name", "direction", "length", "axis", "dof"):
                if key in block:
                    raise self.error(line, f"'{key}' appears twice in one bone")
                block[key] = (line, words[1:])
            # other lines (id, limits and their continuation lines, bodymass, cofmass) are not needed
        if block is not None:
            raise MocapFileError("truncated: the last bone has no 'end'", self.path)
        if not bones:
            raise MocapFileError(":bonedata has no bones", self.path)
        return bones

    def _bone(self, block: dict, length_unit: float, angle_unit: float) -> tuple[str, tuple[int, dict]]:
        for key in ("name", "direction", "length", "axis"):
            if key not in block:
                raise self.error(block["line"], f"the bone that begins here has no '{key}'")
        line, words = block["name"]
        if len(words) != 1:
            raise self.error(line, "expected one bone name")
        name = words[0]
        line, words = block["direction"]
        direction = to_floats(words, 3, self.path, line, f"direction of {name}")
        with np.errstate(over="ignore"):
            norm = float(np.linalg.norm(direction))
        if not (math.isfinite(norm) and norm > 0):
            raise self.error(line, f"direction of {name} is not a direction")
        line, words = block["length"]
        length = to_floats(words, 1, self.path, line, f"length of {name}")[0] * length_unit
        if not (0 <= length < math.inf):
            raise self.error(line, f"length of {name} is negative or too large")
        if length > MAX_OFFSET:
            raise self.error(
                line,
                f"length of {name} is {length:.3g} m (at {length_unit:g} m per file unit); "
                f"at most {MAX_OFFSET:g} m is allowed",
            )
        line, words = block["axis"]
        if len(words) != 4 or not _is_axis_order(words[3]):
            raise self.error(line, f"axis of {name}: expected three angles and an order such as XYZ")
        axis = _axis_matrix(to_floats(words[:3], 3, self.path, line, f"axis of {name}"), words[3], angle_unit)
        dofs: tuple[str, ...] = ()
        if "dof" in block:
            line, words = block["dof"]
            dofs = tuple(w.lower() for w in words)
            if any(d not in BONE_DOFS for d in dofs) or len(set(dofs)) != len(dofs):
                raise self.error(
                    line,
                    f"dof of {name}: expected some of {' '.join(BONE_DOFS)} once each "
                    f"(translation and length dofs are not supported)",
                )
        fields = {"direction": direction / norm, "length": length, "axis": axis, "dofs": dofs}
        return name, (block["name"][0], fields)

    def hierarchy(self, bones: dict[str, tuple[int, dict]]) -> list[tuple[str, str]]:
        """(bone, parent) pairs, parents first, depth first in the order listed."""
        children: dict[str, list[str]] = {}
        lines = [(line, words) for line, words in self.section("hierarchy") if words[0].lower() not in ("begin", "end")]
        for line, words in lines:
            parent = words[0]
            if parent != "root" and parent not in bones:
                raise self.error(line, f"unknown bone '{parent}' in :hierarchy")
            for child in words[1:]:
                if child not in bones:
                    raise self.error(line, f"unknown bone '{child}' in :hierarchy")
            children.setdefault(parent, []).extend(words[1:])
        listed = Counter(c for kids in children.values() for c in kids)
        twice = sorted(c for c, n in listed.items() if n > 1)
        if twice:
            raise MocapFileError(f":hierarchy gives bones more than one parent: {', '.join(twice)}", self.path)
        order: list[tuple[str, str]] = []
        stack = [("root", c) for c in reversed(children.get("root", []))]
        while stack:
            parent, bone = stack.pop()
            order.append((bone, parent))
            stack.extend((bone, c) for c in reversed(children.get(bone, [])))
        missing = sorted(set(bones) - {b for b, _ in order})
        if missing:
            raise MocapFileError(
                f":hierarchy does not connect these bones to the root: {', '.join(missing)}", self.path
            )
        return order


def read_asf(path: str | Path) -> AsfSkeleton:
    """Read an ASF skeleton.

    Parameters
    ----------
    path : str or Path
        The ``.asf`` file.

    Returns
    -------
    AsfSkeleton

    Raises
    ------
    MocapFileError
        For any file that cannot be read as ASF (missing sections or fields, bad
        numbers, unknown bones in the hierarchy, ...); the message names the file,
        the line and the problem.
    """
    path = Path(path)
    parser = _AsfParser(path)
    length_unit, angle_unit = parser.units()
    root_order, root_axis = parser.root(angle_unit)
    bones = parser.bones(length_unit, angle_unit)
    order = parser.hierarchy(bones)
    return AsfSkeleton(
        bones=tuple(AsfBone(name, parent, **bones[name][1]) for name, parent in order),
        root_order=root_order,
        root_axis=root_axis,
        length_unit=length_unit,
        angle_unit=angle_unit,
        source=str(path),
    )


def _is_frame_number(words: list[str]) -> bool:
    return len(words) == 1 and is_count(words[0])


def _parse_amc(lines: list[str], skeleton: AsfSkeleton, path: Path) -> tuple[dict[str, np.ndarray], float]:
    """Values per bone with dofs and the root (``(T, n_dof)``, file units), and radians per angle unit.

    The frames are counted first, so that the arrays are made once, at their size, and a file whose
    motion would not fit the memory cap is refused before anything is made.
    """
    angle_unit = skeleton.angle_unit
    counts = {"root": len(skeleton.root_order)} | {b.name: len(b.dofs) for b in skeleton.bones}
    expected = {name for name, n in counts.items() if n}
    n_frames = 0
    for line in lines:
        words = line.split()
        n_frames += _is_frame_number(words)
    check_motion_size(n_frames, len(skeleton.names), path, values_per_frame=sum(counts.values()))
    values = {name: np.empty((n_frames, counts[name])) for name in expected}
    translated = [k for k, dof in enumerate(skeleton.root_order) if dof[0] == "t"]
    limit = MAX_POSITION / skeleton.length_unit  # the root's bound in file units
    frame = -1  # index of the frame being read
    number = 0  # its number in the file
    seen: set[str] = set()  # the bones of the current frame
    incomplete = None  # (line, number, missing) of the first frame that lacks a bone
    frame_line = 0
    for i, line in enumerate(lines, start=1):
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if words[0].startswith(":"):
            if frame >= 0:
                raise MocapFileError(f"line {i}: header keyword '{words[0]}' after the first frame", path)
            if words[0].upper() in (":DEGREES", ":RADIANS"):
                angle_unit = math.pi / 180.0 if words[0].upper() == ":DEGREES" else 1.0
            continue
        if _is_frame_number(words):
            if frame >= 0 and int(words[0]) != number + 1:
                raise MocapFileError(f"line {i}: frame {words[0]} does not follow frame {number}", path)
            if frame >= 0 and incomplete is None and len(seen) != len(expected):
                incomplete = (frame_line, number, expected - seen)
            frame, number, frame_line = frame + 1, int(words[0]), i
            seen = set()
            continue
        if frame < 0:
            raise MocapFileError(f"line {i}: expected a frame number before '{words[0]}'", path)
        name = words[0]
        if name not in counts:
            raise MocapFileError(f"line {i}: unknown bone '{name}' (not in {skeleton.source})", path)
        if name in seen:
            raise MocapFileError(f"line {i}: bone '{name}' appears twice in frame {number}", path)
        if len(words) - 1 != counts[name]:
            raise MocapFileError(f"line {i}: '{name}' needs {counts[name]} values, found {len(words) - 1}", path)
        seen.add(name)
        if not counts[name]:
            continue
        row = to_floats(words[1:], counts[name], path, i, name)
        if name == "root":
            far = [k for k in translated if not abs(row[k]) <= limit]
            if far:
                k = far[0]
                raise MocapFileError(
                    f"line {i}: root {skeleton.root_order[k]} is "
                    f"{row[k] * skeleton.length_unit:.3g} m (at {skeleton.length_unit:g} m per "
                    f"file unit); at most {MAX_POSITION:g} m is allowed",
                    path,
                )
        values[name][frame] = row
    if frame < 0:
        raise MocapFileError("no frames", path)
    if incomplete is None and len(seen) != len(expected):
        incomplete = (frame_line, number, expected - seen)
        truncated = " (truncated file?)"
    else:
        truncated = ""
    if incomplete is not None:
        line, number, missing = incomplete
        raise MocapFileError(f"line {line}: frame {number} lacks {', '.join(sorted(missing))}{truncated}", path)
    return values, angle_unit


def _dof_rotations(dofs: tuple[str, ...], values: np.ndarray, angle_unit: float) -> np.ndarray:
    """``M`` over frames for rotations listed in ``dofs`` (extrinsic, first listed applied first)."""
    axes = "".join(d[1] for d in dofs)
    return compose_rotations(axes[::-1], values[:, ::-1] * angle_unit)


def read_amc(path: str | Path, skeleton: AsfSkeleton, fps: float = 120.0) -> MotionData:
    """Read an AMC motion of an ASF skeleton into joint positions.

    Parameters
    ----------
    path : str or Path
        The ``.amc`` file (latin-1).
    skeleton : AsfSkeleton
        From :func:`read_asf`.
    fps : float
        Frames per second; AMC files do not store it (CMU and HDM05 capture at 120).

    Returns
    -------
    MotionData
        ``kind="skeleton"``; points ``"root"`` and the *end* of every bone, named
        by the bone (``"lfemur"`` is the knee), metres, z up.

    Raises
    ------
    MocapFileError
        For any file that cannot be read as an AMC of this skeleton (unknown or
        missing bones, wrong value counts, bad numbers, frames out of order); the
        message names the file, the line and the problem.
    ValueError
        When ``fps`` is not from 0.1 to 100 000 (:data:`~core.mocap._common.MIN_FRAME_TIME`,
        :data:`~core.mocap._common.MAX_FRAME_TIME`).
    """
    fps = float(fps)
    if not 1.0 / MAX_FRAME_TIME <= fps <= 1.0 / MIN_FRAME_TIME:
        raise ValueError(f"fps must be from {1.0 / MAX_FRAME_TIME:g} to {1.0 / MIN_FRAME_TIME:g}, got {fps:g}")
    path = Path(path)
    values, angle_unit = _parse_amc(read_text(path, "latin-1", "AMC file"), skeleton, path)
    root = values["root"]
    order = skeleton.root_order
    translated = [k for k, dof in enumerate(order) if dof[0] == "t"]
    rotated = [k for k, dof in enumerate(order) if dof[0] == "r"]
    names = skeleton.names
    stacked = np.empty((root.shape[0], len(names), 3))
    for chunk in frame_chunks(root.shape[0], len(names)):  # bounded temporaries, however long the take
        with np.errstate(all="ignore"):  # huge numbers overflow to inf, caught below
            part = root[chunk]
            translation = np.zeros((part.shape[0], 3))
            translation[:, ["xyz".index(order[k][1]) for k in translated]] = part[:, translated] * skeleton.length_unit
            c = skeleton.root_axis
            rotations = {
                "root": c @ _dof_rotations(tuple(order[k] for k in rotated), part[:, rotated], angle_unit) @ c.T
            }
            positions = {"root": translation}
            for bone in skeleton.bones:
                c = bone.axis
                m = _dof_rotations(bone.dofs, values[bone.name][chunk], angle_unit) if bone.dofs else np.eye(3)
                rotations[bone.name] = rotations[bone.parent] @ (c @ m @ c.T)
                positions[bone.name] = positions[bone.parent] + bone.length * (rotations[bone.name] @ bone.direction)
            stacked[chunk] = np.stack([positions[name] for name in names], axis=1) @ Y_UP_TO_Z_UP.T
    check_finite_positions(stacked, path)
    index = {name: i for i, name in enumerate(names)}
    parents = [-1] + [index[b.parent] for b in skeleton.bones]
    return MotionData(stacked, names, fps, np.array(parents), str(path), "skeleton")
