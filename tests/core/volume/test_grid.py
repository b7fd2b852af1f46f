"""Tests of core.volume.grid: GridSpec lattices, world <-> index, VoxelGrid occupancy and distances."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.volume.grid import GridError, GridSpec, VoxelGrid, frame_occupancy

PROPERTY = settings(max_examples=100, derandomize=True, deadline=None, database=None)


# ----------------------------------------------------------------------------- GridSpec


def test_spec_normalises_fields_and_compares_exactly():
    a = GridSpec(np.array([2, 3, 4]), np.zeros(3), np.float32(0.5))
    b = GridSpec((2, 3, 4), (0.0, 0.0, 0.0), 0.5)
    assert a == b and hash(a) == hash(b)
    assert type(a.shape[0]) is int and type(a.origin[0]) is float and type(a.voxel_size) is float
    assert a != GridSpec((2, 3, 5), (0.0, 0.0, 0.0), 0.5)
    assert a != GridSpec((2, 3, 4), (0.0, 0.0, 1e-12), 0.5)
    assert a.n_voxels == 24


@pytest.mark.parametrize(
    "shape, origin, voxel_size, match",
    [
        ((0, 3, 4), (0, 0, 0), 0.1, "shape"),
        ((-1, 3, 4), (0, 0, 0), 0.1, "shape"),
        ((2, 3), (0, 0, 0), 0.1, "shape"),
        ((2.0, 3.0, 4.0), (0, 0, 0), 0.1, "shape"),
        ((2, 3, 4), (0, 0), 0.1, "origin"),
        ((2, 3, 4), (0, np.nan, 0), 0.1, "origin"),
        ((2, 3, 4), (0, np.inf, 0), 0.1, "origin"),
        ((2, 3, 4), (0, 0, 0), 0.0, "voxel size"),
        ((2, 3, 4), (0, 0, 0), -0.1, "voxel size"),
        ((2, 3, 4), (0, 0, 0), np.nan, "voxel size"),
        ((2, 3, 4), (0, 0, 0), "big", "voxel size"),
        ((2, 3, 4), "here", 0.1, "origin"),
    ],
)
def test_spec_rejects_bad_fields(shape, origin, voxel_size, match):
    with pytest.raises(GridError, match=match):
        GridSpec(shape, origin, voxel_size)
    assert issubclass(GridError, ValueError)


def test_bounds_hand_computed():
    lo, hi = GridSpec((2, 3, 4), (1.0, 0.0, -1.0), 0.5).bounds()
    np.testing.assert_allclose(lo, [0.75, -0.25, -1.25])
    np.testing.assert_allclose(hi, [1.75, 1.25, 0.75])


def test_from_bounds_lab_volume():
    # a 2.5 x 2.5 x 2.2 m capture volume at 2 cm: exactly 125 x 125 x 110 voxels
    spec = GridSpec.from_bounds((-1.25, -1.25, 0.0), (1.25, 1.25, 2.2), 0.02)
    assert spec.shape == (125, 125, 110)
    np.testing.assert_allclose(spec.origin, [-1.24, -1.24, 0.01])
    lo, hi = spec.bounds()
    np.testing.assert_allclose(lo, [-1.25, -1.25, 0.0], atol=1e-12)
    np.testing.assert_allclose(hi, [1.25, 1.25, 2.2], atol=1e-12)


def test_from_bounds_rounds_up_and_gives_thin_boxes_one_voxel():
    spec = GridSpec.from_bounds((0, 0, 0), (0.25, 0.0, 0.01), 0.1)
    assert spec.shape == (3, 1, 1)


@pytest.mark.parametrize(
    "lo, hi, v, match",
    [
        ((0, 0, 1), (1, 1, 0), 0.1, "below"),
        ((0, 0, 0), (1, 1, 1), 0.0, "voxel size"),
        ((0, 0, np.nan), (1, 1, 1), 0.1, "finite"),
        ((0, 0), (1, 1), 0.1, r"\(\.\.\., 3\)"),
    ],
)
def test_from_bounds_rejects_bad_boxes(lo, hi, v, match):
    with pytest.raises(GridError, match=match):
        GridSpec.from_bounds(lo, hi, v)


@PROPERTY
@given(
    lo=st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    extent=st.lists(st.floats(0, 3), min_size=3, max_size=3),
    v=st.sampled_from([0.01, 0.02, 0.025, 0.05, 0.1, 0.3]),
)
def test_from_bounds_covers_box_minimally(lo, extent, v):
    lo = np.array(lo)
    hi = lo + np.array(extent)
    spec = GridSpec.from_bounds(lo, hi, v)
    glo, ghi = spec.bounds()
    tol = 1e-9 * v + 1e-12
    assert np.all(np.abs(glo - lo) <= tol)
    assert np.all(ghi >= hi - 1e-8 * v)  # covers the box (up to the 1e-9 voxel tolerance)
    assert np.all((ghi - hi < v) | (np.array(spec.shape) == 1))  # one voxel fewer would not
    # every corner of the box falls in a voxel (upper corners pulled a hair inside: voxels are half-open)
    corners = np.array(list(itertools.product(*zip(lo, hi))))
    corners = np.where(corners > lo, np.maximum(lo, corners - 1e-6 * v), corners)
    assert spec.contains_index(spec.world_to_index(corners)).all()


# ----------------------------------------------------------------------------- world <-> index


def test_world_to_index_hand_computed():
    spec = GridSpec((10, 10, 10), (1.0, -0.5, 0.25), 0.25)
    pts = [
        [1.0, -0.5, 0.25],  # centre of voxel 0
        [1.6, 0.3, 0.25],  # (0.6 / 0.25, 0.8 / 0.25) = (2.4, 3.2) -> (2, 3)
        [1.125, -0.625, 0.375],  # exact ties: x and z round up (0.5 -> 1), y -0.5 -> 0
        [0.7, -0.5, -0.5],
    ]  # below the origin: -1.2 -> -1, -3.0 -> -3
    np.testing.assert_array_equal(spec.world_to_index(pts), [[0, 0, 0], [2, 3, 0], [1, 0, 1], [-1, 0, -3]])
    assert spec.world_to_index([1.0, -0.5, 0.25]).shape == (3,)
    assert spec.world_to_index(np.zeros((2, 5, 3))).shape == (2, 5, 3)
    assert spec.world_to_index(pts).dtype == np.int64


def test_index_to_world_hand_computed_and_inverse():
    spec = GridSpec((4, 5, 6), (0.1, 0.2, 0.3), 0.02)
    np.testing.assert_allclose(
        spec.index_to_world([[0, 0, 0], [3, 4, 5], [-1, 0, 2]]), [[0.1, 0.2, 0.3], [0.16, 0.28, 0.4], [0.08, 0.2, 0.34]]
    )
    idx = np.random.default_rng(0).integers(-50, 50, (200, 3))
    np.testing.assert_array_equal(spec.world_to_index(spec.index_to_world(idx)), idx)
    # anywhere within half a voxel of a centre maps back to that voxel
    jitter = np.random.default_rng(1).uniform(-0.49, 0.49, (200, 3)) * spec.voxel_size
    np.testing.assert_array_equal(spec.world_to_index(spec.index_to_world(idx) + jitter), idx)


def test_contains_index():
    spec = GridSpec((2, 3, 4), (0, 0, 0), 1.0)
    np.testing.assert_array_equal(
        spec.contains_index([[0, 0, 0], [1, 2, 3], [2, 0, 0], [0, -1, 0], [0, 0, 4]]), [True, True, False, False, False]
    )


@pytest.mark.parametrize("points", [[[0.0, 0.0]], [[0.0, np.nan, 0.0]], 1.0])
def test_world_to_index_rejects_bad_points(points):
    with pytest.raises(GridError):
        GridSpec((2, 2, 2), (0, 0, 0), 1.0).world_to_index(points)


def test_index_functions_reject_non_integers():
    with pytest.raises(GridError, match="integers"):
        GridSpec((2, 2, 2), (0, 0, 0), 1.0).index_to_world([[0.5, 0, 0]])


# ----------------------------------------------------------------------------- VoxelGrid


def _single(shape=(9, 9, 9), at=(4, 4, 4), v=0.5, origin=(0.0, 0.0, 0.0)) -> VoxelGrid:
    occ = np.zeros(shape, dtype=bool)
    occ[at] = True
    return VoxelGrid(occ, origin, v)


def test_voxel_grid_basics():
    occ = np.zeros((3, 4, 5), dtype=bool)
    occ[0, 0, 0] = occ[2, 1, 3] = True
    g = VoxelGrid(occ, (1.0, 2.0, 3.0), 0.1)
    assert g.occupancy is occ  # bool arrays are not copied
    assert g.shape == (3, 4, 5) and g.voxel_size == 0.1 and g.count == 2
    np.testing.assert_array_equal(g.origin, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(g.occupied_indices(), [[0, 0, 0], [2, 1, 3]])
    np.testing.assert_allclose(g.occupied_points(), [[1.0, 2.0, 3.0], [1.2, 2.1, 3.3]])
    np.testing.assert_array_equal(g.world_to_index(g.occupied_points()), g.occupied_indices())
    lo, hi = g.bounds()
    np.testing.assert_allclose(lo, [0.95, 1.95, 2.95])
    np.testing.assert_allclose(hi, [1.25, 2.35, 3.45])
    assert "count=2" in repr(g)


def test_voxel_grid_converts_integers_and_rejects_other_types():
    g = VoxelGrid(np.array([[[0, 1, 2]]], dtype=np.uint8), (0, 0, 0), 1.0)
    assert g.occupancy.dtype == bool and g.occupancy.tolist() == [[[False, True, True]]]
    with pytest.raises(GridError, match="bool or integer"):
        VoxelGrid(np.zeros((2, 2, 2)), (0, 0, 0), 1.0)
    with pytest.raises(GridError, match="3-D"):
        VoxelGrid(np.zeros((2, 2), dtype=bool), (0, 0, 0), 1.0)
    with pytest.raises(GridError, match="3-D"):
        VoxelGrid(np.zeros((2, 0, 2), dtype=bool), (0, 0, 0), 1.0)


def test_voxel_grid_equality_and_from_spec():
    spec = GridSpec((2, 2, 2), (0, 0, 0), 1.0)
    empty = VoxelGrid.from_spec(spec)
    assert empty.count == 0 and empty.spec == spec
    full = VoxelGrid.from_spec(spec, np.ones((2, 2, 2), dtype=np.uint8))
    assert full.count == 8
    assert full == VoxelGrid(np.ones((2, 2, 2), bool), (0, 0, 0), 1.0)
    assert full != empty
    assert full != VoxelGrid(np.ones((2, 2, 2), bool), (0, 0, 1), 1.0)
    assert full.__eq__("grid") is NotImplemented


def test_frame_occupancy_checks_the_spec():
    spec = GridSpec((2, 2, 2), (0, 0, 0), 1.0)
    assert frame_occupancy(np.ones((2, 2, 2), np.uint8), spec).dtype == bool
    with pytest.raises(GridError, match="shape"):
        frame_occupancy(np.ones((2, 2, 3), bool), spec)
    with pytest.raises(GridError, match="differs"):
        frame_occupancy(VoxelGrid(np.ones((2, 2, 2), bool), (0, 0, 0), 0.5), spec)


def test_dilate_is_a_euclidean_ball():
    g = _single()
    assert g.dilate(0) == g and g.dilate(0).occupancy is not g.occupancy
    assert g.dilate(1).count == 7  # the centre and its 6 face neighbours
    assert g.dilate(2).count == 33  # lattice points with |d|^2 <= 4
    assert g.count == 1  # the original is unchanged
    assert VoxelGrid.from_spec(g.spec).dilate(3).count == 0
    for bad in (-1, 1.5, True):
        with pytest.raises(GridError, match="radius"):
            g.dilate(bad)


def test_distance_to_occupied_hand_computed():
    g = _single(v=0.5)
    c = g.index_to_world([4, 4, 4])
    pts = [
        c,
        c + [0.2, -0.2, 0.1],  # same voxel
        c + [0.5, 0, 0],  # face neighbour
        c + [0.5, 0.5, 0],  # edge neighbour
        c + [1.0, 1.0, 0.5],  # (2, 2, 1) away
        [-10.0, 0, 0],
    ]  # outside the grid
    np.testing.assert_allclose(g.distance_to_occupied(pts), [0, 0, 1, math.sqrt(2), 3, np.inf])
    assert g.distance_to_occupied(np.zeros((2, 4, 3))).shape == (2, 4)
    assert np.isinf(VoxelGrid.from_spec(g.spec).distance_to_occupied([c])).all()


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1))
def test_distance_to_occupied_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    g = VoxelGrid(rng.random((6, 7, 5)) < rng.uniform(0.01, 0.3), rng.uniform(-1, 1, 3), rng.uniform(0.01, 0.2))
    pts = rng.uniform(*g.bounds(), size=(40, 3))
    got = g.distance_to_occupied(pts)
    occ = g.occupied_indices()
    if len(occ) == 0:
        assert np.isinf(got).all()
        return
    idx = g.world_to_index(pts)
    want = np.sqrt(((idx[:, None, :] - occ[None, :, :]) ** 2).sum(-1)).min(1)
    inside = g.contains_index(idx)
    np.testing.assert_allclose(got[inside], want[inside])
    assert np.isinf(got[~inside]).all()
