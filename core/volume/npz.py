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
from core.volume.grid import GridError, GridSpec, VoxelGrid, frame_occupancy, positive_float
from core.volume.sequence import AtomicReplace, VolumeSequence, VolumeSequenceWriter

REQUIRED_KEYS = ("occupancy", "origin", "voxel_size", "fps")

#: What zipfile, zlib and numpy's header parser raise on damaged archives.
_ZIP_ERRORS = (OSError, EOFError, zipfile.BadZipFile, zlib.error, lzma.LZMAError, NotImplementedError,
               RuntimeError, struct.error, ValueError, OverflowError, KeyError, MemoryError)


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

    Opening reads the small arrays and the occupancy header and checks them;
    :meth:`frames` then streams the occupancy data.
    """

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise VolumeFileError("no such file", self.path)
        if not self.path.is_file():
            raise VolumeFileError("is not a file", self.path)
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
            raise VolumeFileError(f"missing key(s) {', '.join(repr(k) for k in missing)}; a volume .npz needs "
                                  f"{', '.join(REQUIRED_KEYS)}", self.path)
        origin = self._numbers("origin")
        if origin.shape != (3,):
            raise VolumeFileError(f"'origin' must have shape (3,), got {origin.shape}", self.path)
        voxel_size = self._scalar("voxel_size", "metres")
        self.fps = self._scalar("fps", "frames per second")

        fh, shape, _, dtype = self._open("occupancy")
        fh.close()
        if dtype not in (np.uint8, np.bool_):
            raise VolumeFileError(f"'occupancy' must be uint8 (0/1) or bool, got {dtype}", self.path)
        if len(shape) != 4:
            raise VolumeFileError(f"'occupancy' must be 4-D (T, X, Y, Z), got shape {shape}", self.path)
        try:
            self.spec = GridSpec(shape[1:], origin, voxel_size)
        except GridError as e:
            raise VolumeFileError(f"invalid grid: {e}", self.path) from None
        self.n_frames = shape[0]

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
                raise VolumeFileError(f"'{key}' is truncated: shape {shape} of {dtype} needs {nbytes} bytes, "
                                      f"the archive holds {info.file_size}", self.path)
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

    def _numbers(self, key: str) -> np.ndarray:
        """Small real-valued member ``key`` as a float64 array, checked finite."""
        fh, shape, fortran, dtype = self._open(key)
        with fh:
            if dtype.kind not in "iuf":
                raise VolumeFileError(f"'{key}' must be real numbers, got {dtype}", self.path)
            count = math.prod(shape)
            data = self._read_exactly(fh, count * dtype.itemsize, key)
            self._finish(fh, key)
        a = np.frombuffer(data, dtype=dtype, count=count).reshape(shape, order="F" if fortran else "C")
        a = a.astype(np.float64)
        if not np.all(np.isfinite(a)):
            raise VolumeFileError(f"'{key}' must be finite, got {a.tolist()}", self.path)
        return a

    def _scalar(self, key: str, unit: str) -> float:
        """Member ``key`` as one finite positive number (any shape of size 1)."""
        a = self._numbers(key)
        if a.size != 1:
            raise VolumeFileError(f"'{key}' must be a single number, got shape {a.shape}", self.path)
        value = float(a.reshape(()))
        if value <= 0:
            raise VolumeFileError(f"'{key}' must be positive ({unit}), got {value}", self.path)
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


def load_npz_volumes(path) -> NpzVolumes:
    """Load and validate a plain volume ``.npz``.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    NpzVolumes
        ``occupancy (T, X, Y, Z)`` bool, ``spec``, ``fps``.

    Raises
    ------
    VolumeFileError
        Missing file or key, not a zip archive, damaged or truncated data,
        object (pickled) arrays, occupancy not 4-D uint8/bool, origin not 3
        finite numbers, voxel size or fps not a positive number.
    """
    with _NpzReader(path) as src:
        occ = np.empty((src.n_frames, *src.spec.shape), dtype=bool)
        for k, frame in enumerate(src.frames()):
            occ[k] = frame
        return NpzVolumes(occ, src.spec, src.fps)


def save_npz_volumes(path, frames, spec: GridSpec, fps: float) -> None:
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

    Notes
    -----
    ``occupancy`` is stored as uint8 0/1 (deflate-compressed, as
    :func:`numpy.savez_compressed` does); ``origin`` ``(3,)``, ``voxel_size``
    and ``fps`` as float64.
    """
    if not isinstance(spec, GridSpec):
        raise GridError(f"spec must be a GridSpec, got {type(spec).__name__}")
    fps = positive_float(fps, "fps")
    if not hasattr(frames, "__len__"):
        frames = list(frames)
    n = len(frames)
    with AtomicReplace(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
        with zf.open("occupancy.npy", "w", force_zip64=True) as fh:
            np.lib.format.write_array_header_1_0(
                fh, {"descr": "|u1", "fortran_order": False, "shape": (n, *spec.shape)})
            written = 0
            for frame in frames:
                if written == n:
                    raise ValueError(f"frames yielded more than its len() of {n}")
                fh.write(np.ascontiguousarray(frame_occupancy(frame, spec)).view(np.uint8).reshape(-1))
                written += 1
            if written != n:
                raise ValueError(f"frames yielded {written} frames, but its len() is {n}")
        for key, value in (("origin", np.asarray(spec.origin, dtype=np.float64)),
                           ("voxel_size", np.float64(spec.voxel_size)), ("fps", np.float64(fps))):
            with zf.open(f"{key}.npy", "w") as fh:
                np.lib.format.write_array(fh, np.asarray(value), allow_pickle=False)


def import_npz_to_sequence(npz_path, seq_path, metadata: dict | None = None) -> int:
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

    Returns
    -------
    int
        The number of frames written.
    """
    with _NpzReader(npz_path) as src, VolumeSequenceWriter(seq_path, src.spec, src.fps, metadata) as dst:
        dst.extend(src.frames())
        return len(dst)


def export_sequence_to_npz(seq_path, npz_path) -> int:
    """Convert an HDF5 volume sequence into a plain compressed ``.npz``, frame by frame.

    The sequence's metadata has no place in the plain format and is not
    exported. Returns the number of frames written.
    """
    with VolumeSequence(seq_path) as seq:
        save_npz_volumes(npz_path, seq, seq.spec, seq.fps)
        return len(seq)
