"""Small helpers for safe saving (DESIGN.md: write a temporary file in the same folder, then rename)."""

from __future__ import annotations

import lzma
import os
import stat
import struct
import tempfile
import tokenize
import zipfile
import zlib
from pathlib import Path

#: What zipfile, zlib and numpy's .npy header parser (a literal parser) raise on a damaged .npz;
#: readers catch these and raise their own typed error naming the file.
NPZ_ERRORS = (
    OSError,
    EOFError,
    ValueError,
    TypeError,
    KeyError,
    SyntaxError,
    RuntimeError,
    NotImplementedError,
    OverflowError,
    MemoryError,
    zipfile.BadZipFile,
    zlib.error,
    lzma.LZMAError,
    struct.error,
    tokenize.TokenError,
)


#: Default cap on the bytes read from one text or XML input file (model, mocap, project, rig): 256 MiB.
#: Larger inputs are refused before they are read; ``WOMBAT_MAX_FILE_MB`` raises (or lowers) it.
DEFAULT_MAX_FILE_MB = 256


def env_limit(name: str, default: float, unit: str, whole: bool = False, error=ValueError) -> float:
    """A limit set by the environment variable ``name``, else ``default``.

    The value must be a positive finite number (``"2e8"`` and ``"200_000_000"`` alike; a whole number
    when ``whole``); anything else raises ``error`` naming the variable: it was set to lift a limit,
    so a mistake in it is reported, never ignored.
    """
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (0 < value < float("inf")) or (whole and value != int(value)):
        kind = "positive whole number" if whole else "positive number"
        raise error(f"the environment variable {name} must be a {kind} of {unit}, got {text!r}")
    return int(value) if whole else value


def max_file_bytes() -> int:
    """The cap on one input file's size in bytes (``WOMBAT_MAX_FILE_MB``, default 256 MiB)."""
    return int(env_limit("WOMBAT_MAX_FILE_MB", DEFAULT_MAX_FILE_MB, "MiB") * 2**20)


def check_regular_file(path, error, what: str = "file") -> os.stat_result:
    """Refuse anything but an existing regular file (a FIFO, device, folder or socket would hang or mislead).

    ``error`` is the exception class raised, called as ``error(message, path)`` (the typed file errors of
    :mod:`core.errors`); returns the file's ``stat`` (symlinks followed).
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(f"no such {what}", path) from None
    except OSError as exc:
        raise error(f"cannot read the {what} ({exc.strerror or exc})", path) from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"is a folder, expected a {what}", path)
    if not stat.S_ISREG(st.st_mode):
        kind = (
            "a named pipe (FIFO)"
            if stat.S_ISFIFO(st.st_mode)
            else "a device"
            if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
            else "a socket"
            if stat.S_ISSOCK(st.st_mode)
            else "not a regular file"
        )
        raise error(f"is {kind}, expected a regular {what}", path)
    return st


def _mib(n: int) -> str:
    return f"{n / 2**20:.3g} MiB"


def read_regular_bytes(path, error, what: str = "file", limit: int | None = None) -> bytes:
    """The bytes of a regular file, refused (``error(message, path)``) when it is not one or is over ``limit``.

    ``limit`` defaults to :func:`max_file_bytes`. The file is opened without blocking, so a FIFO that
    appears between the check and the read cannot hang, and at most ``limit + 1`` bytes are read (a file
    that grows while it is read is refused too).
    """
    path = Path(path)
    limit = max_file_bytes() if limit is None else int(limit)
    st = check_regular_file(path, error, what)
    if st.st_size > limit:
        raise error(
            f"the {what} is {_mib(st.st_size)}, over the limit of {_mib(limit)} (set WOMBAT_MAX_FILE_MB to raise it)",
            path,
        )
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except OSError as exc:
        raise error(f"cannot read the {what} ({exc.strerror or exc})", path) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise error(f"is not a regular file, expected a {what}", path)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read the {what} ({exc.strerror or exc})", path) from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise error(f"the {what} is over the limit of {_mib(limit)} (set WOMBAT_MAX_FILE_MB to raise it)", path)
    return data


def default_file_mode() -> int:
    """``0o666`` less the process's umask (what ``open()`` would give a new file)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: a crash leaves the old file or the new one, never half."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        try:  # a file written again keeps its permissions; a new one gets what open() would give it
            mode = os.stat(path).st_mode & 0o7777
        except OSError:
            mode = default_file_mode()
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))
