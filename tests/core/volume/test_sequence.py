"""Tests of core.volume.sequence: the HDF5 volume sequence (writer, reader, validation, atomic saving)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import VolumeFileError
from core.volume.grid import GridError, GridSpec, VoxelGrid
from core.volume.npz import load_npz_volumes
from core.volume.sequence import (
    FORMAT_NAME,
    FORMAT_VERSION,
    MAX_CHUNK_BYTES,
    AtomicReplace,
    VolumeSequence,
    VolumeSequenceWriter,
    chunk_shape,
)

PROPERTY = settings(max_examples=100, derandomize=True, deadline=None, database=None)
ROOT = Path(__file__).resolve().parents[3]
SPEC = GridSpec((6, 5, 4), (0.1, -0.2, 0.3), 0.02)


def random_frames(T: int, shape=SPEC.shape, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((T, *shape)) < 0.3


def write(path, occ, spec=SPEC, fps=30.0, metadata=None) -> Path:
    with VolumeSequenceWriter(path, spec, fps, metadata) as w:
        w.extend(occ)
    return Path(path)


def bad_file(path, reason: str):
    """``pytest.raises`` for a VolumeFileError whose message starts with the file and contains ``reason``."""
    return pytest.raises(VolumeFileError, match=f"^{re.escape(str(path))}: .*{reason}")


def read_everything(path) -> None:
    with VolumeSequence(path) as seq:
        for grid in seq:
            grid.count  # noqa: B018  (the access itself raises)


def siblings(path: Path) -> list[str]:
    return sorted(os.listdir(path.parent))


# ----------------------------------------------------------------------------- round trips


def test_round_trip_values_spec_fps_metadata(tmp_path):
    occ = random_frames(7)
    meta = {
        "cameras": [{"K": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}],
        "command": "wombat carve --fps 50",
        "note": "Überprüft ✓",
    }
    p = write(tmp_path / "walk.h5", occ, fps=50.0, metadata=meta)
    with VolumeSequence(p) as seq:
        assert len(seq) == 7 and seq.fps == 50.0 and seq.spec == SPEC and seq.metadata == meta
        for k in range(7):
            g = seq.frame(k)
            assert isinstance(g, VoxelGrid) and g.spec == SPEC
            np.testing.assert_array_equal(g.occupancy, occ[k])
        np.testing.assert_array_equal(seq[-1].occupancy, occ[6])
        np.testing.assert_array_equal([g.occupancy for g in seq], occ)
        np.testing.assert_array_equal([g.occupancy for g in seq[2:6:2]], occ[[2, 4]])
        assert seq[5:2] == []
        assert "frames=7" in repr(seq)
        with pytest.raises(IndexError):
            seq.frame(7)
        with pytest.raises(IndexError):
            seq[-8]
        with pytest.raises(TypeError):
            seq.frame(1.0)
    assert siblings(p) == ["walk.h5"]


def test_writer_accepts_grids_and_integer_frames(tmp_path):
    frame = np.zeros(SPEC.shape, dtype=np.uint8)
    frame[1, 2, 3] = 7  # any non-zero value is occupied
    with VolumeSequenceWriter(tmp_path / "s.h5", SPEC, 25) as w:
        w.append(VoxelGrid.from_spec(SPEC, frame))
        w.append(frame)
        assert len(w) == 2
    with VolumeSequence(tmp_path / "s.h5") as seq:
        assert [g.count for g in seq] == [1, 1] and seq.metadata == {}
        with h5py.File(tmp_path / "s.h5", "r") as f:
            assert f["occupancy"][1].max() == 1  # stored as 0/1


def test_empty_sequence(tmp_path):
    p = write(tmp_path / "e.h5", np.zeros((0, *SPEC.shape), bool))
    with VolumeSequence(p) as seq:
        assert len(seq) == 0 and list(seq) == [] and seq.spec == SPEC


def test_large_metadata(tmp_path):
    meta = {"log": "x" * 300_000}  # above HDF5's 64 KiB compact-attribute limit
    with VolumeSequence(write(tmp_path / "m.h5", random_frames(1), metadata=meta)) as seq:
        assert seq.metadata == meta


def test_layout_chunks_one_frame_each_compressed_and_checksummed(tmp_path):
    meta = {"a": [1, 2.5, None, True], "b": {"c": "d"}}
    p = write(tmp_path / "c.h5", random_frames(5), metadata=meta)
    with h5py.File(p, "r") as f:
        ds = f["occupancy"]
        assert ds.dtype == np.uint8 and ds.shape == (5, *SPEC.shape) and ds.maxshape == (None, *SPEC.shape)
        assert ds.chunks == (1, *SPEC.shape)
        assert ds.compression == "gzip" and ds.compression_opts == 4 and ds.fletcher32
        assert ds.id.get_num_chunks() == 5
        assert [ds.id.get_chunk_info(i).chunk_offset for i in range(5)] == [(i, 0, 0, 0) for i in range(5)]
        assert f.attrs["format"].decode() == FORMAT_NAME and f.attrs["version"] == FORMAT_VERSION
        assert json.loads(f.attrs["metadata"].decode()) == meta
        np.testing.assert_array_equal(f.attrs["origin"], SPEC.origin)
        assert f.attrs["voxel_size"] == SPEC.voxel_size and f.attrs["fps"] == 30.0


def test_large_frames_are_chunked_in_z_slabs():
    assert chunk_shape((125, 125, 110)) == (1, 125, 125, 110)
    X, Y = 1024, 1024
    c = chunk_shape((X, Y, 300))
    assert c == (1, X, Y, MAX_CHUNK_BYTES // (X * Y)) and X * Y * c[3] <= MAX_CHUNK_BYTES
    assert chunk_shape((4096, 4096, 3)) == (1, 4096, 4096, 1)


def test_reading_a_frame_touches_only_its_chunk(tmp_path):
    occ = random_frames(6)
    p = write(tmp_path / "d.h5", occ)
    with h5py.File(p, "r") as f:
        info = f["occupancy"].id.get_chunk_info_by_coord((3, 0, 0, 0))
    with open(p, "r+b") as fh:  # damage frame 3's compressed bytes
        fh.seek(info.byte_offset + info.size // 2)
        fh.write(b"\x00\xff" * 4)
    with VolumeSequence(p) as seq:
        for k in (0, 1, 2, 4, 5):
            np.testing.assert_array_equal(seq.frame(k).occupancy, occ[k])
        with bad_file(p, "frame 3 cannot be read"):
            seq.frame(3)
        with bad_file(p, "frame 3"):
            list(seq)


def test_writing_and_reading_hold_one_frame_at_a_time(tmp_path):
    spec = GridSpec((60, 60, 60), (0.0, 0.0, 0.0), 0.02)
    T, frame_bytes = 300, spec.n_voxels
    ball = np.sum((np.indices((16, 16, 16)) - 7.5) ** 2, axis=0) < 49
    p = tmp_path / "long.h5"
    tracemalloc.start()
    try:
        with VolumeSequenceWriter(p, spec, 100.0) as w:
            for k in range(T):
                occ = np.zeros(spec.shape, dtype=bool)
                x = k % 44
                occ[x : x + 16, 20:36, 10:26] = ball
                w.append(occ)
        _, write_peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        with VolumeSequence(p) as seq:
            counts = [g.count for g in seq]
        _, read_peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert counts == [int(ball.sum())] * T
    # all frames would be T * frame_bytes = 65 MB; a few frames' worth is all it may take
    assert write_peak < 4 * frame_bytes, write_peak
    assert read_peak < 4 * frame_bytes, read_peak
    assert p.stat().st_size < 0.01 * T * frame_bytes


# ----------------------------------------------------------------------------- writer arguments and atomicity


def test_writer_rejects_bad_arguments(tmp_path):
    p = tmp_path / "x.h5"
    with pytest.raises(GridError, match="GridSpec"):
        VolumeSequenceWriter(p, (6, 5, 4), 30)
    for fps in (0, -1, float("nan"), "fast"):
        with pytest.raises(GridError, match="fps"):
            VolumeSequenceWriter(p, SPEC, fps)
    with pytest.raises(GridError, match="JSON"):
        VolumeSequenceWriter(p, SPEC, 30, {"K": np.eye(3)})
    with pytest.raises(GridError, match="JSON"):
        VolumeSequenceWriter(p, SPEC, 30, {"x": float("nan")})
    with pytest.raises(GridError, match="dict"):
        VolumeSequenceWriter(p, SPEC, 30, ["not", "a", "dict"])
    with pytest.raises(GridError, match="shape"):
        with VolumeSequenceWriter(p, SPEC, 30) as w:
            w.append(np.zeros((6, 5, 5), bool))
    w = VolumeSequenceWriter(p, SPEC, 30)
    with pytest.raises(RuntimeError, match="with block"):
        w.append(np.zeros(SPEC.shape, bool))
    with w:
        with pytest.raises(RuntimeError, match="once"):
            w.__enter__()
    assert siblings(p) == ["x.h5"]


def test_temp_file_is_hidden_next_to_the_target_until_success(tmp_path):
    p = tmp_path / "rec.h5"
    with VolumeSequenceWriter(p, SPEC, 30) as w:
        w.append(np.zeros(SPEC.shape, bool))
        names = siblings(p)
        assert len(names) == 1 and re.fullmatch(r"\.rec\.h5\.tmp-[0-9a-f]{8}", names[0])
    assert siblings(p) == ["rec.h5"]


def test_exception_in_the_with_block_leaves_nothing(tmp_path):
    p = tmp_path / "new.h5"
    with pytest.raises(KeyError):
        with VolumeSequenceWriter(p, SPEC, 30) as w:
            w.append(np.zeros(SPEC.shape, bool))
            raise KeyError("interrupted")
    assert siblings(p) == []


def test_failed_rewrite_keeps_the_old_file(tmp_path):
    p = write(tmp_path / "keep.h5", random_frames(3))
    before = p.read_bytes()
    with pytest.raises(GridError):
        with VolumeSequenceWriter(p, SPEC, 30) as w:
            w.append(np.zeros(SPEC.shape, bool))
            w.append(np.zeros((1, 1, 1), bool))
    assert p.read_bytes() == before and siblings(p) == ["keep.h5"]
    write(p, random_frames(2, seed=5))  # a successful rewrite replaces it
    with VolumeSequence(p) as seq:
        assert len(seq) == 2


def test_crash_leaves_no_half_file(tmp_path):
    p = tmp_path / "crash.h5"
    code = (
        f"import os, numpy as np\n"
        f"from core.volume.grid import GridSpec\n"
        f"from core.volume.sequence import VolumeSequenceWriter\n"
        f"spec = GridSpec((6, 5, 4), (0, 0, 0), 0.02)\n"
        f"with VolumeSequenceWriter({str(p)!r}, spec, 30) as w:\n"
        f"    w.append(np.ones((6, 5, 4), bool))\n"
        f"    os._exit(3)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, timeout=60)
    assert r.returncode == 3, r.stderr.decode()
    assert not p.exists()  # only the hidden temp file may remain


def test_unwritable_targets(tmp_path):
    with bad_file(tmp_path / "nofolder" / "x.h5", "cannot create"):
        with VolumeSequenceWriter(tmp_path / "nofolder" / "x.h5", SPEC, 30):
            pass
    (tmp_path / "adir").mkdir()
    with bad_file(tmp_path / "adir", "cannot be written"):
        with VolumeSequenceWriter(tmp_path / "adir", SPEC, 30) as w:
            w.append(np.zeros(SPEC.shape, bool))
    assert siblings(tmp_path / "adir") == ["adir"]


def test_atomic_replace_directly(tmp_path):
    p = tmp_path / "t.txt"
    with AtomicReplace(p) as tmp:
        tmp.write_text("one")
    assert p.read_text() == "one"
    with pytest.raises(ZeroDivisionError):
        with AtomicReplace(p) as tmp:
            tmp.write_text("two")
            1 / 0  # noqa: B018  (the access itself raises)
    assert p.read_text() == "one" and siblings(p) == ["t.txt"]


# ----------------------------------------------------------------------------- bad files

GOOD_ATTRS = {
    "format": np.bytes_(FORMAT_NAME.encode()),
    "version": np.int64(FORMAT_VERSION),
    "origin": np.array([0.0, 0.0, 0.0]),
    "voxel_size": np.float64(0.02),
    "fps": np.float64(30.0),
    "metadata": np.bytes_(b"{}"),
}


def raw_file(path, data=None, **attrs) -> Path:
    """An HDF5 file made by hand: dataset ``occupancy`` = ``data`` and the good attributes, overridden.

    An attribute given as ``None`` is left out; ``data=False`` leaves out the dataset.
    """
    data = np.zeros((2, 3, 4, 5), np.uint8) if data is None else data
    with h5py.File(path, "w", libver=("v108", "latest")) as f:  # allows attributes over 64 KiB
        for k, v in {**GOOD_ATTRS, **attrs}.items():
            if v is not None:
                f.attrs[k] = v
        if data is not False:
            f.create_dataset("occupancy", data=data)
    return Path(path)


def test_hand_made_file_is_valid(tmp_path):
    with VolumeSequence(raw_file(tmp_path / "ok.h5")) as seq:
        assert len(seq) == 2 and seq.spec == GridSpec((3, 4, 5), (0, 0, 0), 0.02)


def test_bool_dataset_and_values_above_one_are_occupancy(tmp_path):
    data = np.zeros((1, 2, 2, 2), np.uint8)
    data[0, 0, 0, 0], data[0, 1, 1, 1] = 1, 200
    with VolumeSequence(raw_file(tmp_path / "u.h5", data)) as seq:
        assert seq[0].count == 2
    with VolumeSequence(raw_file(tmp_path / "b.h5", data.astype(bool))) as seq:
        assert seq[0].count == 2


def test_missing_file_folder_random_bytes_and_other_formats(tmp_path):
    with bad_file(tmp_path / "nope.h5", "no such file"):
        VolumeSequence(tmp_path / "nope.h5")
    with bad_file(tmp_path, "is a folder, expected a file"):
        VolumeSequence(tmp_path)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(np.random.default_rng(0).bytes(5000))
    with bad_file(junk, "not an HDF5 file"):
        VolumeSequence(junk)
    npz = tmp_path / "v.npz"
    np.savez(npz, occupancy=np.zeros((1, 2, 2, 2), bool))
    with bad_file(npz, "not an HDF5 file"):
        VolumeSequence(npz)


def test_truncated_file(tmp_path):
    p = write(tmp_path / "cut.h5", random_frames(20))
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with bad_file(p, "truncated"):
        VolumeSequence(p)


@pytest.mark.parametrize("name", list(GOOD_ATTRS))
def test_missing_attribute(tmp_path, name):
    p = raw_file(tmp_path / "a.h5", **{name: None})
    with bad_file(p, f"missing attribute '{name}'"):
        VolumeSequence(p)


@pytest.mark.parametrize(
    "attrs, reason",
    [
        ({"format": np.bytes_(b"hdf5-volumes")}, "format is 'hdf5-volumes'"),
        ({"version": np.int64(2)}, "version 2 is not supported"),
        ({"version": np.float64(1.0)}, "'version' must be an integer"),
        ({"origin": np.array([0.0, np.nan, 0.0])}, "'origin' must be finite"),
        ({"origin": np.array([0.0, 0.0])}, "'origin' must be 3 numbers"),
        ({"origin": np.bytes_(b"0 0 0")}, "'origin' must be 3 numbers"),
        ({"voxel_size": np.float64(0.0)}, "'voxel_size' must be positive"),
        ({"voxel_size": np.float64(-0.02)}, "'voxel_size' must be positive"),
        ({"voxel_size": np.float64(np.inf)}, "'voxel_size' must be finite"),
        ({"fps": np.float64(0.0)}, "'fps' must be positive"),
        ({"fps": np.array([30.0, 30.0])}, "'fps' must be a number"),
        ({"metadata": np.bytes_(b"{not json")}, "not valid JSON"),
        ({"metadata": np.bytes_(b"[1, 2]")}, "must be a JSON object"),
        ({"metadata": np.bytes_(b"[" * 100_000)}, "not valid JSON"),
        ({"metadata": np.bytes_(b"\xff\xfe")}, "not UTF-8"),
        ({"metadata": np.array([1, 2])}, "'metadata' must be a string"),
        ({"format": FORMAT_NAME}, "'format' has a variable-length type"),
    ],
)
def test_bad_attributes(tmp_path, attrs, reason):
    p = raw_file(tmp_path / "a.h5", **attrs)
    with bad_file(p, reason):
        VolumeSequence(p)


@pytest.mark.parametrize(
    "data, reason",
    [
        (np.zeros((2, 3, 4, 5), np.float32), "must be uint8 .* or bool, got float32"),
        (np.zeros((2, 3, 4, 5), np.int16), "must be uint8 .* or bool, got int16"),
        (np.zeros((3, 4, 5), np.uint8), r"must be 4-D \(T, X, Y, Z\), got shape \(3, 4, 5\)"),
        (np.zeros((2, 3, 0, 5), np.uint8), "invalid grid"),
        (False, "missing dataset 'occupancy'"),
    ],
)
def test_bad_dataset(tmp_path, data, reason):
    p = raw_file(tmp_path / "d.h5", data)
    with bad_file(p, reason):
        VolumeSequence(p)


def test_occupancy_must_be_a_dataset_in_this_file(tmp_path):
    p = raw_file(tmp_path / "g.h5", False)
    with h5py.File(p, "r+") as f:
        f.create_group("occupancy")
    with bad_file(p, "must be a dataset, not a group"):
        VolumeSequence(p)

    other = raw_file(tmp_path / "other.h5")
    p = raw_file(tmp_path / "link.h5", False)
    with h5py.File(p, "r+") as f:
        f["occupancy"] = h5py.ExternalLink(str(other), "/occupancy")
    with bad_file(p, "must be stored in this file, not a ExternalLink"):
        VolumeSequence(p)

    raw = tmp_path / "raw.bin"
    raw.write_bytes(bytes(2 * 3 * 4 * 5))
    p = raw_file(tmp_path / "ext.h5", False)
    with h5py.File(p, "r+") as f:
        f.create_dataset("occupancy", shape=(2, 3, 4, 5), dtype=np.uint8, external=[(str(raw), 0, 120)])
    with bad_file(p, "keeps its data in other files"):
        VolumeSequence(p)


def test_filters_that_need_a_plugin_are_refused(tmp_path):
    p = raw_file(tmp_path / "f.h5", False)
    with h5py.File(p, "r+") as f:
        dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
        dcpl.set_chunk((1, 3, 4, 5))
        dcpl.set_filter(307, h5py.h5z.FLAG_OPTIONAL)  # bzip2: a plugin, not built in
        space = h5py.h5s.create_simple((2, 3, 4, 5))
        h5py.h5d.create(f.id, b"occupancy", h5py.h5t.STD_U8LE, space, dcpl=dcpl)
    with bad_file(p, "filter 307"):
        VolumeSequence(p)


# ----------------------------------------------------------------------------- damaged files (property-based)


@pytest.fixture(scope="module")
def small_sequence(tmp_path_factory) -> bytes:
    p = tmp_path_factory.mktemp("seq") / "small.h5"
    write(
        p, random_frames(3, shape=(3, 4, 5)), spec=GridSpec((3, 4, 5), (0, 0, 0), 0.02), metadata={"cameras": [1, 2, 3]}
    )
    return p.read_bytes()


def _feed_both_readers(path: Path) -> None:
    """Open and fully read ``path`` with both readers: success or VolumeFileError, nothing else."""
    for read in (read_everything, load_npz_volumes):
        try:
            read(path)
        except VolumeFileError as e:
            assert str(e).startswith(f"{path}: ")


@PROPERTY
@given(
    edits=st.lists(st.tuples(st.integers(0, 2**32), st.integers(0, 255)), min_size=1, max_size=6),
    cut=st.one_of(st.none(), st.integers(0, 2**32)),
)
def test_byte_mutated_sequences_only_raise_volume_file_error(tmp_path_factory, small_sequence, edits, cut):
    data = bytearray(small_sequence)
    for pos, value in edits:
        data[pos % len(data)] = value
    if cut is not None:
        data = data[: cut % len(data)]
    p = tmp_path_factory.getbasetemp() / "mutated.h5"
    p.write_bytes(bytes(data))
    _feed_both_readers(p)
