"""Fixtures of the application layer's tests: a small synthetic scene folder with truth (no shared data)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def scene6(tmp_path_factory):
    """A scene folder of 6 frames of the default model's walk (4 cm voxels, 4 small cameras), its states and joints."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    Q = synthetic_walk(body, 6)
    _, J = forward_kinematics_batch(body, Q)
    folder = tmp_path_factory.mktemp("scene") / "walk"
    scene_from_joints(J, 30.0, folder, SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120)))
    return folder, Q, J
