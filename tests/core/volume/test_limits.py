"""Volume readers are bounded: declared sizes checked against stated limits before anything is allocated,
regular files only, sane voxel sizes and frame rates, empty sequences and empty carvings said as such."""

from __future__ import annotations

import os
import re
import threading
import time
import tracemalloc
import zipfile
from pathlib import Path

import h5py
import numpy as np
import pytest

from core.errors import RigFileError, VolumeFileError
from core.volume import scene as scene_module
from core.volume.cameras import load_rig, ring_rig
from core.volume.grid import DEFAULT_MAX_VOXELS, GridError, GridSpec, max_voxels
from core.volume.npz import NpzFrames, import_npz_to_sequence, load_npz_volumes, save_npz_volumes
from core.volume.scene import Frames, SceneOptions, scene_from_joints
from core.volume.sequence import FORMAT_NAME, VolumeSequence, VolumeSequenceWriter

SPEC = GridSpec((6, 5, 4), (0.1, -0.2, 0.3), 0.02)


def bad_file(path, reason: str, error=VolumeFileError):
    """``pytest.raises`` for an error whose message starts with the file and contains ``reason``."""
    return pytest.raises(error, match=f"^{re.escape(str(path))}: .*{reason}")


def _text(attrs, name, text):
    data = text.encode()
    attrs.create(name, np.bytes_(data), dtype=h5py.string_dtype("utf-8", len(data)))


def declared_h5(path, shape, chunks=None, voxel_size=0.02, fps=30.0, write_frames=0) -> Path:
    """A sequence file whose ``occupancy`` declares ``shape``; only the first ``write_frames`` are written."""
    with h5py.File(path, "w", libver=("v108", "latest")) as f:
        _text(f.attrs, "format", FORMAT_NAME)
        _text(f.attrs, "metadata", "{}")
        f.attrs["version"] = np.int64(1)
        f.attrs["origin"] = np.zeros(3)
        f.attrs["voxel_size"] = np.float64(voxel_size)
        f.attrs["fps"] = np.float64(fps)
        ds = f.create_dataset(
            "occupancy", shape=shape, dtype=np.uint8, chunks=chunks or (1, *shape[1:]), compression="gzip"
        )
        for k in range(write_frames):
            ds[k] = 1
    return Path(path)


def write_h5(path, frames, spec=SPEC, fps=30.0) -> Path:
    with VolumeSequenceWriter(path, spec, fps) as w:
        w.extend(frames)
    return Path(path)


# ----------------------------------------------------------------------------- the voxel cap


def test_default_cap_is_far_above_real_scenes(monkeypatch):
    monkeypatch.delenv("WOMBAT_MAX_VOXELS", raising=False)
    demo = 52 * 180 * 98  # projects/demo/scene: 917,280 voxels a frame
    studio = 125 * 125 * 110  # a 2.5 x 2.5 x 2.2 m studio at 2 cm
    assert max_voxels() == DEFAULT_MAX_VOXELS == 64_000_000
    assert DEFAULT_MAX_VOXELS > 30 * studio and DEFAULT_MAX_VOXELS > 60 * demo


@pytest.mark.parametrize(
    "text, value",
    [
        ("200000000", 200_000_000),
        ("2e8", 200_000_000),
        ("200_000_000", 200_000_000),
        (" 1000 ", 1000),
        ("", DEFAULT_MAX_VOXELS),
    ],
)
def test_cap_from_the_environment(monkeypatch, text, value):
    monkeypatch.setenv("WOMBAT_MAX_VOXELS", text)
    assert max_voxels() == value
    assert max_voxels(5) == 5  # an argument wins over the variable


@pytest.mark.parametrize("text", ["lots", "0", "-5", "1.5", "nan", "inf"])
def test_a_bad_cap_in_the_environment_is_an_error(monkeypatch, text):
    monkeypatch.setenv("WOMBAT_MAX_VOXELS", text)
    with pytest.raises(GridError, match="WOMBAT_MAX_VOXELS must be a positive whole number"):
        max_voxels()


@pytest.mark.parametrize("value", [0, -1, 1.5, True, "100"])
def test_a_bad_cap_argument_is_an_error(value):
    with pytest.raises(GridError, match="max_voxels"):
        max_voxels(value)


def test_tiny_h5_declaring_huge_frames_is_refused_before_reading(tmp_path):
    # 30 frames of 1000^3 voxels declared in a file of well under a kilobyte: nothing was ever written
    p = declared_h5(tmp_path / "huge.h5", (30, 1000, 1000, 1000), chunks=(1, 1000, 1000, 4))
    assert p.stat().st_size < 4096
    tracemalloc.start()
    try:
        with bad_file(
            p,
            r"declares frames of 1000 x 1000 x 1000 = 1,000,000,000 voxels, over the limit of "
            r"64,000,000 voxels a frame \(set the environment variable WOMBAT_MAX_VOXELS",
        ):
            VolumeSequence(p)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 10_000_000, peak
    # with the cap raised the frames are still refused: the file stores none of them
    with bad_file(p, "declares 30 frames of 1000 x 1000 x 1000 voxels but stores only 0 of its 7500 chunks"):
        VolumeSequence(p, max_voxels=2_000_000_000)
    with bad_file(p, "over the limit"):
        Frames(p)


def test_declared_frames_that_were_never_written_are_refused(tmp_path):
    p = declared_h5(tmp_path / "short.h5", (10, 6, 5, 4), write_frames=3)
    with bad_file(p, "declares 10 frames of 6 x 5 x 4 voxels but stores only 3 of its 10 chunks"):
        VolumeSequence(p)
    ok = declared_h5(tmp_path / "full.h5", (3, 6, 5, 4), write_frames=3)
    with VolumeSequence(ok) as seq:
        assert [g.count for g in seq] == [120] * 3


def test_contiguous_dataset_without_storage_is_refused(tmp_path):
    p = tmp_path / "contiguous.h5"
    declared_h5(p, (2, 6, 5, 4))
    with h5py.File(p, "r+") as f:
        del f["occupancy"]
        f.create_dataset("occupancy", shape=(2, 6, 5, 4), dtype=np.uint8)  # contiguous, never written
    with bad_file(p, r"declares 2 frames of 6 x 5 x 4 voxels \(240 bytes\) but stores 0 bytes"):
        VolumeSequence(p)


def test_chunks_over_the_cap_are_refused(tmp_path):
    p = declared_h5(tmp_path / "chunky.h5", (8, 6, 5, 4), chunks=(8, 6, 5, 4), write_frames=8)
    with VolumeSequence(p) as seq:  # 960 bytes a chunk: fine by default
        assert len(seq) == 8
    with bad_file(p, r"stored in chunks \(8, 6, 5, 4\) of 960 bytes, over the limit of 500"):
        VolumeSequence(p, max_voxels=500)


def test_the_cap_applies_to_every_reader_and_writer(tmp_path, monkeypatch):
    frames = np.ones((2, *SPEC.shape), bool)  # 120 voxels a frame
    h5 = write_h5(tmp_path / "v.h5", frames)
    npz = tmp_path / "v.npz"
    save_npz_volumes(npz, frames, SPEC, 30.0)
    for path in (h5, npz):
        with bad_file(path, "= 120 voxels, over the limit of 100 voxels a frame"):
            Frames(path, max_voxels=100)
    with bad_file(npz, "over the limit of 100"):
        load_npz_volumes(npz, max_voxels=100)
    with bad_file(npz, "over the limit of 100"):
        NpzFrames(npz, max_voxels=100)
    with bad_file(npz, "over the limit of 100"):
        import_npz_to_sequence(npz, tmp_path / "out.h5", max_voxels=100)
    assert not (tmp_path / "out.h5").exists()
    with pytest.raises(GridError, match="over the limit of 100 voxels a frame"):
        VolumeSequenceWriter(tmp_path / "w.h5", SPEC, 30.0, max_voxels=100)
    with pytest.raises(GridError, match="over the limit of 100 voxels a frame"):
        save_npz_volumes(tmp_path / "w.npz", frames, SPEC, 30.0, max_voxels=100)
    monkeypatch.setenv("WOMBAT_MAX_VOXELS", "100")  # the variable does the same
    with bad_file(h5, "over the limit of 100 voxels a frame"):
        VolumeSequence(h5)
    with bad_file(npz, "over the limit of 100 voxels a frame"):
        Frames(npz)
    monkeypatch.setenv("WOMBAT_MAX_VOXELS", "120")
    assert len(Frames(h5)) == len(Frames(npz)) == 2


def npz_with_header_only(path, shape, fortran=False) -> Path:
    """An .npz whose occupancy header declares ``shape`` but which holds no data."""
    with zipfile.ZipFile(path, "w") as zf:
        with zf.open("occupancy.npy", "w") as fh:
            np.lib.format.write_array_header_1_0(fh, {"descr": "|u1", "fortran_order": fortran, "shape": shape})
        for key, value in (("origin", np.zeros(3)), ("voxel_size", np.float64(0.02)), ("fps", np.float64(30))):
            with zf.open(f"{key}.npy", "w") as fh:
                np.lib.format.write_array(fh, np.asarray(value))
    return Path(path)


def test_npz_header_declaring_a_huge_array_is_refused(tmp_path):
    p = npz_with_header_only(tmp_path / "huge.npz", (30, 1000, 1000, 1000))
    for read in (load_npz_volumes, NpzFrames, Frames):
        with bad_file(p, "truncated|over the limit"):
            read(p)
    small = npz_with_header_only(tmp_path / "short.npz", (30, 10, 10, 10))
    with bad_file(small, "truncated"):
        NpzFrames(small)


def test_npz_is_streamed_frame_by_frame_and_held_packed(tmp_path):
    spec = GridSpec((100, 100, 100), (0.0, 0.0, 0.0), 0.02)
    T = 20
    p = tmp_path / "long.npz"
    frames = []
    for k in range(T):
        occ = np.zeros(spec.shape, bool)
        occ[k : k + 30, 20:50, 10:80] = True
        frames.append(occ)
    save_npz_volumes(p, frames, spec, 50.0)
    assert p.stat().st_size < 0.01 * T * spec.n_voxels
    tracemalloc.start()
    try:
        held = NpzFrames(p)
        _, peak = tracemalloc.get_traced_memory()
        size, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # the whole array would be T * 1 MB = 20 MB; the reader holds a few frames at a time at most
    assert peak < 5 * spec.n_voxels, peak
    assert size < 0.05 * T * spec.n_voxels, size
    assert len(held) == T and held.spec == spec and held.fps == 50.0
    for k in (0, 7, T - 1, -1):
        np.testing.assert_array_equal(held.frame(k).occupancy, frames[k])
    np.testing.assert_array_equal(held.counts, [30 * 30 * 70] * T)
    with pytest.raises(IndexError):
        held.frame(T)


def test_fortran_order_npz_must_fit_the_cap_whole(tmp_path):
    occ = np.asfortranarray(np.ones((3, *SPEC.shape), np.uint8))
    p = tmp_path / "f.npz"
    np.savez(p, occupancy=occ, origin=np.zeros(3), voxel_size=0.02, fps=30.0)
    np.testing.assert_array_equal(load_npz_volumes(p).occupancy, occ != 0)
    with bad_file(p, "Fortran order, so its 3 frames must be read whole: 360 voxels, over the limit of 200"):
        load_npz_volumes(p, max_voxels=200)


def test_load_npz_volumes_holds_at_most_max_total_voxels(tmp_path):
    p = tmp_path / "v.npz"
    save_npz_volumes(p, np.zeros((4, *SPEC.shape), bool), SPEC, 30.0)
    assert len(load_npz_volumes(p, max_total_voxels=480)) == 4
    with bad_file(p, "declares 4 frames of 120 voxels, 480 in all, over the limit of 479 voxels held at once"):
        load_npz_volumes(p, max_total_voxels=479)
    assert len(NpzFrames(p)) == 4  # no such cap: it holds the frames packed


# ----------------------------------------------------------------------------- not regular files


def fifo_guard(path: Path):
    """A thread that opens ``path`` (a FIFO) for writing and closes it: a reader stuck on it gets EOF,
    so a regression fails the test instead of hanging it. :func:`release` ends the thread."""

    def run():
        fd = os.open(path, os.O_WRONLY)  # returns once a reader has the FIFO open
        os.close(fd)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def release(t: threading.Thread, path: Path) -> None:
    while t.is_alive():
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        time.sleep(0.01)
        os.close(fd)
    t.join()


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
@pytest.mark.parametrize(
    "name, read, error",
    [
        ("v.h5", VolumeSequence, VolumeFileError),
        ("v.h5", Frames, VolumeFileError),
        ("v.npz", load_npz_volumes, VolumeFileError),
        ("v.npz", NpzFrames, VolumeFileError),
        ("v.npz", Frames, VolumeFileError),
        ("rig.yaml", load_rig, RigFileError),
        ("rig.xml", load_rig, RigFileError),
        ("rig.npz", load_rig, RigFileError),
    ],
)
def test_a_fifo_is_refused_not_waited_on(tmp_path, name, read, error):
    p = tmp_path / name
    os.mkfifo(p)
    guard = fifo_guard(p)
    try:
        with bad_file(p, r"is a named pipe \(FIFO\), expected a regular file", error):
            read(p)
    finally:
        release(guard, p)


def test_a_folder_is_refused(tmp_path):
    for read in (VolumeSequence, load_npz_volumes, NpzFrames):
        with bad_file(tmp_path, "is a folder, expected a file"):
            read(tmp_path)


# ----------------------------------------------------------------------------- geometry


@pytest.mark.parametrize(
    "voxel_size, reason",
    [
        (20.0, r"'voxel_size' of 20 m is outside 0.001 .. 1 m \(metres expected; a wrong unit\?\)"),
        (0.0002, "'voxel_size' of 0.0002 m is outside"),
        (0.0, "'voxel_size' must be positive"),
    ],
)
def test_voxel_sizes_that_cannot_be_right(tmp_path, voxel_size, reason):
    p = declared_h5(tmp_path / "v.h5", (1, 6, 5, 4), voxel_size=voxel_size, write_frames=1)
    with bad_file(p, reason):
        VolumeSequence(p)
    z = tmp_path / "v.npz"
    np.savez(z, occupancy=np.zeros((1, 6, 5, 4), np.uint8), origin=np.zeros(3), voxel_size=voxel_size, fps=30.0)
    with bad_file(z, reason):
        load_npz_volumes(z)
    with pytest.raises(GridError, match="voxel size"):
        VolumeSequenceWriter(tmp_path / "w.h5", GridSpec((6, 5, 4), (0, 0, 0), max(voxel_size, 1e-4)), 30.0)


@pytest.mark.parametrize(
    "fps, reason",
    [
        (1e6, "'fps' of 1e\\+06 frames per second is outside 0.1 .. 10000"),
        (0.01, "'fps' of 0.01 frames per second is outside"),
        (-30.0, "'fps' must be positive"),
    ],
)
def test_frame_rates_that_cannot_be_right(tmp_path, fps, reason):
    p = declared_h5(tmp_path / "v.h5", (1, 6, 5, 4), fps=fps, write_frames=1)
    with bad_file(p, reason):
        VolumeSequence(p)
    z = tmp_path / "v.npz"
    np.savez(z, occupancy=np.zeros((1, 6, 5, 4), np.uint8), origin=np.zeros(3), voxel_size=0.02, fps=fps)
    with bad_file(z, reason):
        NpzFrames(z)


def test_writers_refuse_what_readers_refuse(tmp_path):
    with pytest.raises(GridError, match="fps"):
        VolumeSequenceWriter(tmp_path / "w.h5", SPEC, 50_000.0)
    with pytest.raises(GridError, match="voxel size of 2 m"):
        save_npz_volumes(tmp_path / "w.npz", [], GridSpec((6, 5, 4), (0, 0, 0), 2.0), 30.0)
    assert os.listdir(tmp_path) == []


def test_small_arrays_are_checked_on_their_header(tmp_path):
    p = tmp_path / "v.npz"
    np.savez(p, occupancy=np.zeros((1, *SPEC.shape), np.uint8), origin=np.zeros((1000, 3)), voxel_size=0.02, fps=30.0)
    with bad_file(p, r"'origin' must have shape \(3,\), got shape \(1000, 3\)"):
        NpzFrames(p)


# ----------------------------------------------------------------------------- empty sequences


@pytest.mark.parametrize("suffix", [".h5", ".npz"])
def test_a_sequence_of_empty_frames_is_not_tracked_silently(tmp_path, suffix):
    empty = np.zeros((3, *SPEC.shape), bool)
    p = tmp_path / f"empty{suffix}"
    if suffix == ".h5":
        write_h5(p, empty)
    else:
        save_npz_volumes(p, empty, SPEC, 30.0)
    with Frames(p) as frames:
        assert frames.first_occupied() is None
        with bad_file(p, r"all 3 frames are empty: not one occupied voxel in a grid of 6 x 5 x 4; nothing to track"):
            frames.check_not_empty()
        with bad_file(p, r"frames 1 to 1 \(of 3\) are empty"):
            frames.check_not_empty(1, 2)


@pytest.mark.parametrize("suffix", [".h5", ".npz"])
def test_some_empty_frames_are_fine(tmp_path, suffix):
    occ = np.zeros((4, *SPEC.shape), bool)
    occ[2, 1, 1, 1] = True  # the subject is in view in frame 2 only
    p = tmp_path / f"v{suffix}"
    if suffix == ".h5":
        write_h5(p, occ)
    else:
        save_npz_volumes(p, occ, SPEC, 30.0)
    with Frames(p) as frames:
        assert frames.first_occupied() == 2 and frames.first_occupied(3) is None
        frames.check_not_empty()
        frames.check_not_empty(1, 3)
        frames.check_not_empty(5, 9)  # no frame in the range: nothing to say
        with bad_file(p, r"frames 3 to 3 \(of 4\) are empty"):
            frames.check_not_empty(3)
        with bad_file(p, r"frames 0 to 1 \(of 4\) are empty"):
            frames.check_not_empty(0, 2)


def test_a_carving_with_no_voxel_in_any_frame_is_refused(tmp_path, monkeypatch):
    def blind(sil, rig, spec, min_views=None, out=None, fill=True):
        out[...] = 0
        return out

    monkeypatch.setattr(scene_module, "carve", blind)
    J = np.zeros((2, 15, 3))
    J[:, :, 2] = np.linspace(0.1, 1.7, 15)
    J[:, :, 0] = np.linspace(-0.2, 0.2, 15)
    out = tmp_path / "scene"
    with bad_file(out / "volumes.h5", "carving gave not one occupied voxel in any of the 2 frames"):
        scene_from_joints(J, 30.0, out, SceneOptions(voxel_size=0.05, n_cameras=3, image_size=(64, 48)))
    assert not (out / "volumes.h5").exists()
    assert not any(n.startswith(".volumes.h5") for n in os.listdir(out))


def test_a_scene_grid_over_the_cap_is_refused_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setenv("WOMBAT_MAX_VOXELS", "1000")
    J = np.zeros((1, 15, 3))
    J[:, :, 2] = np.linspace(0.1, 1.7, 15)
    with pytest.raises(ValueError, match="the scene's grid has frames of .* over the limit of 1,000"):
        scene_from_joints(J, 30.0, tmp_path / "scene", SceneOptions(voxel_size=0.05))
    assert not (tmp_path / "scene").exists()


def test_ring_rig_scene_rig_round_trip_is_still_valid(tmp_path):
    rig = ring_rig((-1, -1, 0), (1, 1, 2), n_cameras=4)
    rig.save(tmp_path / "rig.yaml")
    assert load_rig(tmp_path / "rig.yaml") == rig


def test_the_demo_scene_is_well_inside_the_limits():
    root = Path(__file__).resolve().parents[3]
    with Frames(root / "projects" / "demo" / "scene") as frames:
        assert frames.spec.n_voxels == 917_280 and frames.spec.n_voxels * 60 < max_voxels()
        assert frames.first_occupied() == 0
        frames.check_not_empty()
    assert load_rig(root / "projects" / "demo" / "scene" / "rig.yaml").n_cameras == 8


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
def test_footage_folders_skip_what_is_not_a_regular_file(tmp_path):
    import cv2

    from core.volume.footage import CameraSource

    cv2.imwrite(str(tmp_path / "frame0.png"), np.zeros((4, 6, 3), np.uint8))
    os.mkfifo(tmp_path / "frame1.png")
    (tmp_path / "frame2.png").mkdir()
    source = CameraSource(tmp_path)
    assert len(source) == 1 and [f.shape for f in source.frames()] == [(4, 6, 3)]
