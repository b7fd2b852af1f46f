"""The plain ``.npz`` interchange format for volume sequences, and conversion to/from HDF5.

Keys (DESIGN.md, "Interchange formats"):

``occupancy``
    ``(T, X, Y, Z)`` uint8 (0/1; any non-zero value reads as occupied) or
    bool; axes frame, world x, y, z.
``origin``
    ``(3,)`` world position in metres of the centre of voxel ``(0, 0, 0)``.
``voxel_size``
    scalar, metres, positive.
``fps``
    scalar, frames per second, positive.

Other keys are ignored. Files are those :func:`numpy.savez` /
:func:`numpy.savez_compressed` write, and :func:`save_npz_volumes` writes
such a file (compressed) that :func:`numpy.load` reads.

Reading and writing stream the occupancy frame by frame through the zip
member instead of going through :func:`numpy.load` / ``savez``: converting a
long recording (1000 frames of 125 x 125 x 110 voxels are 1.7 GB raw) then
holds one frame, not the whole sequence. Only the ``.npy`` headers are parsed
by numpy (:func:`numpy.lib.format.read_array_header_1_0`, a literal parser);
the data are read with :func:`numpy.frombuffer`, so nothing is ever
unpickled — an object array is refused ("pickled objects are not allowed")
exactly as ``np.load(..., allow_pickle=False)`` would refuse it. Every
problem raises :class:`core.errors.VolumeFileError` naming the file.

Bounded reads: every size is checked against the ``.npy`` header before
anything is allocated. A frame may hold at most
:func:`core.volume.grid.max_voxels` voxels (64 million by default;
``WOMBAT_MAX_VOXELS`` or the ``max_voxels`` argument raise it); a
Fortran-order occupancy, whose frames are interleaved, is read whole and so
must fit that cap as a whole; ``origin``, ``voxel_size`` and ``fps`` must
declare 3, 1 and 1 values before they are read. The voxel size must lie in
1 mm .. 1 m, the frame rate in 0.1 .. 10000 frames per second.

Three ways to read: :func:`load_npz_volumes` holds the whole ``(T, X, Y, Z)``
array (refused over ``max_total_voxels``, 2**30 by default);
:class:`NpzFrames` — what the tracker and the workbench use — streams the
file once and keeps each frame bit-packed and deflated in memory (a 2 cm
body frame of 917,280 voxels takes about 3 kB; no frame takes more than
``X*Y*Z/8`` bytes and a few), unpacking one on demand; the conversions
stream through.
"""

from __future__ import annotations

import lzma
import math
import struct
import zipfile
import zlib
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from core.errors import VolumeFileError
from core.fileio import check_regular_file
from core.volume.grid import (
    GridError,
    GridSpec,
    VoxelGrid,
    frame_occupancy,
    max_voxels,
    positive_float,
    sane_fps,
    sane_voxel_size,
    voxel_limit_message,
)
from core.volume.sequence import AtomicReplace, VolumeSequence, VolumeSequenceWriter

REQUIRED_KEYS = ("occupancy", "origin", "voxel_size", "fps")
#: Default cap on the voxels :func:`load_npz_volumes` holds in memory at once (all frames): 2**30,
#: 1 GiB of bool; its ``max_total_voxels`` argument raises it. :class:`NpzFrames` has no such cap.
DEFAULT_MAX_TOTAL_VOXELS = 2**30

#: What zipfile, zlib and numpy's header parser raise on damaged archives.
_ZIP_ERRORS = (
    OSError,
    EOFError,
    zipfile.BadZipFile,
    zlib.error,
    lzma.LZMAError,
    NotImplementedError,
    RuntimeError,
    struct.error,
    ValueError,
    OverflowError,
    KeyError,
    MemoryError,
)


@contextmanager
def _damage(path: Path, what: str):
    """Turn the low-level errors of reading a damaged archive into VolumeFileError."""
    try:
        yield
    except VolumeFileError:
        raise
    except _ZIP_ERRORS as e:
        raise VolumeFileError(f"{what} ({type(e).__name__}: {e})", path) from None


@dataclass(frozen=True, eq=False)
class NpzVolumes:
    """A plain volume sequence loaded into memory.

    Attributes
    ----------
    occupancy : (T, X, Y, Z) bool ndarray
    spec : GridSpec
        The grid of every frame.
    fps : float
        Frames per second.
    """

    occupancy: np.ndarray
    spec: GridSpec
    fps: float

    def __len__(self) -> int:
        return self.occupancy.shape[0]

    def frame(self, k: int) -> VoxelGrid:
        """Frame ``k`` as a :class:`VoxelGrid` (sharing this object's memory)."""
        return VoxelGrid.from_spec(self.spec, self.occupancy[k])


class _NpzReader:
    """An open, validated volume ``.npz`` whose occupancy is read frame by frame.

    Opening reads the small arrays and the occupancy header and checks them
    (frames over ``max_voxels`` voxels are refused before anything is read);
    :meth:`frames` then streams the occupancy data.
    """

    def __init__(self, path, max_voxels: int | None = None):
        self.path = Path(path)
        self.max_voxels = _limit(max_voxels)
        check_regular_file(self.path, VolumeFileError, "file")  # a FIFO would block the zip reader
        with _damage(self.path, "not a readable .npz file (a zip archive of .npy arrays)"):
            self._zip = zipfile.ZipFile(self.path)
        try:
            with _damage(self.path, "damaged .npz archive"):
                self._read_header()
        except BaseException:
            self._zip.close()
            raise

    def _read_header(self) -> None:
        """Index the members, check the keys, read origin, voxel_size, fps and the occupancy header."""
        self._members: dict[str, zipfile.ZipInfo] = {}
        for info in self._zip.infolist():
            key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
            if key in self._members:
                raise VolumeFileError(f"key '{key}' appears twice", self.path)
            self._members[key] = info
        missing = [k for k in REQUIRED_KEYS if k not in self._members]
        if missing:
            raise VolumeFileError(
                f"missing key(s) {', '.join(repr(k) for k in missing)}; a volume .npz needs {', '.join(REQUIRED_KEYS)}",
                self.path,
            )
        origin = self._numbers("origin", 3)
        if origin.shape != (3,):
            raise VolumeFileError(f"'origin' must have shape (3,), got {origin.shape}", self.path)
        voxel_size = self._scalar("voxel_size", sane_voxel_size)
        self.fps = self._scalar("fps", sane_fps)

        fh, shape, fortran, dtype = self._open("occupancy")
        fh.close()
        if dtype not in (np.uint8, np.bool_):
            raise VolumeFileError(f"'occupancy' must be uint8 (0/1) or bool, got {dtype}", self.path)
        if len(shape) != 4:
            raise VolumeFileError(f"'occupancy' must be 4-D (T, X, Y, Z), got shape {shape}", self.path)
        try:
            self.spec = GridSpec(shape[1:], origin, voxel_size)
        except GridError as e:
            raise VolumeFileError(f"invalid grid: {e}", self.path) from None
        problem = voxel_limit_message(self.spec.shape, self.max_voxels)
        if problem:
            raise VolumeFileError(f"'occupancy' declares {problem}", self.path)
        self.n_frames = shape[0]
        if fortran and self.n_frames * self.spec.n_voxels > self.max_voxels:
            raise VolumeFileError(
                f"'occupancy' is stored in Fortran order, so its {self.n_frames} frames must be read whole: "
                f"{self.n_frames * self.spec.n_voxels:,} voxels, over the limit of {self.max_voxels:,} "
                f"(save it in C order, e.g. np.ascontiguousarray, or set WOMBAT_MAX_VOXELS)",
                self.path,
            )

    def _open(self, key: str):
        """Open member ``key`` after its header: ``(stream, shape, fortran_order, dtype)``."""
        info = self._members[key]
        fh = self._zip.open(info)
        try:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                raise VolumeFileError(f"'{key}' is a .npy of version {version}, expected 1.0 or 2.0", self.path)
            if dtype.hasobject:
                raise VolumeFileError(f"'{key}' holds Python objects: pickled objects are not allowed", self.path)
            if any(n < 0 for n in shape):
                raise VolumeFileError(f"'{key}' has a negative dimension in its shape {shape}", self.path)
            nbytes = math.prod(shape) * dtype.itemsize
            if nbytes > info.file_size:
                raise VolumeFileError(
                    f"'{key}' is truncated: shape {shape} of {dtype} needs {nbytes} bytes, "
                    f"the archive holds {info.file_size}",
                    self.path,
                )
        except BaseException:
            fh.close()
            raise
        return fh, shape, fortran, dtype

    def _read_exactly(self, fh, nbytes: int, key: str) -> bytes:
        """The next ``nbytes`` of member ``key``; fewer is an error."""
        data = fh.read(nbytes)
        if len(data) != nbytes:
            raise VolumeFileError(f"'{key}' is truncated", self.path)
        return data

    def _finish(self, fh, key: str) -> None:
        """Check that ``key``'s data end here; reaching the end also verifies the zip CRC."""
        if fh.read(1):
            raise VolumeFileError(f"'{key}' holds more data than its shape", self.path)

    def _numbers(self, key: str, size: int) -> np.ndarray:
        """Small real-valued member ``key`` of ``size`` values as a float64 array, checked finite.

        The size is checked on the header, before the data are read.
        """
        fh, shape, fortran, dtype = self._open(key)
        with fh:
            if dtype.kind not in "iuf":
                raise VolumeFileError(f"'{key}' must be real numbers, got {dtype}", self.path)
            count = math.prod(shape)
            if count != size:
                raise VolumeFileError(
                    f"'{key}' must {'be a single number' if size == 1 else f'have shape ({size},)'}, got shape {shape}",
                    self.path,
                )
            data = self._read_exactly(fh, count * dtype.itemsize, key)
            self._finish(fh, key)
        a = np.frombuffer(data, dtype=dtype, count=count).reshape(shape, order="F" if fortran else "C")
        a = a.astype(np.float64)
        if not np.all(np.isfinite(a)):
            raise VolumeFileError(f"'{key}' must be finite, got {a.tolist()}", self.path)
        return a

    def _scalar(self, key: str, sane) -> float:
        """Member ``key`` as one number (any shape of size 1) that ``sane`` (a grid check) accepts."""
        value = float(self._numbers(key, 1).reshape(()))
        problem = sane(value, f"'{key}'")
        if problem:
            raise VolumeFileError(problem, self.path)
        return value

    def frames(self) -> Iterator[np.ndarray]:
        """The occupancy frames in order, each a fresh ``(X, Y, Z)`` bool array.

        The zip checksum is verified once the last frame has been consumed, so
        a consumer that needs every frame (load, import) sees damage as an
        error before it finishes.
        """
        with _damage(self.path, "the occupancy data are damaged"):
            fh, shape, fortran, dtype = self._open("occupancy")
            with fh:
                frame_bytes = math.prod(self.spec.shape) * dtype.itemsize
                if fortran:  # frames are interleaved on disk: read the whole array
                    data = self._read_exactly(fh, frame_bytes * self.n_frames, "occupancy")
                    self._finish(fh, "occupancy")
                    all_frames = np.frombuffer(data, np.uint8).reshape(shape, order="F")
                    for k in range(self.n_frames):
                        yield all_frames[k] != 0
                    return
                for _ in range(self.n_frames):
                    data = self._read_exactly(fh, frame_bytes, "occupancy")
                    yield np.frombuffer(data, np.uint8).reshape(self.spec.shape) != 0
                self._finish(fh, "occupancy")

    def close(self) -> None:
        self._zip.close()

    def __enter__(self) -> "_NpzReader":
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()


def _limit(value) -> int:
    """The cap on voxels per frame for a ``max_voxels`` argument (whose name hides the function's)."""
    return max_voxels(value)


class NpzFrames:
    """A plain volume ``.npz`` read once, its frames kept packed in memory, one unpacked on demand.

    Opening streams the occupancy frame by frame (never the whole array: see
    the module docstring), validating it all — a damaged file fails here, not
    half-way through a run — and keeps each frame bit-packed and deflated, and
    how many voxels it has occupied.

    Parameters
    ----------
    path : str or os.PathLike
    max_voxels : int, optional
        The cap on voxels per frame (default :func:`core.volume.grid.max_voxels`).

    Attributes
    ----------
    path : Path
    spec : GridSpec
    fps : float
    counts : (T,) int64 ndarray
        Occupied voxels of each frame.
    """

    def __init__(self, path, max_voxels: int | None = None):
        with _NpzReader(path, max_voxels) as src:
            self.path, self.spec, self.fps = src.path, src.spec, src.fps
            packed, counts = [], []
            for frame in src.frames():
                counts.append(int(np.count_nonzero(frame)))
                packed.append(zlib.compress(np.packbits(frame).tobytes(), 1))
        self._packed = packed
        self.counts = np.asarray(counts, dtype=np.int64)

    def __len__(self) -> int:
        return len(self._packed)

    def frame(self, k: int) -> VoxelGrid:
        """Frame ``k`` (negative counts from the end) as a :class:`VoxelGrid` of its own memory."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise TypeError(f"frame index must be an integer, got {type(k).__name__}")
        bits = np.frombuffer(zlib.decompress(self._packed[k]), np.uint8)
        occ = np.unpackbits(bits, count=self.spec.n_voxels).view(bool).reshape(self.spec.shape)
        return VoxelGrid.from_spec(self.spec, occ)

    def first_occupied(self, start: int = 0, stop: int | None = None) -> int | None:
        """The first frame in ``start .. stop - 1`` with an occupied voxel, or None when all are empty."""
        hit = np.flatnonzero(self.counts[max(0, int(start)) : stop])
        return None if len(hit) == 0 else int(hit[0]) + max(0, int(start))

    def close(self) -> None:
        """Nothing to close (the file was read at opening); for symmetry with VolumeSequence."""

    def __enter__(self) -> "NpzFrames":
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()

    def __repr__(self):
        return f"NpzFrames({str(self.path)!r}, frames={len(self)}, spec={self.spec}, fps={self.fps})"


def load_npz_volumes(
    path, max_voxels: int | None = None, max_total_voxels: int = DEFAULT_MAX_TOTAL_VOXELS
) -> NpzVolumes:
    """Load and validate a plain volume ``.npz``, all its frames in one array.

    Parameters
    ----------
    path : str or os.PathLike
    max_voxels : int, optional
        The cap on voxels per frame (default :func:`core.volume.grid.max_voxels`).
    max_total_voxels : int
        The cap on the voxels of all frames together (default 2**30, 1 GiB of
        bool), checked on the header before the array is allocated; use
        :class:`NpzFrames` for long sequences.

    Returns
    -------
    NpzVolumes
        ``occupancy (T, X, Y, Z)`` bool, ``spec``, ``fps``.

    Raises
    ------
    VolumeFileError
        Missing file or key, not a regular file, not a zip archive, damaged or
        truncated data, object (pickled) arrays, occupancy not 4-D uint8/bool
        or over the limits, origin not 3 finite numbers, voxel size or fps
        not a sane positive number.
    """
    with _NpzReader(path, max_voxels) as src:
        total = src.n_frames * src.spec.n_voxels
        if total > max_total_voxels:
            raise VolumeFileError(
                f"'occupancy' declares {src.n_frames} frames of {src.spec.n_voxels:,} voxels, "
                f"{total:,} in all, over the limit of {max_total_voxels:,} voxels held at once "
                f"(pass max_total_voxels= to raise it, or read it with NpzFrames)",
                src.path,
            )
        occ = np.empty((src.n_frames, *src.spec.shape), dtype=bool)
        for k, frame in enumerate(src.frames()):
            occ[k] = frame
        return NpzVolumes(occ, src.spec, src.fps)


def save_npz_volumes(path, frames, spec: GridSpec, fps: float, max_voxels: int | None = None) -> None:
    """Save frames as a compressed plain volume ``.npz``, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Created or replaced only once every frame is written (temporary file
        in the same folder, then rename).
    frames : (T, X, Y, Z) array_like, or an iterable of (X, Y, Z) arrays / VoxelGrids
        Bool or 0/1 integers on ``spec``. Something with ``len()`` (an array,
        a list, a :class:`~core.volume.sequence.VolumeSequence`) is streamed
        one frame at a time; a bare iterator is collected into a list first.
    spec : GridSpec
        The grid of every frame.
    fps : float
        Frames per second, positive.

    max_voxels : int, optional
        The cap on voxels per frame (default :func:`core.volume.grid.max_voxels`):
        a file the reader would refuse is not written.

    Notes
    -----
    ``occupancy`` is stored as uint8 0/1 (deflate-compressed, as
    :func:`numpy.savez_compressed` does); ``origin`` ``(3,)``, ``voxel_size``
    and ``fps`` as float64.
    """
    if not isinstance(spec, GridSpec):
        raise GridError(f"spec must be a GridSpec, got {type(spec).__name__}")
    fps = positive_float(fps, "fps")
    problem = sane_voxel_size(spec.voxel_size) or voxel_limit_message(spec.shape, _limit(max_voxels)) or sane_fps(fps)
    if problem:
        raise GridError(problem)
    if not hasattr(frames, "__len__"):
        frames = list(frames)
    n = len(frames)
    with AtomicReplace(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
        with zf.open("occupancy.npy", "w", force_zip64=True) as fh:
            np.lib.format.write_array_header_1_0(
                fh, {"descr": "|u1", "fortran_order": False, "shape": (n, *spec.shape)}
            )
            written = 0
            for frame in frames:
                if written == n:
                    raise ValueError(f"frames yielded more than its len() of {n}")
                fh.write(np.ascontiguousarray(frame_occupancy(frame, spec)).view(np.uint8).reshape(-1))
                written += 1
            if written != n:
                raise ValueError(f"frames yielded {written} frames, but its len() is {n}")
        for key, value in (
            ("origin", np.asarray(spec.origin, dtype=np.float64)),
            ("voxel_size", np.float64(spec.voxel_size)),
            ("fps", np.float64(fps)),
        ):
            with zf.open(f"{key}.npy", "w") as fh:
                np.lib.format.write_array(fh, np.asarray(value), allow_pickle=False)


def import_npz_to_sequence(npz_path, seq_path, metadata: dict | None = None, max_voxels: int | None = None) -> int:
    """Convert a plain volume ``.npz`` into the project's HDF5 sequence, frame by frame.

    Parameters
    ----------
    npz_path : str or os.PathLike
        The source (validated as by :func:`load_npz_volumes`).
    seq_path : str or os.PathLike
        The ``.h5`` to create or replace (atomically: nothing is left there if
        the source turns out damaged half-way).
    metadata : dict, optional
        Stored as the sequence's metadata, as given.
    max_voxels : int, optional
        The cap on voxels per frame (default :func:`core.volume.grid.max_voxels`).

    Returns
    -------
    int
        The number of frames written.
    """
    with (
        _NpzReader(npz_path, max_voxels) as src,
        VolumeSequenceWriter(seq_path, src.spec, src.fps, metadata, max_voxels=max_voxels) as dst,
    ):
        dst.extend(src.frames())
        return len(dst)


def export_sequence_to_npz(seq_path, npz_path, max_voxels: int | None = None) -> int:
    """Convert an HDF5 volume sequence into a plain compressed ``.npz``, frame by frame.

    The sequence's metadata has no place in the plain format and is not
    exported. Returns the number of frames written. ``max_voxels``: the cap on
    voxels per frame (default :func:`core.volume.grid.max_voxels`).
    """
    with VolumeSequence(seq_path, max_voxels=max_voxels) as seq:
        save_npz_volumes(npz_path, seq, seq.spec, seq.fps, max_voxels=max_voxels)
        return len(seq)
