"""Fixtures shared by all tests: the shared real motion-capture data (``WOMBAT_DATA``)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

#: ``$WOMBAT_DATA/mocap``, by default ``<repo>/../shared/data/mocap``.
MOCAP = Path(os.environ.get("WOMBAT_DATA") or Path(__file__).resolve().parents[1] / ".." / "shared" / "data") / "mocap"


@pytest.fixture(scope="session")
def mocap() -> Path:
    """The folder of the shared motion capture; skips when absent, fails under ``CI``."""
    if not MOCAP.is_dir():
        message = f"shared mocap data not found at {MOCAP} (set WOMBAT_DATA to the folder holding mocap/)"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must have it")
        pytest.skip(message)
    return MOCAP
