"""MotionData: validation, select, resample, joint."""

from __future__ import annotations

import numpy as np
import pytest

from core.mocap import MotionData, load_motion


def _linear(n_frames: int, fps: float) -> MotionData:
    """Two points moving linearly: x = t, y = 2t (t in seconds)."""
    t = np.arange(n_frames) / fps
    positions = np.zeros((n_frames, 2, 3))
    positions[:, 0, 0] = t
    positions[:, 1, 1] = 2 * t
    return MotionData(positions, ("a", "b"), fps, np.array([-1, 0]), "synthetic", "skeleton")


def test_fields_are_checked_and_frozen():
    m = _linear(5, 10.0)
    assert m.n_frames == 5 and m.duration == pytest.approx(0.4)
    assert not m.positions.flags.writeable
    with pytest.raises(AttributeError):
        m.fps = 3.0
    with pytest.raises(ValueError, match="shape"):
        MotionData(np.zeros((3, 2, 3)), ("a",), 10.0)
    with pytest.raises(ValueError, match="shape"):
        MotionData(np.zeros((0, 1, 3)), ("a",), 10.0)
    with pytest.raises(ValueError, match="unique"):
        MotionData(np.zeros((3, 2, 3)), ("a", "a"), 10.0)
    with pytest.raises(ValueError, match="fps"):
        MotionData(np.zeros((3, 1, 3)), ("a",), 0.0)
    with pytest.raises(ValueError, match="kind"):
        MotionData(np.zeros((3, 1, 3)), ("a",), 1.0, kind="bones")
    with pytest.raises(ValueError, match="parents"):
        MotionData(np.zeros((3, 2, 3)), ("a", "b"), 1.0, parents=[1, -1])


def test_joint_and_index():
    m = _linear(5, 10.0)
    np.testing.assert_array_equal(m.joint("b"), m.positions[:, 1])
    with pytest.raises(KeyError, match="there are: a, b"):
        m.joint("c")


def test_select():
    m = _linear(10, 10.0)
    s = m.select(3, 4)
    assert s.n_frames == 4 and s.fps == 10.0 and s.names == m.names
    np.testing.assert_array_equal(s.positions, m.positions[3:7])
    assert m.select(8).n_frames == 2
    for start, n in ((-1, 2), (9, 2), (0, 0), (10, None)):
        with pytest.raises(ValueError, match="not inside"):
            m.select(start, n)


def test_resample_integer_ratio_keeps_every_nth_frame():
    m = _linear(10, 120.0)
    r = m.resample(30.0)
    assert r.fps == 30.0 and r.n_frames == 3
    np.testing.assert_array_equal(r.positions, m.positions[::4])


def test_resample_interpolates_linearly():
    m = _linear(11, 10.0)  # 1 s
    r = m.resample(25.0)
    assert r.n_frames == 26
    t = np.arange(26) / 25.0
    np.testing.assert_allclose(r.positions[:, 0, 0], t, atol=1e-12)
    np.testing.assert_allclose(r.positions[:, 1, 1], 2 * t, atol=1e-12)
    up = m.resample(7.0)  # not a divisor: the last new frame stays inside the old span
    assert up.n_frames == 8 and up.duration <= m.duration


def test_resample_spreads_a_gap_only_to_its_neighbours():
    positions = np.zeros((5, 1, 3))
    positions[2] = np.nan
    m = MotionData(positions, ("m",), 4.0, None, "", "markers")
    r = m.resample(8.0)  # new frames at old 0, 0.5, 1, 1.5, 2, ...
    assert np.isnan(r.positions[:, 0, 0]).tolist() == [False, False, False, True, True, True, False, False, False]
    with pytest.raises(ValueError, match="positive"):
        m.resample(-1.0)


def test_resample_real_cmu_bvh_120_to_30(mocap):
    m = load_motion(mocap / "cmu_bvh_131" / "131_01.bvh").select(100, 400)
    r = m.resample(30.0)
    assert r.n_frames == 100
    np.testing.assert_array_equal(r.positions, m.positions[::4])
