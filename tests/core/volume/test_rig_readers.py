"""Rig readers: OpenCV calibration files, Anipose calibration.toml, per-camera sizes and distortion."""

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.errors import RigFileError
from core.volume.cameras import CameraRig, load_rig, ring_rig
from core.volume.rigs import describe, read_rig, read_rigs

LO, HI = (-1.0, -1.0, 0.0), (1.0, 1.0, 2.0)


@pytest.fixture
def lab_rig():
    """Two cameras of two image sizes, each with its own distortion."""
    base = ring_rig(LO, HI, n_cameras=2)
    K = base.K.copy()
    K[1] = [[900.0, 0.0, 639.5], [0.0, 905.0, 359.5], [0.0, 0.0, 1.0]]
    dist = [np.array([-0.21, 0.05, 0.001, -0.0005, 0.01]), np.array([-0.1, 0.02, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0])]
    return CameraRig(K, base.R, base.t, [[640, 480], [1280, 720]], ("left", "right"), dist)


def _write_opencv(path, rig, nested=True, rodrigues=False, t_scale=1.0):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    for c in range(rig.n_cameras):
        if nested:
            fs.startWriteStruct(rig.names[c], cv2.FILE_NODE_MAP)
        fs.write("camera_matrix", rig.K[c])
        n = 5 if c == 0 else 8
        fs.write("distortion_coefficients", rig.dist[c, :n].reshape(1, -1))
        fs.write("image_width", int(rig.sizes[c, 0]))
        fs.write("image_height", int(rig.sizes[c, 1]))
        if rodrigues:
            fs.write("rvec", cv2.Rodrigues(rig.R[c])[0])
        else:
            fs.write("R", rig.R[c])
        fs.write("T", rig.t[c].reshape(3, 1) / t_scale)
        if nested:
            fs.endWriteStruct()
    fs.release()


def _close(a: CameraRig, b: CameraRig, atol=1e-9):
    assert a.names == b.names
    np.testing.assert_array_equal(a.sizes, b.sizes)
    for x, y in ((a.K, b.K), (a.R, b.R), (a.t, b.t), (a.dist14(), b.dist14())):
        np.testing.assert_allclose(x, y, rtol=0, atol=atol)


@pytest.mark.parametrize("suffix", [".yaml", ".xml"])
@pytest.mark.parametrize("rodrigues", [False, True])
def test_opencv_filestorage_with_distortion_and_two_sizes(lab_rig, tmp_path, suffix, rodrigues):
    p = tmp_path / f"calib{suffix}"
    _write_opencv(p, lab_rig, rodrigues=rodrigues)
    rig = read_rig(p)
    _close(rig, lab_rig)
    assert not rig.one_size and rig.has_distortion
    assert rig.dist.shape == (2, 8)  # the 5-coefficient camera padded with zeros
    with pytest.raises(ValueError, match=r"different image sizes \(left 640x480, right 1280x720\)"):
        _ = rig.width
    assert load_rig(p) == rig


def test_one_camera_per_file_and_image_size_key(lab_rig, tmp_path):
    paths = []
    for c in range(2):
        p = tmp_path / f"cam{c}.yml"
        fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
        fs.write("cameraMatrix", lab_rig.K[c])
        fs.write("dist_coeffs", lab_rig.dist[c])
        fs.write("image_size", tuple(int(v) for v in lab_rig.sizes[c]))
        fs.write("rvec", cv2.Rodrigues(lab_rig.R[c])[0])
        fs.write("tvec", lab_rig.t[c])
        fs.release()
        paths.append(p)
    one = read_rig(paths[1])
    assert one.n_cameras == 1 and one.names == ("cam0",)
    rig = read_rigs(paths)
    assert rig.names == ("cam0", "cam1")  # the files' stems
    np.testing.assert_array_equal(rig.sizes, lab_rig.sizes)
    np.testing.assert_allclose(rig.dist14(), lab_rig.dist14(), atol=1e-12)
    np.testing.assert_allclose(rig.R, lab_rig.R, atol=1e-9)


ANIPOSE = """\
[cam_0]
name = "A"
size = [ 640, 480,]
matrix = [ [ 800.0, 0.0, 319.5,], [ 0.0, 810.0, 239.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.2, 0.04, 0.0, 0.0, 0.0,]
rotation = [ 0.1, -1.2, 0.05,]
translation = [ 120.0, 250.0, 3100.0,]

[cam_1]
name = "B"
size = [ 1920, 1080,]
matrix = [ [ 1400.0, 0.0, 959.5,], [ 0.0, 1400.0, 539.5,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.1, 0.01, 0.001, 0.0, 0.002,]
rotation = [ 0.0, 1.1, 0.0,]
translation = [ -300, 100, 2900,]

[metadata]
adjusted = false
error = 0.41
"""


def test_anipose_toml_read_whole_in_its_unit(tmp_path):
    p = tmp_path / "calibration.toml"
    p.write_text(ANIPOSE)
    mm = read_rig(p, unit="mm")
    assert mm.names == ("A", "B")
    np.testing.assert_array_equal(mm.sizes, [[640, 480], [1920, 1080]])
    np.testing.assert_allclose(mm.t, [[0.12, 0.25, 3.1], [-0.3, 0.1, 2.9]])
    np.testing.assert_allclose(mm.R[0], cv2.Rodrigues(np.array([0.1, -1.2, 0.05]))[0])
    np.testing.assert_allclose(mm.dist, [[-0.2, 0.04, 0, 0, 0], [-0.1, 0.01, 0.001, 0, 0.002]])
    np.testing.assert_allclose(mm.K[0], [[800, 0, 319.5], [0, 810, 239.5], [0, 0, 1]])
    assert np.allclose(read_rig(p).t, mm.t * 1000)  # default metres
    assert np.allclose(load_rig(p, unit="cm").t, mm.t * 10)
    assert np.allclose(read_rig(p, unit=0.001).t, mm.t)
    with pytest.raises(RigFileError, match="unit must be m, cm, mm"):
        read_rig(p, unit="furlong")


def test_own_formats_keep_sizes_and_distortion(lab_rig, tmp_path):
    for suffix in (".npz", ".yaml", ".xml"):
        p = tmp_path / f"rig{suffix}"
        lab_rig.save(p)
        _close(load_rig(p), lab_rig)
    plain = ring_rig(LO, HI, n_cameras=2)
    plain.save(tmp_path / "plain.npz")
    with np.load(tmp_path / "plain.npz") as f:
        assert sorted(f.files) == ["K", "R", "names", "size", "t"]  # unchanged for a rig of one size
    assert load_rig(tmp_path / "plain.npz").dist is None


def test_describe(lab_rig):
    d = describe(lab_rig)
    assert [c["name"] for c in d["cameras"]] == ["left", "right"]
    assert d["cameras"][1]["size"] == [1280, 720]
    assert len(d["cameras"][0]["dist"]) == 8 and np.allclose(d["cameras"][0]["K"], lab_rig.K[0])


def _anipose_with(tmp_path, old, new):
    p = tmp_path / "calibration.toml"
    assert old in ANIPOSE
    p.write_text(ANIPOSE.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    "old, new, reason",
    [
        ('name = "B"', 'name = "B"\nfisheye = true', r"camera 'cam_1': a fisheye"),
        ("size = [ 640, 480,]\n", "", r"camera 'cam_0': missing size"),
        ("distortions = [ -0.2, 0.04, 0.0, 0.0, 0.0,]", "distortions = [ -0.2, 0.04, 0.0,]", "3 values"),
        ("rotation = [ 0.0, 1.1, 0.0,]", "rotation = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]", r"camera 1 \('B'\).*rotat"),
        ("[cam_1]", "[cam_1\n", "not a valid TOML"),
    ],
)
def test_anipose_refused_with_reason(tmp_path, old, new, reason):
    p = _anipose_with(tmp_path, old, new)
    with pytest.raises(RigFileError, match=reason) as err:
        read_rig(p)
    assert str(p) in str(err.value)


def test_opencv_refused_with_reason(lab_rig, tmp_path):
    def variant(name, edit):
        p = tmp_path / name
        _write_opencv(p, lab_rig)
        p.write_text(edit(p.read_text()))
        return p

    fisheye = variant("fisheye.yaml", lambda s: s.replace("right:\n", "right:\n   distortion_model: fisheye\n"))
    with pytest.raises(RigFileError, match=r"fisheye.yaml: camera 'right': the lens model .*fisheye"):
        read_rig(fisheye)
    no_size = variant("nosize.yaml", lambda s: s.replace("   image_width: 1280\n", ""))
    with pytest.raises(RigFileError, match=r"camera 'right': image_width and image_height"):
        read_rig(no_size)
    no_pose = tmp_path / "intrinsics.yaml"
    fs = cv2.FileStorage(str(no_pose), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", lab_rig.K[0])
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    fs.release()
    with pytest.raises(RigFileError, match="pose is missing"):
        read_rig(no_pose)
    six = tmp_path / "six.yaml"
    fs = cv2.FileStorage(str(six), cv2.FILE_STORAGE_WRITE)
    fs.startWriteStruct("right", cv2.FILE_NODE_MAP)
    fs.write("camera_matrix", lab_rig.K[1])
    fs.write("distortion_coefficients", np.zeros((1, 6)))
    fs.write("image_size", (1280, 720))
    fs.write("R", lab_rig.R[1])
    fs.write("T", lab_rig.t[1])
    fs.endWriteStruct()
    fs.release()
    with pytest.raises(RigFileError, match=r"six.yaml: camera 'right': .*6 values"):
        read_rig(six)
    nothing = tmp_path / "empty_map.yaml"
    nothing.write_text("%YAML:1.0\n---\nboard: 7\n")
    with pytest.raises(RigFileError, match="no camera found"):
        read_rig(nothing)


def test_a_rotation_that_is_not_one_is_refused(lab_rig, tmp_path):
    p = tmp_path / "skew.yaml"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.startWriteStruct("cam_a", cv2.FILE_NODE_MAP)
    fs.write("K", lab_rig.K[0])
    fs.write("D", lab_rig.dist[0, :5])
    fs.write("image_size", (640, 480))
    fs.write("R", 2.0 * lab_rig.R[0])
    fs.write("T", lab_rig.t[0])
    fs.endWriteStruct()
    fs.release()
    with pytest.raises(RigFileError, match=r"skew.yaml: camera 0 \('cam_a'\): R must be a rotation"):
        read_rig(p)


_VALID = {}


def _valid_bytes(suffix, tmp_path_factory, lab_rig):
    if suffix not in _VALID:
        path = tmp_path_factory.mktemp("calib") / f"calib{suffix}"
        if suffix == ".toml":
            path.write_text(ANIPOSE)
        else:
            _write_opencv(path, lab_rig, rodrigues=suffix == ".xml")
        _VALID[suffix] = path.read_bytes()
    return _VALID[suffix]


@pytest.mark.parametrize("suffix", [".yaml", ".xml", ".toml"])
@settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_calibration_readers_only_raise_rig_file_error(suffix, data, tmp_path_factory, tmp_path, lab_rig):
    raw = bytearray(_valid_bytes(suffix, tmp_path_factory, lab_rig))
    kind = data.draw(st.sampled_from(["truncate", "flip", "delete", "nest"]))
    if kind == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    elif kind == "flip" and raw:
        for _ in range(data.draw(st.integers(1, 8))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.sampled_from(b" :-[]{}\n\t#.0e!x\"'=<>/"))
    elif kind == "delete" and raw:
        i = data.draw(st.integers(0, len(raw) - 1))
        del raw[i : i + data.draw(st.integers(1, 40))]
    elif kind == "nest":
        depth = data.draw(st.integers(1, 2000))
        raw += {".toml": b"x = " + b"[" * depth, ".xml": b"<a>" * depth}.get(
            suffix, b"".join(b" " * i + b"k:\n" for i in range(depth))
        )
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(bytes(raw))
    try:
        read_rig(path)
    except RigFileError:
        pass


def test_distortion_and_sizes_are_checked_in_the_rig(lab_rig):
    K, R, t = lab_rig.K, lab_rig.R, lab_rig.t
    with pytest.raises(ValueError, match=r"camera 1 \('b'\): 6 distortion coefficients; OpenCV's model has 4, 5"):
        CameraRig(K, R, t, (640, 480), ("a", "b"), [np.zeros(5), np.zeros(6)])
    with pytest.raises(ValueError, match=r"camera 0 \('a'\): distortion coefficients contain NaN"):
        CameraRig(K, R, t, (640, 480), ("a", "b"), [np.full(4, np.nan), np.zeros(4)])
    with pytest.raises(ValueError, match=r"one list of coefficients per camera \(2\), got 1 lists"):
        CameraRig(K, R, t, (640, 480), ("a", "b"), [np.zeros(5)])
    with pytest.raises(ValueError, match=r"image size must be .*shape \(3, 2\)"):
        CameraRig(K, R, t, [[640, 480]] * 3)
    same = CameraRig(K, R, t, [[640, 480], [640, 480]])
    assert same.one_size and same.size.shape == (2,) and same.width == 640
    sub = lab_rig.subset([1])
    assert sub.one_size and sub.width == 1280 and sub.dist.shape == (1, 8)
    assert not lab_rig.without_distortion().has_distortion
    assert lab_rig != lab_rig.without_distortion() and lab_rig == lab_rig.subset([0, 1])
