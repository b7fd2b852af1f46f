"""Scene variations: subjects, the tapered body, rigs, silhouette errors and cameras out of sync."""

import json

import numpy as np
import pytest

from core.cli import main
from core.mocap import load_eval_joints, load_truth_npz
from core.volume.bodies import (
    BODIES,
    CHILD_BONES,
    SKELETON,
    SUBJECTS,
    TaperedBody,
    _in_round_cone,
    body_from_joints,
    child_joints,
    rescale_skeleton,
    tapered_from_joints,
)
from core.volume.cameras import load_rig, ring_rig
from core.volume.carve import carve
from core.volume.grid import GridSpec
from core.volume.render import (
    add_shadows,
    disk,
    erode_dilate,
    fill_convex,
    noisy_silhouettes,
    punch_holes,
    render_body_silhouettes,
    render_parts_silhouettes,
    render_silhouettes,
    shadow_outline,
    speckle,
)
from core.volume.scene import SCENE_FILES, SceneOptions, open_volumes, scene_bounds, scene_from_joints, scene_from_mocap
from core.volume.surface import EVAL_JOINTS, FACTOR_GROUPS, capsules_from_joints

J = {n: i for i, n in enumerate(EVAL_JOINTS)}
#: small, fast scenes: 4 cm voxels, 160 x 120 images
FAST = dict(voxel_size=0.04, image_size=(160, 120))


@pytest.fixture(scope="module")
def walk(mocap):
    """30 frames of a real walk (CMU 131_01) at 30 fps."""
    joints, _, _ = load_eval_joints(mocap / "cmu_bvh_131" / "131_01.bvh", fps=30.0)
    return joints[:30]


@pytest.fixture(scope="module")
def src(mocap):
    return mocap / "cmu_bvh_131" / "131_01.bvh"


def _volumes(folder) -> list:
    with open_volumes(folder) as seq:
        return [seq.frame(k).occupancy.copy() for k in range(len(seq))]


def _occupied_z(folder) -> tuple:
    """Per frame, the world z of every occupied voxel centre, and the grid."""
    with open_volumes(folder) as seq:
        spec = seq.spec
        return [spec.origin[2] + spec.voxel_size * np.nonzero(seq.frame(k).occupancy)[2] for k in range(len(seq))], spec


# -- defaults: the scene it always was ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "opts",
    [dict(FAST), dict(FAST, noise=0.3, seed=4, calibration_error_deg=0.4, drop_camera=1, min_views=6)],
    ids=["clean", "noise-calibration-drop"],
)
def test_default_options_give_the_scene_of_the_plain_road(walk, tmp_path, opts):
    """Without the new options a scene is carved exactly as before: capsules ray cast in the ring rig of the
    scene's bounds, the old noise and calibration error from one seeded stream, carved."""
    joints = walk[:5]
    o = SceneOptions(**opts)
    scene_from_joints(joints, 30.0, tmp_path / "s", o)
    lo, hi = scene_bounds(joints, o.voxel_size, o.margin)
    spec = GridSpec.from_bounds(lo, hi, o.voxel_size)
    rng = np.random.default_rng(o.seed)
    rig = ring_rig(*spec.bounds(), n_cameras=o.n_cameras, size=o.image_size)
    used = [c for c in range(rig.n_cameras) if c != o.drop_camera]
    carve_rig = rig.subset(used)
    if o.calibration_error_deg > 0:
        carve_rig = carve_rig.perturbed(rng, o.calibration_error_deg, o.calibration_error_deg * 0.01)
    for k, got in enumerate(_volumes(tmp_path / "s")):
        sil = render_silhouettes(rig, capsules_from_joints(joints[k]))[used]
        if o.noise > 0:
            sil = noisy_silhouettes(sil, rng, o.noise)
        np.testing.assert_array_equal(got, carve(sil, carve_rig, spec, min_views=o.min_views))
    desc = json.loads((tmp_path / "s" / SCENE_FILES["description"]).read_text())
    assert desc["options"]["subject"] == "average" and desc["options"]["body"] == "capsules"
    assert desc["options"]["camera_heights"] == [0.9, 2.4] and desc["options"]["desync_cameras"] == 0
    assert set(desc["cameras"]) == {"n", "used_for_carving", "file"}  # no random choices to record


def test_options_are_validated_with_clear_messages():
    for bad, match in [
        (dict(subject="fat"), "subject must be one of average, slim, heavy, child"),
        (dict(body="cubes"), "body must be one of capsules, tapered"),
        (dict(ring_distance=0.0), "ring_distance must be from 0.3 to 100 m"),
        (dict(ring_distance=float("nan")), "ring_distance"),
        (dict(camera_heights=()), "camera_heights must be 1 to 64 numbers"),
        (dict(camera_heights=(0.9, -1.0)), "camera_heights must be from 0 to 20 m"),
        (dict(camera_heights="0.9,2.4"), "camera_heights must be 1 to 64 numbers"),
        (dict(image_size=(1280,)), "image_size must be 2 numbers"),
        (dict(image_size=(8, 720)), "image_size must be two whole numbers"),
        (dict(image_size=(640.5, 480)), "image_size must be two whole numbers"),
        (dict(speckle=0.6), "speckle must be a fraction of pixels from 0 to 0.5"),
        (dict(speckle=-0.1), "speckle"),
        (dict(erode_dilate_px=-1), "erode_dilate_px must be a whole number from 0 to 20"),
        (dict(erode_dilate_px=1.5), "erode_dilate_px"),
        (dict(holes=True), "holes must be a whole number"),
        (dict(shadows="yes"), "shadows must be true or false"),
        (dict(desync_cameras=9), r"desync_cameras must be a whole number from 0 to 8 \(cameras used"),
        (dict(desync_cameras=8, drop_camera=0), "from 0 to 7"),
    ]:
        with pytest.raises(ValueError, match=match):
            SceneOptions(**bad)
    # lists (from JSON) are taken as tuples, so options stay hashable and scene.json the same
    o = SceneOptions(image_size=[1280, 720], camera_heights=[0.5, 3])
    assert o.image_size == (1280, 720) and o.camera_heights == (0.5, 3.0)
    assert hash(o) == hash(SceneOptions(image_size=(1280, 720), camera_heights=(0.5, 3.0)))


# -- subjects -------------------------------------------------------------------------------------------------


def test_subject_factors_scale_the_capsules_per_group(walk):
    base = capsules_from_joints(walk[0])
    heavy = capsules_from_joints(walk[0], SUBJECTS["heavy"])
    slim = capsules_from_joints(walk[0], SUBJECTS["slim"])
    i = base.names.index("thigh_l")
    assert heavy.radius[i] == pytest.approx(1.2 * base.radius[i]) and slim.radius[i] == pytest.approx(
        0.85 * base.radius[i]
    )
    head = base.names.index("head")
    assert heavy.radius[head] == base.radius[head]  # the head is no fatter

    def trunk_extent(caps, axis):  # the trunk's width (left) or depth (forward) at the bottom of its capsules
        t = [caps.names.index("trunk_l"), caps.names.index("trunk_r")]
        ends = caps.a[t] @ axis
        return float(ends.max() - ends.min() + 2 * caps.radius[t[0]])

    P = walk[0]
    up = P[J["thorax"]] - P[J["pelvis"]]
    up /= np.linalg.norm(up)
    left = P[J["hip_l"]] - P[J["hip_r"]]  # the capsule body's axes
    left /= np.linalg.norm(left)
    forward = np.cross(left, up)
    for caps, (fw, fd) in ((heavy, (1.15, 1.4)), (slim, (0.88, 0.8))):
        assert trunk_extent(caps, left) == pytest.approx(fw * trunk_extent(base, left))  # wider
        assert trunk_extent(caps, forward) == pytest.approx(fd * trunk_extent(base, forward))  # and deeper
    with pytest.raises(ValueError, match="unknown body factor group 'belly'"):
        capsules_from_joints(walk[0], {"belly": 1.2})
    with pytest.raises(ValueError, match="body factor 'arms' must be a number in"):
        capsules_from_joints(walk[0], {"arms": 0.0})
    assert all(set(f) <= set(FACTOR_GROUPS) for f in SUBJECTS.values())


def test_subject_scenes_order_by_size(src, tmp_path):
    occ = {}
    for s in ("slim", "average", "heavy"):
        d = scene_from_mocap(src, tmp_path / s, frames=2, options=SceneOptions(subject=s, **FAST))
        occ[s] = d["stats"]["occupied_voxels_mean"]
        assert d["options"]["subject"] == s
        assert 1.0 < d["stats"]["hull_inflation"] < 1.8
    assert occ["slim"] < 0.9 * occ["average"] and occ["heavy"] > 1.2 * occ["average"]


def test_rescaled_skeleton_scales_bones_and_keeps_the_motion(walk):
    child = child_joints(walk)
    assert child.shape == walk.shape
    for parent, kid, group in SKELETON:
        p, c = J[parent], J[kid]
        bone, new = walk[:, c] - walk[:, p], child[:, c] - child[:, p]
        np.testing.assert_allclose(
            np.linalg.norm(new, axis=1), CHILD_BONES[group] * np.linalg.norm(bone, axis=1), rtol=1e-9
        )
        # each bone keeps its direction, so every angle between bones is the recorded one
        np.testing.assert_allclose(
            new / np.linalg.norm(new, axis=1, keepdims=True),
            bone / np.linalg.norm(bone, axis=1, keepdims=True),
            atol=1e-9,
        )
    knee, hip, ankle = J["knee_l"], J["hip_l"], J["ankle_l"]

    def angle(P):
        a, b = P[:, hip] - P[:, knee], P[:, ankle] - P[:, knee]
        return np.arccos(np.sum(a * b, axis=1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1))

    np.testing.assert_allclose(angle(child), angle(walk), atol=1e-9)
    # the pelvis travels 0.65 as far (the legs' factor), and the lowest point stays on the floor
    pel = J["pelvis"]
    np.testing.assert_allclose(
        child[:, pel, :2] - child[0, pel, :2], 0.65 * (walk[:, pel, :2] - walk[0, pel, :2]), atol=1e-9
    )
    assert child[..., 2].min() == pytest.approx(walk[..., 2].min())
    stature = child[:, J["head"], 2].max() + 0.1  # the head joint is the head's centre
    assert 1.0 < stature < 1.35, stature

    # a child's head is larger relative to its legs
    def length(P, *names):
        return sum(np.linalg.norm(P[0, J[a]] - P[0, J[b]]) for a, b in zip(names, names[1:]))

    neck, leg = ("thorax", "head"), ("hip_l", "knee_l", "ankle_l")
    assert length(child, *neck) / length(child, *leg) > 1.2 * length(walk, *neck) / length(walk, *leg)
    # factor 1 everywhere is the recorded motion
    np.testing.assert_allclose(rescale_skeleton(walk, {}), walk, atol=1e-12)
    with pytest.raises(ValueError, match="unknown bone group 'tail'"):
        rescale_skeleton(walk, {"tail": 0.5})
    with pytest.raises(ValueError, match="bone factor 'legs' must be from 0.1 to 3"):
        rescale_skeleton(walk, {"legs": 0.0})
    with pytest.raises(ValueError, match=r"joints \(T, 15, 3\)"):
        rescale_skeleton(walk[0], {})


def test_child_scene_truth_is_the_childs(src, walk, tmp_path):
    d = scene_from_mocap(src, tmp_path / "c", frames=4, options=SceneOptions(subject="child", **FAST))
    truth = load_truth_npz(tmp_path / "c" / SCENE_FILES["truth"])
    np.testing.assert_allclose(truth.positions, child_joints(walk[:4]), atol=1e-5)
    adult = scene_from_mocap(src, tmp_path / "a", frames=4, options=SceneOptions(**FAST))
    assert d["stats"]["occupied_voxels_mean"] < 0.6 * adult["stats"]["occupied_voxels_mean"]
    # the child's joints lie in its volume
    with open_volumes(tmp_path / "c") as seq:
        for k in range(len(seq)):
            assert np.all(seq.frame(k).distance_to_occupied(truth.positions[k]) <= 1.0)


# -- the tapered body ------------------------------------------------------------------------------------------


def test_round_cone_is_the_hull_of_its_two_spheres():
    rng = np.random.default_rng(1)
    for a, b, ra, rb in [
        ((0, 0, 0), (0.4, 0.1, 0.0), 0.09, 0.05),
        ((0, 0, 0), (0, 0, -0.3), 0.04, 0.07),
        ((0, 0, 0), (0.02, 0, 0), 0.1, 0.03),  # one sphere holds the other
    ]:
        a, b = np.array(a, float), np.array(b, float)
        p = rng.uniform(-0.25, 0.55, size=(20000, 3))
        w = np.linspace(0.0, 1.0, 2001)
        centres = a + w[:, None] * (b - a)
        radii = ra + w * (rb - ra)
        # the union of the spheres on the segment with radii interpolated, by brute force
        d = np.min(np.linalg.norm(p[:, None] - centres[None], axis=2) - radii[None], axis=1)
        got = _in_round_cone(p, a, b, ra, rb)
        clear = np.abs(d) > 1e-4  # leave the points within 0.1 mm of the surface (the brute force's step)
        np.testing.assert_array_equal(got[clear], d[clear] <= 0)


def test_tapered_body_is_another_construction(walk):
    body = tapered_from_joints(walk[0])
    assert isinstance(body, TaperedBody)
    assert {"thigh_l", "shank_r", "trunk", "pelvis", "head", "foot_l"} <= set(body.names)
    assert body.contains(walk[0]).all()  # every joint inside
    i = body.names.index("thigh_l")
    assert body.ra[i] > 1.4 * body.rb[i]  # thick at the hip, thin at the knee
    trunk = body.axes[body.names.index("trunk") - len(body.a)]
    half = np.linalg.norm(trunk, axis=0)  # up, width, depth
    assert half[1] > 1.4 * half[2]  # wider than deep
    lo, hi = walk[0].min(0) - 0.3, walk[0].max(0) + 0.3
    pts = np.random.default_rng(0).uniform(lo, hi, size=(200_000, 3))
    vol = body.contains(pts).mean() * np.prod(hi - lo)
    assert 0.04 < vol < 0.09  # an adult's 40 to 90 litres
    blo, bhi = body.bounds()
    assert np.all(pts[body.contains(pts)] >= blo) and np.all(pts[body.contains(pts)] <= bhi)
    heavy = tapered_from_joints(walk[0], SUBJECTS["heavy"])
    assert heavy.contains(pts).mean() * np.prod(hi - lo) > 1.2 * vol
    with pytest.raises(ValueError, match="15 evaluation joints"):
        tapered_from_joints(walk[0][:4])
    assert set(BODIES) == {"capsules", "tapered"}


def test_tapered_silhouettes_are_the_bodys_projection(walk):
    body = tapered_from_joints(walk[5])
    lo, hi = scene_bounds(walk, 0.02, 0.3)
    rig = ring_rig(lo, hi, n_cameras=4, size=(320, 240))
    sil = render_parts_silhouettes(rig, body)
    assert sil.shape == (4, 240, 320) and sil.dtype == np.uint8
    np.testing.assert_array_equal(render_body_silhouettes(rig, body), sil)
    # every point inside the body projects into its silhouette (but at the rim, where rounding decides)
    pts = np.random.default_rng(2).uniform(*body.bounds(), size=(400_000, 3))
    inside = pts[body.contains(pts)]
    uv, _ = rig.project(inside)
    ij = np.floor(uv + 0.5).astype(int)
    for c in range(4):
        assert sil[c, ij[c, :, 1], ij[c, :, 0]].mean() > 0.99
        # and the silhouette is no bigger than the body's projection, a pixel's rim aside
        seen = np.zeros_like(sil[c])
        seen[ij[c, :, 1], ij[c, :, 0]] = 1
        import cv2

        assert sil[c].sum() <= cv2.dilate(seen, disk(1)).sum()


def test_round_cones_of_one_radius_render_as_the_ray_cast_capsules(walk):
    """The two renderers, two methods: cones whose radii are equal are the capsule body, and the outline
    polygons fill the same pixels as the ray cast but for a few on the rim."""
    caps = capsules_from_joints(walk[3])
    cones = TaperedBody(caps.a, caps.b, caps.radius, caps.radius, np.zeros((0, 3)), np.zeros((0, 3, 3)), caps.names)
    lo, hi = scene_bounds(walk, 0.02, 0.3)
    for size in ((320, 240), (1280, 720)):
        rig = ring_rig(lo, hi, n_cameras=4, size=size)
        ray, hull = render_silhouettes(rig, caps), render_parts_silhouettes(rig, cones)
        assert np.count_nonzero(ray != hull) < 0.003 * ray.sum(), size
    np.testing.assert_array_equal(cones.contains(walk[3]), caps.contains(walk[3]))


def test_an_ellipsoid_renders_as_its_rays_see_it():
    """One tilted ellipsoid: the pixels whose rays meet it (solved exactly) are its silhouette, but for a
    few on the rim."""
    lo, hi = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 1.0, 2.0])
    rig = ring_rig(lo, hi, n_cameras=3, size=(640, 480))
    c, _ = np.linalg.qr(np.random.default_rng(4).normal(size=(3, 3)))
    axes = c * np.array([0.3, 0.12, 0.07])  # semi-axes as columns
    centre = np.array([0.1, -0.1, 1.1])
    body = TaperedBody(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0), centre[None], axes[None], ("e",))
    sil = render_parts_silhouettes(rig, body)
    u, v = np.meshgrid(np.arange(640), np.arange(480))
    for k in range(3):
        K, R, eye = rig.K[k], rig.R[k], rig.centres()[k]
        rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1) @ R  # world
        o = np.linalg.solve(axes, eye - centre)
        d = rays @ np.linalg.inv(axes).T
        hit = (d @ o) ** 2 - np.sum(d * d, -1) * (o @ o - 1.0) >= 0
        assert hit.sum() > 1000
        assert np.count_nonzero(hit != sil[k]) <= 0.01 * hit.sum(), k


def test_fill_convex_fills_the_pixels_whose_centres_are_inside():
    img = np.zeros((6, 8), np.uint8)
    fill_convex(img, [(0.5, 0.5), (3.5, 0.5), (3.5, 2.0), (0.5, 2.0)])
    expect = np.zeros_like(img)
    expect[1:3, 1:4] = 1  # centres 1..3 across, rows 1 and 2 (2.0 on the edge counts)
    np.testing.assert_array_equal(img, expect)
    img[:] = 0
    fill_convex(img, [(-5.0, -5.0), (14.0, -5.0), (-5.0, 14.0)])  # reaching out of the image: clipped
    assert img[0].all() and img[:, 0].all() and img[5, 7] == 0
    img[:] = 0
    fill_convex(img, [(2.0, 2.0)])  # a point: nothing
    assert not img.any()


def test_tapered_hull_contains_the_body_and_the_stats_use_it(src, walk, tmp_path):
    import scipy.ndimage as ndi

    d = scene_from_mocap(src, tmp_path / "t", frames=3, options=SceneOptions(body="tapered", voxel_size=0.03))
    assert d["options"]["body"] == "tapered"
    with open_volumes(tmp_path / "t") as seq:
        spec, occ = seq.spec, seq.frame(0).occupancy
    idx = np.stack(np.nonzero(np.ones(spec.shape, bool)), axis=-1)
    inside = tapered_from_joints(walk[0]).contains(spec.origin + spec.voxel_size * idx).reshape(spec.shape)
    assert occ[ndi.binary_erosion(inside)].all()  # voxels a voxel deep inside the body are in the hull
    assert 1.0 < occ.sum() / inside.sum() < 1.6
    # body_voxels_mean counts the tapered body, not the capsules
    assert d["stats"]["body_voxels_mean"] == pytest.approx(
        np.mean([body_count(walk[k], spec, "tapered") for k in range(3)])
    )
    assert body_count(walk[0], spec, "tapered") != body_count(walk[0], spec, "capsules")


def body_count(joints, spec, body):
    idx = np.stack(np.nonzero(np.ones(spec.shape, bool)), axis=-1)
    return int(body_from_joints(joints, body).contains(spec.origin + spec.voxel_size * idx).sum())


# -- rigs ------------------------------------------------------------------------------------------------------


def test_ring_distance_heights_and_image_size_reach_the_rig(src, tmp_path):
    o = SceneOptions(ring_distance=4.0, camera_heights=(0.5, 3.0), n_cameras=6, image_size=(1280, 720), voxel_size=0.04)
    d = scene_from_mocap(src, tmp_path / "r", frames=2, options=o)
    rig = load_rig(tmp_path / "r" / SCENE_FILES["rig"])
    assert (rig.width, rig.height, rig.n_cameras) == (1280, 720, 6)
    with open_volumes(tmp_path / "r") as seq:
        lo, hi = seq.spec.bounds()
    centres = rig.centres()
    ring = np.hypot(*(centres[:, :2] - 0.5 * (lo + hi)[:2]).T)
    np.testing.assert_allclose(ring, 0.5 * np.hypot(*(hi - lo)[:2]) + 4.0, atol=1e-6)
    np.testing.assert_allclose(centres[:, 2] - lo[2], [0.5, 3.0] * 3, atol=1e-6)
    assert d["options"]["ring_distance"] == 4.0 and d["options"]["camera_heights"] == [0.5, 3.0]
    assert d["options"]["image_size"] == [1280, 720]
    base = scene_from_mocap(src, tmp_path / "b", frames=2, options=SceneOptions(voxel_size=0.04, n_cameras=6))
    ratio = d["stats"]["occupied_voxels_mean"] / base["stats"]["occupied_voxels_mean"]
    assert 0.85 < ratio < 1.15  # another rig, about the same hull


# -- silhouette errors -----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def blob():
    """Two cameras' silhouettes: a filled ellipse and a rectangle, 120 x 160."""
    import cv2

    sil = np.zeros((2, 120, 160), np.uint8)
    cv2.ellipse(sil[0], (80, 60), (40, 30), 20.0, 0.0, 360.0, 1, -1)
    sil[1, 20:100, 50:90] = 1
    return sil


def test_speckle_flips_about_the_fraction_asked(blob):
    rng = np.random.default_rng(0)
    for f in (0.005, 0.05):
        out = speckle(blob, rng, f)
        flipped = np.mean(out != blob)
        assert abs(flipped - f) < 0.15 * f + 0.001, (f, flipped)
        assert set(np.unique(out)) <= {0, 1}
    np.testing.assert_array_equal(speckle(blob, rng, 0.0), blob)
    np.testing.assert_array_equal(
        speckle(blob, np.random.default_rng(5), 0.01), speckle(blob, np.random.default_rng(5), 0.01)
    )
    with pytest.raises(ValueError, match="speckle must be a fraction"):
        speckle(blob, rng, 0.7)


def test_erode_by_one_removes_the_boundary_dilate_adds_the_rim(blob):
    def neighbours(s):  # per pixel, its 4 neighbours (outside the image: background)
        p = np.pad(s, 1)
        return p[:-2, 1:-1], p[2:, 1:-1], p[1:-1, :-2], p[1:-1, 2:]

    boundary = (blob[0] == 1) & (np.minimum.reduce(neighbours(blob[0])) == 0)
    rim = (blob[1] == 0) & (np.maximum.reduce(neighbours(blob[1])) == 1)
    out = erode_dilate(blob, [-1, 1])
    np.testing.assert_array_equal(out[0], blob[0] & ~boundary)
    np.testing.assert_array_equal(out[1], blob[1] | rim)
    assert out[1].sum() == blob[1].sum() + 2 * (80 + 40)  # a rectangle grows by its perimeter
    two = erode_dilate(blob, [-2, 0])
    assert two[0].sum() < out[0].sum() and np.array_equal(two[1], blob[1])
    with pytest.raises(ValueError, match="one number of pixels per camera"):
        erode_dilate(blob, [1])


def test_holes_are_punched_into_the_silhouette_only(blob):
    rng = np.random.default_rng(3)
    out = punch_holes(blob, rng, 5)
    assert np.all(out <= blob)  # only silhouette pixels are removed
    import scipy.ndimage as ndi

    for c in range(2):
        lost = blob[c] & (1 - out[c])
        assert lost.sum() > 5
        assert ndi.label(lost)[1] <= 5  # at most five blobs (some may overlap)
        assert lost.sum() <= 5 * np.pi * (0.5 * max(3.0, 0.015 * 160) + 1) ** 2
    np.testing.assert_array_equal(punch_holes(blob, rng, 0), blob)
    with pytest.raises(ValueError, match="holes must be >= 0"):
        punch_holes(blob, rng, -1)


def test_holes_and_speckle_carve_voxels_away_erosion_too_dilation_adds(src, tmp_path):
    base = scene_from_mocap(src, tmp_path / "base", frames=3, options=SceneOptions(**FAST))["stats"]
    c = base["occupied_voxels_mean"]
    for name, opts in [("holes", dict(holes=6)), ("speckle", dict(speckle=0.01))]:
        d = scene_from_mocap(src, tmp_path / name, frames=3, options=SceneOptions(**opts, **FAST))
        assert d["stats"]["occupied_voxels_mean"] < c, name
    # erosion or dilation, chosen per camera once per scene with the seed, recorded
    signs = {}
    for seed in (7, 8):
        d = scene_from_mocap(
            src, tmp_path / f"e{seed}", frames=3, options=SceneOptions(erode_dilate_px=2, seed=seed, **FAST)
        )
        signs[seed] = d["cameras"]["erode_dilate_px"]
        assert len(signs[seed]) == 8 and set(signs[seed]) <= {-2, 2}
        assert d["stats"]["occupied_voxels_mean"] != c
    assert signs[7] != signs[8]


def test_erosion_thins_and_dilation_fattens_the_hull(walk):
    lo, hi = scene_bounds(walk[:1], 0.04, 0.3)
    spec = GridSpec.from_bounds(lo, hi, 0.04)
    rig = ring_rig(*spec.bounds(), n_cameras=8, size=(160, 120))
    sil = render_silhouettes(rig, capsules_from_joints(walk[0]))
    n = carve(sil, rig, spec).sum()
    assert carve(erode_dilate(sil, [-1] * 8), rig, spec).sum() < n < carve(erode_dilate(sil, [1] * 8), rig, spec).sum()


def test_shadows_add_voxels_near_the_floor_only(src, walk, tmp_path):
    base = scene_from_mocap(src, tmp_path / "b", frames=3, options=SceneOptions(**FAST))
    d = scene_from_mocap(src, tmp_path / "s", frames=3, options=SceneOptions(shadows=True, **FAST))
    assert d["stats"]["occupied_voxels_mean"] > base["stats"]["occupied_voxels_mean"]
    shadow = d["cameras"]["shadows"]
    assert shadow["floor"] == 0.0 and np.hypot(*shadow["light_direction"]) == pytest.approx(1.0)
    with_shadow, without = _volumes(tmp_path / "s"), _volumes(tmp_path / "b")
    with open_volumes(tmp_path / "s") as seq:
        spec = seq.spec
    for k in range(3):
        assert np.all(with_shadow[k] >= without[k])  # the hull only grows
        added = np.argwhere(with_shadow[k] > without[k])
        assert len(added) > 0
        z = spec.origin[2] + spec.voxel_size * added[:, 2]
        # at the floor: most no higher than the shadow's slab and a voxel; the rest where a camera's shadow
        # and foot merge, below the knees
        assert np.mean(z < 0.03 + spec.voxel_size) > 0.75
        assert z.max() < 0.3 < walk[k, [J["knee_l"], J["knee_r"]], 2].min()
        # and near a foot
        xy = spec.origin[:2] + spec.voxel_size * added[:, :2]
        ankles = walk[k, [J["ankle_l"], J["ankle_r"]], :2]
        assert np.min(np.linalg.norm(xy[:, None] - ankles[None], axis=2), axis=1).max() < 0.35


def test_shadow_outline_and_projection(walk):
    out = shadow_outline((0.2, 0.3, 0.1), 0.0, (1.0, 0.0))
    assert out.shape == (128, 3) and set(np.round(out[:, 2], 6)) == {0.0, 0.03}
    assert out[:, 0].max() == pytest.approx(0.2 + 0.06 + 0.2) and out[:, 1].max() == pytest.approx(0.3 + 0.12)
    lo, hi = scene_bounds(walk, 0.04, 0.3)
    rig = ring_rig(lo, hi, n_cameras=3, size=(160, 120))
    empty = np.zeros((3, 120, 160), np.uint8)
    sil = add_shadows(empty, rig, walk[0, [J["ankle_l"]]], 0.0, (0.0, 1.0))
    assert np.all(sil.sum(axis=(1, 2)) > 0)
    # the shadow's pixels lie below the ankle's in every image (it is on the floor)
    uv, _ = rig.project(walk[0, J["ankle_l"]])
    for c in range(3):
        rows = np.nonzero(sil[c].any(axis=1))[0]
        assert rows.mean() > uv[c, 0, 1]
    with pytest.raises(ValueError, match="silhouettes have shape"):
        add_shadows(empty[:2], rig, walk[0, [J["ankle_l"]]], 0.0, (0.0, 1.0))


# -- cameras out of sync ---------------------------------------------------------------------------------------


def test_desync_cameras_see_the_previous_frame(walk, tmp_path):
    joints = walk[:4]
    scene_from_joints(joints, 30.0, tmp_path / "b", SceneOptions(**FAST))
    d = scene_from_joints(joints, 30.0, tmp_path / "d", SceneOptions(desync_cameras=2, seed=3, **FAST))
    late = d["cameras"]["desync"]
    assert len(late) == 2 and len(set(late)) == 2 and all(0 <= c < 8 for c in late)
    assert d["options"]["desync_cameras"] == 2
    a, b = _volumes(tmp_path / "b"), _volumes(tmp_path / "d")
    np.testing.assert_array_equal(a[0], b[0])  # frame 0 sees frame 0
    assert all(not np.array_equal(a[k], b[k]) for k in range(1, 4))
    # by hand: the late cameras' silhouettes from the frame before
    spec = GridSpec.from_bounds(*scene_bounds(joints, 0.04, 0.3), 0.04)
    rig = ring_rig(*spec.bounds(), n_cameras=8, size=(160, 120))
    for k in (1, 3):
        now = render_silhouettes(rig, capsules_from_joints(joints[k]))
        before = render_silhouettes(rig, capsules_from_joints(joints[k - 1]))
        now[late] = before[late]
        np.testing.assert_array_equal(b[k], carve(now, rig, spec))
    # a still pose: being late changes nothing
    still = np.repeat(walk[:1], 3, axis=0)
    scene_from_joints(still, 30.0, tmp_path / "s0", SceneOptions(**FAST))
    scene_from_joints(still, 30.0, tmp_path / "s1", SceneOptions(desync_cameras=3, **FAST))
    for x, y in zip(_volumes(tmp_path / "s0"), _volumes(tmp_path / "s1")):
        np.testing.assert_array_equal(x, y)
    # the choice is the seed's: other seeds, other cameras
    late = set()
    for seed in range(4):
        o = SceneOptions(desync_cameras=2, seed=seed, **FAST)
        late.add(tuple(scene_from_joints(joints[:1], 30.0, tmp_path / f"late{seed}", o)["cameras"]["desync"]))
    assert len(late) > 1


# -- the command line ------------------------------------------------------------------------------------------


def test_cli_flags_reach_the_scene(src, tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["scene", "from-mocap", str(src), "--out", str(out), "--frames", "3", "--voxel", "0.04"]
    args += ["--subject", "child", "--body", "tapered", "--ring-distance", "3", "--camera-heights", "0.8,2.2"]
    args += ["--image-size", "320x240", "--speckle", "0.005", "--erode-dilate", "1", "--holes", "3", "--shadows"]
    args += ["--desync", "1"]
    assert main(args) == 0
    assert "3 frames" in capsys.readouterr().out
    desc = json.loads((out / "scene.json").read_text())
    o = desc["options"]
    assert (o["subject"], o["body"], o["ring_distance"], o["camera_heights"]) == ("child", "tapered", 3.0, [0.8, 2.2])
    assert (o["image_size"], o["speckle"], o["erode_dilate_px"], o["holes"]) == ([320, 240], 0.005, 1, 3)
    assert o["shadows"] is True and o["desync_cameras"] == 1 and len(desc["cameras"]["desync"]) == 1
    png = tmp_path / "f.png"
    assert main(["scene", "snapshot", str(out), "--frame", "2", "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "flag, value, message",
    [
        ("--subject", "fat", "invalid choice: 'fat'"),
        ("--body", "cubes", "invalid choice: 'cubes'"),
        ("--ring-distance", "0", "argument --ring-distance: must be from 0.3 to 100"),
        ("--camera-heights", "0.9,x", "argument --camera-heights: camera heights are metres"),
        ("--camera-heights", "0.9,-2", "argument --camera-heights: camera heights must be from 0 to 20 m"),
        ("--image-size", "1280", "argument --image-size: the image size is WIDTHxHEIGHT"),
        ("--image-size", "8x8", "argument --image-size: width and height must be from 16"),
        ("--speckle", "0.9", "argument --speckle: must be from 0 to 0.5"),
        ("--erode-dilate", "1.5", "argument --erode-dilate: must be a whole number"),
        ("--holes", "-2", "argument --holes: must be from 0 to 1000"),
        ("--desync", "-1", "argument --desync: must be >= 0"),
    ],
)
def test_cli_bad_values_are_clear_errors(src, tmp_path, capsys, flag, value, message):
    with pytest.raises(SystemExit) as exc:
        main(["scene", "from-mocap", str(src), "--out", str(tmp_path / "x"), flag, value])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_cli_desync_beyond_the_cameras(src, tmp_path, capsys):
    args = ["scene", "from-mocap", str(src), "--out", str(tmp_path / "x"), "--cameras", "4", "--drop-camera", "0"]
    assert main(args + ["--desync", "4"]) == 1
    assert "--desync 4: at most the 3 cameras used for carving" in capsys.readouterr().err


def test_cli_takes_every_subject_and_body_of_the_core():
    from core.cli import build_parser

    parser = build_parser()
    for flag, names in (("--subject", SUBJECTS), ("--body", BODIES)):
        for name in names:
            args = parser.parse_args(["scene", "from-mocap", "f.bvh", "--out", "o", flag, name])
            assert getattr(args, flag[2:]) == name


# -- the subject turned ------------------------------------------------------------------------------------------


def test_heading_turns_the_motion_and_its_truth(walk, tmp_path):
    from core.volume.scene import turn_joints

    joints = walk[:3]
    turned = turn_joints(joints, 90.0)
    centre = joints[0].mean(axis=0)
    # about the vertical through the first frame's centre: heights and distances to that axis kept
    np.testing.assert_allclose(turned[..., 2], joints[..., 2])
    r0 = np.linalg.norm(joints[..., :2] - centre[:2], axis=-1)
    np.testing.assert_allclose(np.linalg.norm(turned[..., :2] - centre[:2], axis=-1), r0)
    d = joints[0, 1, :2] - centre[:2]  # a quarter turn anticlockwise: (x, y) -> (-y, x)
    np.testing.assert_allclose(turned[0, 1, :2] - centre[:2], [-d[1], d[0]], atol=1e-12)
    np.testing.assert_array_equal(turn_joints(joints, 0.0), joints)
    desc = scene_from_joints(joints, 30.0, tmp_path / "t", SceneOptions(heading_deg=135.0, **FAST))
    assert desc["options"]["heading_deg"] == 135.0
    np.testing.assert_allclose(load_truth_npz(tmp_path / "t" / "truth.npz").positions, turn_joints(joints, 135.0))
    with pytest.raises(ValueError, match="heading_deg must be a finite number"):
        SceneOptions(heading_deg=float("nan"))
