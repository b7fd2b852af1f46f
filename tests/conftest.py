"""Fixtures shared by all tests: the shared real motion-capture data (``WOMBAT_DATA``), and small
synthetic walk scenes made from the default model (no shared data needed)."""

from __future__ import annotations

import os
import types
from pathlib import Path

import numpy as np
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


@pytest.fixture(scope="session")
def make_walk_scene(tmp_path_factory):
    """``make_walk_scene(frames, voxel_size, image_size)``: a scene folder of the default model's
    synthetic walk (4 cameras), its states and joints; each kind made once per session."""
    made = {}

    def make(frames: int, voxel_size: float, image_size: tuple[int, int]):
        key = (int(frames), float(voxel_size), tuple(image_size))
        if key not in made:
            from core.model.default import default_body
            from core.model.kinematics import forward_kinematics_batch
            from core.model.motion import synthetic_walk
            from core.volume.scene import SceneOptions, scene_from_joints

            body = default_body()
            Q = synthetic_walk(body, key[0])
            _, J = forward_kinematics_batch(body, Q)
            folder = tmp_path_factory.mktemp("scene") / "walk"
            options = SceneOptions(voxel_size=key[1], n_cameras=4, image_size=key[2])
            scene_from_joints(J, 30.0, folder, options)
            made[key] = (folder, Q, J)
        return made[key]

    return make


@pytest.fixture(scope="session")
def walk_scene(make_walk_scene):
    """A scene folder of 6 walk frames at 2 cm (4 small cameras), its states and joints."""
    return make_walk_scene(6, 0.02, (320, 240))


@pytest.fixture
def project_file(walk_scene, tmp_path):
    """A fresh project file over the walk scene (in its own folder, so tests may change it)."""
    from core.project.file import new_project

    folder, _, _ = walk_scene
    path = tmp_path / "walk.wombat.json"
    new_project(path, folder)
    return path


@pytest.fixture
def project_with_run(walk_scene, project_file):
    """The project with one run covering frames 0-2 (the walk's own states, shifted 10 cm in x)."""
    from core.project.file import load_project
    from core.tracking.params import FilterParams
    from core.tracking.result import TrackResult

    _, Q, J = walk_scene
    proj = load_project(project_file)
    res = TrackResult.empty(Q.shape[1], J.shape[1], 1, {"fps": 30.0})
    for k in range(3):
        q = Q[k].copy()
        q[0] += 0.1
        res.append(
            k,
            types.SimpleNamespace(
                state=q,
                points=J[k],
                weight=0.5,
                diagnostics=np.zeros((1, 7)),
                partition_of_layer=[0],
                evaluations=1,
                seconds=0.0,
            ),
        )
    name, path = proj.new_run_path()
    res.save(path)
    proj.add_run(name, path, FilterParams())
    return project_file, name
