"""Occupancy grids: which voxels of a regular world-aligned lattice a body fills.

Conventions (DESIGN.md, "Interchange formats"): the occupancy array has shape
``(X, Y, Z)`` with its axes in world x, y, z order; ``origin`` is the world
position in metres of the *centre* of voxel ``(0, 0, 0)``; ``voxel_size`` is
the edge length of a (cubic) voxel in metres. Voxel ``(i, j, k)`` is therefore
centred on ``origin + (i, j, k) * voxel_size`` and covers that centre
``± voxel_size / 2`` along each axis; a world point belongs to the voxel whose
centre is nearest (ties go to the higher index, so the voxels tile space
without overlap: each covers ``[centre - v/2, centre + v/2)``).

Glossary: ``X, Y, Z`` grid size in voxels along world x, y, z; ``N`` (or any
leading shape ``...``) a batch of points or indices.

:class:`GridSpec` is the lattice alone (shape, origin, voxel size: immutable,
comparable, hashable); :class:`VoxelGrid` is a lattice plus its occupancy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from core.errors import WombatError
from core.fileio import env_limit


class GridError(WombatError, ValueError):
    """Invalid grid arguments given in code (files raise :class:`core.errors.VolumeFileError`)."""


# ----------------------------------------------------------------------------- limits

#: Default cap on the voxels of one frame a reader accepts, 64 million (64 MB a frame as uint8).
#: The demo scene has 917,280 voxels a frame (52 x 180 x 98 at 2 cm), a 2.5 x 2.5 x 2.2 m studio at
#: 2 cm 1.7 million, the same at 5 mm 110 million would be refused; ``WOMBAT_MAX_VOXELS`` (or the
#: readers' ``max_voxels`` argument) raises it.
DEFAULT_MAX_VOXELS = 64_000_000
#: Voxel sizes a volume file or scene may have, metres: 1 mm to 1 m (a body is about 1.8 m tall; a
#: size outside this range is a wrong unit, not a grid).
MIN_VOXEL_SIZE = 0.001
MAX_VOXEL_SIZE = 1.0
#: Frame rates a volume file or scene may have, frames per second.
MIN_FPS = 0.1
MAX_FPS = 10_000.0


def max_voxels(value=None) -> int:
    """The cap on voxels per frame: ``value`` when given, else ``WOMBAT_MAX_VOXELS``, else 64 million.

    ``value`` (or the variable) must be a positive whole number; a bad value raises :class:`GridError`
    (a bad variable is a mistake to report, not to ignore: it was set to lift a limit).
    """
    if value is None:
        return env_limit("WOMBAT_MAX_VOXELS", DEFAULT_MAX_VOXELS, "voxels", whole=True, error=GridError)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise GridError(f"max_voxels must be a positive whole number, got {value!r}")
    return int(value)


def voxel_limit_message(shape, limit: int) -> str | None:
    """Why frames of ``shape (X, Y, Z)`` are over ``limit`` voxels (naming how to raise it), or None."""
    n = math.prod(int(s) for s in shape)
    if n <= limit:
        return None
    return (
        f"frames of {' x '.join(str(int(s)) for s in shape)} = {n:,} voxels, over the limit of "
        f"{limit:,} voxels a frame (set the environment variable WOMBAT_MAX_VOXELS to raise it)"
    )


def _number(value) -> float | None:
    """``value`` as a float when it is a real number (not a bool or a string), else None."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        return None
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        return None


def sane_voxel_size(value, what: str = "voxel size") -> str | None:
    """Why ``value`` (metres) cannot be a voxel size, or None when it can (finite, 1 mm .. 1 m)."""
    v = _number(value)
    if v is None:
        return f"{what} must be a number (metres), got {value!r}"
    if not math.isfinite(v):
        return f"{what} must be finite, got {value!r}"
    if v <= 0:
        return f"{what} must be positive (metres), got {v:g}"
    if not MIN_VOXEL_SIZE <= v <= MAX_VOXEL_SIZE:
        return (
            f"{what} of {v:g} m is outside {MIN_VOXEL_SIZE:g} .. {MAX_VOXEL_SIZE:g} m (metres expected; a wrong unit?)"
        )
    return None


def sane_fps(value, what: str = "fps") -> str | None:
    """Why ``value`` cannot be a frame rate, or None when it can (finite, 0.1 .. 10000 frames/s)."""
    v = _number(value)
    if v is None:
        return f"{what} must be a number (frames per second), got {value!r}"
    if not math.isfinite(v):
        return f"{what} must be finite, got {value!r}"
    if v <= 0:
        return f"{what} must be positive, got {v:g}"
    if not MIN_FPS <= v <= MAX_FPS:
        return f"{what} of {v:g} frames per second is outside {MIN_FPS:g} .. {MAX_FPS:g}"
    return None


def positive_float(value, what: str) -> float:
    """``value`` as a finite, positive float; else :class:`GridError` naming ``what``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise GridError(f"{what} must be a positive number, got {value!r}")
    return v


def _points(points, what: str) -> np.ndarray:
    """``points`` as a finite float64 array of shape ``(..., 3)``."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise GridError(f"{what} must have shape (..., 3), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise GridError(f"{what} must be finite")
    return p


def _indices(idx) -> np.ndarray:
    """``idx`` as an int64 array of shape ``(..., 3)``."""
    a = np.asarray(idx)
    if a.ndim == 0 or a.shape[-1] != 3:
        raise GridError(f"voxel indices must have shape (..., 3), got {a.shape}")
    if a.size and a.dtype.kind not in "iu":
        raise GridError(f"voxel indices must be integers, got {a.dtype}")
    return a.astype(np.int64, copy=False)


@dataclass(frozen=True)
class GridSpec:
    """The lattice of a grid: its size in voxels, where it lies and how fine it is.

    Parameters
    ----------
    shape : (3,) ints
        ``(X, Y, Z)``, voxels along world x, y, z; each at least 1.
    origin : (3,) floats
        World position (metres) of the centre of voxel ``(0, 0, 0)``; finite.
    voxel_size : float
        Edge length of a voxel, metres; finite and positive.

    Notes
    -----
    The fields are stored as plain Python tuples and floats, so specs compare
    (``==``) and hash exactly; a spec that went through a file compares equal
    to the one that was saved.
    """

    shape: tuple[int, int, int]
    origin: tuple[float, float, float]
    voxel_size: float

    def __post_init__(self):
        shape = np.asarray(self.shape)
        if shape.shape != (3,) or shape.dtype.kind not in "iu" or np.any(shape < 1):
            raise GridError(f"grid shape must be three positive integers (X, Y, Z), got {self.shape!r}")
        try:
            origin = np.asarray(self.origin, dtype=np.float64)
        except (TypeError, ValueError):
            origin = np.empty(0)
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise GridError(f"grid origin must be 3 finite numbers (metres), got {self.origin!r}")
        voxel_size = positive_float(self.voxel_size, "voxel size (metres)")
        object.__setattr__(self, "shape", tuple(int(n) for n in shape))
        object.__setattr__(self, "origin", tuple(float(c) for c in origin))
        object.__setattr__(self, "voxel_size", voxel_size)

    @classmethod
    def from_bounds(cls, lo, hi, voxel_size: float) -> "GridSpec":
        """The smallest grid of ``voxel_size`` whose voxels cover the world box ``[lo, hi]``.

        Parameters
        ----------
        lo, hi : (3,) array_like
            Opposite corners of the box, metres, ``lo <= hi`` on every axis.
        voxel_size : float
            Edge length of a voxel, metres.

        Returns
        -------
        GridSpec
            Its first voxel's lower corner lies on ``lo``; its upper corner
            lies on or just beyond ``hi`` (``ceil`` of the extent in voxels,
            with a tolerance of 1e-9 voxel so that ``2.5 m / 2 cm`` gives 125,
            not 126). A box thinner than a voxel gets one voxel.
        """
        lo = _points(lo, "lower corner")
        hi = _points(hi, "upper corner")
        if lo.shape != (3,) or hi.shape != (3,):
            raise GridError("box corners must be single points of shape (3,)")
        if np.any(hi < lo):
            raise GridError(f"upper corner {hi.tolist()} lies below lower corner {lo.tolist()}")
        v = positive_float(voxel_size, "voxel size (metres)")
        n = np.maximum(1, np.ceil((hi - lo) / v - 1e-9)).astype(np.int64)
        return cls(tuple(n), tuple(lo + 0.5 * v), v)

    @property
    def n_voxels(self) -> int:
        """``X * Y * Z``."""
        return math.prod(self.shape)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World corners ``(lo, hi)``, each ``(3,)`` metres, of the box the voxels tile."""
        o = np.asarray(self.origin)
        v = self.voxel_size
        return o - 0.5 * v, o + (np.asarray(self.shape) - 0.5) * v

    def world_to_index(self, points) -> np.ndarray:
        """Index of the voxel each world point falls in.

        Parameters
        ----------
        points : (..., 3) array_like
            World positions, metres; finite.

        Returns
        -------
        (..., 3) int64 ndarray
            ``floor((p - origin) / voxel_size + 0.5)``, i.e. the nearest voxel
            centre, ties upward; a point less than 1e-9 voxel below a voxel
            face counts as on it, so that e.g. the lower corner ``lo`` of
            :meth:`from_bounds` lands in voxel 0 despite rounding in
            ``p - origin``. Points outside the grid give indices outside
            ``[0, shape)``; see :meth:`contains_index`.
        """
        p = _points(points, "points")
        return np.floor((p - np.asarray(self.origin)) / self.voxel_size + (0.5 + 1e-9)).astype(np.int64)

    def index_to_world(self, idx) -> np.ndarray:
        """World centres ``(..., 3)`` (metres) of voxels ``idx (..., 3)`` (integers, any range)."""
        return np.asarray(self.origin) + _indices(idx) * self.voxel_size

    def contains_index(self, idx) -> np.ndarray:
        """Whether each index ``(..., 3)`` lies inside the grid: a ``(...)`` bool array."""
        i = _indices(idx)
        return np.all((i >= 0) & (i < np.asarray(self.shape)), axis=-1)


def frame_occupancy(frame, spec: GridSpec) -> np.ndarray:
    """The occupancy of one frame on ``spec``, from a :class:`VoxelGrid` or an array.

    Parameters
    ----------
    frame : VoxelGrid or (X, Y, Z) array_like of bool or integers
        A grid must have exactly ``spec``; an array must have ``spec.shape``
        (non-zero means occupied).
    spec : GridSpec

    Returns
    -------
    (X, Y, Z) bool ndarray
        Shared with the input where that is already a bool array.
    """
    if isinstance(frame, VoxelGrid):
        if frame.spec != spec:
            raise GridError(f"frame grid {frame.spec} differs from the expected {spec}")
        return frame.occupancy
    occ = _occupancy(frame)
    if occ.shape != spec.shape:
        raise GridError(f"frame has shape {occ.shape}, expected {spec.shape}")
    return occ


def _occupancy(occupancy) -> np.ndarray:
    """``occupancy`` as a 3-D bool array (non-zero integers are occupied)."""
    occ = np.asarray(occupancy)
    if occ.dtype.kind not in "biu":
        raise GridError(f"occupancy must be bool or integer (0/1), got {occ.dtype}")
    if occ.ndim != 3 or min(occ.shape) < 1:
        raise GridError(f"occupancy must be a non-empty 3-D array (X, Y, Z), got shape {occ.shape}")
    return occ if occ.dtype == bool else occ != 0


class VoxelGrid:
    """An occupancy grid: a :class:`GridSpec` and which of its voxels are filled.

    Parameters
    ----------
    occupancy : (X, Y, Z) array_like of bool or integers
        Axes in world x, y, z order; non-zero means occupied. A bool array is
        kept as it is (not copied), anything else is converted.
    origin : (3,) array_like
        World position (metres) of the centre of voxel ``(0, 0, 0)``.
    voxel_size : float
        Edge length of a voxel, metres.

    Attributes
    ----------
    occupancy : (X, Y, Z) bool ndarray
    spec : GridSpec
    """

    __slots__ = ("occupancy", "spec")

    def __init__(self, occupancy, origin, voxel_size: float):
        occ = _occupancy(occupancy)
        self.occupancy = occ
        self.spec = GridSpec(occ.shape, origin, voxel_size)

    @classmethod
    def from_spec(cls, spec: GridSpec, occupancy=None) -> "VoxelGrid":
        """A grid on ``spec``: empty, or with ``occupancy (X, Y, Z)`` of ``spec.shape``."""
        occ = np.zeros(spec.shape, dtype=bool) if occupancy is None else frame_occupancy(occupancy, spec)
        return cls(occ, spec.origin, spec.voxel_size)

    # ------------------------------------------------------------------ lattice (see GridSpec)

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(X, Y, Z)``."""
        return self.spec.shape

    @property
    def origin(self) -> np.ndarray:
        """World centre ``(3,)`` (metres) of voxel ``(0, 0, 0)``."""
        return np.asarray(self.spec.origin)

    @property
    def voxel_size(self) -> float:
        """Edge length of a voxel, metres."""
        return self.spec.voxel_size

    def world_to_index(self, points) -> np.ndarray:
        """Voxel index ``(..., 3)`` of world points ``(..., 3)``; see :meth:`GridSpec.world_to_index`."""
        return self.spec.world_to_index(points)

    def index_to_world(self, idx) -> np.ndarray:
        """World centres ``(..., 3)`` of voxel indices ``(..., 3)``; see :meth:`GridSpec.index_to_world`."""
        return self.spec.index_to_world(idx)

    def contains_index(self, idx) -> np.ndarray:
        """Whether indices ``(..., 3)`` lie inside the grid, ``(...)`` bool."""
        return self.spec.contains_index(idx)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World corners ``(lo, hi)``, each ``(3,)`` metres, of the grid's box."""
        return self.spec.bounds()

    # ------------------------------------------------------------------ occupancy

    @property
    def count(self) -> int:
        """Number of occupied voxels."""
        return int(np.count_nonzero(self.occupancy))

    def occupied_indices(self) -> np.ndarray:
        """Indices ``(N, 3)`` int64 of the occupied voxels, in C order."""
        return np.argwhere(self.occupancy).astype(np.int64, copy=False)

    def occupied_points(self) -> np.ndarray:
        """World centres ``(N, 3)`` (metres) of the occupied voxels, in C order."""
        return self.spec.index_to_world(self.occupied_indices())

    def _distance_field(self) -> np.ndarray:
        """Distance ``(X, Y, Z)``, in voxels, from every voxel centre to the nearest occupied one."""
        if not self.occupancy.any():
            return np.full(self.shape, np.inf)
        return ndimage.distance_transform_edt(~self.occupancy)

    def dilate(self, n: int) -> "VoxelGrid":
        """A new grid where every voxel within ``n`` voxels (Euclidean, centre to centre) of an occupied one is set.

        Parameters
        ----------
        n : int
            Radius in voxels, ``>= 0``; ``0`` gives a copy.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise GridError(f"dilation radius must be a non-negative integer (voxels), got {n!r}")
        return VoxelGrid(self._distance_field() <= n, self.spec.origin, self.spec.voxel_size)

    def distance_to_occupied(self, points) -> np.ndarray:
        """How far, in voxels, each world point's voxel is from the nearest occupied voxel.

        Parameters
        ----------
        points : (..., 3) array_like
            World positions, metres.

        Returns
        -------
        (...) float ndarray
            Euclidean distance in voxel units between the centre of the voxel
            the point falls in and the nearest occupied voxel centre: 0 inside
            the volume, 1 next to it along an axis, ``sqrt(2)`` diagonally.
            ``inf`` for points outside the grid and for an empty grid. Use
            ``distance <= 1`` to check that, e.g., a ground-truth joint lies
            within one voxel of the observed volume.
        """
        idx = self.spec.world_to_index(points)
        inside = self.spec.contains_index(idx)
        out = np.full(idx.shape[:-1], np.inf)
        if inside.any():
            i = idx[inside]
            out[inside] = self._distance_field()[i[:, 0], i[:, 1], i[:, 2]]
        return out

    # ------------------------------------------------------------------ comparison

    def __eq__(self, other):
        if not isinstance(other, VoxelGrid):
            return NotImplemented
        return self.spec == other.spec and np.array_equal(self.occupancy, other.occupancy)

    __hash__ = None  # mutable occupancy

    def __repr__(self):
        return (
            f"VoxelGrid(shape={self.shape}, origin={self.spec.origin}, voxel_size={self.voxel_size}, "
            f"count={self.count})"
        )
