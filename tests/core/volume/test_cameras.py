"""Camera rigs: projection, the default ring, OpenCV YAML and npz files."""

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.errors import RigFileError
from core.volume.cameras import CameraRig, load_rig, look_at, ring_rig

LO, HI = np.array([-1.25, -1.25, 0.0]), np.array([1.25, 1.25, 2.2])


@pytest.fixture(scope="module")
def rig():
    return ring_rig(LO, HI)


def test_ring_sees_the_whole_volume(rig):
    assert rig.n_cameras == 8 and rig.width == 640 and rig.height == 480
    corners = np.array([[x, y, z] for x in (LO[0], HI[0]) for y in (LO[1], HI[1]) for z in (LO[2], HI[2])])
    uv, depth = rig.project(corners)
    assert np.all(depth > 0)
    assert np.all((uv[..., 0] >= 0) & (uv[..., 0] <= 639) & (uv[..., 1] >= 0) & (uv[..., 1] <= 479))
    heights = rig.centres()[:, 2]
    assert len(np.unique(np.round(heights, 6))) == 2  # two heights, alternating


def test_projection_matches_opencv(rig):
    import cv2

    pts = np.random.default_rng(0).uniform(LO, HI, size=(50, 3))
    uv, _ = rig.project(pts)
    for c in range(rig.n_cameras):
        rvec, _ = cv2.Rodrigues(rig.R[c])
        ref, _ = cv2.projectPoints(pts, rvec, rig.t[c], rig.K[c], None)
        np.testing.assert_allclose(uv[c], ref[:, 0, :], atol=1e-6)


def test_look_at_convention():
    R, t = look_at((0.0, -5.0, 1.0), (0.0, 0.0, 1.0))
    # looking along +y: image right is world +x, image down is world -z
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(R @ [0.0, -5.0, 1.0] + t, 0.0, atol=1e-12)


@pytest.mark.parametrize("suffix", [".npz", ".yaml", ".yml", ".xml"])
def test_round_trip(rig, tmp_path, suffix):
    path = tmp_path / f"rig{suffix}"
    rig.save(path)
    again = load_rig(path)
    assert again == rig
    assert again.names == rig.names
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_yaml_with_rodrigues_vectors(rig, tmp_path):
    import cv2

    path = tmp_path / "rvec.yaml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("num_cameras", 2)
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    for i in range(2):
        fs.write(f"K_{i}", rig.K[i])
        fs.write(f"rvec_{i}", cv2.Rodrigues(rig.R[i])[0])
        fs.write(f"t_{i}", rig.t[i].reshape(3, 1))
    fs.release()
    got = load_rig(path)
    np.testing.assert_allclose(got.R, rig.R[:2], atol=1e-9)


def test_subset_and_perturbed(rig):
    sub = rig.subset([0, 3])
    assert sub.n_cameras == 2 and sub.names == (rig.names[0], rig.names[3])
    p = rig.perturbed(np.random.default_rng(1), rotation_deg=0.5, translation_m=0.01)
    assert p != rig
    angle = np.degrees(np.arccos((np.trace(p.R[0] @ rig.R[0].T) - 1) / 2))
    assert 0.0 < angle < 5.0


def test_invalid_rigs():
    K = np.eye(3)[None]
    with pytest.raises(ValueError, match="rotation"):
        CameraRig(K, 2 * np.eye(3)[None], np.zeros((1, 3)), (640, 480))
    with pytest.raises(ValueError, match="size"):
        CameraRig(K, np.eye(3)[None], np.zeros((1, 3)), (0, 480))
    with pytest.raises(ValueError, match="NaN"):
        CameraRig(K * np.nan, np.eye(3)[None], np.zeros((1, 3)), (640, 480))


def _broken(rig, camera: int, K=None, R=None, t=None):
    """``rig``'s arrays with one camera's K, R or t replaced."""
    Ks, Rs, ts = rig.K.copy(), rig.R.copy(), rig.t.copy()
    for a, v in ((Ks, K), (Rs, R), (ts, t)):
        if v is not None:
            a[camera] = v
    return Ks, Rs, ts


@pytest.mark.parametrize(
    "change, reason",
    [
        ({"K": np.zeros((3, 3))}, r"K must be a camera matrix \[\[fx, s, cx\], \[0, fy, cy\], \[0, 0, 1\]\]"),
        ({"K": np.diag([0.0, 0.0, 1.0])}, "focal lengths must be from 1 to 1e.06 pixels, got fx=0, fy=0"),
        ({"K": np.array([[500.0, 0, 320], [0, -500.0, 240], [0, 0, 1]])}, "fy=-500"),
        ({"K": np.array([[1e9, 0, 320], [0, 1e9, 240], [0, 0, 1]])}, "focal lengths"),
        ({"K": np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 2]])}, "K must be a camera matrix"),
        ({"K": np.array([[500.0, 0, np.nan], [0, 500.0, 240], [0, 0, 1]])}, "K contains NaN"),
        ({"R": np.zeros((3, 3))}, r"R must be a rotation \(orthonormal\)"),
        ({"R": np.diag([1.0, 1.0, -1.0])}, r"its determinant is -1 \(a reflection\)"),
        ({"t": np.array([0.0, np.inf, 0.0])}, "t contains NaN or infinite"),
    ],
)
def test_each_camera_is_checked_and_named(rig, change, reason):
    K, R, t = _broken(rig, 2, **change)
    with pytest.raises(ValueError, match=r"camera 2 \('cam2'\): .*" + reason):
        CameraRig(K, R, t, rig.size, rig.names)


@pytest.mark.parametrize("size", [(640.5, 480), (np.nan, 480), (640, 10**6), (-640, 480), (640,), ("w", "h")])
def test_image_sizes_whole_positive_and_bounded(rig, size):
    with pytest.raises(ValueError, match="size|numbers"):
        CameraRig(rig.K, rig.R, rig.t, size)


def test_rig_sizes_and_names():
    K, R, t = np.eye(3)[None], np.eye(3)[None], np.zeros((1, 3))
    with pytest.raises(ValueError, match="at most 1000 cameras"):
        CameraRig(np.repeat(K, 1001, 0), np.repeat(R, 1001, 0), np.repeat(t, 1001, 0), (640, 480))
    with pytest.raises(ValueError, match="names must be strings"):
        CameraRig(K, R, t, (640, 480), (3,))
    assert CameraRig(K, R, t, np.array([640.0, 480.0])).size.dtype.kind == "i"


def test_ring_rig_and_look_at_arguments():
    with pytest.raises(ValueError, match="target apart from it"):
        look_at((1.0, 2.0, 3.0), (1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="target apart from it"):
        look_at((np.nan, 0.0, 0.0), (0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="from 1 to 1000 cameras"):
        ring_rig(LO, HI, n_cameras=0)
    with pytest.raises(ValueError, match="from 1 to 1000 cameras"):
        ring_rig(LO, HI, n_cameras=2.5)
    with pytest.raises(ValueError, match="capture box"):
        ring_rig(HI, LO)
    with pytest.raises(ValueError, match="distance"):
        ring_rig(LO, HI, distance=0.0)


@pytest.mark.parametrize("suffix", [".npz", ".yaml", ".xml"])
@pytest.mark.parametrize(
    "what, change, reason",
    [
        ("zero camera matrix", {"K": np.zeros((3, 3))}, "K must be a camera matrix"),
        ("zero focal lengths", {"K": np.array([[0.0, 0, 319.5], [0, 0.0, 239.5], [0, 0, 1]])}, "focal lengths"),
        ("reflection", {"R": -np.eye(3)}, "determinant is -1"),
    ],
)
def test_rig_files_with_impossible_cameras_are_refused(rig, tmp_path, suffix, what, change, reason):
    """A zero camera matrix or focal lengths of 0 would carve no voxel (or every voxel) without a word."""
    K, R, t = _broken(rig, 1, **change)
    good = tmp_path / f"good{suffix}"
    rig.save(good)
    p = tmp_path / f"bad{suffix}"
    if suffix == ".npz":
        np.savez(p, K=K, R=R, t=t, size=rig.size, names=np.array(rig.names))
    else:  # the same file with camera 1's matrices replaced (the writer itself would refuse the rig)
        import cv2

        fs = cv2.FileStorage(suffix, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
        fs.write("num_cameras", rig.n_cameras)
        fs.write("image_width", rig.width)
        fs.write("image_height", rig.height)
        for i in range(rig.n_cameras):
            fs.write(f"name_{i}", rig.names[i])
            fs.write(f"K_{i}", K[i])
            fs.write(f"R_{i}", R[i])
            fs.write(f"t_{i}", t[i].reshape(3, 1))
        p.write_text(fs.releaseAndGetString())
    assert load_rig(good) == rig
    with pytest.raises(RigFileError, match=rf"^{re.escape(str(p))}: camera 1 \('cam1'\): .*{reason}"):
        load_rig(p)


def test_rig_npz_arrays_are_checked_on_their_headers(rig, tmp_path):
    p = tmp_path / "big.npz"
    np.savez_compressed(p, K=np.zeros((200_000, 3, 3)), R=rig.R, t=rig.t, size=rig.size)
    assert p.stat().st_size < 100_000
    with pytest.raises(RigFileError, match=r"K declares shape \(200000, 3, 3\) of float64: more than a rig"):
        load_rig(p)


def test_bad_files(tmp_path, rig):
    with pytest.raises(RigFileError, match="no such file"):
        load_rig(tmp_path / "missing.yaml")
    txt = tmp_path / "rig.txt"
    txt.write_text("x")
    with pytest.raises(RigFileError, match="unknown rig file type"):
        load_rig(txt)
    bad = tmp_path / "bad.npz"
    np.savez(bad, K=rig.K, R=rig.R)
    with pytest.raises(RigFileError, match=r"bad.npz: missing key\(s\) t, size"):
        load_rig(bad)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, K=np.array([object()], dtype=object), R=rig.R, t=rig.t, size=rig.size)
    with pytest.raises(RigFileError, match="pickled"):
        load_rig(pickled)
    y = tmp_path / "short.yaml"
    y.write_text("%YAML:1.0\n---\nnum_cameras: 2\nimage_width: 640\nimage_height: 480\n")
    with pytest.raises(RigFileError, match="short.yaml: missing matrix 'K_0'"):
        load_rig(y)


_VALID = {}


def _valid_bytes(suffix, tmp_path_factory):
    if suffix not in _VALID:
        path = tmp_path_factory.mktemp("rig") / f"rig{suffix}"
        ring_rig(LO, HI, n_cameras=2).save(path)
        _VALID[suffix] = path.read_bytes()
    return _VALID[suffix]


@pytest.mark.parametrize("suffix", [".npz", ".yaml"])
@settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_readers_only_raise_rig_file_error(suffix, data, tmp_path_factory, tmp_path):
    raw = bytearray(_valid_bytes(suffix, tmp_path_factory))
    kind = data.draw(st.sampled_from(["random", "truncate", "flip", "delete"]))
    if kind == "random":
        raw = bytearray(data.draw(st.binary(max_size=400)))
    elif kind == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    elif kind == "flip" and raw:
        for _ in range(data.draw(st.integers(1, 8))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] = data.draw(st.integers(0, 255))
    elif raw:
        i = data.draw(st.integers(0, len(raw) - 1))
        del raw[i : i + data.draw(st.integers(1, 40))]
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(bytes(raw))
    try:
        load_rig(path)
    except RigFileError:
        pass
