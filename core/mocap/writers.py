"""Writers for the formats motion-analysis tools open: C3D and TRC (points), BVH (a skeleton's motion).

Every writer takes frame numbers ``frames`` ``(T,)`` (wombat's, counted from 0,
strictly increasing) beside the data, and ``fps``, the rate of the frames
(the volume sequence's); writes go to a temporary file beside ``path``, then a
rename (:func:`core.fileio.atomic_write_bytes`).

* **C3D** (:func:`write_c3d`, through the ``c3d`` package): the points as POINT
  data in millimetres (``POINT:UNITS`` ``"mm"``, float data), labelled with their
  names, at ``POINT:RATE`` = ``fps``, in wombat's world (z up, as C3D labs are).
  C3D counts frames from 1: the file's first frame is ``frames[0] + 1``.
  Every frame from the first to the last is written; a frame missing from
  ``frames`` and a point that is not finite are invalid samples (residual -1,
  coordinates 0), as the format marks a marker not seen.
* **TRC** (:func:`write_trc`), as OpenSim's ``TRCFileAdapter`` reads and writes
  it: the ``PathFileType 4 (X/Y/Z)`` line, the eight keys ``DataRate CameraRate
  NumFrames NumMarkers Units OrigDataRate OrigDataStartFrame OrigNumFrames`` and
  their values, the ``Frame#``/``Time`` line with the marker names, the
  ``X1 Y1 Z1 ...`` line, an empty line, then one row per frame; tab separated,
  every field followed by a tab, millimetres.  ``Frame#`` counts from 1
  (``frames + 1``), ``Time`` is ``frames / fps`` seconds.  Missing frames and
  points are empty fields.  Axes: y up by default (OpenSim's ground), with
  wombat's rule for y-up files (:data:`~core.mocap._common.Y_UP_TO_Z_UP`,
  ``(x, y, z)_trc = (y, z, x)_wombat``: a model facing +y faces OpenSim's +x,
  its right at +z); ``up="z"`` keeps wombat's world.
* **BVH** (:func:`write_bvh`): the body's segments as the hierarchy (the root
  with 6 channels, every other segment with 3 rotation channels), the states as
  motion, in BVH's y-up axes (the same rule), ``Frame Time`` = ``1 / fps``.
  Module :mod:`core.mocap.bvh` reads it back to the same joints.
"""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import numpy as np

from core.errors import ResultFileError
from core.fileio import atomic_write_bytes, atomic_write_text
from core.mocap._common import Y_UP_TO_Z_UP

#: The rotation channels of a BVH joint: wombat's ``R = Rz·Ry·Rx`` in BVH's y-up axes, where wombat's
#: z, y, x axes are BVH's Y, X, Z (:data:`~core.mocap._common.Y_UP_TO_Z_UP`); their values are rz, ry, rx.
BVH_ROTATION_CHANNELS = ("Yrotation", "Xrotation", "Zrotation")
#: The root's position channels, before its rotation channels.
BVH_POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
#: Length units :func:`write_bvh` writes: name -> file units per metre.
BVH_UNITS = {"m": 1.0, "cm": 100.0, "mm": 1000.0}
#: Axis choices of :func:`write_trc`.
TRC_UP = ("y", "z")


def _check_frames(points, names, fps, frames, path) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], float]:
    """``points`` as float ``(T, J, 3)``, ``frames`` as int ``(T,)``, the names, ``fps``; ValueError if they do
    not fit together (a program's mistake), :class:`ResultFileError` naming ``path`` for data no file can hold."""
    points = np.asarray(points, dtype=float)
    names = tuple(str(n) for n in names)
    frames = np.asarray(frames)
    if points.ndim != 3 or points.shape[2] != 3 or points.shape[1] != len(names):
        raise ValueError(f"points must have shape (T, {len(names)}, 3), got {points.shape}")
    if frames.shape != points.shape[:1] or (len(frames) and frames.dtype.kind not in "iu"):
        raise ValueError(f"frames must be {points.shape[0]} frame numbers, got shape {frames.shape} {frames.dtype}")
    frames = frames.astype(np.int64)
    if len(frames) == 0:
        raise ResultFileError("nothing to write: no frames", path)
    if frames[0] < 0 or np.any(np.diff(frames) <= 0):
        raise ResultFileError("the frame numbers must be 0 or more and increasing", path)
    if len(set(names)) != len(names) or not all(names):
        raise ResultFileError(f"the point names must be unique and not empty: {', '.join(names)}", path)
    fps = float(fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ResultFileError(f"the frame rate must be a positive number of frames per second, got {fps}", path)
    return points, frames, names, fps


def _every_frame(points: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """``(frames[-1] - frames[0] + 1, J, 3)``: the points at their frames, NaN in the frames between."""
    full = np.full((int(frames[-1] - frames[0]) + 1,) + points.shape[1:], np.nan)
    full[frames - frames[0]] = points
    return full


# -- C3D ------------------------------------------------------------------------------------------


def c3d_bytes(points, names, fps: float, frames, path=None) -> bytes:
    """The C3D file of ``points`` ``(T, J, 3)`` metres named ``names`` at ``frames`` (module docstring)."""
    import c3d

    points, frames, names, fps = _check_frames(points, names, fps, frames, path)
    bad = [n for n in names if not n.isascii() or not n.isprintable()]
    if bad:
        raise ResultFileError(f"C3D labels are printable ASCII; these names are not: {', '.join(bad)}", path)
    full = _every_frame(points, frames) * 1000.0  # millimetres
    seen = np.isfinite(full).all(axis=2)
    writer = c3d.Writer(point_rate=fps, point_scale=-1.0, point_units="mm  ")
    writer.set_point_labels(list(names))
    writer.set_start_frame(int(frames[0]) + 1)
    empty = np.zeros((0, 0), np.float32)
    rows = np.zeros((len(full), len(names), 5), np.float32)
    rows[..., :3] = np.where(seen[..., None], full, 0.0)
    rows[..., 3] = np.where(seen, 0.0, -1.0)  # residual 0: a computed point; -1: not seen
    writer.add_frames([(row, empty) for row in rows])
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(buf)
    data = bytearray(buf.getvalue())
    # the package leaves an invalid sample's coordinates at the last valid ones of that point: make them 0
    start = 512 * (int(writer.header.data_block) - 1)
    count = rows.shape[0] * rows.shape[1] * 4
    raw = np.frombuffer(bytes(data[start : start + 4 * count]), "<f4").reshape(rows.shape[0], rows.shape[1], 4).copy()
    raw[~seen, :3] = 0.0
    data[start : start + 4 * count] = raw.tobytes()
    return bytes(data)


def write_c3d(path, points, names, fps: float, frames) -> None:
    """Write ``points`` ``(T, J, 3)`` (metres) as a C3D file (module docstring: units, frames, gaps).

    Raises
    ------
    ResultFileError
        Naming ``path``: no frames, frame numbers not increasing, names not unique or not printable ASCII,
        a frame rate that is not positive.
    """
    atomic_write_bytes(path, c3d_bytes(points, names, fps, frames, path))


# -- TRC ------------------------------------------------------------------------------------------


def _number(v: float) -> str:
    return "" if not math.isfinite(v) else f"{v:.5f}"


def trc_text(points, names, fps: float, frames, file_name: str = "", up: str = "y", path=None) -> str:
    """The TRC text of ``points`` ``(T, J, 3)`` metres (module docstring)."""
    points, frames, names, fps = _check_frames(points, names, fps, frames, path)
    if up not in TRC_UP:
        raise ValueError(f"up must be one of {', '.join(TRC_UP)}, got {up!r}")
    bad = [n for n in names if any(c in n for c in "\t\r\n")]
    if bad:
        raise ResultFileError(f"TRC marker names cannot hold tabs or line ends: {bad!r}", path)
    full = _every_frame(points, frames) * 1000.0
    if up == "y":
        full = full @ Y_UP_TO_Z_UP  # p_trc = Y_UP_TO_Z_UP.T @ p_wombat
    n, first = len(full), int(frames[0])
    rate = f"{fps:.10g}"
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{file_name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        f"{rate}\t{rate}\t{n}\t{len(names)}\tmm\t{rate}\t{first + 1}\t{n}",
        "Frame#\tTime\t" + "".join(f"{name}\t\t\t" for name in names),
        "\t\t" + "".join(f"X{i}\tY{i}\tZ{i}\t" for i in range(1, len(names) + 1)),
        "",
    ]
    for k in range(n):
        frame = first + k
        values = "".join(f"{_number(v)}\t" for v in full[k].ravel())
        lines.append(f"{frame + 1}\t{frame / fps:.10g}\t{values}")
    return "\n".join(lines) + "\n"


def write_trc(path, points, names, fps: float, frames, up: str = "y") -> None:
    """Write ``points`` ``(T, J, 3)`` (metres) as an OpenSim TRC file (module docstring); errors as
    :func:`write_c3d`, and for a name with a tab or a line end."""
    atomic_write_text(path, trc_text(points, names, fps, frames, Path(path).name, up, path))


# -- BVH ------------------------------------------------------------------------------------------


def _euler_zyx(R: np.ndarray) -> np.ndarray:
    """``(..., 3)`` angles (rx, ry, rz) with ``R = Rz·Ry·Rx`` (ry in [-pi/2, pi/2]), for ``(..., 3, 3)``."""
    ry = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    rx = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    rz = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    lock = np.abs(R[..., 2, 0]) >= 1.0 - 1e-12  # gimbal lock: everything in rz
    rx = np.where(lock, 0.0, rx)
    rz = np.where(lock, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), rz)
    return np.stack([rx, ry, rz], axis=-1)


def _segment_end(segment) -> np.ndarray | None:
    """Where a leaf segment's End Site goes, in its frame: its farthest evaluation point off its origin, else
    the farthest reference point of its shapes (an elliptic cylinder's far end, another shape's centre)."""
    candidates = [np.array(p.position) for p in segment.points]
    if not any(np.linalg.norm(c) > 1e-9 for c in candidates):
        candidates = []
        for shape in segment.shapes:
            local = np.array([0.0, 0.0, shape.h]) if shape.kind == "elliptic_cylinder" else np.zeros(3)
            candidates.append(shape.placement.rotation_matrix() @ local + np.array(shape.placement.translation))
    if not candidates:
        return None
    far = max(candidates, key=lambda c: float(np.linalg.norm(c)))
    return far if np.linalg.norm(far) > 1e-9 else None


def bvh_text(body, states, fps: float, frames, unit: str = "m", path=None) -> str:
    """The BVH text of ``states`` ``(T, D)`` of ``body`` at consecutive ``frames`` (:func:`write_bvh`)."""
    states = body.check_state(states, batch=True)
    frames = np.asarray(frames)
    if frames.shape != (len(states),):
        raise ValueError(f"frames must be {len(states)} frame numbers, got shape {frames.shape}")
    if len(frames) == 0:
        raise ResultFileError("nothing to write: no frames", path)
    if frames[0] < 0 or np.any(np.diff(frames) <= 0):
        raise ResultFileError("the frame numbers must be 0 or more and increasing", path)
    gaps = np.flatnonzero(np.diff(frames) != 1)
    if len(gaps):
        k = int(gaps[0])
        a, b = int(frames[k]) + 1, int(frames[k + 1]) - 1
        missing = f"frame {a} is missing" if a == b else f"frames {a} to {b} are missing"
        raise ResultFileError(
            f"BVH holds consecutive frames only, and {missing} ({len(frames)} frames from {int(frames[0])} "
            f"to {int(frames[-1])}); "
            "export to C3D or TRC, which mark missing frames",
            path,
        )
    fps = float(fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ResultFileError(f"the frame rate must be a positive number of frames per second, got {fps}", path)
    if unit not in BVH_UNITS:
        raise ValueError(f"unit must be one of {', '.join(BVH_UNITS)}, got {unit!r}")
    bad = [s for s in body.segment_names if not s or any(c.isspace() for c in s) or s in ("{", "}")]
    if bad:
        raise ResultFileError(f"BVH joint names cannot hold blanks: {bad!r}", path)
    scale = BVH_UNITS[unit]
    to_bvh = Y_UP_TO_Z_UP.T  # p_bvh = Y_UP_TO_Z_UP.T @ p_wombat
    N, S = len(states), body.n_segments
    values = np.broadcast_to(body.dof_fixed, (N, S, 6)).copy()
    seg, ax = np.nonzero(body.dof_index >= 0)
    values[:, seg, ax] = states[:, body.dof_index[seg, ax]]
    rest = np.broadcast_to(body.dof_fixed, (S, 6)).copy()
    rest[seg, ax] = body.rest_state()[body.dof_index[seg, ax]]
    columns = []
    for s in range(S):
        angles = values[:, s, 3:]  # rx, ry, rz of the joint
        if not np.array_equal(body.anchor_R[s], np.eye(3)):  # the anchor's rotation goes into the channels
            from core.model.rotations import euler_zyx_batch

            angles = _euler_zyx(body.anchor_R[s] @ euler_zyx_batch(angles))
        rotation = np.degrees(angles[:, ::-1])  # rz, ry, rx: the values of BVH_ROTATION_CHANNELS
        if body.parents[s] < 0:
            where = body.anchor_t[s] + values[:, s, :3] @ body.anchor_R[s].T
            columns.append(where @ to_bvh.T * scale)
        columns.append(rotation)
    motion = np.concatenate(columns, axis=1)

    def vec(v) -> str:
        return " ".join(f"{x:.6f}" for x in np.asarray(v, float) @ to_bvh.T * scale)

    lines = ["HIERARCHY"]
    children = {s: body.children(s) for s in range(S)}

    def emit(s: int, depth: int) -> None:
        pad = "  " * depth
        segment = body.segments[s]
        root = body.parents[s] < 0
        if root:
            offset = body.anchor_t[s] + body.anchor_R[s] @ rest[s, :3]
            channels = BVH_POSITION_CHANNELS + BVH_ROTATION_CHANNELS
        else:
            offset = body.anchor_t[s]
            channels = BVH_ROTATION_CHANNELS
        lines.append(f"{pad}{'ROOT' if root else 'JOINT'} {segment.name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {vec(offset)}")
        lines.append(f"{pad}  CHANNELS {len(channels)} {' '.join(channels)}")
        for c in children[s]:
            emit(c, depth + 1)
        if not children[s]:
            end = _segment_end(segment)
            lines.append(f"{pad}  End Site")
            lines.append(f"{pad}  {{")
            lines.append(f"{pad}    OFFSET {vec(np.zeros(3) if end is None else end)}")
            lines.append(f"{pad}  }}")
        lines.append(f"{pad}}}")

    for s in range(S):
        if body.parents[s] < 0:
            emit(s, 0)
    lines += ["MOTION", f"Frames: {N}", f"Frame Time: {1.0 / fps:.10g}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in motion]
    return "\n".join(lines) + "\n"


def write_bvh(path, body, states, fps: float, frames, unit: str = "m") -> None:
    """Write the poses ``states`` ``(T, D)`` of ``body`` as a BVH file (module docstring).

    The hierarchy is the body's segments (names as in the model), each a joint at
    its anchor: ``OFFSET`` the anchor's translation in the parent, in ``unit``
    (:data:`BVH_UNITS`; BVH has no unit field), the root's the rest pose's
    position.  The root has the position channels (its world position) and every
    segment the rotation channels :data:`BVH_ROTATION_CHANNELS` (degrees), all
    three even where the model fixes an axis (its fixed value, 0 for an absent
    one); an anchor's own rotation is folded into its segment's channels.  A leaf
    segment ends in an End Site at its farthest evaluation point off its origin
    (the head's), else at the end of its shapes.  ``frames`` must be consecutive.

    Raises
    ------
    ResultFileError
        Naming ``path``: no frames, frames that are not consecutive, a frame rate that is not positive, a
        segment name with a blank.
    """
    atomic_write_text(path, bvh_text(body, states, fps, frames, unit, path))
