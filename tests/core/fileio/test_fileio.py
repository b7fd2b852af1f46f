"""The shared read helpers: regular files only, reads bounded by a stated limit."""

from __future__ import annotations

import os

import pytest

from core.errors import ModelFileError
from core.fileio import check_regular_file, max_file_bytes, read_regular_bytes


def test_a_regular_file_is_read_whole(tmp_path):
    p = tmp_path / "m.xml"
    p.write_bytes(b"<body/>")
    assert read_regular_bytes(p, ModelFileError, "model file") == b"<body/>"


@pytest.mark.parametrize("kind", ["fifo", "device", "folder", "missing"])
def test_anything_but_a_regular_file_is_refused_naming_it(tmp_path, kind):
    p = {"fifo": tmp_path / "pipe.xml", "device": "/dev/zero", "folder": tmp_path, "missing": tmp_path / "none.xml"}[
        kind
    ]
    if kind == "fifo":
        os.mkfifo(p)
    expected = {"fifo": "named pipe", "device": "a device", "folder": "is a folder", "missing": "no such"}[kind]
    with pytest.raises(ModelFileError, match=expected) as info:
        read_regular_bytes(p, ModelFileError, "model file")  # never blocks on the FIFO
    assert str(p) in str(info.value)
    with pytest.raises(ModelFileError):
        check_regular_file(p, ModelFileError, "model file")


def test_a_file_over_the_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    p = tmp_path / "big.xml"
    p.write_bytes(b"x" * 5000)
    with pytest.raises(
        ModelFileError,
        match=r"big.xml: the model file is 0.00477 MiB, over the limit of "
        r"0.00381 MiB \(set WOMBAT_MAX_FILE_MB",
    ):
        read_regular_bytes(p, ModelFileError, "model file", limit=4000)
    monkeypatch.setenv("WOMBAT_MAX_FILE_MB", "0.001")
    assert max_file_bytes() == 1048
    with pytest.raises(ModelFileError, match="over the limit"):
        read_regular_bytes(p, ModelFileError, "model file")
    monkeypatch.setenv("WOMBAT_MAX_FILE_MB", "1")
    assert len(read_regular_bytes(p, ModelFileError, "model file")) == 5000


def test_a_bad_limit_setting_is_an_error_naming_the_variable(monkeypatch):
    monkeypatch.setenv("WOMBAT_MAX_FILE_MB", "")
    assert max_file_bytes() == 256 * 2**20
    for text in ("lots", "-3", "0", "inf", "nan"):
        monkeypatch.setenv("WOMBAT_MAX_FILE_MB", text)
        with pytest.raises(ValueError, match="WOMBAT_MAX_FILE_MB must be a positive number"):
            max_file_bytes()


def test_an_atomic_rewrite_keeps_the_file_mode(tmp_path):
    from core.fileio import atomic_write_text

    p = tmp_path / "p.wombat.json"
    atomic_write_text(p, "{}")
    os.chmod(p, 0o640)
    atomic_write_text(p, '{"a": 1}')
    assert p.read_text() == '{"a": 1}' and (os.stat(p).st_mode & 0o777) == 0o640
