"""The workbench window around its docks: fitting the screen, remembered layers, the Edit and Help menus,
New project (with a scene made from motion capture), Save As offered where a file is needed, and the
questions asked when the model editor saves elsewhere."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("PySide6")

from PySide6.QtCore import QRect, QSize  # noqa: E402

from wombat_gui.main_window import DEFAULT_SIZE, MainWindow, fit_size  # noqa: E402
from scripted_dialogs import ScriptedDialogs, new_choice  # noqa: E402


def test_fit_size_keeps_the_window_on_the_screen():
    assert fit_size(DEFAULT_SIZE, QRect(0, 0, 1920, 1050)) == DEFAULT_SIZE
    small = fit_size(DEFAULT_SIZE, QRect(0, 0, 1366, 738))
    assert small.width() <= 1366 - 48 and small.height() <= 738 - 48
    assert fit_size(DEFAULT_SIZE, None) == DEFAULT_SIZE
    assert fit_size(QSize(5000, 5000), QRect(0, 0, 100, 100)) == QSize(320, 240)  # never unusably small


@pytest.mark.parametrize("size", [(1366, 768), (1920, 1080)])
def test_layout_at_common_screen_sizes(qtbot, settings, project_file, size):
    """Laid out for a laptop's and a desktop's screen: the window fills it, the 3-D view keeps most of it,
    and at 1366 x 768 the left column is one set of tabs (Layers among them) for the Pose and Filter tabs."""
    window = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(window)
    window.fit_screen(*size)
    window.show()
    qtbot.waitExposed(window)
    assert window.open_project(project_file)
    qtbot.wait(50)
    assert (window.width(), window.height()) == size
    view = window.view.vtk_widget
    assert view.height() >= 0.45 * size[1]  # the 3-D view is the largest part
    assert view.width() >= 0.5 * size[0]
    compact = size[1] < 900
    assert window.compact is compact
    tabbed = {d.objectName() for d in window.tabifiedDockWidgets(window.project_dock)}
    assert ("dock-layers" in tabbed) is compact
    window.pose_dock.raise_()
    qtbot.wait(20)
    assert window.pose_dock.height() >= 0.6 * size[1] if compact else True
    window.doc.discard_changes()
    window.close()


def test_saved_geometry_larger_than_the_screen_is_fitted(qtbot, settings):
    from wombat_gui.main_window import available_geometry

    first = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(first)
    first.resize(6000, 4000)
    first.show()
    first.close()
    again = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(again)
    screen = available_geometry(again)
    assert again.width() <= screen.width() and again.height() <= screen.height()


def test_layer_settings_are_remembered(qtbot, settings):
    first = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(first)
    first.doc.set_visible("cameras", False)
    first.doc.set_opacity("voxels", 0.2)
    first.doc.set_voxel_style("surface")
    first.doc.set_model_colouring("fit")
    first.close()
    settings.sync()
    again = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(again)
    doc = again.doc
    assert not doc.layer("cameras").visible and doc.layer("model").visible
    assert doc.layer("voxels").opacity == pytest.approx(0.2)
    assert doc.voxel_style == "surface" and doc.model_colouring == "fit"
    assert not again.layers.checks["cameras"].isChecked()  # the Layers dock shows them too
    settings.setValue("layers/voxels/opacity", "lots")  # a hand-edited settings file: defaults kept
    third = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(third)
    assert third.doc.layer("voxels").opacity == pytest.approx(0.5)


def test_help_menu_pages(window, project_file):
    window.open_project(project_file)
    text = window.show_shortcuts()
    for keys in ("Ctrl+R", "Space", "Ctrl+Z", "Ctrl+E"):
        assert keys in text
    assert "Run the filter" in text and "Undo" in text
    legend = window.show_legend()
    assert "Truth joints" in legend and "Evaluation points" in legend and "gold" in legend
    about = window.show_about()
    assert "wombat" in about and "VTK" in about and "MIT" in about
    assert [t for t, _ in window.dialogs.pages] == ["Keyboard shortcuts — wombat", "Legend — wombat", "About wombat"]
    menus = [a.text().replace("&", "") for a in window.menuBar().actions()]
    assert menus == ["File", "Edit", "View", "Playback", "Run", "Tools", "Help"]


def test_edit_menu_undoes_a_pose_edit_wherever_the_focus_is(window, project_file, qtbot):
    from PySide6.QtCore import Qt

    window.open_project(project_file)
    panel = window.pose_panel
    i = panel.dof_index("knee_r.rx")
    before = window.doc.state[i]
    panel.set_dof(i, -40.0)
    assert window.doc.state[i] != before
    window.activateWindow()
    window.project_dock.raise_()
    window.project_tree.setFocus()  # another dock has the focus, not the Pose tab
    qtbot.keyClick(window.project_tree, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert window.doc.state[i] == pytest.approx(before)
    assert window.act_redo.isEnabled()
    window.act_redo.trigger()
    assert window.doc.state[i] == pytest.approx(-40.0 * 3.141592653589793 / 180, abs=1e-6)
    spin = window.timeline.spin  # a number field of the window (a spin box takes Ctrl+Z for itself)
    spin.setFocus()
    qtbot.keyClick(spin, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert window.doc.state[i] == pytest.approx(before)


def test_new_project_writes_the_file_with_the_preset_chosen(window, walk_scene, tmp_path):
    from core.project.file import load_project
    from core.tracking.params import preset

    window.dialogs.volume_paths = [new_choice(walk_scene[0], tmp_path / "lab", "subject 1", preset="thesis")]
    assert window.new_project()
    path = tmp_path / "lab" / "subject 1.wombat.json"
    assert window.doc.path == path and not window.doc.untitled and not window.doc.dirty
    assert load_project(path).parameters == preset("thesis")
    assert window.doc.truth is not None  # the scene's truth.npz found beside its volumes


def test_new_project_refuses_a_bad_choice_naming_the_field(window, walk_scene, tmp_path):
    (tmp_path / "taken.wombat.json").write_text("{}")
    window.dialogs.volume_paths = [
        new_choice(walk_scene[0], tmp_path, "taken"),
        new_choice(tmp_path / "nowhere", tmp_path, "x"),
        new_choice(walk_scene[0], tmp_path, ""),
    ]
    for expected in ("exists already", "does not exist", "Name: give the project a name"):
        assert not window.new_project()
        assert expected in window.dialogs.errors[-1]
    assert window.doc.project is None
    assert (tmp_path / "taken.wombat.json").read_text() == "{}"


def test_new_project_from_motion_capture(window, walk_scene, tmp_path, qtbot):
    """A scene made from a motion-capture file (here truth joints), then the project over it."""
    mocap = {
        "file": str(walk_scene[0] / "truth.npz"),
        "scene": str(tmp_path / "made-scene"),
        "fps": 30.0,
        "start": 1,
        "frames": 3,
        "voxel": 0.04,
        "cameras": 4,
        "noise": 0.0,
        "seed": 0,
    }
    window.dialogs.volume_paths = [new_choice(None, tmp_path, "from-mocap", mocap=mocap)]
    assert window.new_project()
    assert window.doc.n_frames == 3 and window.doc.truth is not None
    assert window.doc.grid.voxel_size == pytest.approx(0.04)
    assert (tmp_path / "made-scene" / "volumes.h5").is_file()
    assert window.doc.path == tmp_path / "from-mocap.wombat.json"


def test_making_a_scene_can_be_cancelled(window, walk_scene, tmp_path, monkeypatch):
    """Cancel at the first frame carved: no scene, no project (the motion resampled to 240 fps gives
    the worker some 40 frames to carve, so the cancel arrives long before the end)."""
    from PySide6.QtWidgets import QPushButton

    from wombat_gui import new_project as module

    start = module.SceneBuilder.start

    def start_and_cancel_at_the_first_frame(builder):
        def cancel(done, _total):
            if done == 1:
                window.scene_progress.findChild(QPushButton).click()  # the Cancel button

        builder.progress.connect(cancel)
        start(builder)

    monkeypatch.setattr(module.SceneBuilder, "start", start_and_cancel_at_the_first_frame)
    mocap = {
        "file": str(walk_scene[0] / "truth.npz"),
        "scene": str(tmp_path / "never"),
        "fps": 240.0,
        "start": 0,
        "frames": None,
        "voxel": 0.04,
        "cameras": 8,
        "noise": 0.0,
        "seed": 0,
    }
    window.dialogs.volume_paths = [new_choice(None, tmp_path, "cancelled", mocap=mocap)]
    assert not window.new_project()
    assert not (tmp_path / "never").exists()  # the empty folder is removed too
    assert not (tmp_path / "cancelled.wombat.json").exists()
    assert window.doc.project is None and not window.dialogs.errors


def test_untitled_project_offers_save_as_before_a_run(window, walk_scene, tmp_path):
    assert window.doc.new_project(walk_scene[0])  # untitled
    window.dialogs.answers = ["Cancel"]
    assert not window.start_run()
    assert window.dialogs.questions[-1][0] == "Save the project first"
    assert window.doc.untitled and not window.dialogs.errors
    target = tmp_path / "named.wombat.json"
    window.dialogs.answers = ["Save As…"]
    window.dialogs.save_paths = [str(target)]
    window.filter_panel.set_range(0, 1)
    window.filter_panel.set_parameter("annealing", "particles", 8)
    window.filter_panel.set_parameter("annealing", "layers", 1)
    assert window.start_run()
    assert target.is_file() and not window.doc.untitled
    window.filter_panel.wait()
    window.filter_panel.shutdown()


def test_a_model_saved_elsewhere_is_used_only_when_the_user_says_so(window, project_file, tmp_path):
    from core.model.default import DEFAULT_MODEL_PATH

    window.open_project(project_file)
    other = tmp_path / "other.xml"
    other.write_bytes(Path(DEFAULT_MODEL_PATH).read_bytes())
    before = window.doc.project.model
    window.dialogs.answers = ["Keep the project's model"]
    window._on_model_saved(str(other))
    assert window.doc.project.model == before and not window.doc.dirty
    window.dialogs.answers = ["Use it for the project"]
    window._on_model_saved(str(other))
    assert window.doc.project.model == "other.xml" and window.doc.dirty


def test_untitled_project_offers_save_as_before_storing_a_gold_pose(window, walk_scene, tmp_path):
    assert window.doc.new_project(walk_scene[0])  # untitled
    target = tmp_path / "annotated.wombat.json"
    window.dialogs.answers = ["Save As…"]
    window.dialogs.save_paths = [str(target)]
    window.pose_panel.save_button.click()
    assert target.is_file() and not window.doc.untitled
    assert window.doc.gold_frames == [window.doc.frame]  # stored once the project had its file
    window.dialogs.answers = []
    assert window.doc.new_project(walk_scene[0])
    window.dialogs.answers = ["Cancel"]
    window.filter_panel.run_button.click()  # the Run button asks too; cancelled: nothing runs
    assert not window.filter_panel.running and window.doc.untitled


def test_moving_the_frame_during_a_run_lets_follow_go(window, project_file, qtbot):
    window.open_project(project_file)
    panel = window.filter_panel
    panel.set_range(0, 5)
    panel.set_parameter("annealing", "particles", 8)
    panel.set_parameter("annealing", "layers", 1)
    assert window.start_run()
    window.act_next.trigger()  # the user steps a frame (Right)
    assert not panel.follow_check.isChecked()
    panel.wait()
    panel.shutdown()


def test_unsaved_pose_edits_are_asked_about_even_after_a_save(window, project_file):
    window.open_project(project_file)
    panel = window.pose_panel
    panel.set_dof(panel.dof_index("knee_r.rx"), -40.0)
    assert window.save()  # the project file saved: the hand edit is still no gold pose
    assert window.doc.edited_frames == [0] and not window.doc.dirty
    window.dialogs.answers = ["Cancel"]
    assert not window.open_project(project_file)
    title, text = window.dialogs.questions[-1]
    assert title == "Unsaved pose edits" and "Frame 0" in text
    assert window.doc.edited_frames == [0]  # kept
    window.dialogs.answers = ["Discard the edits"]
    assert window.open_project(project_file)
    assert window.doc.edited_frames == []
