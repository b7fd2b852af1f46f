"""Fixtures of the workbench tests: a small project over a synthetic walk (no shared data).

Qt runs offscreen and VTK through OSMesa; the settings go to an ini file in a
temporary folder, never to the user's.
"""

from __future__ import annotations

import os
import types

import numpy as np
import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
os.environ.pop("DISPLAY", None)


@pytest.fixture(scope="session")
def walk_scene(tmp_path_factory):
    """A scene folder of 6 walk frames at 2 cm (4 small cameras), its states and joints."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    Q = synthetic_walk(body, 6)
    _, J = forward_kinematics_batch(body, Q)
    folder = tmp_path_factory.mktemp("scene") / "walk"
    scene_from_joints(J, 30.0, folder, SceneOptions(voxel_size=0.02, n_cameras=4, image_size=(320, 240)))
    return folder, Q, J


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


@pytest.fixture
def settings(tmp_path):
    """The window's settings in an ini file of the test's own (never the user's)."""
    from PySide6.QtCore import QSettings

    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


@pytest.fixture
def dialogs(request):
    """The window's dialogs: scripted (an unexpected question fails), or quiet (every question answered
    *discard*) in a module that sets ``QUIET_DIALOGS = True``."""
    from scripted_dialogs import QuietDialogs, ScriptedDialogs

    return QuietDialogs() if getattr(request.module, "QUIET_DIALOGS", False) else ScriptedDialogs()


@pytest.fixture
def window(qtbot, settings, dialogs):
    """The workbench window, shown offscreen at 1000 x 700; closed without questions afterwards."""
    from wombat_gui.main_window import MainWindow

    w = MainWindow(settings=settings, dialogs=dialogs)
    qtbot.addWidget(w)
    w.resize(1000, 700)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.filter_panel.shutdown()
    w.doc._set_dirty(False)  # never ask on teardown
    w.close()
