"""C3D, TRC and BVH writers (core.mocap.writers), each read back by a reader wombat did not write where one is
at hand: the ``c3d`` package, ``ezc3d``, a parse of the TRC as OpenSim's TRCFileAdapter reads it, ``bvhio``;
and the BVH by wombat's own reader, whose joints must be the run's."""

from __future__ import annotations

import warnings

import c3d
import numpy as np
import pytest

from core.app.results import poses_result
from core.errors import ResultFileError
from core.mocap import read_bvh, read_c3d
from core.mocap._common import Y_UP_TO_Z_UP
from core.mocap.writers import (
    BVH_ROTATION_CHANNELS,
    bvh_text,
    trc_text,
    write_bvh,
    write_c3d,
    write_trc,
)
from core.model.default import default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.model.xml import dumps_body, loads_body

FPS = 60.0


@pytest.fixture(scope="module")
def walk():
    """The default body walking 12 frames (with random joint angles on top), frames 7..18 of a sequence."""
    body = default_body()
    rng = np.random.default_rng(3)
    states = synthetic_walk(body, 12, fps=FPS)
    states = body.clip(states + rng.normal(0.0, 0.4, states.shape) * body.is_rotation())
    _, points = forward_kinematics_batch(body, states)
    return body, states, points, np.arange(7, 19)


def _opensim_tokens(line: str) -> list[str]:
    """OpenSim's ``FileAdapter::tokenize`` with the TRC delimiters: a token at every delimiter (empty ones
    kept), and the rest of the line only where it is not empty."""
    tokens, start = [], 0
    for i, ch in enumerate(line):
        if ch in "\t\r":
            tokens.append(line[start:i].strip())
            start = i + 1
    if start < len(line):
        tokens.append(line[start:].strip())
    return tokens


def _read_trc(text: str):
    """The TRC as OpenSim's TRCFileAdapter::extendRead reads it: metadata, marker names, times, points (NaN
    where a field is empty), frame numbers; asserting what it checks."""
    lines = text.split("\n")
    assert lines[0].split()[:3] == ["PathFileType", "4", "(X/Y/Z)"]
    keys = [k for k in _opensim_tokens(lines[1]) if k]
    assert keys == [
        "DataRate",
        "CameraRate",
        "NumFrames",
        "NumMarkers",
        "Units",
        "OrigDataRate",
        "OrigDataStartFrame",
        "OrigNumFrames",
    ]
    values = [v for v in _opensim_tokens(lines[2]) if v]
    meta = dict(zip(keys, values, strict=True))
    m = int(meta["NumMarkers"])
    labels = [v for v in _opensim_tokens(lines[3]) if v]
    assert labels[:2] == ["Frame#", "Time"] and len(labels) == m + 2
    xyz = [v for v in _opensim_tokens(lines[4]) if v]
    assert xyz == [f"{a}{i}" for i in range(1, m + 1) for a in "XYZ"]
    row = 5
    while not lines[row].strip():  # blank lines between the header and the data are skipped
        row += 1
    frames, times, points = [], [], []
    while row < len(lines) and lines[row]:  # an empty line ends the data
        tokens = _opensim_tokens(lines[row])
        assert len(tokens) == 3 * m + 2, f"row {row}: {len(tokens)} fields"
        frames.append(int(tokens[0]))
        times.append(float(tokens[1]))
        points.append([float(t) if t else np.nan for t in tokens[2:]])
        row += 1
    assert len(frames) == int(meta["NumFrames"])
    return meta, labels[2:], np.array(frames), np.array(times), np.array(points).reshape(len(frames), m, 3)


# -- C3D ------------------------------------------------------------------------------------------


def test_c3d_read_by_the_c3d_package(walk, tmp_path):
    body, _, points, frames = walk
    path = tmp_path / "walk.c3d"
    write_c3d(path, points, body.point_names, FPS, frames)
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(f)
        assert [label.strip() for label in reader.point_labels] == list(body.point_names)
        assert reader.point_rate == FPS and reader.header.frame_rate == FPS
        assert reader.get("POINT:UNITS").string_value.strip() == "mm"
        assert reader.first_frame == 8 and reader.frame_count == 12  # C3D counts from 1: frame 7 is 8
        data = np.array([p[:, :4] for _, p, _ in reader.read_frames()])
    np.testing.assert_allclose(data[..., :3], points * 1000.0, atol=1e-3)  # millimetres (float32)
    assert np.all(data[..., 3] == 0)  # every sample valid
    back = read_c3d(path)  # and wombat's own reader, in metres
    assert back.names == body.point_names and back.fps == FPS
    np.testing.assert_allclose(back.positions, points, atol=1e-6)


def test_c3d_read_by_ezc3d(walk, tmp_path):
    ezc3d = pytest.importorskip("ezc3d", reason="ezc3d (a C3D reader in C++) is not installed")
    body, _, points, frames = walk
    path = tmp_path / "walk.c3d"
    write_c3d(path, points, body.point_names, FPS, frames)
    f = ezc3d.c3d(str(path))
    assert f["parameters"]["POINT"]["LABELS"]["value"] == list(body.point_names)
    assert f["parameters"]["POINT"]["UNITS"]["value"] == ["mm"]
    assert f["parameters"]["POINT"]["RATE"]["value"][0] == FPS
    assert f["header"]["points"]["first_frame"] == 7  # ezc3d counts from 0
    xyz = f["data"]["points"][:3]  # (3, J, T), millimetres
    np.testing.assert_allclose(np.transpose(xyz, (2, 1, 0)), points * 1000.0, atol=1e-3)


def test_c3d_marks_missing_frames_and_points_invalid(walk, tmp_path):
    body, _, points, _ = walk
    some = points[:3].copy()
    some[1, 4] = np.nan  # elbow_l not known in the second pose
    path = tmp_path / "gaps.c3d"
    write_c3d(path, some, body.point_names, FPS, [2, 5, 6])
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(f)
        assert reader.first_frame == 3 and reader.frame_count == 5
        raw = np.array([p[:, :4] for _, p, _ in reader.read_frames()])
    assert np.all(raw[1:3, :, 3] == -1) and np.all(raw[1:3, :, :3] == 0)  # frames 3, 4: not seen, at 0
    assert raw[3, 4, 3] == -1 and np.all(raw[3, 4, :3] == 0) and np.all(raw[3, 5, 3] == 0)
    back = read_c3d(path).positions
    assert np.isnan(back[1:3]).all() and np.isnan(back[3, 4]).all()
    np.testing.assert_allclose(back[[0, 4]], some[[0, 2]], atol=1e-6)


def test_c3d_refuses_what_it_cannot_hold(walk, tmp_path):
    body, _, points, frames = walk
    path = tmp_path / "x.c3d"
    with pytest.raises(ResultFileError, match="ASCII") as err:
        write_c3d(path, points[:, :1], ["Kopf-ü"], FPS, frames)
    assert str(path) in str(err.value)
    with pytest.raises(ResultFileError, match="increasing"):
        write_c3d(path, points[:2], body.point_names, FPS, [3, 3])
    with pytest.raises(ResultFileError, match="frame rate"):
        write_c3d(path, points, body.point_names, 0.0, frames)
    with pytest.raises(ResultFileError, match="no frames"):
        write_c3d(path, points[:0], body.point_names, FPS, frames[:0])
    assert not path.exists()


# -- TRC ------------------------------------------------------------------------------------------


def test_trc_as_opensim_reads_it(walk, tmp_path):
    body, _, points, frames = walk
    path = tmp_path / "walk.trc"
    write_trc(path, points, body.point_names, FPS, frames)
    text = path.read_text()
    assert text.splitlines()[0] == "PathFileType\t4\t(X/Y/Z)\twalk.trc"
    meta, names, numbers, times, xyz = _read_trc(text)
    assert meta == {
        "DataRate": "60",
        "CameraRate": "60",
        "NumFrames": "12",
        "NumMarkers": "15",
        "Units": "mm",
        "OrigDataRate": "60",
        "OrigDataStartFrame": "8",
        "OrigNumFrames": "12",
    }
    assert names == list(body.point_names)
    np.testing.assert_array_equal(numbers, frames + 1)  # Frame# counts from 1
    np.testing.assert_allclose(times, frames / FPS, atol=1e-9)  # seconds from wombat's frame 0
    # y up: (x, y, z)_trc = (y, z, x)_wombat, millimetres
    np.testing.assert_allclose(xyz @ Y_UP_TO_Z_UP.T / 1000.0, points, atol=1e-8)
    head, ankle = body.point_names.index("head"), body.point_names.index("ankle_l")
    assert np.all(xyz[:, head, 1] - xyz[:, ankle, 1] > 500)  # the head is up, at OpenSim's +y
    _, _, _, _, z_up = _read_trc(trc_text(points, body.point_names, FPS, frames, up="z"))
    np.testing.assert_allclose(z_up / 1000.0, points, atol=1e-8)


def test_trc_missing_frames_and_points_are_empty_fields(walk):
    body, _, points, _ = walk
    some = points[:2].copy()
    some[1, -1] = np.nan  # the last marker: its empty fields end the row
    _, _, numbers, times, xyz = _read_trc(trc_text(some, body.point_names, FPS, [0, 3]))
    np.testing.assert_array_equal(numbers, [1, 2, 3, 4])
    np.testing.assert_allclose(times, np.arange(4) / FPS)
    assert np.isnan(xyz[1:3]).all() and np.isnan(xyz[3, -1]).all() and np.isfinite(xyz[3, :-1]).all()


def test_trc_refuses_a_name_with_a_tab(walk, tmp_path):
    _, _, points, frames = walk
    with pytest.raises(ResultFileError, match="tabs"):
        write_trc(tmp_path / "x.trc", points[:, :1], ["a\tb"], FPS, frames)


# -- BVH ------------------------------------------------------------------------------------------


def _joint_errors(body, motion, points) -> dict[str, float]:
    """Largest distance (m) per evaluation point that sits on a BVH joint (its segment's origin, or the head's
    End Site) between the BVH read back and ``points``."""
    out = {}
    for j, name in enumerate(body.point_names):
        segment = body.segment_names[body.point_segment[j]]
        if np.linalg.norm(body.point_local[j]) < 1e-12:
            out[name] = float(np.abs(motion.joint(segment) - points[:, j]).max())
        elif f"{segment}_end" in motion.names and not body.children(int(body.point_segment[j])):
            out[name] = float(np.abs(motion.joint(f"{segment}_end") - points[:, j]).max())
    return out


def test_bvh_read_back_gives_the_run_joints(walk, tmp_path):
    body, states, points, frames = walk
    path = tmp_path / "walk.bvh"
    write_bvh(path, body, states, FPS, frames)
    motion = read_bvh(path, unit=1.0)
    assert motion.n_frames == 12 and motion.fps == FPS
    errors = _joint_errors(body, motion, points)
    assert set(errors) == set(body.point_names) - {"thorax"}  # the thorax point lies between joints
    assert max(errors.values()) < 0.001, errors
    assert read_bvh(path).fps == FPS  # the unit guessed from the size: metres
    text = path.read_text()
    assert "Frame Time: 0.01666666667" in text and "Frames: 12" in text
    assert "ROOT pelvis" in text and text.count("JOINT ") == body.n_segments - 1
    assert text.count("CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation") == 1
    assert text.count(f"CHANNELS 3 {' '.join(BVH_ROTATION_CHANNELS)}") == body.n_segments - 1


def test_bvh_channels_are_the_state(walk):
    """The channels hold the state itself: rz, ry, rx in degrees per joint (0 where the model has no axis)."""
    body, states, _, frames = walk
    row = np.array(bvh_text(body, states, FPS, frames).split("\n")[-2].split(), float)
    knee = 3 + 3 * body.segment_names.index("shank_l")
    np.testing.assert_allclose(row[knee : knee + 3], [0.0, 0.0, np.degrees(states[-1, body.dof("knee_l.rx")])])
    root = body.anchor_t[0] + states[-1, :3]  # the pelvis in the world, wombat's axes
    np.testing.assert_allclose(row[:3], root[[1, 2, 0]], atol=1e-6)  # BVH's x, y (up), z
    np.testing.assert_allclose(row[3:6], np.degrees(states[-1, [5, 4, 3]]), atol=1e-6)  # rz, ry, rx


def test_bvh_in_centimetres_and_read_by_bvhio(walk, tmp_path):
    bvhio = pytest.importorskip("bvhio", reason="bvhio (a BVH reader in Python) is not installed")
    body, states, points, frames = walk
    path = tmp_path / "walk.bvh"
    write_bvh(path, body, states, FPS, frames, unit="cm")
    assert max(_joint_errors(body, read_bvh(path, unit=0.01), points).values()) < 0.001
    container = bvhio.readAsBvh(str(path))
    assert container.FrameCount == 12 and abs(container.FrameTime - 1 / FPS) < 1e-9
    root = bvhio.readAsHierarchy(str(path))
    for k in (0, 5, 11):
        root.loadPose(k)
        where = {joint.Name: np.array(joint.PositionWorld) for joint, _, _ in root.layout()}
        for j in range(body.n_points):
            if np.linalg.norm(body.point_local[j]) < 1e-12:
                segment = body.segment_names[body.point_segment[j]]
                np.testing.assert_allclose(Y_UP_TO_Z_UP @ where[segment] / 100.0, points[k, j], atol=1e-3)


def test_bvh_folds_an_anchor_rotation_into_the_channels(walk, tmp_path):
    body, states, _, frames = walk
    xml = dumps_body(body).decode("utf-8")
    xml = xml.replace('<anchor translation="-0 0 -0.3"/>', '<anchor translation="-0 0 -0.3" rotation="10 -20 30"/>')
    turned = loads_body(xml.encode("utf-8"), "turned")
    assert not np.allclose(turned.anchor_R[turned.segment_index("forearm_l")], np.eye(3))
    _, points = forward_kinematics_batch(turned, states)
    write_bvh(tmp_path / "t.bvh", turned, states, FPS, frames)
    assert max(_joint_errors(turned, read_bvh(tmp_path / "t.bvh", unit=1.0), points).values()) < 0.001


def test_bvh_refuses_missing_frames(walk, tmp_path):
    body, states, _, _ = walk
    with pytest.raises(ResultFileError, match="frames 4 to 9 are missing") as err:
        write_bvh(tmp_path / "g.bvh", body, states[:3], FPS, [2, 3, 10])
    assert "C3D or TRC" in str(err.value) and str(tmp_path / "g.bvh") in str(err.value)
    with pytest.raises(ValueError, match="unit"):
        write_bvh(tmp_path / "g.bvh", body, states, FPS, np.arange(12), unit="inch")


# -- through TrackResult.export -------------------------------------------------------------------


def test_result_exports_c3d_trc_bvh(walk, tmp_path):
    body, states, points, frames = walk
    result = poses_result(
        body,
        frames,
        states,
        np.ones(len(frames)),
        {"dof_names": list(body.dof_names), "point_names": list(body.point_names), "fps": FPS},
    )
    for fmt in ("c3d", "trc", "bvh"):
        result.export(tmp_path / "out" / f"r.{fmt}", fmt)
    np.testing.assert_allclose(read_c3d(tmp_path / "out" / "r.c3d").positions, points, atol=1e-6)
    _, names, _, _, xyz = _read_trc((tmp_path / "out" / "r.trc").read_text())
    assert names == list(body.point_names)
    np.testing.assert_allclose(xyz @ Y_UP_TO_Z_UP.T / 1000.0, points, atol=1e-8)
    motion = read_bvh(tmp_path / "out" / "r.bvh", unit=1.0)  # no model_xml: the default model fits
    assert max(_joint_errors(body, motion, points).values()) < 0.001
    result.export(tmp_path / "t.csv", "csv", time_column=True)
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0].startswith("frame,time (s),weight,root.tx (m)")
    assert [line.split(",")[1] for line in lines[1:3]] == [f"{7 / FPS:.6f}", f"{8 / FPS:.6f}"]
    other = poses_result(body, frames, states, np.ones(12), {"fps": FPS})
    other.states = states[:, :20]  # states of no model it holds or knows
    with pytest.raises(ResultFileError, match="no model that fits"):
        other.export(tmp_path / "x.bvh", "bvh")
    with pytest.raises(ResultFileError, match="not its model"):
        other.export(tmp_path / "x.bvh", "bvh", body=body)
    assert not (tmp_path / "x.bvh").exists()
