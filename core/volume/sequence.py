"""The project's own on-disk volume sequence: HDF5, one compressed chunk per frame.

Long recordings (thousands of frames of ``125 x 125 x 110`` voxels) are written
frame by frame and read back one frame at a time, never all at once.

File layout (format ``"wombat-volume-sequence"``, version 1)
------------------------------------------------------------
dataset ``/occupancy``
    ``(T, X, Y, Z)`` uint8, 0 or 1 (readers also accept HDF5 bool and treat
    any non-zero value as occupied); axes frame, world x, y, z. Resizable
    along ``T``; chunked ``(1, X, Y, Z)`` — one frame per chunk — or, for a
    frame over :data:`MAX_CHUNK_BYTES`, ``(1, X, Y, z)`` z-slabs, so that
    reading frame ``k`` touches only frame ``k``'s chunks. Compressed with gzip
    level 4 and protected by a Fletcher-32 checksum per chunk.
root attributes
    ``format`` (str), ``version`` (int64), ``origin`` ``(3,)`` float64 metres
    (centre of voxel ``(0, 0, 0)``), ``voxel_size`` float64 metres, ``fps``
    float64 frames per second, ``metadata`` (str): a JSON object, free-form
    (cameras, provenance, command line, ...). Strings are fixed-length UTF-8
    (see "Safety"). The file uses the HDF5 1.8 object formats (``libver``
    ``v108``), which allow attributes over 64 KiB.

Why gzip level 4? Measured on the default body (:mod:`core.model.default`)
walking in place (:func:`core.model.motion.synthetic_walk`, speed 0),
rasterised at 2 cm into 125 x 125 x 110 voxels (2.5 x 2.5 x 2.2 m), 300
frames, one chunk per frame; "SfS-like" = the same dilated by one voxel plus
0.2 % random ghost voxels, closer to shape-from-silhouette output. Per frame:
file size, write time, read time of a random frame (median of 300); a 2-core
build machine, h5py 3.16 / HDF5 2.0::

    filter        clean: KiB  write ms  read ms    SfS-like: KiB  write ms  read ms
    none              1678.6      1.2     0.41            1678.6      5.3     0.41
    lzf                 22.9      2.4     2.03              31.4      3.5     2.56
    gzip 1              10.3      3.2     0.97              23.3      4.0     1.45
    gzip 4               3.9      5.8     1.45              14.0      7.9     1.63
    gzip 9               3.0     10.7     1.88               8.7     25.9     1.54
    gzip 4 + fl32        3.9      6.1     1.55              14.0      6.0     1.62

lzf is 2-6 times larger than gzip and, on these sparse binary frames, slower
to read; gzip 4 is 120-430 times smaller than raw (a 1000-frame recording:
4-14 MB instead of 1.7 GB), reads a frame in under 2 ms and writes well above
100 frames/s; gzip 1 is 1.7-2.6 times larger for little gain in speed, gzip 9
saves little more at several times the write cost. The Fletcher-32 checksum
costs nothing measurable and makes a damaged chunk an error instead of wrong
voxels. Through this module (bool conversion included) frame 0 and frame
299 both read in about 2.5 ms.

Safety: files are opened read-only; a dataset that lives in another file
(external link, external storage, virtual dataset) or that needs a filter
other than HDF5's built-in ones and lzf is refused before any data is read,
so no filter plugin is ever loaded. Variable-length attributes are refused
without being read: their values live in HDF5's global heap, and one
mutated byte there (an object's size) made libhdf5 2.0 spin at 100 % CPU
without end while this reader was fuzzed.
Every problem with a file raises :class:`core.errors.VolumeFileError` naming
the file.

Bounded reads: the declared shape is checked before anything is allocated. A
frame may hold at most :func:`core.volume.grid.max_voxels` voxels (64 million
by default; ``WOMBAT_MAX_VOXELS`` or the ``max_voxels`` argument raise it), a
chunk no more than that many bytes, and every frame the file declares must be
stored in it: HDF5 reads a chunk that was never written as zeros, so a file of
a few hundred bytes could otherwise declare thousands of huge, empty frames.
The voxel size must lie in 1 mm .. 1 m and the frame rate in 0.1 .. 10000
frames per second (:data:`core.volume.grid.MIN_VOXEL_SIZE` and its siblings);
the writer refuses what the reader would refuse.

Saving is atomic (DESIGN.md "Saving"): :class:`VolumeSequenceWriter` writes
``.<name>.tmp-XXXXXXXX`` in the target's folder and renames it onto the target
only when the ``with`` block ends without an exception.
"""

from __future__ import annotations

import json
import math
import os
import secrets
from pathlib import Path

import h5py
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

FORMAT_NAME = "wombat-volume-sequence"
FORMAT_VERSION = 1
#: Frames larger than this (bytes, uncompressed) are chunked in z-slabs of at most this size.
MAX_CHUNK_BYTES = 4 * 1024 * 1024
COMPRESSION = "gzip"
COMPRESSION_LEVEL = 4

#: HDF5 filters a reader accepts: deflate, shuffle, fletcher32, szip, nbit, scale-offset
#: (all built into libhdf5) and lzf (built into h5py); anything else would load a plugin.
_SAFE_FILTERS = frozenset({1, 2, 3, 4, 5, 6, 32000})
#: What h5py raises on damaged files (OSError mostly; the others from odd low-level states).
_H5_ERRORS = (OSError, RuntimeError, KeyError, ValueError, TypeError, MemoryError)


def _fsync(path) -> None:
    """Flush a file's (or folder's) data to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class AtomicReplace:
    """A temporary file next to ``path`` that replaces ``path`` when committed.

    Usage: ``with AtomicReplace(path) as tmp: write(tmp)`` — on a normal exit
    the temporary file is flushed to disk and renamed onto ``path``; on an
    exception it is removed and ``path`` is left as it was. The temporary file
    is ``.<name>.tmp-<random hex>`` in ``path``'s folder (the same file
    system, so the rename is atomic), created with the usual permissions.

    Parameters
    ----------
    path : str or os.PathLike
        The file to (re)place; its folder must exist.

    Raises
    ------
    VolumeFileError
        The temporary file cannot be created, or the rename fails.
    """

    def __init__(self, path):
        self.path = Path(path)
        for _ in range(100):
            tmp = self.path.with_name(f".{self.path.name}.tmp-{secrets.token_hex(4)}")
            try:
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
                break
            except FileExistsError:
                continue
            except OSError as e:
                raise VolumeFileError(f"cannot create a file in this folder ({e.strerror})", self.path) from e
        else:  # pragma: no cover - 100 collisions of 32 random bits
            raise VolumeFileError("cannot find a free temporary file name", self.path)
        self.tmp = tmp
        self._done = False

    def commit(self) -> None:
        """Flush the temporary file to disk and rename it onto the target."""
        try:
            _fsync(self.tmp)
            os.replace(self.tmp, self.path)
        except OSError as e:
            self.discard()
            raise VolumeFileError(f"cannot be written ({e.strerror})", self.path) from e
        self._done = True
        try:  # make the rename itself durable (POSIX; folders cannot be opened everywhere)
            _fsync(self.path.parent)
        except OSError:
            pass

    def discard(self) -> None:
        """Remove the temporary file (where possible) unless it was committed."""
        if not self._done:
            self._done = True
            try:
                os.unlink(self.tmp)
            except OSError:
                pass

    def __enter__(self) -> Path:
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
        else:
            self.discard()


def chunk_shape(shape) -> tuple[int, int, int, int]:
    """HDF5 chunk ``(1, X, Y, z)`` for frames of ``shape (X, Y, Z)``: a frame, or z-slabs of a large one."""
    X, Y, Z = shape
    return 1, X, Y, max(1, min(Z, MAX_CHUNK_BYTES // (X * Y)))


class VolumeSequenceWriter:
    """Write a volume sequence frame by frame, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.h5`` file to create or replace (only once the ``with`` block
        ends without an exception).
    spec : GridSpec
        The grid every frame is on.
    fps : float
        Frames per second, positive.
    metadata : dict, optional
        Free-form, JSON-serialisable (str keys; lists, not arrays), stored as
        the ``metadata`` attribute: cameras, provenance, command line, ...
    max_voxels : int, optional
        The cap on voxels per frame (default :func:`core.volume.grid.max_voxels`):
        a file the reader would refuse is not written.

    Examples
    --------
    >>> with VolumeSequenceWriter("walk.h5", spec, fps=50.0, metadata={"subject": "S1"}) as w:
    ...     for occupancy in frames:        # (X, Y, Z) bool arrays or VoxelGrids
    ...         w.append(occupancy)          # doctest: +SKIP

    Only the frame being written is held in memory.
    """

    def __init__(self, path, spec: GridSpec, fps: float, metadata: dict | None = None, max_voxels: int | None = None):
        if not isinstance(spec, GridSpec):
            raise GridError(f"spec must be a GridSpec, got {type(spec).__name__}")
        problem = (
            sane_voxel_size(spec.voxel_size)
            or voxel_limit_message(spec.shape, _limit(max_voxels))
            or sane_fps(positive_float(fps, "fps"))
        )
        if problem:
            raise GridError(problem)
        metadata = {} if metadata is None else metadata
        if not isinstance(metadata, dict):
            raise GridError(f"metadata must be a dict, got {type(metadata).__name__}")
        try:
            self._metadata_json = json.dumps(metadata, allow_nan=False, ensure_ascii=False)
        except (TypeError, ValueError) as e:
            raise GridError(f"metadata must be JSON-serialisable (use lists, not arrays): {e}") from None
        self.path = Path(path)
        self.spec = spec
        self.fps = positive_float(fps, "fps")
        self._target: AtomicReplace | None = None
        self._file: h5py.File | None = None
        self._ds = None

    def __enter__(self) -> "VolumeSequenceWriter":
        if self._target is not None:
            raise RuntimeError("a VolumeSequenceWriter can be entered only once")
        self._target = AtomicReplace(self.path)
        try:
            self._file = h5py.File(self._target.tmp, "w", libver=("v108", "latest"))
            a = self._file.attrs
            _set_text(a, "format", FORMAT_NAME)
            a["version"] = np.int64(FORMAT_VERSION)
            a["origin"] = np.asarray(self.spec.origin, dtype=np.float64)
            a["voxel_size"] = np.float64(self.spec.voxel_size)
            a["fps"] = np.float64(self.fps)
            _set_text(a, "metadata", self._metadata_json)
            X, Y, Z = self.spec.shape
            self._ds = self._file.create_dataset(
                "occupancy",
                shape=(0, X, Y, Z),
                maxshape=(None, X, Y, Z),
                dtype=np.uint8,
                chunks=chunk_shape(self.spec.shape),
                compression=COMPRESSION,
                compression_opts=COMPRESSION_LEVEL,
                fletcher32=True,
                track_times=False,
            )
        except BaseException as e:
            self._close_file()
            self._target.discard()
            if isinstance(e, OSError):
                raise VolumeFileError(f"cannot be written ({e})", self.path) from e
            raise
        return self

    def append(self, frame) -> None:
        """Write the next frame: a :class:`VoxelGrid` on ``spec`` or an ``(X, Y, Z)`` bool/0-1 array."""
        if self._ds is None:
            raise RuntimeError("use VolumeSequenceWriter in a with block; it is not open")
        occ = frame_occupancy(frame, self.spec)
        k = self._ds.shape[0]
        try:
            self._ds.resize(k + 1, axis=0)
            self._ds[k] = occ.view(np.uint8)
        except OSError as e:
            raise VolumeFileError(f"frame {k} cannot be written ({e})", self.path) from e

    def extend(self, frames) -> None:
        """:meth:`append` every frame of an iterable (a ``(T, X, Y, Z)`` array, a sequence, ...)."""
        for frame in frames:
            self.append(frame)

    def __len__(self) -> int:
        """Frames written so far."""
        return 0 if self._ds is None else self._ds.shape[0]

    def _close_file(self) -> None:
        """Close the temporary HDF5 file (idempotent)."""
        f, self._file, self._ds = self._file, None, None
        if f is not None:
            f.close()

    def __exit__(self, exc_type, exc, tb):
        try:
            try:
                self._close_file()
            except OSError as e:
                raise VolumeFileError(f"cannot be written ({e})", self.path) from e
            if exc_type is None:
                self._target.commit()
        finally:
            self._target.discard()


def _limit(value) -> int:
    """The cap on voxels per frame for a ``max_voxels`` argument (whose name hides the function's)."""
    return max_voxels(value)


def _open_hdf5(path: Path) -> h5py.File:
    """Open ``path`` read-only, turning every failure into a VolumeFileError.

    Anything but a regular file is refused first: libhdf5 would block for ever on a FIFO.
    """
    check_regular_file(path, VolumeFileError, "file")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        msg = str(e)
        if "truncated file" in msg:
            raise VolumeFileError(f"the HDF5 file is truncated ({msg})", path) from None
        if "signature not found" in msg:
            raise VolumeFileError("not an HDF5 file (a volume sequence must be HDF5)", path) from None
        raise VolumeFileError(f"cannot be opened as HDF5 ({msg})", path) from None


def _set_text(attrs, name: str, text: str) -> None:
    """Store ``text`` as a fixed-length UTF-8 string attribute (see :func:`_attr`)."""
    data = text.encode("utf-8")
    attrs.create(name, np.bytes_(data), dtype=h5py.string_dtype("utf-8", len(data)))


def _attr(attrs, name: str, path: Path):
    """The value of attribute ``name``, refusing variable-length types before reading them.

    Variable-length values (strings, sequences) live in HDF5's global heap,
    whose parser can hang on a damaged file; wombat writes only fixed-length
    values, so such an attribute is refused without being read.
    """
    if name not in attrs:
        raise VolumeFileError(f"missing attribute '{name}'; not a {FORMAT_NAME} file?", path)
    if attrs.get_id(name).dtype.hasobject:
        raise VolumeFileError(f"attribute '{name}' has a variable-length type; expected a fixed-length value", path)
    return attrs[name]


def _text_attr(attrs, name: str, path: Path) -> str:
    """Attribute ``name`` as text: a fixed-length UTF-8 string."""
    value = _attr(attrs, name, path)
    if not isinstance(value, bytes):  # np.bytes_ is a bytes subclass
        raise VolumeFileError(f"attribute '{name}' must be a string, got {type(value).__name__}", path)
    try:
        return value.decode("utf-8")
    except UnicodeDecodeError:
        raise VolumeFileError(f"attribute '{name}' is not UTF-8 text", path) from None


def _number_attr(attrs, name: str, path: Path, shape=()) -> np.ndarray:
    """Attribute ``name`` as finite float64 values of ``shape``."""
    value = np.asarray(_attr(attrs, name, path))
    if value.dtype.kind not in "iuf" or value.shape != shape:
        raise VolumeFileError(
            f"attribute '{name}' must be {'a number' if shape == () else f'{shape[0]} numbers'}, "
            f"got {value.dtype} of shape {value.shape}",
            path,
        )
    if not np.all(np.isfinite(value)):
        raise VolumeFileError(f"attribute '{name}' must be finite, got {value.tolist()}", path)
    return value.astype(np.float64)


def _check_stored(ds, path: Path, limit: int) -> None:
    """Refuse chunks over ``limit`` bytes and a dataset that declares more data than it stores.

    HDF5 returns the fill value for chunks that were never written, so a file can declare any number
    of frames it does not hold; the writer writes every chunk of every frame.
    """
    shape = tuple(int(n) for n in ds.shape)
    if math.prod(shape) == 0:
        return
    layout = ds.id.get_create_plist().get_layout()
    if layout == h5py.h5d.CHUNKED:
        chunks = tuple(int(n) for n in ds.chunks)
        chunk_bytes = math.prod(chunks) * ds.dtype.itemsize
        if chunk_bytes > limit:
            raise VolumeFileError(
                f"'occupancy' is stored in chunks {chunks} of {chunk_bytes:,} bytes, over the "
                f"limit of {limit:,} (set the environment variable WOMBAT_MAX_VOXELS to raise it)",
                path,
            )
        expected = math.prod(-(-n // c) for n, c in zip(shape, chunks))
        stored = int(ds.id.get_num_chunks())
        if stored < expected:
            raise VolumeFileError(
                f"'occupancy' declares {shape[0]} frames of {' x '.join(map(str, shape[1:]))} "
                f"voxels but stores only {stored} of its {expected} chunks (frames that were "
                f"never written would read as empty); refused",
                path,
            )
    else:
        needed = math.prod(shape) * ds.dtype.itemsize
        stored = int(ds.id.get_storage_size())
        if stored < needed:
            raise VolumeFileError(
                f"'occupancy' declares {shape[0]} frames of {' x '.join(map(str, shape[1:]))} "
                f"voxels ({needed:,} bytes) but stores {stored:,} bytes; refused",
                path,
            )


def _read_header(f: h5py.File, path: Path, limit: int):
    """Validate the layout of an open sequence file: ``(dataset, spec, fps, metadata)``."""
    attrs = f.attrs
    fmt = _text_attr(attrs, "format", path)
    if fmt != FORMAT_NAME:
        raise VolumeFileError(f"not a volume sequence: format is {fmt!r}, expected {FORMAT_NAME!r}", path)
    version = np.asarray(_attr(attrs, "version", path))
    if version.shape != () or version.dtype.kind not in "iu":
        raise VolumeFileError(f"attribute 'version' must be an integer, got {version.dtype} {version.shape}", path)
    if int(version) != FORMAT_VERSION:
        raise VolumeFileError(
            f"format version {int(version)} is not supported (this wombat reads version {FORMAT_VERSION})", path
        )
    origin = _number_attr(attrs, "origin", path, shape=(3,))
    voxel_size = float(_number_attr(attrs, "voxel_size", path))
    problem = sane_voxel_size(voxel_size, "attribute 'voxel_size'")
    if problem:
        raise VolumeFileError(problem, path)
    fps = float(_number_attr(attrs, "fps", path))
    problem = sane_fps(fps, "attribute 'fps'")
    if problem:
        raise VolumeFileError(problem, path)
    try:
        metadata = json.loads(_text_attr(attrs, "metadata", path))
    except (ValueError, RecursionError) as e:
        raise VolumeFileError(f"attribute 'metadata' is not valid JSON ({e})", path) from None
    if not isinstance(metadata, dict):
        raise VolumeFileError("attribute 'metadata' must be a JSON object", path)

    link = f.get("occupancy", getlink=True)
    if link is None:
        raise VolumeFileError("missing dataset 'occupancy'", path)
    if not isinstance(link, h5py.HardLink):
        raise VolumeFileError(f"'occupancy' must be stored in this file, not a {type(link).__name__}", path)
    ds = f["occupancy"]
    if not isinstance(ds, h5py.Dataset):
        raise VolumeFileError("'occupancy' must be a dataset, not a group", path)
    if ds.dtype not in (np.uint8, np.bool_):
        raise VolumeFileError(f"'occupancy' must be uint8 (0/1) or bool, got {ds.dtype}", path)
    if ds.ndim != 4:
        raise VolumeFileError(f"'occupancy' must be 4-D (T, X, Y, Z), got shape {ds.shape}", path)
    if ds.is_virtual or ds.external:
        raise VolumeFileError("'occupancy' keeps its data in other files; refused", path)
    plist = ds.id.get_create_plist()
    for i in range(plist.get_nfilters()):
        code, _flags, _values, name = plist.get_filter(i)
        if code not in _SAFE_FILTERS:
            raise VolumeFileError(
                f"'occupancy' uses HDF5 filter {code} ({name.decode(errors='replace')}), "
                "which would need a plugin; refused",
                path,
            )
    try:
        spec = GridSpec(ds.shape[1:], origin, voxel_size)
    except GridError as e:
        raise VolumeFileError(f"invalid grid: {e}", path) from None
    problem = voxel_limit_message(spec.shape, limit)
    if problem:
        raise VolumeFileError(f"'occupancy' declares {problem}", path)
    _check_stored(ds, path, limit)
    return ds, spec, fps, metadata


class VolumeSequence:
    """Read a volume sequence, one frame at a time.

    Opening validates the whole layout (see the module docstring); every
    problem, there or later while reading a damaged frame, raises
    :class:`core.errors.VolumeFileError` naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.h5`` file, opened read-only.
    max_voxels : int, optional
        The cap on voxels per frame (default :func:`core.volume.grid.max_voxels`:
        ``WOMBAT_MAX_VOXELS``, else 64 million); a file declaring larger frames
        is refused before anything is read.

    Attributes
    ----------
    path : Path
    spec : GridSpec
    fps : float
        Frames per second.
    metadata : dict
        The free-form metadata the writer stored.

    Examples
    --------
    >>> with VolumeSequence("walk.h5") as seq:          # doctest: +SKIP
    ...     grid = seq[500]                              # VoxelGrid, reads frame 500 only
    ...     first = seq[0:10]                            # list of 10 VoxelGrids
    ...     for grid in seq: ...
    """

    def __init__(self, path, max_voxels: int | None = None):
        self.path = Path(path)
        limit = _limit(max_voxels)
        self._file = _open_hdf5(self.path)
        try:
            try:
                self._ds, self.spec, self.fps, self.metadata = _read_header(self._file, self.path, limit)
            except _H5_ERRORS as e:
                if isinstance(e, VolumeFileError):
                    raise
                raise VolumeFileError(f"damaged HDF5 structure ({type(e).__name__}: {e})", self.path) from None
            self._n = int(self._ds.shape[0])
        except BaseException:
            self._file.close()
            raise

    def __len__(self) -> int:
        return self._n

    def frame(self, k: int) -> VoxelGrid:
        """Frame ``k`` (negative counts from the end) as a :class:`VoxelGrid`; reads that frame only."""
        return VoxelGrid.from_spec(self.spec, self._occupancy(k))

    def first_occupied(self, start: int = 0, stop: int | None = None) -> int | None:
        """The first frame in ``start .. stop - 1`` with an occupied voxel, or None when all are empty.

        Reads frames from ``start`` until one holds a voxel: one frame for a normal recording, every
        frame of the range for an empty one.
        """
        stop = self._n if stop is None else min(int(stop), self._n)
        for k in range(max(0, int(start)), stop):
            if self._occupancy(k).any():
                return k
        return None

    def _occupancy(self, k) -> np.ndarray:
        """Frame ``k``'s occupancy, ``(X, Y, Z)`` bool, read from the file."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise TypeError(f"frame index must be an integer, got {type(k).__name__}")
        if not -self._n <= k < self._n:
            raise IndexError(f"frame {k} out of range for a sequence of {self._n} frames")
        k = int(k) % self._n
        if not self._file:
            raise ValueError(f"{self.path}: the sequence is closed")
        try:
            raw = self._ds[k]
        except _H5_ERRORS as e:
            raise VolumeFileError(
                f"frame {k} cannot be read, the data is damaged ({type(e).__name__}: {e})", self.path
            ) from None
        occ = raw.view(np.uint8)
        np.minimum(occ, 1, out=occ)  # any non-zero value is occupied; in place, no second frame
        return occ.view(np.bool_)

    def __getitem__(self, key):
        """``seq[k]`` one :class:`VoxelGrid`; ``seq[a:b:s]`` a list of them, read frame by frame."""
        if isinstance(key, slice):
            return [self.frame(k) for k in range(*key.indices(self._n))]
        return self.frame(key)

    def __iter__(self):
        for k in range(self._n):
            yield self.frame(k)

    def close(self) -> None:
        """Close the file (idempotent)."""
        self._file.close()

    def __enter__(self) -> "VolumeSequence":
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()

    def __repr__(self):
        return f"VolumeSequence({str(self.path)!r}, frames={self._n}, spec={self.spec}, fps={self.fps})"
