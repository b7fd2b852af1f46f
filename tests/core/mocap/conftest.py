"""Fixtures of the mocap tests: the shared real data, found through ``WOMBAT_DATA``."""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path

import c3d
import numpy as np
import pytest

#: ``$WOMBAT_DATA/mocap``, by default ``<repo>/../shared/data/mocap``.
MOCAP = Path(os.environ.get("WOMBAT_DATA") or Path(__file__).resolve().parents[3] / ".." / "shared" / "data") / "mocap"


@pytest.fixture(scope="session")
def mocap() -> Path:
    """The folder of the shared motion capture; skips when absent, fails under ``CI``."""
    if not MOCAP.is_dir():
        message = f"shared mocap data not found at {MOCAP} (set WOMBAT_DATA to the folder holding mocap/)"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must have it")
        pytest.skip(message)
    return MOCAP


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
