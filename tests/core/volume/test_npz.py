"""Tests of core.volume.npz: the plain .npz interchange format and conversion to/from HDF5 sequences."""

from __future__ import annotations

import io
import os
import re
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import VolumeFileError
from core.volume.grid import GridError, GridSpec, VoxelGrid
from core.volume.npz import (
    REQUIRED_KEYS,
    NpzVolumes,
    export_sequence_to_npz,
    import_npz_to_sequence,
    load_npz_volumes,
    save_npz_volumes,
)
from core.volume.sequence import VolumeSequence, VolumeSequenceWriter

PROPERTY = settings(max_examples=100, derandomize=True, deadline=None, database=None)
SPEC = GridSpec((6, 5, 4), (0.1, -0.2, 0.3), 0.02)


def random_frames(T: int, shape=SPEC.shape, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((T, *shape)) < 0.3


def bad_file(path, reason: str):
    """``pytest.raises`` for a VolumeFileError whose message starts with the file and contains ``reason``."""
    return pytest.raises(VolumeFileError, match=f"^{re.escape(str(path))}: .*{reason}")


def plain(path, **overrides) -> Path:
    """A volume .npz written by numpy itself, with keys overridden (``None`` leaves a key out)."""
    arrays = {
        "occupancy": random_frames(3).astype(np.uint8),
        "origin": np.array(SPEC.origin),
        "voxel_size": SPEC.voxel_size,
        "fps": 30.0,
        **overrides,
    }
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    return Path(path)


# ----------------------------------------------------------------------------- round trips


def test_save_load_round_trip(tmp_path):
    occ = random_frames(5)
    p = tmp_path / "v.npz"
    save_npz_volumes(p, occ, SPEC, 50.0)
    v = load_npz_volumes(p)
    assert isinstance(v, NpzVolumes) and len(v) == 5 and v.spec == SPEC and v.fps == 50.0
    assert v.occupancy.dtype == bool
    np.testing.assert_array_equal(v.occupancy, occ)
    assert v.frame(2) == VoxelGrid.from_spec(SPEC, occ[2])
    assert sorted(os.listdir(tmp_path)) == ["v.npz"]


def test_saved_file_is_a_plain_compressed_npz(tmp_path):
    occ = random_frames(4)
    p = tmp_path / "v.npz"
    save_npz_volumes(p, occ, SPEC, 25.0)
    with np.load(p, allow_pickle=False) as z:
        assert sorted(z.files) == sorted(REQUIRED_KEYS)
        assert z["occupancy"].dtype == np.uint8 and z["occupancy"].shape == (4, *SPEC.shape)
        np.testing.assert_array_equal(z["occupancy"], occ)
        np.testing.assert_array_equal(z["origin"], SPEC.origin)
        assert z["voxel_size"].shape == () and float(z["voxel_size"]) == SPEC.voxel_size
        assert float(z["fps"]) == 25.0
    with zipfile.ZipFile(p) as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_DEFLATED}


@pytest.mark.parametrize("saver", [np.savez, np.savez_compressed])
@pytest.mark.parametrize("dtype", [bool, np.uint8])
def test_loads_what_numpy_writes(tmp_path, saver, dtype):
    occ = random_frames(3)
    p = tmp_path / "n.npz"
    saver(
        p,
        occupancy=occ.astype(dtype),
        origin=list(SPEC.origin),
        voxel_size=np.float32(0.02),
        fps=np.int64(60),
        extra=np.arange(3),
    )  # unknown keys are ignored
    v = load_npz_volumes(p)
    np.testing.assert_array_equal(v.occupancy, occ)
    assert v.spec == GridSpec(SPEC.shape, SPEC.origin, float(np.float32(0.02))) and v.fps == 60.0


def test_values_above_one_fortran_order_and_size_one_scalars(tmp_path):
    occ = np.zeros((2, *SPEC.shape), np.uint8)
    occ[0, 1, 2, 3], occ[1, 5, 4, 3] = 1, 255
    p = plain(tmp_path / "f.npz", occupancy=np.asfortranarray(occ), voxel_size=np.array([[0.02]]))
    v = load_npz_volumes(p)
    np.testing.assert_array_equal(v.occupancy, occ != 0)
    assert v.spec.voxel_size == 0.02


def test_save_accepts_iterables_of_frames_and_grids(tmp_path):
    occ = random_frames(4)
    p = tmp_path / "g.npz"
    save_npz_volumes(p, (frame.astype(np.uint8) for frame in occ), SPEC, 30)  # a generator
    np.testing.assert_array_equal(load_npz_volumes(p).occupancy, occ)
    save_npz_volumes(p, [VoxelGrid.from_spec(SPEC, f) for f in occ], SPEC, 30)  # a list of grids
    np.testing.assert_array_equal(load_npz_volumes(p).occupancy, occ)
    save_npz_volumes(p, np.zeros((0, *SPEC.shape), bool), SPEC, 30)  # no frames
    assert len(load_npz_volumes(p)) == 0


def test_save_rejects_bad_arguments(tmp_path):
    p = tmp_path / "x.npz"
    with pytest.raises(GridError, match="GridSpec"):
        save_npz_volumes(p, random_frames(1), SPEC.shape, 30)
    with pytest.raises(GridError, match="fps"):
        save_npz_volumes(p, random_frames(1), SPEC, 0)
    with pytest.raises(GridError, match="shape"):
        save_npz_volumes(p, np.zeros((2, 6, 5, 5), bool), SPEC, 30)
    with pytest.raises(GridError, match="differs"):
        save_npz_volumes(p, [VoxelGrid(np.zeros(SPEC.shape, bool), (0, 0, 0), 0.02)], SPEC, 30)

    class Liar(list):  # len() disagrees with the frames it yields
        def __len__(self):
            return 5

    with pytest.raises(ValueError, match="len"):
        save_npz_volumes(p, Liar(random_frames(2)), SPEC, 30)
    assert os.listdir(tmp_path) == []


def test_sequence_npz_sequence_round_trip(tmp_path):
    occ = random_frames(6)
    npz = tmp_path / "in.npz"
    save_npz_volumes(npz, occ, SPEC, 40.0)
    meta = {"source": str(npz), "cameras": [[1, 2], [3, 4]]}
    assert import_npz_to_sequence(npz, tmp_path / "s.h5", meta) == 6
    with VolumeSequence(tmp_path / "s.h5") as seq:
        assert seq.spec == SPEC and seq.fps == 40.0 and seq.metadata == meta
        np.testing.assert_array_equal([g.occupancy for g in seq], occ)
    assert export_sequence_to_npz(tmp_path / "s.h5", tmp_path / "out.npz") == 6
    v = load_npz_volumes(tmp_path / "out.npz")
    assert v.spec == SPEC and v.fps == 40.0
    np.testing.assert_array_equal(v.occupancy, occ)
    assert sorted(os.listdir(tmp_path)) == ["in.npz", "out.npz", "s.h5"]


def test_conversions_stream_one_frame_at_a_time(tmp_path):
    spec = GridSpec((50, 50, 40), (0, 0, 0), 0.02)
    T = 120
    with VolumeSequenceWriter(tmp_path / "s.h5", spec, 30) as w:
        for k in range(T):
            occ = np.zeros(spec.shape, bool)
            occ[k % 40 : k % 40 + 10, 10:20, 5:35] = True
            w.append(occ)
    tracemalloc.start()
    try:
        export_sequence_to_npz(tmp_path / "s.h5", tmp_path / "v.npz")
        _, export_peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        import_npz_to_sequence(tmp_path / "v.npz", tmp_path / "back.h5")
        _, import_peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # all frames would be T * 100 kB = 12 MB; streaming holds a handful (read buffer, bool frame, ...)
    assert export_peak < 10 * spec.n_voxels, export_peak
    assert import_peak < 10 * spec.n_voxels, import_peak
    with VolumeSequence(tmp_path / "back.h5") as seq:
        assert len(seq) == T and seq[T - 1].count == 3000


# ----------------------------------------------------------------------------- atomic saving


def test_failed_save_leaves_nothing_and_keeps_an_old_file(tmp_path):
    p = tmp_path / "v.npz"

    def frames_then_crash():
        yield np.zeros(SPEC.shape, bool)
        raise KeyError("camera unplugged")

    class Frames:  # has len(): streamed, fails half-way
        def __len__(self):
            return 3

        def __iter__(self):
            return frames_then_crash()

    with pytest.raises(KeyError):
        save_npz_volumes(p, Frames(), SPEC, 30)
    assert os.listdir(tmp_path) == []
    save_npz_volumes(p, random_frames(2), SPEC, 30)
    before = p.read_bytes()
    with pytest.raises(KeyError):
        save_npz_volumes(p, Frames(), SPEC, 30)
    assert p.read_bytes() == before and os.listdir(tmp_path) == ["v.npz"]


def test_import_of_a_damaged_npz_leaves_no_sequence(tmp_path):
    occ = np.zeros((4, *SPEC.shape), np.uint8)
    npz = plain(tmp_path / "v.npz", occupancy=occ)  # stored, not compressed: the bytes are visible
    data = bytearray(npz.read_bytes())
    start = data.index(b"\x00" * 100)  # inside the occupancy data
    data[start + 50] = 1  # valid data, but the CRC no longer matches
    npz.write_bytes(bytes(data))
    with bad_file(npz, "CRC"):
        import_npz_to_sequence(npz, tmp_path / "s.h5")
    with bad_file(npz, "CRC"):
        load_npz_volumes(npz)
    assert os.listdir(tmp_path) == ["v.npz"]


# ----------------------------------------------------------------------------- bad files


def test_missing_file_folder_random_bytes_and_hdf5(tmp_path):
    with bad_file(tmp_path / "nope.npz", "no such file"):
        load_npz_volumes(tmp_path / "nope.npz")
    with bad_file(tmp_path, "is a folder, expected a file"):
        load_npz_volumes(tmp_path)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(np.random.default_rng(0).bytes(3000))
    with bad_file(junk, "not a readable .npz"):
        load_npz_volumes(junk)
    h5 = tmp_path / "s.h5"
    with VolumeSequenceWriter(h5, SPEC, 30) as w:
        w.append(np.zeros(SPEC.shape, bool))
    with bad_file(h5, "not a readable .npz"):
        load_npz_volumes(h5)


def test_truncated_npz(tmp_path):
    p = tmp_path / "cut.npz"
    save_npz_volumes(p, random_frames(20), SPEC, 30)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with bad_file(p, "not a readable .npz"):
        load_npz_volumes(p)


@pytest.mark.parametrize("key", REQUIRED_KEYS)
def test_missing_key(tmp_path, key):
    p = plain(tmp_path / "m.npz", **{key: None})
    with bad_file(p, f"missing key\\(s\\) '{key}'"):
        load_npz_volumes(p)


@pytest.mark.parametrize(
    "overrides, reason",
    [
        ({"occupancy": np.zeros((2, 6, 5, 4), np.float32)}, "'occupancy' must be uint8 .* or bool, got float32"),
        ({"occupancy": np.zeros((2, 6, 5, 4), np.int64)}, "'occupancy' must be uint8 .* or bool, got int64"),
        ({"occupancy": np.zeros((6, 5, 4), np.uint8)}, r"must be 4-D \(T, X, Y, Z\), got shape \(6, 5, 4\)"),
        ({"occupancy": np.zeros((2, 6, 0, 4), np.uint8)}, "invalid grid"),
        ({"occupancy": np.array([{"voxels": 1}], dtype=object)}, "pickled objects are not allowed"),
        ({"origin": np.array([0.0, "x", None], dtype=object)}, "'origin' .*pickled objects are not allowed"),
        ({"origin": np.array([0.0, np.nan, 0.0])}, "'origin' must be finite"),
        ({"origin": np.array([0.0, 0.0])}, r"'origin' must have shape \(3,\)"),
        ({"origin": np.array(["0", "0", "0"])}, "'origin' must be real numbers"),
        ({"voxel_size": 0.0}, "'voxel_size' must be positive"),
        ({"voxel_size": -0.02}, "'voxel_size' must be positive"),
        ({"voxel_size": np.inf}, "'voxel_size' must be finite"),
        ({"voxel_size": np.array([0.02, 0.02])}, "'voxel_size' must be a single number"),
        ({"fps": 0}, "'fps' must be positive"),
        ({"fps": 1j}, "'fps' must be real numbers"),
    ],
)
def test_bad_contents(tmp_path, overrides, reason):
    p = plain(tmp_path / "b.npz", **overrides)
    with bad_file(p, reason):
        load_npz_volumes(p)
    with bad_file(p, reason):
        import_npz_to_sequence(p, tmp_path / "s.h5")
    assert sorted(os.listdir(tmp_path)) == ["b.npz"]


def test_forged_headers_and_duplicate_keys(tmp_path):
    p = plain(tmp_path / "h.npz")
    npy = io.BytesIO()
    np.lib.format.write_array(npy, np.zeros((2, 6, 5, 4), np.uint8))
    forged = npy.getvalue().replace(b"(2, 6, 5, 4)", b"(9, 6, 5, 4)")  # a consistent zip, a lying header
    with zipfile.ZipFile(p, "a") as zf:
        zf.writestr("occupancy", forged)  # no .npy suffix: still the key 'occupancy'
    with bad_file(p, "'occupancy' appears twice"):
        load_npz_volumes(p)
    q = plain(tmp_path / "q.npz", occupancy=None)
    with zipfile.ZipFile(q, "a") as zf:
        zf.writestr("occupancy.npy", forged)
    with bad_file(q, r"'occupancy' is truncated: shape \(9, 6, 5, 4\)"):
        load_npz_volumes(q)
    r = plain(tmp_path / "r.npz", occupancy=None)
    with zipfile.ZipFile(r, "a") as zf:
        zf.writestr("occupancy.npy", npy.getvalue().replace(b"(2, 6, 5, 4), }", b"(-2, 6, 5, 4),}"))
    with bad_file(r, "negative dimension"):
        load_npz_volumes(r)


# ----------------------------------------------------------------------------- damaged files (property-based)


@pytest.fixture(scope="module")
def small_npz(tmp_path_factory) -> dict[str, bytes]:
    d = tmp_path_factory.mktemp("npz")
    occ = random_frames(3, shape=(3, 4, 5))
    spec = GridSpec((3, 4, 5), (0, 0, 0), 0.02)
    save_npz_volumes(d / "ours.npz", occ, spec, 30)
    np.savez(d / "numpy.npz", occupancy=occ, origin=np.zeros(3), voxel_size=0.02, fps=30.0)
    return {name: (d / f"{name}.npz").read_bytes() for name in ("ours", "numpy")}


def _read_sequence(path) -> None:
    with VolumeSequence(path) as seq:
        for grid in seq:
            grid.count  # noqa: B018  (the access itself raises)


def _feed_both_readers(path: Path) -> None:
    """Open and fully read ``path`` with both readers: success or VolumeFileError, nothing else."""
    for read in (load_npz_volumes, _read_sequence):
        try:
            read(path)
        except VolumeFileError as e:
            assert str(e).startswith(f"{path}: ")


@PROPERTY
@given(
    which=st.sampled_from(["ours", "numpy"]),
    edits=st.lists(st.tuples(st.integers(0, 2**32), st.integers(0, 255)), min_size=1, max_size=6),
    cut=st.one_of(st.none(), st.integers(0, 2**32)),
)
def test_byte_mutated_npz_only_raise_volume_file_error(tmp_path_factory, small_npz, which, edits, cut):
    data = bytearray(small_npz[which])
    for pos, value in edits:
        data[pos % len(data)] = value
    if cut is not None:
        data = data[: cut % len(data)]
    p = tmp_path_factory.getbasetemp() / "mutated.npz"
    p.write_bytes(bytes(data))
    _feed_both_readers(p)


@PROPERTY
@given(
    data=st.one_of(
        st.binary(max_size=2048),
        st.binary(max_size=2048).map(lambda b: b"\x89HDF\r\n\x1a\n" + b),
        st.binary(max_size=2048).map(lambda b: b"PK\x03\x04" + b),
        st.binary(max_size=2048).map(lambda b: b"PK\x03\x04" + b + b"PK\x05\x06" + bytes(18)),
    )
)
def test_random_bytes_only_raise_volume_file_error(tmp_path_factory, data):
    p = tmp_path_factory.getbasetemp() / "random.bin"
    p.write_bytes(data)
    _feed_both_readers(p)
