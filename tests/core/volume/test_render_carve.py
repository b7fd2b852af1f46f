"""Silhouettes by ray casting and shape-from-silhouette carving, against their numpy twins."""

from types import SimpleNamespace

import numpy as np
import pytest

from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.volume.cameras import ring_rig
from core.volume.carve import carve, carve_numpy
from core.volume.render import noisy_silhouettes, render_labels, render_labels_numpy, render_silhouettes
from core.volume.surface import RADII, capsules_from_joints

LO, HI = np.array([-1.25, -1.25, 0.0]), np.array([1.25, 1.25, 2.2])


@pytest.fixture(scope="module")
def joints():
    body = build_default_body()
    _, P = forward_kinematics_batch(body, synthetic_walk(body, 12, fps=30.0))
    return P


def _spec(lo, hi, v):
    shape = tuple(int(n) for n in np.round((hi - lo) / v))
    return SimpleNamespace(shape=shape, origin=lo + v / 2, voxel_size=v)


def test_capsules_are_not_the_tracker_model(joints):
    caps = capsules_from_joints(joints[0])
    assert len(caps.names) == 18 and "head" in caps.names
    # every joint lies inside the body surface
    assert caps.contains(joints[0]).all()
    # about the volume of an adult (60-90 litres), counted without overlaps by sampling
    rng = np.random.default_rng(0)
    pts = rng.uniform(joints[0].min(0) - 0.2, joints[0].max(0) + 0.2, size=(200_000, 3))
    box = np.prod(joints[0].max(0) - joints[0].min(0) + 0.4)
    vol = caps.contains(pts).mean() * box
    assert 0.04 < vol < 0.09
    with pytest.raises(ValueError, match="15 evaluation joints"):
        capsules_from_joints(joints[0][:3])
    assert set(RADII) >= {"thigh", "head", "trunk"}


def test_render_matches_numpy_twin(joints):
    rig = ring_rig(LO, HI, n_cameras=3, size=(96, 72))
    caps = capsules_from_joints(joints[3])
    fast, _ = render_labels(rig, caps)
    slow = render_labels_numpy(rig, caps)
    np.testing.assert_array_equal(fast >= 0, slow >= 0)  # silhouettes identical
    assert np.mean(fast[fast >= 0] == slow[fast >= 0]) > 0.99  # labels agree but for depth ties


def test_silhouettes_contain_projected_joints(joints):
    rig = ring_rig(LO, HI)
    caps = capsules_from_joints(joints[5])
    sil = render_silhouettes(rig, caps)
    assert sil.dtype == np.uint8 and sil.shape == (8, 480, 640)
    uv, _ = rig.project(joints[5])
    ij = np.floor(uv + 0.5).astype(int)
    for c in range(8):
        assert sil[c, ij[c, :, 1], ij[c, :, 0]].all()


def test_carve_matches_numpy_twin(joints):
    rig = ring_rig(LO, HI)
    sil = render_silhouettes(rig, capsules_from_joints(joints[2]))
    spec = SimpleNamespace(shape=(30, 26, 40), origin=np.array([-0.3, -0.25, 0.3]), voxel_size=0.035)
    for k in (None, 6):
        np.testing.assert_array_equal(carve(sil, rig, spec, min_views=k), carve_numpy(sil, rig, spec, min_views=k))


def test_visual_hull_contains_the_body_and_is_solid(joints):
    import scipy.ndimage as ndi

    rig = ring_rig(LO, HI)
    lo = np.floor((joints[7].min(0) - 0.3) / 0.02) * 0.02
    spec = _spec(lo, lo + 0.02 * np.ceil((joints[7].max(0) + 0.3 - lo) / 0.02), 0.02)
    caps = capsules_from_joints(joints[7])
    occ = carve(render_silhouettes(rig, caps), rig, spec)
    idx = np.stack(np.nonzero(np.ones(spec.shape, bool)), axis=-1)
    centres = spec.origin + 0.02 * idx
    inside = caps.contains(centres).reshape(spec.shape)
    # the hull contains every voxel a voxel deep inside the body; at the surface,
    # pixel quantisation decides (a voxel centre inside may project to a pixel
    # whose own ray misses the body)
    deep = ndi.binary_erosion(inside)
    assert occ[deep].all()
    assert (occ[inside] == 1).mean() > 0.97
    # it inflates the body, but not grossly
    assert 1.0 <= occ.sum() / inside.sum() < 1.6
    # no cavities: filling holes adds nothing
    assert ndi.binary_fill_holes(occ).sum() == occ.sum()


def test_min_views_and_noise(joints):
    rig = ring_rig(LO, HI)
    spec = _spec(LO, HI, 0.02)
    sil = render_silhouettes(rig, capsules_from_joints(joints[0]))
    rng = np.random.default_rng(3)
    noisy = noisy_silhouettes(sil, rng, 0.3)
    assert 0 < np.count_nonzero(noisy != sil) < 0.05 * sil.size
    np.testing.assert_array_equal(noisy_silhouettes(sil, rng, 0.0), sil)
    strict = carve(noisy, rig, spec)
    lenient = carve(noisy, rig, spec, min_views=7)
    assert lenient.sum() > strict.sum()
    with pytest.raises(ValueError, match="min_views"):
        carve(sil, rig, spec, min_views=9)
    with pytest.raises(ValueError, match="silhouettes have shape"):
        carve(sil[:3], rig, spec)
    with pytest.raises(ValueError, match="noise level"):
        noisy_silhouettes(sil, rng, 2.0)
