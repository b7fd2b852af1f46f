"""Closing the observed voxels before weighting (``weighting.fill_holes``)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from core.measure.weight import Observation, close_voxels, observe
from core.measure.weighting import WeightParams
from core.tracking.params import FilterParams
from core.volume.grid import VoxelGrid


def _box_with_holes():
    occ = np.zeros((20, 20, 30), np.uint8)
    occ[5:15, 6:14, 3:27] = 1
    occ[9, 9, 10] = 0  # a hole inside
    occ[6:14, 10, 20] = 0  # a crack across, short of the faces
    return occ


def test_closing_fills_holes_and_cracks_without_growing_the_outline():
    occ = _box_with_holes()
    closed = close_voxels(occ, 1)
    solid = np.zeros_like(occ, bool)
    solid[5:15, 6:14, 3:27] = True
    assert np.array_equal(closed, solid)
    assert not close_voxels(occ, 0)[9, 9, 10]  # 0: nothing changes


def test_closing_is_scipys_closing_of_a_grid_padded_with_empty_space():
    rng = np.random.default_rng(3)
    occ = (ndimage.gaussian_filter(rng.random((24, 22, 26)), 1.5) > 0.52).astype(np.uint8)
    occ[0, :, :] = 1  # reaches the grid's border
    cross = ndimage.generate_binary_structure(3, 1)
    for steps in (1, 2):
        padded = np.pad(occ != 0, steps + 1)
        want = ndimage.binary_closing(padded, cross, steps)[steps + 1 : -(steps + 1)][:, steps + 1 : -(steps + 1)][
            :, :, steps + 1 : -(steps + 1)
        ]
        assert np.array_equal(close_voxels(occ, steps), want | (occ != 0))


def test_the_observation_counts_the_filled_voxels():
    occ = _box_with_holes()
    grid = VoxelGrid(occ, origin=np.zeros(3), voxel_size=0.02)
    plain = observe(grid, WeightParams())
    filled = observe(grid, WeightParams(fill_holes=1))
    assert plain.n_occupied == int(occ.sum())
    assert filled.n_occupied == 10 * 8 * 24
    assert Observation.from_grid(grid, 0.05, 1).n_occupied == filled.n_occupied


@pytest.mark.parametrize("bad", [-1, 6, 1.5, True, "1"])
def test_a_bad_fill_is_refused_with_its_name(bad):
    with pytest.raises(ValueError, match="weighting.fill_holes"):
        WeightParams(fill_holes=bad)
    with pytest.raises(ValueError, match="weighting.fill_holes"):
        FilterParams.from_dict({"weighting": {"fill_holes": bad}})
