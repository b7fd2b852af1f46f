"""Fixtures of the application layer's tests: a small synthetic scene folder with truth (no shared data)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def scene6(make_walk_scene):
    """A scene folder of 6 frames of the default model's walk (4 cm voxels, 4 small cameras), its states and joints."""
    return make_walk_scene(6, 0.04, (160, 120))
