"""Silhouettes from footage: background models on rendered footage reach IoU >= 0.9."""

import numpy as np
import pytest

from core.errors import VolumeFileError
from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.volume.cameras import ring_rig
from core.volume.footage import BackgroundModel, CameraSource, clean_mask, iou, render_footage, textured_backgrounds
from core.volume.render import render_labels
from core.volume.surface import capsules_from_joints


@pytest.fixture(scope="module")
def footage():
    body = build_default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, 24, fps=15.0))
    rig = ring_rig(np.array([-1.25, -1.25, 0.0]), np.array([1.25, 2.5, 2.2]), n_cameras=4)
    rng = np.random.default_rng(7)
    bg = textured_backgrounds(rng, 4, rig.width, rig.height)
    colours = rng.uniform(40, 220, size=(19, 3))
    empty = np.full((4, rig.height, rig.width), -1, np.int16)
    plates = np.array([render_footage(empty, bg, colours, rng) for _ in range(10)])
    frames, truth = [], []
    for k in range(0, 24, 3):
        lab, _ = render_labels(rig, capsules_from_joints(J[k]))
        truth.append(lab >= 0)
        frames.append(render_footage(lab, bg, colours, rng))
    return plates, np.array(frames), np.array(truth)


@pytest.mark.parametrize("method,threshold", [("median", 30.0), ("mog2", 16.0)])
def test_silhouettes_iou(footage, method, threshold):
    plates, frames, truth = footage
    model = BackgroundModel(method, threshold).fit([plates[:, c] for c in range(plates.shape[1])])
    ious = [iou(model.silhouettes(f)[c], t[c]) for f, t in zip(frames, truth) for c in range(len(t))]
    assert min(ious) >= 0.9, np.round(ious, 3)


def test_clean_mask_fills_holes_and_drops_specks():
    m = np.zeros((60, 60), np.uint8)
    m[10:40, 10:40] = 1
    m[20:25, 20:25] = 0  # a hole
    m[50, 50] = 1  # a speck
    c = clean_mask(m, min_area=10)
    assert c[22, 22] == 1 and c[50, 50] == 0 and c[30, 30] == 1


def test_iou():
    a = np.zeros((4, 4))
    a[:2] = 1
    b = np.zeros((4, 4))
    b[1:3] = 1
    assert iou(a, b) == pytest.approx(1 / 3)
    assert iou(np.zeros(3), np.zeros(3)) == 1.0


def test_camera_source_folder(tmp_path, footage):
    import cv2

    _, frames, _ = footage
    for k in range(3):
        cv2.imwrite(str(tmp_path / f"f{k:03d}.png"), frames[k, 0][..., ::-1])
    src = CameraSource(tmp_path)
    assert len(src) == 3
    got = list(src.frames([0, 2]))
    np.testing.assert_array_equal(got[1], frames[2, 0])
    with pytest.raises(VolumeFileError, match="f000.png: expected a folder of images or a video"):
        CameraSource(tmp_path / "f000.png")
    (tmp_path / "empty").mkdir()
    with pytest.raises(VolumeFileError, match="no images"):
        CameraSource(tmp_path / "empty")
    with pytest.raises(ValueError, match="unknown background method"):
        BackgroundModel("magic")
