"""Tests of shape rasterisation (core.model.shapes)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from core.errors import ModelError
from core.model.body import Body, Box, EllipticCylinder, Ellipsoid, EvalPoint, JointAxis, Placement, Segment, Sphere
from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics
from core.model.shapes import rasterise_body, rasterise_shape, rasterise_shape_local

V = 0.01

CYLINDERS = [
    EllipticCylinder(r1, r2, h)
    for r1, r2, h in [
        (0.03, 0.03, 0.10),
        (0.03, 0.05, 0.25),
        (0.04, 0.04, 0.24),
        (0.05, 0.055, 0.40),
        (0.075, 0.08, 0.40),
        (0.1, 0.06, 0.33),
        (0.12, 0.09, 0.50),
        (0.15, 0.15, 0.10),
        (0.15, 0.105, 0.20),
        (0.037, 0.083, 0.17),
        (0.142, 0.061, 0.46),
    ]
]
ELLIPSOIDS = [
    Ellipsoid(a, b, c)
    for a, b, c in [
        (0.03, 0.03, 0.03),
        (0.03, 0.05, 0.10),
        (0.05, 0.05, 0.15),
        (0.08, 0.095, 0.115),
        (0.1, 0.12, 0.25),
        (0.15, 0.15, 0.15),
        (0.15, 0.07, 0.04),
        (0.047, 0.113, 0.091),
        (0.12, 0.12, 0.5),
    ]
]
BOXES = [
    Box(sx, sy, sz)
    for sx, sy, sz in [
        (0.04, 0.04, 0.04),
        (0.03, 0.08, 0.18),
        (0.09, 0.25, 0.07),
        (0.4, 0.4, 0.4),
        (0.05, 0.31, 0.12),
        (0.2, 0.1, 0.06),
        (0.137, 0.262, 0.389),
    ]
]
SPHERES = [Sphere(r) for r in (0.03, 0.04, 0.05, 0.06, 0.075, 0.09, 0.1, 0.12, 0.133, 0.15)]
SHAPES = CYLINDERS + ELLIPSOIDS + BOXES + SPHERES

PLACEMENTS = [
    Placement(),
    Placement((0.1, -0.2, 0.3)),
    Placement((0.0, 0.0, 0.0), (math.pi, 0.0, 0.0)),
    Placement((0.0, 0.0, 0.0), (0.0, math.pi / 2, 0.0)),
    Placement((0.05, 0.02, -0.4), (0.3, -0.7, 1.9)),
    Placement((-1.0, 2.0, 0.5), (-2.5, 0.4, -0.2)),
]


def _id(shape):
    sizes = ",".join(f"{getattr(shape, f) * 100:g}" for f in shape.__dataclass_fields__ if f != "placement")
    return f"{shape.kind}({sizes})"


def _enlarged(shape, eps):
    """The same shape grown by ``eps`` metres in every size (for checks after a floating-point round trip)."""
    fields = [f for f in shape.__dataclass_fields__ if f != "placement"]
    out = replace(shape, **{f: getattr(shape, f) + eps for f in fields})
    if isinstance(shape, EllipticCylinder):  # grow downwards too
        return _Shifted(out, eps)
    return out


class _Shifted:
    def __init__(self, shape, dz):
        self.shape, self.dz = shape, dz

    def contains(self, p):
        return self.shape.contains(p + np.array([0.0, 0.0, self.dz]))


def _to_local(shape, pts):
    M = shape.placement.matrix()
    return (pts - M[:3, 3]) @ M[:3, :3]


# ----------------------------------------------------------------------------- single shapes


@pytest.mark.parametrize("shape", SHAPES, ids=_id)
def test_volume_within_3_percent(shape):
    pts = rasterise_shape_local(shape, V)
    assert pts.shape[1] == 3 and pts.dtype == np.float64
    assert len(pts) * V**3 == pytest.approx(shape.volume, rel=0.03)


@pytest.mark.parametrize("seed", range(4))
def test_volume_within_3_percent_random_sizes(seed):
    """Radii 5-15 cm, heights and box edges whole centimetres (heights and edges are quantised to
    whole voxels, so a 10.5 cm height would be 5 % off whatever the rasteriser does)."""
    rng = np.random.default_rng(seed)
    for _ in range(15):
        r1, r2, r3 = rng.uniform(0.05, 0.15, 3)
        h = rng.integers(10, 51) * V
        e = rng.integers(4, 41, size=3) * V
        for shape in (EllipticCylinder(r1, r2, h), Ellipsoid(r1, r2, r3), Sphere(r1), Box(*e)):
            n = len(rasterise_shape_local(shape, V))
            assert n * V**3 == pytest.approx(shape.volume, rel=0.03), shape


@pytest.mark.parametrize("shape", SHAPES, ids=_id)
def test_local_points_inside_shape(shape):
    pts = rasterise_shape_local(shape, V)
    assert len(pts) > 0
    assert np.all(shape.contains(pts))
    lo, hi = shape.bounds()
    assert np.all(pts >= lo) and np.all(pts <= hi)


@pytest.mark.parametrize("placement", PLACEMENTS, ids=range(len(PLACEMENTS)))
@pytest.mark.parametrize("shape", SHAPES[::2], ids=_id)
def test_placed_points_inside_shape(shape, placement):
    shape = replace(shape, placement=placement)
    pts = rasterise_shape(shape, V)
    local = _to_local(shape, pts)
    # the only tolerance is for the rounding of the rotation there and back (1e-12 m)
    assert np.all(_enlarged(shape, 1e-12).contains(local))
    np.testing.assert_allclose(local, rasterise_shape_local(shape, V), atol=1e-12)


@pytest.mark.parametrize("placement", PLACEMENTS, ids=range(len(PLACEMENTS)))
@pytest.mark.parametrize("shape", SHAPES[1::3], ids=_id)
def test_points_on_lattice_in_shape_frame(shape, placement):
    shape = replace(shape, placement=placement)
    local = _to_local(shape, rasterise_shape(shape, V))
    k = (local - local[0]) / V
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    # no duplicates: each lattice cell at most once
    assert len(np.unique(np.round(k).astype(np.int64), axis=0)) == len(local)


@pytest.mark.parametrize("shape", SHAPES, ids=_id)
def test_rasterisation_is_solid(shape):
    """Every lattice point between the extremes that lies inside the shape is present (no holes)."""
    pts = rasterise_shape_local(shape, V)
    origin = pts.min(axis=0)
    idx = np.round((pts - origin) / V).astype(np.int64)
    dims = idx.max(axis=0) + 1
    grid = np.zeros(dims, dtype=bool)
    grid[tuple(idx.T)] = True
    cells = np.stack(np.meshgrid(*[np.arange(d) for d in dims], indexing="ij"), axis=-1).reshape(-1, 3)
    centres = origin + cells * V
    got = grid.reshape(-1)

    def inside(eps):  # contains, for the shape grown by eps (lattice points can lie on the surface)
        if isinstance(shape, EllipticCylinder):  # the height is sampled by count: all layers present
            return (centres[:, 0] / (shape.r1 + eps)) ** 2 + (centres[:, 1] / (shape.r2 + eps)) ** 2 <= 1.0
        return _enlarged(shape, eps).contains(centres)

    assert np.all(got[inside(-1e-12)])  # nothing inside is missing
    assert not np.any(got[~inside(1e-12)])  # nothing outside is there


@pytest.mark.parametrize("shape", SHAPES, ids=_id)
def test_symmetric_shapes_centred(shape):
    pts = rasterise_shape_local(shape, V)
    centre = np.zeros(3)
    if isinstance(shape, EllipticCylinder):
        centre[2] = shape.h / 2
    np.testing.assert_allclose(pts.mean(axis=0), centre, atol=1e-12)


@pytest.mark.parametrize("placement", PLACEMENTS, ids=range(len(PLACEMENTS)))
@pytest.mark.parametrize("shape", ELLIPSOIDS + SPHERES[::3], ids=_id)
def test_ellipsoid_centroid_is_placement_translation(shape, placement):
    pts = rasterise_shape(replace(shape, placement=placement), V)
    np.testing.assert_allclose(pts.mean(axis=0), placement.translation, atol=1e-9)


def test_cylinder_placement_turned_down():
    """A cylinder placed with rotation (pi, 0, 0) hangs from its origin down to -h."""
    cyl = EllipticCylinder(0.05, 0.04, 0.3, Placement((0.1, 0.0, 0.0), (math.pi, 0.0, 0.0)))
    pts = rasterise_shape(cyl, V)
    assert pts[:, 2].max() < 0 and pts[:, 2].min() > -0.3
    assert pts[:, 2].max() == pytest.approx(-V / 2) and pts[:, 2].min() == pytest.approx(-0.3 + V / 2)
    np.testing.assert_allclose(pts[:, :2].mean(axis=0), [0.1, 0.0], atol=1e-12)
    # r2 is along y; Rx(pi) flips y but keeps the extent
    assert np.abs(pts[:, 1]).max() <= 0.04 + 1e-12 and np.abs(pts[:, 0] - 0.1).max() <= 0.05 + 1e-12


def test_box_points_exactly_count():
    pts = rasterise_shape_local(Box(0.04, 0.06, 0.1), V)
    assert len(pts) == 4 * 6 * 10
    np.testing.assert_allclose(np.unique(pts[:, 0].round(12)), [-0.015, -0.005, 0.005, 0.015])


@pytest.mark.parametrize(
    "shape",
    [Box(0.001, 0.001, 0.001), Sphere(0.004), Ellipsoid(0.002, 0.003, 0.001), EllipticCylinder(0.002, 0.002, 0.002)],
    ids=_id,
)
def test_shape_smaller_than_a_voxel_is_one_point(shape):
    lo, hi = shape.bounds()
    np.testing.assert_allclose(rasterise_shape_local(shape, V), [(lo + hi) / 2], atol=1e-15)


@pytest.mark.parametrize(
    "shape",
    [
        Ellipsoid(0.2, 0.2, 0.003),
        Ellipsoid(0.003, 0.15, 0.1),
        Sphere(0.006),
        EllipticCylinder(0.003, 0.2, 0.3),
        EllipticCylinder(0.2, 0.2, 0.004),
    ],
    ids=_id,
)
def test_thin_shapes_do_not_vanish(shape):
    """A shape thinner than a voxel gets one layer of points, not none (an empty set would be
    nearer the analytic volume, but the part would disappear from the model)."""
    pts = rasterise_shape_local(shape, V)
    assert len(pts) > 0
    assert np.all(shape.contains(pts))


def test_deterministic():
    for shape in SHAPES[::4]:
        np.testing.assert_array_equal(rasterise_shape_local(shape, V), rasterise_shape_local(shape, V))


@pytest.mark.parametrize("v", [0.02, 0.005])
def test_other_voxel_sizes(v):
    for shape in (Sphere(0.1), EllipticCylinder(0.12, 0.1, 0.4), Box(0.2, 0.4, 0.1)):
        n = len(rasterise_shape_local(shape, v))
        assert n * v**3 == pytest.approx(shape.volume, rel=0.03)


@pytest.mark.parametrize("v", [0.0, -0.01, math.nan, math.inf, -math.inf])
def test_invalid_voxel_size(v):
    with pytest.raises(ModelError, match="voxel size must be a positive length"):
        rasterise_shape_local(Sphere(0.1), v)
    with pytest.raises(ModelError, match="voxel size must be a positive length"):
        rasterise_shape(Box(0.1, 0.1, 0.1), v)
    body = Body([Segment("s", shapes=(Sphere(0.1),))])
    with pytest.raises(ModelError, match="voxel size"):
        rasterise_body(body, v)


# ----------------------------------------------------------------------------- bodies


def _two_part_body():
    return Body(
        [
            Segment(
                "base",
                None,
                anchor=Placement((0.0, 0.0, 1.0)),
                axes=(JointAxis("rz"),),
                shapes=(Box(0.2, 0.1, 0.1), Sphere(0.05, Placement((0.0, 0.0, 0.2)))),
            ),
            Segment("empty", "base", anchor=Placement((0.3, 0.0, 0.0))),
            Segment(
                "arm",
                "base",
                anchor=Placement((0.0, 0.5, 0.0)),
                axes=(JointAxis("rx"),),
                shapes=(EllipticCylinder(0.04, 0.03, 0.3, Placement(rotation=(math.pi, 0.0, 0.0))),),
                points=(EvalPoint("hand", (0.0, 0.0, -0.3)),),
            ),
        ]
    )


def test_rasterise_body_counts_offsets_segments():
    body = _two_part_body()
    r = rasterise_body(body, V)
    parts = [[rasterise_shape(sh, V) for sh in seg.shapes] for seg in body.segments]
    counts = [sum(len(p) for p in ps) for ps in parts]
    assert counts[1] == 0
    np.testing.assert_array_equal(r.counts(), counts)
    np.testing.assert_array_equal(r.offsets, np.concatenate([[0], np.cumsum(counts)]))
    assert r.voxel_size == V
    assert r.points.shape == (sum(counts), 3) and r.segment.shape == (sum(counts),)
    for s in range(body.n_segments):
        a, b = r.offsets[s], r.offsets[s + 1]
        assert np.all(r.segment[a:b] == s)
        if counts[s]:
            np.testing.assert_array_equal(r.points[a:b], np.concatenate(parts[s]))
    assert r.segment.dtype == np.int64 and r.offsets.dtype == np.int64


def test_rasterise_body_read_only_and_cached():
    body = _two_part_body()
    r = rasterise_body(body, V)
    assert rasterise_body(body, V) is r
    assert rasterise_body(_two_part_body(), V) is r  # an equal body shares the cache entry
    assert rasterise_body(body, 0.02) is not r
    assert rasterise_body(body, 0.02).voxel_size == 0.02
    for a in (r.points, r.segment, r.offsets):
        with pytest.raises(ValueError):
            a[0] = 0


def test_rasterise_body_without_shapes():
    body = Body([Segment("a"), Segment("b", "a")])
    r = rasterise_body(body, V)
    assert r.points.shape == (0, 3) and len(r.segment) == 0
    np.testing.assert_array_equal(r.offsets, [0, 0, 0])
    T, _ = forward_kinematics(body, np.zeros(0))
    assert r.posed(T).shape == (0, 3)


def test_posed_at_rest_is_points_plus_accumulated_translation():
    body = _two_part_body()
    r = rasterise_body(body, V)
    T, _ = forward_kinematics(body, body.rest_state())
    W = r.posed(T)
    offset = {0: [0, 0, 1.0], 1: [0.3, 0, 1.0], 2: [0, 0.5, 1.0]}
    for s, t in offset.items():
        a, b = r.offsets[s], r.offsets[s + 1]
        np.testing.assert_allclose(W[a:b], r.points[a:b] + t, atol=1e-15)
    # the arm cylinder hangs from its anchor (0, 0.5, 1) down to the hand point
    arm = W[r.offsets[2] : r.offsets[3]]
    assert arm[:, 2].max() < 1.0 and arm[:, 2].min() > 0.7
    np.testing.assert_allclose(arm.mean(axis=0)[:2], [0.0, 0.5], atol=1e-12)


def test_posed_moves_points_with_the_segment():
    body = _two_part_body()
    r = rasterise_body(body, V)
    q = np.array([math.pi / 2, math.pi / 2])  # base.rz, arm.rx: the arm points forward from the base
    T, P = forward_kinematics(body, q)
    W = r.posed(T)
    arm = W[r.offsets[2] : r.offsets[3]]
    # base turned by 90 deg about z: the arm's anchor (0, 0.5, 0) goes to (-0.5, 0, 0);
    # then arm rx 90 deg swings the down-hanging cylinder to +y in the arm frame, i.e. -x in the world
    np.testing.assert_allclose(P[0], [-0.8, 0.0, 1.0], atol=1e-12)
    assert arm[:, 0].max() < -0.5 and arm[:, 0].min() > -0.8
    np.testing.assert_allclose(arm[:, 2].mean(), 1.0, atol=1e-12)
    # every posed point, taken back through its own transform, is the local point
    Ti = np.linalg.inv(T[r.segment])
    back = np.einsum("pij,pj->pi", Ti[:, :3, :3], W) + Ti[:, :3, 3]
    np.testing.assert_allclose(back, r.points, atol=1e-12)


# ----------------------------------------------------------------------------- the default model


DEFAULT = build_default_body()
DEFAULT_SHAPES = [(seg.name, k, sh) for seg in DEFAULT.segments for k, sh in enumerate(seg.shapes)]


@pytest.mark.parametrize("seg, k, shape", DEFAULT_SHAPES, ids=[f"{s}-{k}" for s, k, _ in DEFAULT_SHAPES])
def test_default_model_shapes_within_3_percent(seg, k, shape):
    pts = rasterise_shape(shape, V)
    assert len(pts) * V**3 == pytest.approx(shape.volume, rel=0.03)
    assert np.all(_enlarged(shape, 1e-12).contains(_to_local(shape, pts)))


def test_default_model_total_volume():
    r = rasterise_body(DEFAULT, V)
    total = sum(sh.volume for seg in DEFAULT.segments for sh in seg.shapes)
    assert len(r.points) * V**3 == pytest.approx(total, rel=0.01)
    assert np.all(r.counts() > 0)  # every segment of the default model has a shape
