"""The result of every motion-capture reader: named 3-D points over time."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core.errors import MocapFileError
from core.mocap._common import max_motion_bytes

#: The values of :attr:`MotionData.kind`.
KINDS = ("skeleton", "markers")


@dataclass(frozen=True, eq=False)
class MotionData:
    """Positions of the joints of a skeleton, or of markers, over time.

    Parameters
    ----------
    positions : ndarray, shape (T, K, 3)
        At least one frame.  Metres, wombat world frame (right-handed, z up).
        NaN where a marker was not seen (and in the joints computed from it);
        a skeleton posed from BVH or AMC is always finite.  Stored as a
        read-only float64 array.
    names : tuple of str
        The K joint or marker names, unique.
    fps : float
        Frames per second.
    parents : ndarray of int, shape (K,), or None
        For a skeleton, the index of each joint's parent (-1 for a root); parents
        come before their children.  None for markers, and for joints without a
        tree (the evaluation joints, a truth file).
    source : str
        The file the data came from (for messages), or ``""``.
    kind : {"skeleton", "markers"}
        What the points are.

    Raises
    ------
    ValueError
        When the fields do not fit together (a programming error, not a bad file).
    """

    positions: np.ndarray
    names: tuple[str, ...]
    fps: float
    parents: np.ndarray | None = None
    source: str = ""
    kind: str = "skeleton"

    def __post_init__(self):
        positions = np.array(self.positions, dtype=np.float64)
        names = tuple(str(n) for n in self.names)
        if positions.ndim != 3 or positions.shape[0] < 1 or positions.shape[2] != 3 or positions.shape[1] != len(names):
            raise ValueError(f"positions must have shape (T >= 1, {len(names)}, 3), got {positions.shape}")
        if len(set(names)) != len(names):
            raise ValueError(f"names are not unique: {names}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        fps = float(self.fps)
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be positive, got {self.fps}")
        parents = self.parents
        if parents is not None:
            parents = np.array(parents, dtype=np.int64)
            if parents.shape != (len(names),) or np.any(parents >= np.arange(len(names))) or np.any(parents < -1):
                raise ValueError("parents must have one entry per name, -1 or an earlier index")
            parents.setflags(write=False)
        positions.setflags(write=False)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "fps", fps)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "source", str(self.source))

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return self.positions.shape[0]

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame, ``(T - 1) / fps``."""
        return max(self.n_frames - 1, 0) / self.fps

    def index(self, name: str) -> int:
        """Index of a joint or marker.

        Raises
        ------
        KeyError
            When there is no point of that name (the message lists the names).
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(
                f"no joint or marker {name!r} in {self.source or 'this motion'}; there are: {', '.join(self.names)}"
            ) from None

    def joint(self, name: str) -> np.ndarray:
        """Positions of one joint or marker, shape (T, 3), read-only."""
        return self.positions[:, self.index(name)]

    def _replace_positions(self, positions: np.ndarray, fps: float) -> MotionData:
        return MotionData(positions, self.names, fps, self.parents, self.source, self.kind)

    def select(self, start: int = 0, n_frames: int | None = None) -> MotionData:
        """Frames ``start … start + n_frames - 1``.

        Parameters
        ----------
        start : int
            First frame, ``0 <= start < T``.
        n_frames : int, optional
            How many frames, at least 1 and at most ``T - start``; default: all
            from ``start`` to the end.

        Raises
        ------
        ValueError
            When the range is empty or does not lie inside the motion.
        """
        stop = self.n_frames if n_frames is None else start + n_frames
        if not (0 <= start < stop <= self.n_frames):
            raise ValueError(
                f"frames {start} to {stop - 1} are not inside the {self.n_frames} frames "
                f"of {self.source or 'this motion'}"
            )
        return self._replace_positions(self.positions[start:stop], self.fps)

    def resample(self, fps: float) -> MotionData:
        """The motion at another frame rate, by linear interpolation in time.

        New frame ``k`` is at time ``k / fps`` (frame 0 stays frame 0) and gets the
        positions linearly interpolated between the two neighbouring old frames; the
        new frames cover the old time span, so there are
        ``floor((T - 1) * fps / self.fps) + 1`` of them.  A new frame that falls on an
        old one (within 1e-9 frames) is that frame exactly, so an integer ratio such
        as 120 -> 30 fps keeps every 4th frame unchanged.  A NaN (a missing marker)
        spreads only into the new frames interpolated from it.  Interpolating
        positions is exact for translation, and a good approximation for the
        joints of a skeleton when the new rate is not far from the old.

        Parameters
        ----------
        fps : float
            The new rate, positive.

        Raises
        ------
        ValueError
            When ``fps`` is not a positive number.
        MocapFileError
            When the resampled positions would exceed the memory cap
            (:func:`~core.mocap._common.max_motion_bytes`, ``WOMBAT_MAX_MOTION_MB``).
        """
        fps = float(fps)
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be positive, got {fps}")
        span = (self.n_frames - 1) * fps / self.fps + 1e-9
        limit = max_motion_bytes()
        if not (span + 1) * len(self.names) * 3 * 8 <= limit:
            raise MocapFileError(
                f"resampling {self.n_frames} frames from {self.fps:g} to {fps:g} fps would make "
                f"{span + 1:.3g} frames of {len(self.names)} points, over the limit of "
                f"{limit / 2**20:.0f} MiB (set WOMBAT_MAX_MOTION_MB to raise it)",
                self.source or None,
            )
        count = math.floor(span) + 1
        s = np.arange(count) * self.fps / fps
        nearest = np.rint(s)
        s = np.where(np.abs(s - nearest) < 1e-9, nearest, s)
        i0 = np.minimum(np.floor(s).astype(np.int64), self.n_frames - 1)
        i1 = np.minimum(i0 + 1, self.n_frames - 1)
        w = (s - i0)[:, None, None]
        p = self.positions
        mixed = (1.0 - w) * p[i0] + w * p[i1]
        return self._replace_positions(np.where(w == 0.0, p[i0], mixed), fps)
