"""Joint ground truth files (``.npz``, DESIGN.md "Interchange formats").

``joints (T, J, 3)`` float metres (NaN where a joint is unknown), ``names (J,)``
unicode, ``fps`` a positive scalar.  Saving is atomic (a temporary file in the
same folder, then :func:`os.replace`); loading never unpickles and checks every
array's header before reading its data: the size each zip entry declares must be
within :func:`core.fileio.max_file_bytes` (``WOMBAT_MAX_FILE_MB``) and the shape
its ``.npy`` header declares must fit that entry, so a small archive cannot unpack
into more memory than the limit.  Joints lie within
:data:`~core.mocap._common.MAX_POSITION` of the origin (NaN where unknown), fps
from 0.1 to 100 000.
"""

from __future__ import annotations

import io
import math
import os
import secrets
import struct
import tokenize
import zipfile
import zlib
from pathlib import Path

import numpy as np
from numpy.lib import format as npy_format

from core.errors import MocapFileError
from core.fileio import max_file_bytes, read_regular_bytes
from core.mocap._common import MAX_FRAME_TIME, MAX_POSITION, MIN_FRAME_TIME, check_motion_size
from core.mocap.motion import MotionData

#: The arrays of a truth file.
KEYS = ("joints", "names", "fps")

_HEADER_READERS = {(1, 0): npy_format.read_array_header_1_0, (2, 0): npy_format.read_array_header_2_0}

#: What numpy and zipfile raise on damaged archives (numpy parses a .npy header as a Python literal).
_ARCHIVE_ERRORS = (
    OSError,
    EOFError,
    ValueError,
    TypeError,
    SyntaxError,
    RuntimeError,
    NotImplementedError,
    zipfile.BadZipFile,
    zlib.error,
    struct.error,
    tokenize.TokenError,
)


def save_truth_npz(path: str | Path, joints: np.ndarray, names, fps: float) -> None:
    """Write a joint ground-truth file atomically.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file to write (replaced if it exists).
    joints : array_like, shape (T, J, 3)
        Metres, finite or NaN.
    names : sequence of str, length J
        Joint names, unique.
    fps : float
        Frames per second, positive.

    Raises
    ------
    ValueError
        When the arrays do not fit the format.
    MocapFileError
        When the file cannot be written.
    """
    path = Path(path)
    joints = np.asarray(joints, dtype=np.float64)
    names = np.array([str(n) for n in names], dtype=np.str_)
    _check(joints, names, float(fps), ValueError)
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")  # same folder: os.replace is atomic
    try:
        with open(temporary, "xb") as handle:  # normal permissions, unlike tempfile's 0600
            np.savez(handle, joints=joints, names=names, fps=np.float64(fps))
        os.replace(temporary, path)
    except OSError as exc:
        temporary.unlink(missing_ok=True)
        raise MocapFileError(f"cannot write the file ({exc.strerror or exc})", path) from exc


def _check(joints: np.ndarray, names: np.ndarray, fps: float, error) -> None:
    """Raise ``error(message)`` when the three arrays do not make a truth file."""
    if joints.ndim != 3 or joints.shape[0] < 1 or joints.shape[1] < 1 or joints.shape[2] != 3:
        raise error(f"joints must have shape (T, J, 3) with T, J >= 1, found {joints.shape}")
    if np.isinf(joints).any():
        raise error("joints hold infinite values")
    if names.shape != (joints.shape[1],):
        raise error(f"names must have shape ({joints.shape[1]},) to match joints, found {names.shape}")
    if len(set(names.tolist())) != len(names) or "" in names.tolist():
        raise error("names must be unique and not empty")
    if not (math.isfinite(fps) and fps > 0):
        raise error(f"fps must be a positive number, found {fps}")
    if not 1.0 / MAX_FRAME_TIME <= fps <= 1.0 / MIN_FRAME_TIME:
        raise error(f"fps must be from {1.0 / MAX_FRAME_TIME:g} to {1.0 / MIN_FRAME_TIME:g}, found {fps:g}")
    with np.errstate(invalid="ignore"):
        far = np.argwhere(np.abs(joints) > MAX_POSITION)
    if len(far):
        frame, joint, axis = (int(v) for v in far[0])
        raise error(
            f"joints: frame {frame}, joint {joint} is at {'xyz'[axis]} = {joints[frame, joint, axis]:.3g} m; "
            f"at most {MAX_POSITION:g} m from the origin is allowed"
        )


def _read_member(archive: zipfile.ZipFile, key: str, path: Path) -> np.ndarray:
    """One array of the archive, its header checked before its data are read."""
    try:
        info = archive.getinfo(f"{key}.npy")
    except KeyError:
        raise MocapFileError(f"no '{key}' array (a truth file holds {', '.join(KEYS)})", path) from None
    limit = max_file_bytes()
    if info.file_size > limit:  # declared by the archive: refused before anything is unpacked
        raise MocapFileError(
            f"'{key}' would unpack to {info.file_size / 2**20:.1f} MiB, over the limit of "
            f"{limit / 2**20:.0f} MiB (set WOMBAT_MAX_FILE_MB to raise it)",
            path,
        )
    with archive.open(info) as member:
        version = npy_format.read_magic(member)
        if version not in _HEADER_READERS:
            raise MocapFileError(f"'{key}': unsupported .npy version {version}", path)
        shape, _, dtype = _HEADER_READERS[version](member)
    if dtype.hasobject:
        raise MocapFileError(f"'{key}' holds Python objects (pickled data), which are not loaded", path)
    if math.prod(shape) * dtype.itemsize > info.file_size:
        raise MocapFileError(f"'{key}': the header promises more data than the archive holds", path)
    if key == "joints" and len(shape) == 3:
        check_motion_size(shape[0], shape[1], path)
    with archive.open(info) as member:
        return npy_format.read_array(member, allow_pickle=False)


def load_truth_npz(path: str | Path) -> MotionData:
    """Read a joint ground-truth file.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file.

    Returns
    -------
    MotionData
        ``kind="skeleton"``, ``parents=None``, the names and fps of the file.

    Raises
    ------
    MocapFileError
        When the file cannot be read (missing, not a regular file, over the size
        limit), is not an ``.npz`` archive, lacks an array, holds pickled objects,
        declares entries or arrays larger than the limits, or has arrays of the
        wrong shape, type or range.
    """
    path = Path(path)
    data = read_regular_bytes(path, MocapFileError, "truth file")
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            joints, names, fps = (_read_member(archive, key, path) for key in KEYS)
    except MocapFileError:
        raise
    except zipfile.BadZipFile as exc:
        raise MocapFileError(f"not an .npz (zip) archive, or a damaged one ({exc})", path) from exc
    except _ARCHIVE_ERRORS as exc:
        raise MocapFileError(f"damaged .npz archive ({type(exc).__name__}: {exc})", path) from exc
    if joints.dtype.kind not in "fiu":
        raise MocapFileError(f"joints must be numbers, found dtype {joints.dtype}", path)
    if names.dtype.kind != "U":
        raise MocapFileError(f"names must be unicode strings, found dtype {names.dtype}", path)
    if fps.dtype.kind not in "fiu" or fps.size != 1:
        raise MocapFileError(f"fps must be one number, found dtype {fps.dtype} shape {fps.shape}", path)
    joints = joints.astype(np.float64)
    fps = float(fps.reshape(()))
    _check(joints, names, fps, lambda message: MocapFileError(message, path))
    return MotionData(joints, tuple(names.tolist()), fps, None, str(path), "skeleton")
