"""Small helpers for safe saving (DESIGN.md: write a temporary file in the same folder, then rename)."""

from __future__ import annotations

import lzma
import os
import struct
import tempfile
import tokenize
import zipfile
import zlib
from pathlib import Path

#: What zipfile, zlib and numpy's .npy header parser (a literal parser) raise on a damaged .npz;
#: readers catch these and raise their own typed error naming the file.
NPZ_ERRORS = (OSError, EOFError, ValueError, TypeError, KeyError, SyntaxError, RuntimeError, NotImplementedError,
              OverflowError, MemoryError, zipfile.BadZipFile, zlib.error, lzma.LZMAError, struct.error,
              tokenize.TokenError)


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
        os.chmod(tmp, default_file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))
