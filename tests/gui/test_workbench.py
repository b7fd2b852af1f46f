"""The workbench window, headless (Qt offscreen, VTK through OSMesa)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402

from wombat_gui import scene3d  # noqa: E402
from wombat_gui.main_window import MainWindow  # noqa: E402
from scripted_dialogs import ScriptedDialogs, new_choice  # noqa: E402


def colour_fraction(image: np.ndarray, colour, tol: float = 0.03) -> float:
    """Share of pixels whose chromaticity (r, g, b) / sum matches ``colour``'s (shading keeps it)."""
    a = image.reshape(-1, 3).astype(float)
    s = a.sum(axis=1)
    lit = s > 60
    chroma = a[lit] / s[lit, None]
    c = np.asarray(colour, float) / np.sum(colour)
    return float(np.mean(np.all(np.abs(chroma - c) < tol, axis=1))) * lit.mean()


def test_open_step_and_status(window, project_file, qtbot):
    assert window.open_project(project_file)
    doc = window.doc
    assert doc.n_frames == 6
    assert "frame 0 / 5" in window.status_frame.text()
    assert f"{doc.grid.count} voxels" == window.status_voxels.text()
    assert "weight 0." in window.status_weight.text()
    assert window.windowTitle().startswith("walk.wombat.json")
    qtbot.keyClick(window, Qt.Key.Key_Right)
    assert doc.frame == 1 and window.timeline.slider.value() == 1 and window.timeline.spin.value() == 1
    window.act_next.trigger()
    window.act_prev.trigger()
    assert doc.frame == 1
    window.timeline.slider.setValue(4)
    assert doc.frame == 4 and "frame 4 / 5" in window.status_frame.text()
    window.timeline.spin.setValue(2)
    assert doc.frame == 2
    tree = window.project_tree
    labels = [tree.topLevelItem(i).text(0) for i in range(tree.topLevelItemCount())]
    assert labels[:6] == ["Project", "Model", "Volumes", "Truth", "Gold poses", "Runs"]
    assert str(project_file.resolve()) == window.recent_projects()[0]


def test_play_advances_at_the_sequence_fps(window, project_file, qtbot):
    window.open_project(project_file)
    window.act_play.trigger()
    assert window.timeline.playing and window.timeline.timer.interval() == 33
    qtbot.waitUntil(lambda: window.doc.frame >= 2, timeout=3000)
    window.act_play.trigger()
    assert not window.timeline.playing


def test_layers_dock_writes_through(window, project_file):
    window.open_project(project_file)
    doc, panel, scene = window.doc, window.layers, window.view.scene
    panel.checks["model"].setChecked(False)
    assert not doc.layer("model").visible
    assert not any(a.GetVisibility() for a in scene.actors["model"])
    panel.sliders["voxels"].setValue(20)
    assert doc.layer("voxels").opacity == pytest.approx(0.2)
    cubes, surface = scene.actors["voxels"]
    assert cubes.GetProperty().GetOpacity() == pytest.approx(0.2)
    panel.style.setCurrentText("surface")
    assert doc.voxel_style == "surface" and surface.GetVisibility() and not cubes.GetVisibility()
    doc.set_visible("floor", False)  # the document drives the dock, too
    assert not panel.checks["floor"].isChecked()


def test_the_view_draws_voxels_and_model(window, project_file):
    window.open_project(project_file)
    doc, view = window.doc, window.view
    for name in ("points", "truth", "cameras", "floor", "model"):
        doc.set_visible(name, False)
    doc.set_opacity("voxels", 1.0)
    img = view.capture()
    assert img.shape[0] > 100 and img.shape[1] > 100
    voxels = colour_fraction(img, scene3d.VOXEL_COLOUR)
    doc.set_visible("voxels", False)
    doc.set_visible("model", True)
    img = view.capture()
    colour = scene3d.part_colour("thorax", 0)
    thorax = colour_fraction(img, colour)
    print(f"voxel-coloured pixels {voxels:.3%}, thorax-coloured pixels {thorax:.3%}")
    assert voxels > 0.005 and thorax > 0.001
    assert colour_fraction(img, scene3d.VOXEL_COLOUR) < 0.0005  # voxels really hidden
    doc.set_visible("voxels", True)
    doc.set_voxel_style("surface")
    assert colour_fraction(view.capture(), scene3d.VOXEL_COLOUR, tol=0.05) > 0.001


def _drawn_voxels(view) -> int:
    """Occupied voxels in the 3-D view's voxel cubes (what the next render draws)."""
    return view.scene.drawn_voxels


def test_frame_change_redraws_once_in_the_next_turn(window, project_file, walk_scene, qtbot):
    """A frame change puts the frame's voxels and pose into the view and draws them once, in the next turn
    of the event loop (changes within one turn draw once); a pose not cached is solved again from the truth.
    How long it takes is measured by `wombat bench --gui` (docs/performance.md), not asserted."""
    _, _, J = walk_scene
    window.open_project(project_file)
    doc, view = window.doc, window.view
    assert doc.grid.voxel_size == pytest.approx(0.02)
    qtbot.waitUntil(lambda: not view.render_pending)
    drawn = []
    render_now = view.render_now

    def counted():
        drawn.append(doc.frame)
        render_now()

    view.render_now = counted  # View3D.render() looks it up when it asks for a redraw
    for k in range(1, doc.n_frames):
        doc.set_frame(k)
        assert _drawn_voxels(view) == doc.grid.count > 0  # the scene holds frame k at once
        assert drawn == list(range(1, k))  # ... and draws it in the next turn
        qtbot.waitUntil(lambda k=k: len(drawn) == k)
        assert drawn[-1] == k and doc.pose_source == "truth (IK)"
        np.testing.assert_allclose(doc.points, J[k], atol=0.02)  # the pose is the truth's (IK)
    n = len(drawn)
    for k in (1, 2, 3):  # three changes in one turn: one redraw, of the last
        doc.set_frame(k)
    qtbot.waitUntil(lambda: len(drawn) > n)
    qtbot.wait(50)
    assert drawn[n:] == [3]
    cached = {}
    for k in range(doc.n_frames):
        doc.set_frame(k)
        cached[k] = doc.state
    doc.set_frame(0)
    doc._ik_cache.clear()
    for k in range(1, doc.n_frames):  # pose not cached: warm-started IK each step, to the same pose
        doc.set_frame(k)
        np.testing.assert_allclose(doc.points, J[k], atol=0.02)
        np.testing.assert_allclose(doc.state, cached[k], atol=1e-3)
    del view.render_now


def test_save_and_reopen(window, project_file, tmp_path):
    from core.tracking.params import FilterParams

    window.open_project(project_file)
    window.doc.set_parameters(FilterParams(annealing=type(window.doc.project.parameters.annealing)(particles=42)))
    assert window.windowTitle().startswith("walk.wombat.json *")
    target = tmp_path / "saved" / "copy.wombat.json"
    target.parent.mkdir()
    window.dialogs.save_paths = [str(target)]
    window.act_save_as.trigger()
    assert target.is_file() and not window.doc.dirty
    assert window.windowTitle().startswith("copy.wombat.json —")
    window.doc.close_project()
    assert window.open_project(target)
    assert window.doc.project.parameters.annealing.particles == 42 and window.doc.n_frames == 6
    assert window.recent_projects()[:2] == [str(target.resolve()), str(project_file.resolve())]
    window.doc.mark_dirty()
    window.act_save.trigger()
    assert not window.doc.dirty


def test_unsaved_changes_guard(window, project_file, walk_scene, tmp_path):
    window.open_project(project_file)
    dialogs = window.dialogs
    window.doc.mark_dirty()
    dialogs.unsaved = ["cancel"]
    assert not window.open_project(project_file)  # cancelled: nothing opened, still dirty
    assert dialogs.asked == ["walk.wombat.json"] and window.doc.dirty
    dialogs.unsaved = ["cancel"]
    assert window.isVisible()  # close refused
    dialogs.unsaved = ["discard"]
    dialogs.volume_paths = [new_choice(walk_scene[0], tmp_path, "fresh")]
    window.act_new.trigger()  # New: discard, then the new project, written at once
    assert window.doc.path == tmp_path / "fresh.wombat.json" and not window.doc.dirty
    assert window.doc.new_project(walk_scene[0])  # an untitled project (as `wombat gui FOLDER` makes)
    assert window.doc.untitled and window.doc.dirty
    dialogs.unsaved = ["save"]
    dialogs.save_paths = [str(tmp_path / "new.wombat.json")]
    assert window.open_project(project_file)  # save (as) first, then open
    assert (tmp_path / "new.wombat.json").is_file()
    assert window.doc.path == project_file
    assert dialogs.asked == ["walk.wombat.json", "walk.wombat.json", "untitled"]  # once per guarded action


def test_broken_project_shows_a_clear_message(window, project_file, tmp_path):
    bad = tmp_path / "broken.wombat.json"
    bad.write_text('{"format": "wombat-project", "version": 1, "volumes": "nowhere"}')
    assert not window.open_project(bad)
    assert len(window.dialogs.errors) == 1
    assert "Cannot open the project" in window.dialogs.errors[0] and "does not exist" in window.dialogs.errors[0]
    assert "no project" in window.status_frame.text()
    (tmp_path / "garbage.wombat.json").write_bytes(b"\x00\xff{")
    window.dialogs.open_paths = [str(tmp_path / "garbage.wombat.json")]
    window.act_open.trigger()
    assert len(window.dialogs.errors) == 2
    assert window.open_project(project_file)  # still usable


def test_views_and_shortcuts(window, project_file, qtbot):
    window.open_project(project_file)
    cam = window.view.scene.renderer.GetActiveCamera()
    window.view.reset_view("z")
    assert np.allclose(np.array(cam.GetDirectionOfProjection()), [0, 0, 1], atol=1e-6)
    window.view.reset_view("-x")
    assert np.allclose(np.array(cam.GetDirectionOfProjection()), [-1, 0, 0], atol=1e-6)
    qtbot.keyClick(window, Qt.Key.Key_R)
    assert cam.GetDirectionOfProjection()[2] < 0  # the default oblique view again
    qtbot.keyClick(window, Qt.Key.Key_Space)
    assert window.timeline.playing
    qtbot.keyClick(window, Qt.Key.Key_Space)
    assert not window.timeline.playing
    keys = {a.shortcut().toString() for a in window.actions()}
    assert {"Ctrl+O", "Ctrl+S", "Space", "Left", "Right", "R"} <= keys


def test_geometry_and_last_project_are_remembered(qtbot, settings, project_file):
    w = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(w)
    w.show()
    w.open_project(project_file)
    w.resize(780, 560)  # (within the offscreen test screen of 800 x 800)
    w.close()
    again = MainWindow(settings=settings, dialogs=ScriptedDialogs())
    qtbot.addWidget(again)
    assert again.last_project() == str(project_file.resolve())
    assert again.size().width() == 780 and again.size().height() == 560
    again.close()


def test_run_gui_writes_a_screenshot(project_with_run, tmp_path, settings):
    from PySide6.QtGui import QImage

    from wombat_gui.app import main

    path, _ = project_with_run
    shot = tmp_path / "shot.png"
    settings_file = str(tmp_path / "s.ini")
    rc = main(
        ["gui", str(path), "--frame", "2", "--screenshot", str(shot), "--settings", settings_file, "--size", "1366x768"]
    )
    assert rc == 0
    img = QImage(str(shot))
    assert (img.width(), img.height()) == (1366, 768)  # laid out as on a laptop's screen
    rgb = img.convertToFormat(QImage.Format.Format_RGB888)
    a = np.frombuffer(rgb.constBits(), np.uint8).reshape(rgb.height(), rgb.bytesPerLine())
    a = a[:, : 3 * rgb.width()].reshape(rgb.height(), rgb.width(), 3)
    assert colour_fraction(a, scene3d.BACKGROUND, tol=0.01) > 0.2  # the 3-D view was composed in
    bad = tmp_path / "bad.wombat.json"
    bad.write_text("{")
    assert main([str(bad), "--screenshot", str(tmp_path / "no.png"), "--settings", str(tmp_path / "s.ini")]) == 1


def test_new_project_from_plain_npz_with_truth(qtbot, walk_scene, settings, tmp_path):
    """New project over volumes in the plain .npz interchange format, with truth chosen separately."""
    from core.volume.npz import export_sequence_to_npz
    from wombat_gui.new_project import NewProjectDialog

    folder = walk_scene[0]
    npz = tmp_path / "walk.npz"
    export_sequence_to_npz(folder / "volumes.h5", npz)
    choice = new_choice(npz, tmp_path / "projects", "gait", truth=str(folder / "truth.npz"))
    dialogs = ScriptedDialogs(volumes=[choice])
    window = MainWindow(dialogs=dialogs, settings=settings)
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    assert window.new_project()
    assert window.doc.project is not None and window.doc.n_frames == 6
    assert window.doc.truth is not None
    assert window.doc.path == tmp_path / "projects" / "gait.wombat.json" and not window.doc.dirty  # written
    window.close()
    dlg = NewProjectDialog(folder=str(tmp_path))
    qtbot.addWidget(dlg)
    dlg.name.setText("gait")
    dlg.volumes.setText(str(npz))
    assert dlg.values() == new_choice(npz, tmp_path, "gait")


def test_sweep_summary_opens_and_loads_a_run(qtbot, window, walk_scene, tmp_path):
    """The workbench opens a sweep's summary and shows any of its runs on the run's volumes."""
    from core.batch.sweep import load_spec, run_one, write_summary

    spec = tmp_path / "spec.toml"
    spec.write_text(
        f'scenes = ["{walk_scene[0]}"]\nframes = "0:3"\nseeds = [0, 1]\n'
        "[base]\nannealing = {particles = 10, layers = 2}\n"
    )
    sweep = load_spec(spec)
    sweep.out.mkdir(parents=True)
    write_summary(sweep, [run_one(t) for t in sweep.tasks])  # the runs without a Dask cluster
    view = window.open_sweep(sweep.out)
    assert view is not None and view.table.rowCount() == 2
    path = view.run_path(1)
    assert path.is_file()
    view._chosen(1, 0)  # as a double-click does
    doc = window.doc
    assert doc.run_name == path.stem and doc.pose_source.startswith("run")
    np.testing.assert_allclose(doc.state, doc.runs[path.stem].states[0])
    doc.discard_changes()


def test_model_coloured_by_fit(window, project_file):
    """'fit' colours each part from red (no overlap) to green (all its points on voxels)."""
    window.open_project(project_file)
    doc, scene = window.doc, window.view.scene
    scores = doc.part_scores
    assert scores is not None and scores.shape == (doc.body.n_segments,)
    assert np.nanmin(scores) >= 0 and np.nanmax(scores) <= 1
    doc.set_model_colouring("fit")
    assert window.layers.colouring.currentText() == "fit"
    colours = {s: actor.GetProperty().GetColor() for s, _M, actor in scene._part_actors}
    thorax = doc.body.segment_index("thorax")
    assert colours[thorax][1] > colours[thorax][0]  # the thorax fits: greener than red
    state = doc.state.copy()
    state[doc.body.dof("shoulder_r.ry")] = np.radians(-100)  # arm up and out of the voxels
    doc.set_state(state)
    arm = doc.body.segment_index("forearm_r")
    r, g, _ = [a for s, _M, a in scene._part_actors if s == arm][0].GetProperty().GetColor()
    assert doc.part_scores[arm] < 0.3 and r > g  # the lost forearm turns red
    doc.set_model_colouring("parts")
    assert scene._part_actors[0][2].GetProperty().GetColor() == pytest.approx(
        scene3d.part_colour(doc.body.segments[scene._part_actors[0][0]].name, scene._part_actors[0][0])
    )
    with pytest.raises(Exception, match="model colouring"):
        doc.set_model_colouring("rainbow")
    doc.discard_changes()


def test_clicking_a_part_selects_its_dofs(window, project_file):
    """Picking the thorax at its drawn position selects the thoracic joint's DOFs in the Pose tab."""
    window.open_project(project_file)
    doc, view = window.doc, window.view
    for name in ("voxels", "points", "truth", "cameras", "floor"):
        doc.set_visible(name, False)
    view.render_now()
    s = doc.body.segment_index("thorax")
    centre = doc.transforms[s][:3, 3] + doc.transforms[s][:3, 2] * 0.12  # half way up the thorax
    ren = view.scene.renderer
    ren.SetWorldPoint(*centre, 1.0)
    ren.WorldToDisplay()
    x, y, _ = ren.GetDisplayPoint()
    assert view.scene.pick_segment(int(x), int(y)) == s
    assert view.scene.pick_segment(2, 2) is None  # a corner: background
    picked = []
    view.part_clicked.connect(picked.append)
    view.part_clicked.emit(s)  # as a click does
    assert picked == [s]
    i = window.pose_panel.selected
    assert doc.body.dof_names[i] == "thoracic.rz"
    assert window.pose_panel.spins[i].hasFocus() or not window.isActiveWindow()
    # through the voxels around the model, and after a screenshot (a read-back once crashed the picker)
    doc.set_visible("voxels", True)
    view.capture()
    assert view.scene.pick_segment(int(x), int(y)) == s
    doc.discard_changes()


def test_model_editor_from_the_workbench(window, project_file, tmp_path, qtbot):
    """Tools → Model editor opens the project's model (the default here); a model saved there is the
    project's model at once, with the shown frame kept."""
    from core.model.xml import load_body
    from wombat_gui.model_editor import EditorDialogs

    class Answers(EditorDialogs):
        def save_model(self, parent, folder=""):
            return str(tmp_path / "longer.xml")

        def ask_unsaved(self, parent, title):
            return "discard"

        def error(self, parent, message):
            raise AssertionError(message)

    assert window.doc.open_project(project_file)
    window.doc.set_frame(2)
    window.editor_dialogs = Answers()
    window.act_model_editor.trigger()
    editor = window.model_editor
    assert editor.session.draft.names[0] == "pelvis" and len(editor.session.draft.names) == 18
    editor.session.select("shank_l")
    editor.segment_panel.anchor_t[2].enter(-0.47)  # a longer thigh
    window.dialogs.answers = ["Use it for the project"]  # saved as another file: asked before it is used
    assert editor.save_as()
    assert window.dialogs.questions[-1][0] == "Use the model?"
    proj = window.doc.project
    assert proj.resolve(proj.model).resolve() == (tmp_path / "longer.xml").resolve()
    i = window.doc.body.segment_index("shank_l")
    assert window.doc.body.anchor_t[i][2] == pytest.approx(-0.47)
    assert window.doc.body == load_body(tmp_path / "longer.xml")
    assert window.doc.frame == 2 and window.doc.dirty
    window.act_model_editor.trigger()
    assert window.model_editor is editor  # one editor window
    qtbot.addWidget(editor)  # qtbot closes it (once) at teardown
    window.doc.discard_changes()  # no question when qtbot closes the window
