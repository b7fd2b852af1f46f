"""Camera rigs: projection, the default ring, OpenCV YAML and npz files."""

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
@settings(max_examples=120, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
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
        del raw[i: i + data.draw(st.integers(1, 40))]
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(bytes(raw))
    try:
        load_rig(path)
    except RigFileError:
        pass
