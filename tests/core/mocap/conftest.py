"""Fixtures of the mocap tests (the shared data fixture ``mocap`` is in tests/conftest.py)."""

from __future__ import annotations

import io
import warnings

import c3d
import numpy as np
import pytest


def _c3d_bytes(frames: list[np.ndarray], labels: list[str], units: str = "mm", rate: float = 100.0) -> bytes:
    """A C3D file of float points; ``frames`` are ``(N, 4)`` arrays of x, y, z, residual."""
    writer = c3d.Writer(point_rate=rate, point_units=units.ljust(4))
    for points in frames:
        five = np.zeros((len(points), 5), np.float32)
        five[:, :4] = points
        writer.add_frames([(five, np.array([]))])
    writer.set_point_labels(labels)
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the writer warns about parameters it fills in
        writer.write(buffer)
    return buffer.getvalue()


@pytest.fixture(scope="session")
def c3d_bytes():
    """``c3d_bytes(frames, labels, units="mm", rate=100.0)``: the bytes of a small C3D file."""
    return _c3d_bytes
