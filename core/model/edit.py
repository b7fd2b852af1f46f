"""Editing a body model: the headless core of the model editor.

A :class:`Draft` is an immutable description of a body that, unlike
:class:`~core.model.body.Body`, may be empty (a new model has no segments yet).
Every edit is a method that returns a *new* draft and leaves the old one as it
was; an invalid edit raises :class:`~core.errors.ModelError` (a ``ValueError``)
whose message says what is wrong, and nothing changes. An editor keeps drafts
on its undo stack as plain values: undo is "show the previous draft".

After every edit the draft is checked by building the :class:`Body` it describes
(unique segment, joint and point names, one root, only the root translates,
lower <= upper, and the human-scale geometry of :mod:`core.model.body`: shape
sizes from ``MIN_SIZE`` to ``MAX_RADIUS``/``MAX_LENGTH``, anchors, shape
placements and points within ``MAX_OFFSET`` of their frame, the root within
``MAX_ROOT_DISTANCE``), so the editor refuses a 50 m radius or a 1e-300 m one
with the reason, the same check a model file gets; a non-empty draft always converts with
:meth:`Draft.to_body`; its segments are kept in the body's topological order, so
``Draft.from_body(d.to_body()) == d``.

Left and right (thesis 4.3; :mod:`core.model.default`): the subject faces +y,
its right is +x. :meth:`Draft.duplicate_mirrored` copies a limb into the
mirror plane x = 0: x of anchors, shape placements and points is negated, and
rotations (rx, ry, rz) become (rx, -ry, -rz) -- for the mirror ``M = diag(-1, 1, 1)``,
``M·Rz(a)·Ry(b)·Rx(c)·M = Rz(-a)·Ry(-b)·Rx(c)`` -- so the limits of ry and rz
swap and change sign while those of rx stay. Names swap their side marker
(``_l`` <-> ``_r``, ``left`` <-> ``right``; see :func:`mirror_name`).

>>> d = Draft().add_child(None, "pelvis").add_child("pelvis", "thigh_l")
>>> d = d.set_anchor("thigh_l", Placement((-0.1, 0.0, 0.0)))
>>> d = d.duplicate_mirrored("thigh_l")
>>> d.names, d.segment("thigh_r").anchor.translation
(('pelvis', 'thigh_l', 'thigh_r'), (0.1, 0.0, 0.0))
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from typing import Iterable

from core.errors import ModelError
from core.model.body import (
    AXES,
    ROTATION_AXES,
    SHAPE_FIELDS,
    SHAPE_TYPES,
    TRANSLATION_AXES,
    Body,
    EllipticCylinder,
    EvalPoint,
    JointAxis,
    Placement,
    Segment,
    Shape,
)

__all__ = ["Draft", "mirror_name", "mirror_segment", "check_name", "default_shape", "ROOT_AXES", "CHILD_AXES"]

#: the axes a new root gets: free translations and rotations (yaw and roll wrap, as in the default model)
ROOT_AXES = (
    JointAxis("tx", -10.0, 10.0),
    JointAxis("ty", -10.0, 10.0),
    JointAxis("tz", -2.0, 3.0),
    JointAxis("rx", -math.pi, math.pi, circular=True),
    JointAxis("ry", -math.pi / 2, math.pi / 2),
    JointAxis("rz", -math.pi, math.pi, circular=True),
)
#: the axes a new child segment gets: three free rotations of +-90 degrees
CHILD_AXES = tuple(JointAxis(a, -math.pi / 2, math.pi / 2) for a in ROTATION_AXES)

# side markers, tried in order; each keeps the rest of the name
_SIDE_SUFFIX = re.compile(r"^(.*[_.\-])([lLrR])$")  # thigh_l, Thigh.R, arm-l
_SIDE_PREFIX = re.compile(r"^([lLrR])([_.\-].*)$")  # l_thigh, R.arm
_SIDE_WORD = re.compile(
    r"(?:^|(?<=[_.\-]))(left|right|LEFT|RIGHT)(?=$|[_.\-])"  # upperarm_left
    r"|(Left|Right)(?=$|[A-Z0-9_.\-])"
)  # LeftArm, HandRight
_SWAP = {
    "l": "r",
    "r": "l",
    "L": "R",
    "R": "L",
    "left": "right",
    "right": "left",
    "Left": "Right",
    "Right": "Left",
    "LEFT": "RIGHT",
    "RIGHT": "LEFT",
}


def mirror_name(name: str) -> str | None:
    """``name`` with its side marker swapped, or ``None`` when it has none.

    >>> mirror_name("thigh_l"), mirror_name("R_hand"), mirror_name("LeftArm"), mirror_name("pelvis")
    ('thigh_r', 'L_hand', 'RightArm', None)
    """
    m = _SIDE_SUFFIX.match(name)
    if m:
        return m.group(1) + _SWAP[m.group(2)]
    m = _SIDE_PREFIX.match(name)
    if m:
        return _SWAP[m.group(1)] + m.group(2)
    m = _SIDE_WORD.search(name)
    if m:
        word = m.group(0)
        return name[: m.start()] + _SWAP[word] + name[m.end() :]
    return None


def check_name(name, what: str = "name") -> str:
    """``name`` if it can be a segment, joint or point name (not empty, no white space), else ModelError."""
    if not isinstance(name, str) or not name:
        raise ModelError(f"{what} must not be empty")
    if any(c.isspace() for c in name):
        raise ModelError(f"{what} {name!r} must not contain white space")
    if not name.isprintable():
        raise ModelError(f"{what} {name!r} contains control characters")
    return name


def default_shape(kind: str = "elliptic_cylinder", like: Shape | None = None) -> Shape:
    """A shape of ``kind`` (keeping ``like``'s placement and, roughly, its size)."""
    if kind not in SHAPE_TYPES:
        raise ModelError(f"unknown shape type {kind!r}; expected one of {', '.join(SHAPE_TYPES)}")
    placement = like.placement if like is not None else Placement()
    size = 0.05
    length = 0.2
    if like is not None:
        lo, hi = like.bounds()
        ext = [float(h - l) for l, h in zip(lo, hi)]
        size, length = max(min(ext) / 2, 1e-3), max(ext)
    dims = {
        "elliptic_cylinder": (size, size, length),
        "ellipsoid": (size, size, length / 2),
        "box": (2 * size, 2 * size, length),
        "sphere": (size,),
    }[kind]
    return SHAPE_TYPES[kind](*dims, placement=placement)


def _mirror_placement(p: Placement) -> Placement:
    t, r = p.translation, p.rotation
    return Placement((-t[0], t[1], t[2]), (r[0], -r[1], -r[2]))


def _mirror_axis(ax: JointAxis) -> JointAxis:
    if ax.axis in ("tx", "ry", "rz"):  # these change sign in the mirror x = 0
        return replace(ax, lower=-ax.upper, upper=-ax.lower, value=-ax.value)
    return ax


def mirror_segment(seg: Segment, names: dict[str, str]) -> Segment:
    """``seg`` mirrored in the plane x = 0, every name mapped through ``names`` (missing: unchanged)."""
    return Segment(
        name=names.get(seg.name, seg.name),
        parent=None if seg.parent is None else names.get(seg.parent, seg.parent),
        joint=names.get(seg.joint, seg.joint),
        anchor=_mirror_placement(seg.anchor),
        axes=tuple(_mirror_axis(a) for a in seg.axes),
        shapes=tuple(replace(s, placement=_mirror_placement(s.placement)) for s in seg.shapes),
        points=tuple(
            EvalPoint(names.get(p.name, p.name), (-p.position[0], p.position[1], p.position[2])) for p in seg.points
        ),
    )


@dataclass(frozen=True)
class Draft:
    """A body under construction: a name and segments (possibly none), in topological order.

    Every method that edits returns a new draft; invalid input raises
    :class:`ModelError` and changes nothing.
    """

    name: str = "body"
    segments: tuple[Segment, ...] = ()

    # -- conversion -------------------------------------------------------------
    @classmethod
    def from_body(cls, body: Body) -> "Draft":
        return cls(body.name, tuple(body.segments))

    def to_body(self) -> Body:
        """The body this draft describes; ModelError when it has no segments."""
        if not self.segments:
            raise ModelError(f"the model {self.name!r} has no segments; add a root segment first")
        return Body(self.segments, name=self.name)

    @staticmethod
    def _make(name: str, segments: Iterable[Segment]) -> "Draft":
        """A checked draft: builds the body (which validates) and keeps its order."""
        segs = list(segments)
        if not segs:
            return Draft(name, ())
        return Draft(name, Body(segs, name=name).segments)

    def _with(self, segments: Iterable[Segment]) -> "Draft":
        return self._make(self.name, segments)

    # -- lookup ------------------------------------------------------------------
    @property
    def is_empty(self) -> bool:
        return not self.segments

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.segments)

    @property
    def root(self) -> Segment | None:
        return self.segments[0] if self.segments else None

    def __contains__(self, name) -> bool:
        return any(s.name == name for s in self.segments)

    def segment(self, name: str) -> Segment:
        for s in self.segments:
            if s.name == name:
                return s
        raise ModelError(f"no segment named {name!r} in the model")

    def index(self, name: str) -> int:
        return self.names.index(self.segment(name).name)

    def children(self, name: str | None) -> list[str]:
        return [s.name for s in self.segments if s.parent == name]

    def subtree(self, name: str) -> list[str]:
        """``name`` and all its descendants, in order."""
        out = [self.segment(name).name]
        for s in self.segments:
            if s.parent in out and s.name not in out:
                out.append(s.name)
        return out

    def _joint_names(self) -> set[str]:
        return {s.joint for s in self.segments}

    def _point_names(self) -> set[str]:
        return {p.name for s in self.segments for p in s.points}

    def _replace(self, name: str, **changes) -> "Draft":
        seg = self.segment(name)
        new = replace(seg, **changes)
        return self._with(new if s.name == name else s for s in self.segments)

    def unique_name(self, base: str) -> str:
        """``base``, or ``base2``, ``base3`` ... whichever is not yet a segment, joint or point name."""
        taken = set(self.names) | self._joint_names() | self._point_names()
        if base not in taken:
            return base
        k = 2
        while f"{base}{k}" in taken:
            k += 1
        return f"{base}{k}"

    # -- the model ---------------------------------------------------------------
    def rename_model(self, name: str) -> "Draft":
        return Draft(check_name(name, "model name"), self.segments)

    # -- the tree ----------------------------------------------------------------
    def add_child(
        self,
        parent: str | None,
        name: str | None = None,
        *,
        anchor: Placement | None = None,
        axes: tuple[JointAxis, ...] | None = None,
        shapes: tuple[Shape, ...] | None = None,
    ) -> "Draft":
        """Add a segment under ``parent`` (``None``: the root of an empty model).

        A new root gets free translations and rotations (:data:`ROOT_AXES`), a
        child three free rotations (:data:`CHILD_AXES`) and an elliptic cylinder
        hanging down from its joint; pass ``axes``/``shapes`` to choose.
        """
        if parent is None and self.segments:
            raise ModelError(f"the model has a root already ({self.root.name!r}); add the segment under a parent")
        if parent is not None:
            self.segment(parent)
        if name is None:
            name = self.unique_name("segment" if parent is None else f"{parent}_child")
        check_name(name, "segment name")
        if name in self:
            raise ModelError(f"a segment named {name!r} exists already")
        if name in self._joint_names():
            raise ModelError(f"{name!r} is already the name of a joint")
        if axes is None:
            axes = ROOT_AXES if parent is None else CHILD_AXES
        if shapes is None:
            shapes = (EllipticCylinder(0.05, 0.05, 0.2, Placement(rotation=(math.pi, 0.0, 0.0))),)
        seg = Segment(name, parent, anchor=anchor or Placement(), axes=tuple(axes), shapes=tuple(shapes))
        return self._with(self.segments + (seg,))

    def delete(self, name: str) -> "Draft":
        """Remove ``name`` and everything below it (the root too: the model is then empty)."""
        gone = set(self.subtree(name))
        return self._with(s for s in self.segments if s.name not in gone)

    def rename(self, old: str, new: str) -> "Draft":
        """Rename a segment; its children follow, and a joint named like the segment is renamed with it."""
        seg = self.segment(old)
        check_name(new, "segment name")
        if new == old:
            return self
        if new in self:
            raise ModelError(f"a segment named {new!r} exists already")
        joint = new if seg.joint == old else seg.joint
        if joint != seg.joint and joint in self._joint_names():
            raise ModelError(f"{new!r} is already the name of a joint")
        segs = []
        for s in self.segments:
            if s.name == old:
                s = replace(s, name=new, joint=joint)
            if s.parent == old:
                s = replace(s, parent=new)
            segs.append(s)
        return self._with(segs)

    def set_joint_name(self, name: str, joint: str) -> "Draft":
        """Name the joint of segment ``name`` (its DOFs are called ``joint.rx`` ...)."""
        seg = self.segment(name)
        check_name(joint, "joint name")
        if joint != seg.joint and joint in self._joint_names():
            raise ModelError(f"the joint name {joint!r} is already used")
        return self._replace(name, joint=joint)

    def reparent(self, name: str, parent: str, position: int | None = None) -> "Draft":
        """Move ``name`` (with its subtree) under ``parent``, as its ``position``-th child (default: last)."""
        seg = self.segment(name)
        self.segment(parent)
        if seg.parent is None:
            raise ModelError(f"{name!r} is the root; it cannot be moved under another segment")
        if parent in self.subtree(name):
            raise ModelError(f"cannot move {name!r} under {parent!r}: {parent!r} is part of {name!r}'s own limb")
        moved = replace(seg, parent=parent)
        rest = [s for s in self.segments if s.name != name]
        siblings = [s.name for s in rest if s.parent == parent]
        if position is None or position >= len(siblings):
            rest.append(moved)
        else:
            at = next(i for i, s in enumerate(rest) if s.name == siblings[max(0, position)])
            rest.insert(at, moved)
        return self._with(rest)

    def duplicate(self, name: str) -> "Draft":
        """A copy of ``name``'s limb next to it; every name gets a ``_copy`` suffix (made unique)."""
        seg = self.segment(name)
        if seg.parent is None:
            raise ModelError("the root cannot be duplicated (a body has one root)")
        limb = [self.segment(n) for n in self.subtree(name)]
        taken = set(self.names) | self._joint_names() | self._point_names()
        names: dict[str, str] = {}

        def fresh(n):
            base, k = f"{n}_copy", 2
            new = base
            while new in taken:
                new, k = f"{base}{k}", k + 1
            taken.add(new)
            return new

        for s in limb:
            names[s.name] = fresh(s.name)
            if s.joint != s.name:
                names[s.joint] = fresh(s.joint)
            for p in s.points:
                names[p.name] = fresh(p.name)
        copies = [
            replace(
                s,
                name=names[s.name],
                parent=names.get(s.parent, s.parent),
                joint=names.get(s.joint, names[s.name] if s.joint == s.name else s.joint),
                points=tuple(EvalPoint(names[p.name], p.position) for p in s.points),
            )
            for s in limb
        ]
        return self._insert_after(name, copies)

    def mirrored_name(self, name: str) -> str:
        """The name the mirror image of segment ``name`` gets (ModelError when it has no side marker)."""
        new = mirror_name(self.segment(name).name)
        if new is None:
            raise ModelError(
                f"{name!r} has no side marker (_l/_r, left/right) in its name; rename it first "
                "so that the mirror image can be named"
            )
        return new

    def duplicate_mirrored(self, name: str) -> "Draft":
        """Mirror ``name``'s limb into the other side (x -> -x), names with their side marker swapped.

        The copy hangs under the mirror image of ``name``'s parent when that
        exists (``clavicle_l`` -> ``clavicle_r``), else under the same parent.
        """
        seg = self.segment(name)
        if seg.parent is None:
            raise ModelError("the root cannot be mirrored (a body has one root); mirror a limb")
        limb = [self.segment(n) for n in self.subtree(name)]
        taken = set(self.names) | self._joint_names() | self._point_names()
        names: dict[str, str] = {}
        for s in limb:
            own = [("segment", s.name)] + ([("joint", s.joint)] if s.joint != s.name else [])
            own += [("point", p.name) for p in s.points]
            for what, n in own:
                m = mirror_name(n)
                if m is None:
                    raise ModelError(
                        f"the {what} {n!r} has no side marker (_l/_r, left/right) in its name; "
                        "rename it first so that its mirror image can be named"
                    )
                if m in taken:
                    raise ModelError(f"mirroring {name!r} would create the {what} {m!r}, which exists already")
                names[n] = m
        parent = mirror_name(seg.parent)
        names[seg.parent] = parent if parent is not None and parent in self else seg.parent
        mirrored = [mirror_segment(s, names) for s in limb]
        return self._insert_after(name, mirrored)

    def _insert_after(self, name: str, new: list[Segment]) -> "Draft":
        """Insert segments just after ``name``'s subtree (so a copy is the next sibling)."""
        last = self.subtree(name)[-1]
        segs = list(self.segments)
        at = segs.index(self.segment(last)) + 1
        return self._with(segs[:at] + new + segs[at:])

    # -- one segment ----------------------------------------------------------------
    def set_anchor(self, name: str, anchor: Placement) -> "Draft":
        """The placement of ``name``'s joint frame in its parent's frame (translation m, rotation rad)."""
        if not isinstance(anchor, Placement):
            raise ModelError(f"an anchor must be a Placement, got {anchor!r}")
        return self._replace(name, anchor=anchor)

    def set_axis(self, name: str, axis: str, value: JointAxis | None) -> "Draft":
        """Set (or with ``None`` remove: locked at 0) one joint axis of ``name``."""
        seg = self.segment(name)
        if axis not in AXES:
            raise ModelError(f"unknown joint axis {axis!r}; expected one of {', '.join(AXES)}")
        if value is not None and value.axis != axis:
            raise ModelError(f"axis {value.axis} given for {axis}")
        if value is not None and axis in TRANSLATION_AXES and seg.parent is not None:
            raise ModelError(f"only the root may translate (axis {axis} of {name!r}); joints are rotational")
        axes = [a for a in seg.axes if a.axis != axis] + ([value] if value is not None else [])
        return self._replace(name, axes=tuple(axes))

    def update_axis(self, name: str, axis: str, **changes) -> "Draft":
        """Change fields (``lower``, ``upper`` in rad or m, ``locked``, ``value``, ``circular``) of one axis.

        An axis that is not there starts locked at 0 with the default limits; an
        axis that ends up locked at 0 with default limits and not circular is
        removed (the two mean the same).
        """
        seg = self.segment(name)
        current = seg.axis(axis) or JointAxis(axis, locked=True)
        unknown = set(changes) - {"lower", "upper", "locked", "value", "circular"}
        if unknown:
            raise ModelError(f"unknown axis field(s) {', '.join(sorted(unknown))}")
        new = replace(current, **changes)  # JointAxis checks lower <= upper, finiteness, circular
        if new == JointAxis(axis, locked=True):
            new = None
        return self.set_axis(name, axis, new)

    def add_shape(self, name: str, shape: Shape | None = None) -> "Draft":
        seg = self.segment(name)
        shape = default_shape() if shape is None else shape
        if not isinstance(shape, tuple(SHAPE_TYPES.values())):
            raise ModelError(f"not a shape: {shape!r}")
        return self._replace(name, shapes=seg.shapes + (shape,))

    def _shape_index(self, seg: Segment, index: int) -> int:
        if not 0 <= index < len(seg.shapes):
            raise ModelError(f"segment {seg.name!r} has no shape number {index + 1} (it has {len(seg.shapes)})")
        return index

    def set_shape(self, name: str, index: int, shape: Shape) -> "Draft":
        seg = self.segment(name)
        self._shape_index(seg, index)
        if not isinstance(shape, tuple(SHAPE_TYPES.values())):
            raise ModelError(f"not a shape: {shape!r}")
        shapes = list(seg.shapes)
        shapes[index] = shape
        return self._replace(name, shapes=tuple(shapes))

    def update_shape(self, name: str, index: int, **changes) -> "Draft":
        """Change dimensions (``r1``, ``a``, ``sx``, ``r`` ... in metres) or the ``placement`` of one shape."""
        seg = self.segment(name)
        shape = seg.shapes[self._shape_index(seg, index)]
        allowed = set(SHAPE_FIELDS[shape.kind]) | {"placement"}
        unknown = set(changes) - allowed
        if unknown:
            raise ModelError(
                f"a {shape.kind} has no field(s) {', '.join(sorted(unknown))} "
                f"(it has {', '.join(SHAPE_FIELDS[shape.kind])}, placement)"
            )
        return self.set_shape(name, index, replace(shape, **changes))

    def set_shape_kind(self, name: str, index: int, kind: str) -> "Draft":
        """Turn one shape into another type, keeping its placement and roughly its size."""
        seg = self.segment(name)
        shape = seg.shapes[self._shape_index(seg, index)]
        if shape.kind == kind:
            return self
        return self.set_shape(name, index, default_shape(kind, like=shape))

    def remove_shape(self, name: str, index: int) -> "Draft":
        seg = self.segment(name)
        self._shape_index(seg, index)
        return self._replace(name, shapes=seg.shapes[:index] + seg.shapes[index + 1 :])

    def add_point(self, name: str, point: EvalPoint | None = None) -> "Draft":
        seg = self.segment(name)
        if point is None:
            point = EvalPoint(self.unique_name(f"{name}_point"))
        check_name(point.name, "point name")
        if point.name in self._point_names():
            raise ModelError(f"an evaluation point named {point.name!r} exists already")
        return self._replace(name, points=seg.points + (point,))

    def _point_index(self, seg: Segment, index: int) -> int:
        if not 0 <= index < len(seg.points):
            raise ModelError(f"segment {seg.name!r} has no point number {index + 1} (it has {len(seg.points)})")
        return index

    def set_point(self, name: str, index: int, point: EvalPoint) -> "Draft":
        seg = self.segment(name)
        old = seg.points[self._point_index(seg, index)]
        check_name(point.name, "point name")
        if point.name != old.name and point.name in self._point_names():
            raise ModelError(f"an evaluation point named {point.name!r} exists already")
        points = list(seg.points)
        points[index] = point
        return self._replace(name, points=tuple(points))

    def remove_point(self, name: str, index: int) -> "Draft":
        seg = self.segment(name)
        self._point_index(seg, index)
        return self._replace(name, points=seg.points[:index] + seg.points[index + 1 :])
