"""The body model: a tree of rigid segments with joints, shapes and evaluation points.

Glossary (short names used throughout, as in pinocchio):

``S``  number of segments, in topological order (``parents[i] < i``)
``D``  number of free DOFs = length of a state vector
``J``  number of evaluation points
``N``  number of poses (particles) in a batch

A :class:`Body` is built once and never changes; per-pose results live in
arrays the caller owns (see :mod:`core.model.kinematics`).

Each segment has an *anchor*: a fixed placement (translation, then rotation
``Rz·Ry·Rx``) of its joint frame in the parent's frame. The joint then applies
its own translation (root only) and rotation ``Rz(rz)·Ry(ry)·Rx(rx)``, where
each of the six axes is free (a DOF in the state vector), locked at a value,
or absent (locked at 0). Shapes and evaluation points are given in the
segment's frame, i.e. after the joint.

The state vector holds, in segment order, each segment's free DOFs in the
order ``tx, ty, tz, rx, ry, rz``; for the default model this is root
translation (3), root rotation (3), then the joints' angles, as DESIGN.md asks.
DOF names are ``"<joint>.<axis>"``, e.g. ``"knee_l.rx"``.

Geometry is held to human scale (:data:`MIN_SIZE`, :data:`MAX_RADIUS`,
:data:`MAX_LENGTH`, :data:`MAX_OFFSET`, :data:`MAX_ROOT_DISTANCE`): every
shape, point, anchor and root translation limit is checked where it is built,
so a body from a file, from code or from the editor cannot hold a 50 m radius,
a 1e-300 m one or a joint metres from its parent.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import ClassVar, Iterable, Sequence, Union

import numpy as np

from core.errors import ModelError, StateError
from core.model.rotations import angle_difference, euler_zyx, wrap_angle

AXES: tuple[str, ...] = ("tx", "ty", "tz", "rx", "ry", "rz")
TRANSLATION_AXES = AXES[:3]
ROTATION_AXES = AXES[3:]

Vec3 = tuple[float, float, float]

# Human-scale bounds on a model's geometry (metres). Values outside them cannot describe a
# person (a 50 m radius, a 1e-300 m one, a joint 1 km from its parent) and would make the
# rasteriser, the tracker or the scene allocate without bound, so every Body refuses them.
#: smallest shape dimension (radius, semi-axis, height, box edge)
MIN_SIZE = 0.001
#: largest radius or semi-axis (elliptic cylinder r1 r2, ellipsoid a b c, sphere r)
MAX_RADIUS = 1.0
#: largest full length (elliptic cylinder h, box sx sy sz)
MAX_LENGTH = 2.0
#: largest distance from its segment's frame of a child's anchor, a shape placement or an evaluation point
MAX_OFFSET = 3.0
#: largest distance of the root anchor from the world origin, and largest root translation limit or value
MAX_ROOT_DISTANCE = 1000.0


def _vec3(v, what: str) -> Vec3:
    try:
        t = tuple(float(x) for x in v)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{what}: expected three numbers, got {v!r}") from exc
    if len(t) != 3 or not all(math.isfinite(x) for x in t):
        raise ModelError(f"{what}: expected three finite numbers, got {v!r}")
    return t  # type: ignore[return-value]


def check_offset(v: Vec3, what: str, limit: float = MAX_OFFSET) -> Vec3:
    """``v`` if it lies within ``limit`` metres of the origin, else :class:`ModelError` saying so."""
    distance = math.hypot(*v)
    if not distance <= limit:
        raise ModelError(
            f"{what} ({', '.join(f'{x:g}' for x in v)}) is {distance:g} m from its frame's origin; "
            f"at most {limit:g} m is allowed"
        )
    return v


@dataclass(frozen=True)
class Placement:
    """A rigid placement: translation (metres), then rotation (rx, ry, rz) in radians."""

    translation: Vec3 = (0.0, 0.0, 0.0)
    rotation: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "translation", _vec3(self.translation, "placement translation"))
        object.__setattr__(self, "rotation", _vec3(self.rotation, "placement rotation"))

    def rotation_matrix(self) -> np.ndarray:
        return euler_zyx(*self.rotation)

    def matrix(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.rotation_matrix()
        T[:3, 3] = self.translation
        return T


# ----------------------------------------------------------------------------- shapes


def _positive(value: float, what: str, largest: float = MAX_RADIUS) -> float:
    """A shape dimension: a positive length from :data:`MIN_SIZE` to ``largest`` metres."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be a positive length in metres, got {value!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ModelError(f"{what} must be a positive length in metres, got {value!r}")
    if not MIN_SIZE <= value <= largest:
        raise ModelError(f"{what} must be from {MIN_SIZE:g} to {largest:g} m, got {value!r}")
    return value


def _shape_placement(shape) -> None:
    """Check a shape's placement: a Placement within :data:`MAX_OFFSET` of the segment's frame."""
    if not isinstance(shape.placement, Placement):
        raise ModelError(f"{shape.kind} placement must be a Placement, got {shape.placement!r}")
    check_offset(shape.placement.translation, f"{shape.kind.replace('_', ' ')} placement translation")


class _Primitive:
    """What the four shape primitives share.

    A primitive is a frozen dataclass of its dimensions (:attr:`dims`, in file order) and a
    ``placement`` in its segment's frame. On construction every dimension becomes a float
    checked to be a positive length from :data:`MIN_SIZE` to its largest value
    (:attr:`largest`, else :data:`MAX_RADIUS`), and the placement is checked. A shape centred
    on its origin gives its half extents and has the bounds ``±`` them. Its own are the
    volume and the inside test, and the bounds of one that is not centred.
    """

    #: the name of the shape type in model files
    kind: ClassVar[str]
    #: the dimension fields, in file order
    dims: ClassVar[tuple[str, ...]]
    #: the largest value of a dimension, where it is not :data:`MAX_RADIUS`
    largest: ClassVar[dict[str, float]] = {}

    def __post_init__(self):
        what = self.kind.replace("_", " ")
        for name in self.dims:
            value = _positive(getattr(self, name), f"{what} {name}", self.largest.get(name, MAX_RADIUS))
            object.__setattr__(self, name, value)
        _shape_placement(self)

    def half_extents(self) -> np.ndarray:
        """Half the edge lengths of the bounding box of a shape centred on its origin (x, y, z)."""
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds in the shape's own frame."""
        e = self.half_extents()
        return -e, e


@dataclass(frozen=True)
class EllipticCylinder(_Primitive):
    """Straight cylinder with elliptic base (thesis eq. 4.1).

    In its own frame: ``x²/r1² + y²/r2² <= 1`` and ``0 <= z <= h``.
    """

    r1: float
    r2: float
    h: float
    placement: Placement = field(default_factory=Placement)
    kind = "elliptic_cylinder"
    dims = ("r1", "r2", "h")
    largest = {"h": MAX_LENGTH}

    @property
    def volume(self) -> float:
        return math.pi * self.r1 * self.r2 * self.h

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds in the shape's own frame (its base is at ``z = 0``)."""
        return np.array([-self.r1, -self.r2, 0.0]), np.array([self.r1, self.r2, self.h])

    def contains(self, p: np.ndarray) -> np.ndarray:
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        return ((x / self.r1) ** 2 + (y / self.r2) ** 2 <= 1.0) & (z >= 0.0) & (z <= self.h)


@dataclass(frozen=True)
class Ellipsoid(_Primitive):
    """Ellipsoid with semi-axes a, b, c along its own x, y, z, centred at its origin."""

    a: float
    b: float
    c: float
    placement: Placement = field(default_factory=Placement)
    kind = "ellipsoid"
    dims = ("a", "b", "c")

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.a * self.b * self.c

    def half_extents(self) -> np.ndarray:
        return np.array([self.a, self.b, self.c])

    def contains(self, p):
        return (p[..., 0] / self.a) ** 2 + (p[..., 1] / self.b) ** 2 + (p[..., 2] / self.c) ** 2 <= 1.0


@dataclass(frozen=True)
class Box(_Primitive):
    """Box with edge lengths sx, sy, sz, centred at its origin."""

    sx: float
    sy: float
    sz: float
    placement: Placement = field(default_factory=Placement)
    kind = "box"
    dims = ("sx", "sy", "sz")
    largest = {"sx": MAX_LENGTH, "sy": MAX_LENGTH, "sz": MAX_LENGTH}

    @property
    def volume(self) -> float:
        return self.sx * self.sy * self.sz

    def half_extents(self) -> np.ndarray:
        return np.array([self.sx, self.sy, self.sz]) / 2.0

    def contains(self, p):
        return np.all(np.abs(p) <= self.half_extents(), axis=-1)


@dataclass(frozen=True)
class Sphere(_Primitive):
    """Sphere of radius r centred at its origin."""

    r: float
    placement: Placement = field(default_factory=Placement)
    kind = "sphere"
    dims = ("r",)

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.r**3

    def half_extents(self) -> np.ndarray:
        return np.full(3, self.r)

    def contains(self, p):
        return np.sum(p * p, axis=-1) <= self.r**2


Shape = Union[EllipticCylinder, Ellipsoid, Box, Sphere]
SHAPE_TYPES: dict[str, type] = {cls.kind: cls for cls in (EllipticCylinder, Ellipsoid, Box, Sphere)}
#: the dimension fields of each shape kind, in file order
SHAPE_FIELDS: dict[str, tuple[str, ...]] = {kind: cls.dims for kind, cls in SHAPE_TYPES.items()}


# ----------------------------------------------------------------------------- joints


@dataclass(frozen=True)
class JointAxis:
    """One axis of a joint: free (a DOF with limits) or locked at ``value``.

    Rotations in radians, translations in metres. ``circular`` marks a wrapping
    angle: it is wrapped into ``[-pi, pi)`` instead of being clipped to its limits,
    and differences are taken the shorter way round.
    """

    axis: str
    lower: float = -math.pi
    upper: float = math.pi
    locked: bool = False
    value: float = 0.0
    circular: bool = False

    def __post_init__(self):
        if self.axis not in AXES:
            raise ModelError(f"unknown joint axis {self.axis!r}; expected one of {', '.join(AXES)}")
        for name in ("lower", "upper", "value"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ModelError(f"axis {self.axis}: {name} must be finite, got {v!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "locked", bool(self.locked))
        object.__setattr__(self, "circular", bool(self.circular))
        if self.lower > self.upper:
            raise ModelError(
                f"axis {self.axis}: lower limit {self._show(self.lower)} is above upper limit {self._show(self.upper)}"
            )
        if self.circular and self.axis in TRANSLATION_AXES:
            raise ModelError(f"axis {self.axis}: a translation cannot be circular")
        if self.axis in TRANSLATION_AXES:
            for name in ("lower", "upper", "value"):
                if abs(getattr(self, name)) > MAX_ROOT_DISTANCE:
                    raise ModelError(
                        f"axis {self.axis}: {name} {getattr(self, name):g} m is more than "
                        f"{MAX_ROOT_DISTANCE:g} m from the origin"
                    )

    def _show(self, v: float) -> str:
        return f"{v:g} m" if self.axis in TRANSLATION_AXES else f"{math.degrees(v):g} deg"

    @property
    def free(self) -> bool:
        return not self.locked


@dataclass(frozen=True)
class EvalPoint:
    """A named point on a segment (a joint centre, a marker), in the segment's frame."""

    name: str
    position: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ModelError("an evaluation point needs a non-empty name")
        what = f"point {self.name!r} position"
        object.__setattr__(self, "position", check_offset(_vec3(self.position, what), what))


def check_anchor(anchor: Placement, root: bool, what: str = "anchor translation") -> Placement:
    """``anchor`` if its translation is human-scale: within :data:`MAX_OFFSET` of the parent's frame for a
    child, :data:`MAX_ROOT_DISTANCE` of the world origin for the root; else :class:`ModelError`."""
    check_offset(anchor.translation, what, MAX_ROOT_DISTANCE if root else MAX_OFFSET)
    return anchor


@dataclass(frozen=True)
class Segment:
    """One rigid body of the tree.

    ``parent`` is the parent segment's name (``None`` for the root). ``joint``
    names the joint at the segment's anchor (defaults to the segment's name) and
    prefixes its DOF names. Axes not listed in ``axes`` are locked at 0.
    """

    name: str
    parent: str | None = None
    joint: str = ""
    anchor: Placement = field(default_factory=Placement)
    axes: tuple[JointAxis, ...] = ()
    shapes: tuple[Shape, ...] = ()
    points: tuple[EvalPoint, ...] = ()

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ModelError("a segment needs a non-empty name")
        if not self.joint:
            object.__setattr__(self, "joint", self.name)
        if not isinstance(self.anchor, Placement):
            raise ModelError(f"segment {self.name!r}: the anchor must be a Placement, got {self.anchor!r}")
        check_anchor(self.anchor, self.parent is None, f"segment {self.name!r}: anchor translation")
        axes = tuple(self.axes)
        seen = set()
        for ax in axes:
            if ax.axis in seen:
                raise ModelError(f"segment {self.name!r}: axis {ax.axis} given twice")
            seen.add(ax.axis)
        object.__setattr__(self, "axes", tuple(sorted(axes, key=lambda a: AXES.index(a.axis))))
        object.__setattr__(self, "shapes", tuple(self.shapes))
        object.__setattr__(self, "points", tuple(self.points))

    def axis(self, name: str) -> JointAxis | None:
        for ax in self.axes:
            if ax.axis == name:
                return ax
        return None

    @property
    def free_axes(self) -> tuple[JointAxis, ...]:
        return tuple(a for a in self.axes if a.free)


# ----------------------------------------------------------------------------- body


def _topological(segments: Sequence[Segment]) -> list[Segment]:
    """Order segments so that every parent comes before its children (stable)."""
    by_name: dict[str, Segment] = {}
    for seg in segments:
        if seg.name in by_name:
            raise ModelError(f"duplicate segment name {seg.name!r}")
        by_name[seg.name] = seg
    roots = [s for s in segments if s.parent is None]
    if not roots:
        raise ModelError("the body has no root segment (one segment must have no parent)")
    if len(roots) > 1:
        raise ModelError(
            f"the body has {len(roots)} root segments ({', '.join(r.name for r in roots)}); exactly one is allowed"
        )
    for seg in segments:
        if seg.parent is not None and seg.parent not in by_name:
            raise ModelError(f"segment {seg.name!r}: parent {seg.parent!r} does not exist")
        if seg.parent == seg.name:
            raise ModelError(f"segment {seg.name!r} is its own parent")
    children: dict[str | None, list[Segment]] = {}
    for seg in segments:
        children.setdefault(seg.parent, []).append(seg)
    order: list[Segment] = []
    stack = [roots[0]]
    while stack:  # depth-first keeps limbs contiguous; children in file order
        seg = stack.pop()
        order.append(seg)
        stack.extend(reversed(children.get(seg.name, [])))
    if len(order) != len(segments):
        stuck = sorted(set(by_name) - {s.name for s in order})
        raise ModelError(f"segments {', '.join(map(repr, stuck))} form a cycle and are not reachable from the root")
    return order


class Body:
    """An immutable articulated body. Build once, pose many times.

    Parameters
    ----------
    segments : sequence of Segment
        In any order; stored in topological (depth-first) order.
    name : str
        Model name (kept in files).
    """

    def __init__(self, segments: Iterable[Segment], name: str = "body"):
        segs = _topological(list(segments))
        self.name = str(name)
        self.segments: tuple[Segment, ...] = tuple(segs)
        self._build_arrays()

    # -- construction ---------------------------------------------------------
    def _build_arrays(self):
        segs = self.segments
        index = {s.name: i for i, s in enumerate(segs)}
        S = len(segs)
        parents = np.array([-1 if s.parent is None else index[s.parent] for s in segs], dtype=np.int64)
        anchor_R = np.empty((S, 3, 3))
        anchor_t = np.empty((S, 3))
        dof_index = np.full((S, 6), -1, dtype=np.int64)
        dof_fixed = np.zeros((S, 6))
        names, lower, upper, circular, dof_seg, dof_axis = [], [], [], [], [], []
        joints_seen: dict[str, str] = {}
        point_names, point_seg, point_local = [], [], []
        for i, s in enumerate(segs):
            if s.joint in joints_seen:
                raise ModelError(
                    f"segments {joints_seen[s.joint]!r} and {s.name!r} use the same joint name {s.joint!r}"
                )
            joints_seen[s.joint] = s.name
            anchor_R[i] = s.anchor.rotation_matrix()
            anchor_t[i] = s.anchor.translation
            for ax in s.axes:
                k = AXES.index(ax.axis)
                if ax.axis in TRANSLATION_AXES and s.parent is not None:
                    raise ModelError(
                        f"segment {s.name!r}: only the root may translate (axis {ax.axis}); "
                        "joints are rotational (thesis 4.3.1)"
                    )
                if ax.locked:
                    dof_fixed[i, k] = ax.value
                    continue
                dof_index[i, k] = len(names)
                names.append(f"{s.joint}.{ax.axis}")
                lower.append(ax.lower)
                upper.append(ax.upper)
                circular.append(ax.circular)
                dof_seg.append(i)
                dof_axis.append(k)
            for p in s.points:
                point_names.append(p.name)
                point_seg.append(i)
                point_local.append(p.position)
        dup = {n for n, count in Counter(point_names).items() if count > 1}
        if dup:
            raise ModelError(f"duplicate evaluation point name(s): {', '.join(sorted(dup))}")
        self.segment_names: tuple[str, ...] = tuple(s.name for s in segs)
        self.parents = parents
        self.anchor_R = anchor_R
        self.anchor_t = anchor_t
        self.dof_index = dof_index
        self.dof_fixed = dof_fixed
        self.dof_names: tuple[str, ...] = tuple(names)
        self.lower = np.array(lower, dtype=float)
        self.upper = np.array(upper, dtype=float)
        self.circular = np.array(circular, dtype=bool)
        self.dof_segment = np.array(dof_seg, dtype=np.int64)
        self.dof_axis = np.array(dof_axis, dtype=np.int64)
        self.point_names: tuple[str, ...] = tuple(point_names)
        self.point_segment = np.array(point_seg, dtype=np.int64)
        self.point_local = np.array(point_local, dtype=float).reshape(-1, 3)
        self._index = index
        for a in (
            self.parents,
            self.anchor_R,
            self.anchor_t,
            self.dof_index,
            self.dof_fixed,
            self.lower,
            self.upper,
            self.circular,
            self.dof_segment,
            self.dof_axis,
            self.point_segment,
            self.point_local,
        ):
            a.setflags(write=False)

    # -- sizes and lookup -----------------------------------------------------
    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def n_dofs(self) -> int:
        return len(self.dof_names)

    @property
    def n_points(self) -> int:
        return len(self.point_names)

    def segment(self, name: str) -> Segment:
        return self.segments[self.segment_index(name)]

    def segment_index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ModelError(f"no segment named {name!r} in body {self.name!r}") from None

    def dof(self, name: str) -> int:
        """Index of the DOF called ``name`` (e.g. ``"knee_l.rx"``) in the state vector."""
        try:
            return self.dof_names.index(name)
        except ValueError:
            raise ModelError(f"no DOF named {name!r} in body {self.name!r}") from None

    def point(self, name: str) -> int:
        try:
            return self.point_names.index(name)
        except ValueError:
            raise ModelError(f"no evaluation point named {name!r} in body {self.name!r}") from None

    def children(self, index: int) -> list[int]:
        return [i for i, p in enumerate(self.parents) if p == index]

    def subtree(self, index: int) -> list[int]:
        """Indices of segment ``index`` and all its descendants."""
        out = [index]
        inside = {index}
        for i in range(index + 1, self.n_segments):
            if int(self.parents[i]) in inside:
                out.append(i)
                inside.add(i)
        return out

    def is_rotation(self) -> np.ndarray:
        """(D,) bool: which DOFs are angles."""
        return self.dof_axis >= 3

    # -- states ---------------------------------------------------------------
    def check_state(self, q, batch: bool = False) -> np.ndarray:
        """Validate and return ``q`` as float64 ``(D,)`` (or ``(N, D)`` with ``batch``)."""
        q = np.asarray(q, dtype=np.float64)
        want = 2 if batch else 1
        if q.ndim != want or q.shape[-1] != self.n_dofs:
            shape = "(N, D)" if batch else "(D,)"
            raise StateError(
                f"state has shape {q.shape}, expected {shape} with D = {self.n_dofs} for body {self.name!r}"
            )
        if not np.all(np.isfinite(q)):
            raise StateError("state contains NaN or infinite values")
        return q

    def rest_state(self) -> np.ndarray:
        """All DOFs at 0 (clipped into the limits where 0 is outside them)."""
        return np.clip(np.zeros(self.n_dofs), self.lower, self.upper)

    def wrap(self, q) -> np.ndarray:
        """Map circular DOFs into [-pi, pi); others unchanged."""
        q = np.array(q, dtype=float, copy=True)
        q[..., self.circular] = wrap_angle(q[..., self.circular])
        return q

    def clip(self, q) -> np.ndarray:
        """Wrap circular DOFs, clip the others into their limits."""
        q = self.wrap(q)
        nc = ~self.circular
        q[..., nc] = np.clip(q[..., nc], self.lower[nc], self.upper[nc])
        return q

    def within_limits(self, q, tol: float = 1e-12) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        nc = ~self.circular
        ok = (q[..., nc] >= self.lower[nc] - tol) & (q[..., nc] <= self.upper[nc] + tol)
        return np.all(ok, axis=-1)

    def difference(self, a, b) -> np.ndarray:
        """``a - b`` per DOF, the shorter way round for circular angles (thesis 4.3.3)."""
        d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
        d = np.array(d, copy=True)
        d[..., self.circular] = angle_difference(
            np.asarray(a, dtype=float)[..., self.circular], np.asarray(b, dtype=float)[..., self.circular]
        )
        return d

    def random_states(
        self, rng: np.random.Generator, n: int, translation_spread: float | None = None, centre=None
    ) -> np.ndarray:
        """``(n, D)`` states uniform within the joint limits.

        Root translations are drawn within ``translation_spread`` metres of
        ``centre`` (the rest state) when given, else over their full limits.
        """
        lo, hi = self.lower.copy(), self.upper.copy()
        if translation_spread is not None:
            base = self.rest_state() if centre is None else np.asarray(centre, dtype=float)
            tr = self.dof_axis < 3
            lo[tr] = np.maximum(lo[tr], base[tr] - translation_spread)
            hi[tr] = np.minimum(hi[tr], base[tr] + translation_spread)
        return rng.uniform(lo, hi, size=(n, self.n_dofs))

    # -- derived bodies -------------------------------------------------------
    def replace_segments(self, segments: Iterable[Segment], name: str | None = None) -> "Body":
        return Body(segments, name=self.name if name is None else name)

    def with_segment(self, name: str, **changes) -> "Body":
        segs = [replace(s, **changes) if s.name == name else s for s in self.segments]
        return Body(segs, name=self.name)

    # -- equality -------------------------------------------------------------
    def __eq__(self, other):
        if not isinstance(other, Body):
            return NotImplemented
        return self.name == other.name and self.segments == other.segments

    def __hash__(self):
        return hash((self.name, self.segments))

    def __repr__(self):
        return f"Body({self.name!r}, segments={self.n_segments}, dofs={self.n_dofs}, points={self.n_points})"

    def summary(self) -> dict:
        """A plain-data description (used by ``wombat model check --json``)."""
        return {
            "name": self.name,
            "segments": [
                {
                    "name": s.name,
                    "parent": s.parent,
                    "joint": s.joint,
                    "dofs": [f"{s.joint}.{a.axis}" for a in s.free_axes],
                    "shapes": [sh.kind for sh in s.shapes],
                }
                for s in self.segments
            ],
            "dofs": self.n_dofs,
            "dof_names": list(self.dof_names),
            "eval_points": list(self.point_names),
        }
