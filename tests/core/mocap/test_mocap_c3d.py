"""C3D reader: small files written with the c3d library (fixture ``c3d_bytes``), errors, the HDM05 markers."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import MocapFileError
from core.mocap import read_c3d


def _frames() -> list[np.ndarray]:
    """Three markers over four frames: A moves along x, B is never seen, C drops out in frame 2."""
    frames = []
    for k in range(4):
        frames.append(np.array([[100.0 * k, 200, 300, 1], [0, 0, 0, 0], [10, 20, 30, -1 if k == 2 else 2]]))
    return frames


def test_units_gaps_names_and_rate(tmp_path, c3d_bytes):
    path = tmp_path / "small.c3d"
    path.write_bytes(c3d_bytes(_frames(), ["dg:LFHD", " Daniel:C7 ", "RFHD"], rate=60.0))
    m = read_c3d(path)
    assert m.kind == "markers" and m.parents is None and m.fps == 60.0
    assert m.names == ("LFHD", "C7", "RFHD")
    np.testing.assert_allclose(m.joint("LFHD"), [[0.1 * k, 0.2, 0.3] for k in range(4)], rtol=1e-6)
    assert np.isnan(m.joint("C7")).all()  # all-zero coordinates: never seen
    assert np.isnan(m.joint("RFHD")).any(axis=1).tolist() == [False, False, True, False]  # residual < 0
    np.testing.assert_allclose(m.joint("RFHD")[3], [0.01, 0.02, 0.03], rtol=1e-6)


def test_metres_are_not_scaled_and_names_stay_unique(tmp_path, c3d_bytes):
    path = tmp_path / "m.c3d"
    path.write_bytes(c3d_bytes(_frames(), ["a:X", "b:X", ""], units="m"))
    m = read_c3d(path)
    assert m.names == ("X_0", "X_1", "point_2")
    np.testing.assert_allclose(m.joint("X_0")[1], [100.0, 200.0, 300.0])


def test_errors(tmp_path, c3d_bytes):
    good = c3d_bytes(_frames(), ["A", "B", "C"])
    path = tmp_path / "bad.c3d"
    path.write_bytes(good[:-400])  # the data (4 × 3 × 16 bytes) start a 512-byte block
    with pytest.raises(MocapFileError, match="truncated"):
        read_c3d(path)
    path.write_bytes(b"HIERARCHY\nROOT hips\n" * 40)
    with pytest.raises(MocapFileError, match=f"^{path}: not a valid C3D file"):
        read_c3d(path)
    path.write_bytes(c3d_bytes(_frames(), ["A", "B", "C"], units="ft"))
    with pytest.raises(MocapFileError, match="POINT:UNITS is 'ft  '; expected one of mm, cm, m"):
        read_c3d(path)
    with pytest.raises(MocapFileError, match="missing.c3d: no such C3D file"):
        read_c3d(tmp_path / "missing.c3d")
    path.write_bytes(c3d_bytes(_frames(), ["A", "B", "C"], rate=1e6))
    with pytest.raises(MocapFileError, match="frame rate in the header is 1e\\+06, expected 0.1 to 100000"):
        read_c3d(path)
    far = _frames()
    far[3][0, 1] = 2e6  # 2 km in mm
    path.write_bytes(c3d_bytes(far, ["A", "B", "C"]))
    with pytest.raises(MocapFileError, match=f"^{path}: frame 3: marker A is at y = 2e\\+03 m; at most 1000 m"):
        read_c3d(path)


def test_hdm05_markers(mocap):
    m = read_c3d(mocap / "hdm05_pair" / "HDM_dg_06-03_03_120.c3d")
    assert m.fps == 120.0 and m.n_frames == 202 and len(m.names) == 44
    assert {"LFHD", "C7", "CLAV", "LSHO", "LELB", "LWRA", "LFWT", "RBWT", "LKNE", "LANK", "RTOE"} <= set(m.names)
    assert np.isfinite(m.positions).all()  # this take has no gaps
    head = np.mean([m.joint(n)[:, 2] for n in ("LFHD", "RFHD", "LBHD", "RBHD")], axis=0)
    assert np.all((1.5 < head) & (head < 1.9))  # mm -> m, z up
    assert np.all(m.joint("LTOE")[:, 2] < 0.3)
