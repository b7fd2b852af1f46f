"""File > Export… (wombat_gui.export_dialog): a run or the gold poses of the open project written as C3D, TRC,
BVH or the other export formats; the dialog's fields; errors shown, never raised."""

from __future__ import annotations

import numpy as np
import pytest

from core.mocap import read_bvh, read_c3d
from wombat_gui.export_dialog import FORMAT_LABELS, GOLD, ExportDialog, choices, export_from_window


def _answer(*values):
    """An ``ask`` that answers ``values`` (``None``: cancelled) and records what it was offered."""
    offered = []

    def ask(parent, names, shown, folder):
        offered.append((list(names), shown, folder))
        return values[0] if values else None

    ask.offered = offered
    return ask


@pytest.fixture
def opened(window, project_with_run):
    project_file, name = project_with_run
    assert window.open_project(project_file)
    return window, name


def test_export_a_run_as_c3d_and_bvh(opened, walk_scene, tmp_path):
    window, name = opened
    ask = _answer((name, str(tmp_path / "out" / "run.c3d"), "c3d"))
    written = export_from_window(window, ask)
    assert written == tmp_path / "out" / "run.c3d"
    assert ask.offered == [([name], name, str(window.doc.project.path.parent))]
    assert f"Exported {name} to {written}" in window.statusBar().currentMessage()
    motion = read_c3d(written)
    body = window.doc.body
    assert motion.names == body.point_names  # the run names no points: the model's names
    np.testing.assert_allclose(motion.positions, window.doc.runs[name].points, atol=1e-6)
    bvh = export_from_window(window, _answer((name, str(tmp_path / "run.bvh"), "bvh")))
    assert read_bvh(bvh, unit=1.0).n_frames == 3 and read_bvh(bvh, unit=1.0).fps == 30.0
    assert window.dialogs.errors == []


def test_export_the_gold_poses_as_trc(opened, tmp_path):
    window, name = opened
    doc = window.doc
    for k in (0, 2):
        assert doc.save_gold(k, doc.runs[name].states[k])
    assert choices(doc) == [name, GOLD]
    written = export_from_window(window, _answer((GOLD, str(tmp_path / "gold.trc"), "trc")))
    rows = written.read_text().splitlines()
    assert rows[2].split("\t")[:4] == ["30", "30", "3", "15"]  # frames 0..2, frame 1 empty
    assert [r.split("\t")[0] for r in rows[6:]] == ["1", "2", "3"] and rows[7].split("\t")[2] == ""


def test_errors_are_shown_and_cancel_writes_nothing(opened, tmp_path):
    window, name = opened
    assert export_from_window(window, _answer()) is None
    assert export_from_window(window, _answer((name, str(tmp_path), "csv"))) is None  # a folder
    assert export_from_window(window, _answer((name, str(tmp_path / "g.bvh"), "bvh"))) is not None
    assert export_from_window(window, _answer((GOLD, str(tmp_path / "g.c3d"), "c3d"))) is None
    assert len(window.dialogs.errors) == 2
    assert window.dialogs.errors[0].startswith(f"Cannot export {name}: ") and "is a folder" in window.dialogs.errors[0]
    assert window.dialogs.errors[1].endswith("the project has no gold poses")
    assert not (tmp_path / "g.c3d").exists()


def test_nothing_to_export(window, project_file):
    assert window.open_project(project_file)
    assert export_from_window(window, _answer(("x", "y.c3d", "c3d"))) is None
    assert window.dialogs.errors == ["Nothing to export: the project has no runs and no gold poses"]


def test_the_dialog_fields(qtbot):
    dlg = ExportDialog(None, ["run-001", "run-002", GOLD], shown="run-002", folder="/tmp")
    qtbot.addWidget(dlg)
    assert dlg.what.currentText() == "run-002"
    assert [dlg.format.itemData(i) for i in range(dlg.format.count())] == list(FORMAT_LABELS)
    ok = dlg.buttons.button(dlg.buttons.StandardButton.Ok)
    assert not ok.isEnabled()  # no file yet
    dlg.path.setText("/tmp/walk.trc")  # the suffix chooses the format
    assert ok.isEnabled() and dlg.fmt() == "trc"
    dlg.format.setCurrentIndex(dlg.format.findData("bvh"))  # the format gives the file its suffix
    assert dlg.path.text() == "/tmp/walk.bvh"
    dlg.path.setText("/tmp/walk")
    assert dlg.values() == ("run-002", "/tmp/walk.bvh", "bvh")


def test_the_file_menus_export_opens_the_export(opened, monkeypatch):
    """File > Export… (Ctrl+Shift+E) hands the window to the export."""
    import wombat_gui.export_dialog as module

    window, name = opened
    seen = []
    monkeypatch.setattr(module, "export_from_window", lambda w: seen.append(w))
    file_menu = window.menuBar().actions()[0].menu()
    assert window.act_export in file_menu.actions()
    assert window.act_export.shortcut().toString() == "Ctrl+Shift+E"
    window.act_export.trigger()
    assert seen == [window]
