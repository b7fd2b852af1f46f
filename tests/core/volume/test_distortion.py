"""Carving through lens distortion and cameras of different image sizes."""

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.volume.cameras import CameraRig, ring_rig
from core.volume.carve import carve, carve_numpy, lens_limits
from core.volume.render import render_silhouettes
from core.volume.surface import capsules_from_joints

#: Barrel distortion of a wide-angle lens, a little tangential and thin-prism distortion.
DIST = np.array([-0.42, 0.135, 0.0018, -0.0012, -0.018, 0.0, 0.0, 0.0, 0.00075, 0.0, -0.0006, 0.0])


def _iou(a, b):
    a, b = a.astype(bool), b.astype(bool)
    return np.count_nonzero(a & b) / np.count_nonzero(a | b)


def distort_images(images: np.ndarray, rig: CameraRig, dist: np.ndarray) -> np.ndarray:
    """What cameras with ``dist`` record of a pinhole rig's images: each pixel samples its undistorted point."""
    out = np.empty_like(images)
    H, W = images.shape[1:]
    uu, vv = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    pts = np.stack([uu, vv], -1).reshape(-1, 1, 2)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10)
    for c in range(rig.n_cameras):
        und = cv2.undistortPoints(pts, rig.K[c], dist[c], R=None, P=rig.K[c], criteria=criteria).reshape(H, W, 2)
        mx, my = und[..., 0].astype(np.float32), und[..., 1].astype(np.float32)
        out[c] = cv2.remap(images[c], mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return out


@pytest.fixture(scope="module")
def scene():
    """A walker filling the images of 8 cameras 1 m from its box, with lenses of k1 from -0.29 to -0.42."""
    body = build_default_body()
    _, P = forward_kinematics_batch(body, synthetic_walk(body, 6, fps=30.0))
    lo, hi = P[5].min(0) - 0.25, P[5].max(0) + 0.25
    lo[2] = 0.0
    rig = ring_rig(lo, hi, n_cameras=8, size=(640, 480), distance=1.0)
    sil = render_silhouettes(rig, capsules_from_joints(P[5]))
    dist = np.tile(DIST, (rig.n_cameras, 1)) * np.linspace(0.7, 1.0, rig.n_cameras)[:, None]
    lens = CameraRig(rig.K, rig.R, rig.t, rig.size, rig.names, dist)

    def spec(v):
        shape = tuple(int(n) for n in np.round((hi - lo) / v))
        return SimpleNamespace(shape=shape, origin=lo + v / 2, voxel_size=v)

    sil_d = distort_images(sil, rig, dist)
    return SimpleNamespace(rig=rig, lens=lens, sil=sil, sil_d=sil_d, spec=spec, box=(lo, hi), joints=P[5])


def test_distortion_aware_carving_matches_the_pinhole_hull(scene):
    spec = scene.spec(0.02)
    truth = carve(scene.sil, scene.rig, spec)
    aware = carve(scene.sil_d, scene.lens, spec)
    naive = carve(scene.sil_d, scene.rig, spec)  # the distortion ignored
    iou_aware, iou_naive = _iou(aware, truth), _iou(naive, truth)
    # measured: IoU 0.97 through the lens model, 0.89 ignoring it (2 cm voxels); the voxels' count
    # within 0.3 % of the pinhole hull's through the lens model, 8 % fewer ignoring it
    assert iou_aware > 0.95
    assert iou_naive < iou_aware - 0.05
    assert abs(int(aware.sum()) - int(truth.sum())) < 0.02 * truth.sum()
    assert naive.sum() < 0.95 * truth.sum()


def test_lens_kernel_matches_its_numpy_twin_and_opencv(scene):
    spec = scene.spec(0.05)
    np.testing.assert_array_equal(carve(scene.sil_d, scene.lens, spec), carve_numpy(scene.sil_d, scene.lens, spec))
    X = np.random.default_rng(1).uniform(*scene.box, size=(200, 3))
    uv, _ = scene.lens.project(X)
    for c in (0, 7):
        rvec = cv2.Rodrigues(scene.lens.R[c])[0]
        ref, _ = cv2.projectPoints(X, rvec, scene.lens.t[c], scene.lens.K[c], scene.lens.dist[c])
        np.testing.assert_allclose(uv[c], ref.reshape(-1, 2), atol=1e-9)


def test_zero_distortion_carves_bit_for_bit_as_before(scene):
    spec = scene.spec(0.05)
    zeros = CameraRig(scene.rig.K, scene.rig.R, scene.rig.t, scene.rig.size, scene.rig.names, np.zeros((8, 5)))
    assert not zeros.has_distortion
    np.testing.assert_array_equal(carve(scene.sil, zeros, spec), carve(scene.sil, scene.rig, spec))


def test_cameras_of_different_sizes(scene):
    """Camera 0 at twice the resolution sees what it saw: the same hull, from a list of silhouettes."""
    spec = scene.spec(0.04)
    K = scene.rig.K.copy()
    K[0, :2] *= 2.0
    K[0, :2, 2] = K[0, :2, 2] + 0.5  # pixel centres: (u + 0.5) * 2 - 0.5
    sizes = np.repeat(scene.rig.size[None], 8, axis=0)
    sizes[0] = (1280, 960)
    mixed = CameraRig(K, scene.rig.R, scene.rig.t, sizes, scene.rig.names)
    sils = [cv2.resize(scene.sil[0], (1280, 960), interpolation=cv2.INTER_NEAREST)] + list(scene.sil[1:])
    hull = carve(sils, mixed, spec)
    same = carve(scene.sil, scene.rig, spec)
    assert _iou(hull, same) > 0.97
    np.testing.assert_array_equal(hull, carve_numpy(sils, mixed, spec))
    with pytest.raises(ValueError, match="different image sizes: give the silhouettes as a list"):
        carve(scene.sil, mixed, spec)
    with pytest.raises(ValueError, match=r"silhouette 0 \('cam0'\) has shape \(480, 640\), expected \(960, 1280\)"):
        carve(list(scene.sil), mixed, spec)
    with pytest.raises(ValueError, match="different image sizes"):
        render_silhouettes(mixed, capsules_from_joints(np.zeros((15, 3))))


def test_lens_limits_bound_the_image(scene):
    lim = lens_limits(scene.lens)
    assert np.all(np.isfinite(lim))
    # the corners of each image undistort inside the box; points far beyond it are not in any image
    assert np.all(lim[:, 0] < -0.4) and np.all(lim[:, 1] > 0.4)
    assert np.all(np.isinf(lens_limits(scene.rig)))


def test_scene_from_video_with_a_distorted_opencv_calibration(scene, tmp_path):
    """Footage of distorted cameras, an OpenCV calibration file with its distortion: the right hull."""
    from core.cli import main
    from core.volume.footage import render_footage, textured_backgrounds
    from core.volume.grid import GridSpec
    from core.volume.render import render_labels
    from core.volume.scene import open_volumes

    rig, lens = scene.rig, scene.lens
    rng = np.random.default_rng(0)
    bg = textured_backgrounds(rng, rig.n_cameras, rig.width, rig.height)
    colours = rng.uniform(40, 220, size=(18, 3))
    lab, _ = render_labels(rig, capsules_from_joints(scene.joints))
    lab_d = distort_images(lab + 1, rig, lens.dist) - 1  # -1: background, also beyond the pinhole image
    cams, plates = [], []
    for c in range(rig.n_cameras):
        for kind, labels, folders in (("cam", lab_d, cams), ("empty", np.full_like(lab_d, -1), plates)):
            folder = tmp_path / f"{kind}{c}"
            folder.mkdir()
            img = render_footage(labels, bg, colours, rng)
            cv2.imwrite(str(folder / "000.png"), img[c][..., ::-1])
            folders.append(str(folder))
    calib = tmp_path / "calib.yaml"
    fs = cv2.FileStorage(str(calib), cv2.FILE_STORAGE_WRITE)
    for c in range(rig.n_cameras):
        fs.startWriteStruct(f"cam_{c}", cv2.FILE_NODE_MAP)
        fs.write("camera_matrix", lens.K[c])
        fs.write("distortion_coefficients", lens.dist[c].reshape(1, -1))
        fs.write("image_width", rig.width)
        fs.write("image_height", rig.height)
        fs.write("rvec", cv2.Rodrigues(lens.R[c])[0])
        fs.write("tvec", lens.t[c])
        fs.endWriteStruct()
    fs.release()
    rig.save(tmp_path / "pinhole.yaml")  # the same cameras, their distortion ignored
    lo, hi = scene.box
    bounds = " ".join(f"{v:g}" for v in (*lo, *hi))
    spec = GridSpec.from_bounds(lo, hi, 0.03)
    truth = carve(scene.sil, rig, spec)
    ious = {}
    for name in ("calib", "pinhole"):
        args = ["scene", "from-video", "--rig", str(tmp_path / f"{name}.yaml"), "--bounds", bounds, "--voxel", "0.03"]
        for c in range(rig.n_cameras):
            args += ["--camera", cams[c], "--background", plates[c]]
        assert main([*args, "--out", str(tmp_path / name)]) == 0
        with open_volumes(tmp_path / name) as seq:
            ious[name] = _iou(seq.frame(0).occupancy, truth)
    # measured: IoU 0.92 with the calibration's distortion, 0.85 without (segmentation costs some)
    assert ious["calib"] > 0.88 and ious["pinhole"] < ious["calib"] - 0.05


def test_rendering_through_a_lens_is_refused():
    """The synthetic renderer casts pinhole rays: a rig with distortion is refused, not drawn wrong."""
    from core.volume.surface import capsules_from_joints

    body = build_default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, 1))
    rig = ring_rig(np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0]), n_cameras=2, size=(64, 48))
    lens = CameraRig(rig.K, rig.R, rig.t, rig.size, dist=np.tile([-0.2, 0.05, 0.0, 0.0, 0.0], (2, 1)))
    with pytest.raises(ValueError, match="distortion"):
        render_silhouettes(lens, capsules_from_joints(J[0][:15]))
