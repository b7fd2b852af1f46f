"""Fixtures of the tracking tests: small synthetic scenes made from the default model's walk.

No shared data is needed: the walk is :func:`core.model.motion.synthetic_walk`, the
observations are carved from the capsule body of its joints.
"""

from __future__ import annotations

import pytest


class GridFrames:
    """In-memory frames with the ``frame(k)`` / ``len`` protocol of :meth:`Tracker.run`."""

    def __init__(self, grids):
        self.grids = list(grids)

    def frame(self, k):
        return self.grids[k]

    def __len__(self):
        return len(self.grids)


@pytest.fixture(scope="session")
def walk6():
    """Six frames of the walk at 2 cm (as ``core.cli.bench`` builds them): body, states, grids, joints."""
    from core.cli.bench import _walk_scene
    from core.model.kinematics import forward_kinematics_batch

    body, Q, grids = _walk_scene(6)
    _, J = forward_kinematics_batch(body, Q)
    return body, Q, GridFrames(grids), J


@pytest.fixture(scope="session")
def scene8(make_walk_scene):
    """A scene folder of 8 walk frames (4 cm voxels, 4 small cameras: quick to make), its states and joints."""
    return make_walk_scene(8, 0.04, (160, 120))
