"""File > Import motion capture (wombat_gui.import_mocap): a scene made from a mocap file with its reading
options, a project over it, opened; the dialog's fields; errors shown, cancel leaves nothing."""

from __future__ import annotations

import json

import pytest

from wombat_gui.import_mocap import ImportMocapDialog, check_import, default_project, import_from_window


def _answer(values):
    """An ``ask`` that answers ``values`` (``None``: cancelled) and records the folder it was offered."""
    offered = []

    def ask(parent, folder):
        offered.append(folder)
        return values

    ask.offered = offered
    return ask


def _values(file, scene, **changes):
    values = {
        "file": str(file),
        "unit": None,
        "asf": None,
        "amc_fps": None,
        "scene": str(scene),
        "project": None,
        "start": 0,
        "frames": 2,
        "fps": 30.0,
        "voxel": 0.05,
    }
    values.update(changes)
    return values


def test_import_a_bvh_in_its_unit(window, mocap, tmp_path):
    bvh = mocap / "cmu_bvh_131" / "131_01.bvh"
    scene = tmp_path / "walk-scene"
    ask = _answer(_values(bvh, scene, unit=str(0.0254 / 0.45), start=3))
    project = import_from_window(window, ask)
    assert project == default_project(scene) == tmp_path / "walk-scene.wombat.json"
    assert ask.offered == [""]
    assert window.doc.path == project and window.doc.n_frames == 2 and window.doc.truth is not None
    source = json.loads((scene / "scene.json").read_text())["source"]
    assert source["unit_from"] == "given" and source["metres_per_unit"] == pytest.approx(0.0254 / 0.45)
    assert source["start"] == 3
    assert "Imported 131_01.bvh" in window.statusBar().currentMessage()
    assert window.dialogs.errors == []


def test_import_an_amc_with_its_skeleton_and_rate(window, mocap, tmp_path):
    amc = mocap / "cmu_asfamc" / "charleston1.amc"
    asf = mocap / "cmu_asfamc" / "charleston.asf"
    scene = tmp_path / "dance"
    project = import_from_window(window, _answer(_values(amc, scene, asf=str(asf), amc_fps=60.0)))
    assert project is not None and window.doc.n_frames == 2
    source = json.loads((scene / "scene.json").read_text())["source"]
    assert source["asf"] == str(asf.resolve()) and source["amc_fps"] == 60.0


def test_problems_are_shown_and_nothing_is_made(window, mocap, tmp_path):
    bvh = mocap / "cmu_bvh_131" / "131_01.bvh"
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x.txt").write_text("x")
    assert import_from_window(window, _answer(None)) is None
    assert import_from_window(window, _answer(_values(bvh, tmp_path / "full"))) is None
    assert import_from_window(window, _answer(_values(bvh, tmp_path / "s", asf="a.asf"))) is None
    assert import_from_window(window, _answer(_values(bvh, tmp_path / "s", unit="parsec"))) is None
    assert import_from_window(window, _answer(_values(bvh, tmp_path / "s", start=10**6))) is None
    errors = window.dialogs.errors
    assert len(errors) == 4
    assert "Scene folder:" in errors[0] and "is not empty" in errors[0]
    assert "ASF skeleton: a.asf is not a file." in errors[1] and "only for an AMC file" in errors[1]
    assert "Unit: unit must be m, cm, mm, in" in errors[2]
    assert errors[3].startswith("Cannot import ") and "start frame 1000000 is outside" in errors[3]
    assert not (tmp_path / "s").exists() and not (tmp_path / "s.wombat.json").exists()


def test_cancel_leaves_no_scene_and_no_project(window, mocap, tmp_path):
    bvh = mocap / "cmu_bvh_131" / "131_01.bvh"
    scene = tmp_path / "long"

    def cancel_at_first_frame(builder):
        builder.progress.connect(lambda done, total: builder.cancel())

    values = _values(bvh, scene, frames=None, fps=120.0, voxel=0.1)
    assert import_from_window(window, _answer(values), started=cancel_at_first_frame) is None
    assert "Import cancelled" in window.statusBar().currentMessage()
    assert not scene.exists() and not default_project(scene).exists()
    assert window.dialogs.errors == []


def test_the_dialog_fields(qtbot, tmp_path):
    dlg = ImportMocapDialog(None, folder=str(tmp_path))
    qtbot.addWidget(dlg)
    assert not dlg.unit.isEnabled() and not dlg.asf.isEnabled()
    dlg.file.setText(str(tmp_path / "walk.bvh"))
    assert dlg.unit.isEnabled() and not dlg.asf.isEnabled() and not dlg.amc_fps.isEnabled()
    assert not dlg.asf_row.isEnabled()  # its Browse… too
    assert dlg.scene.text() == str(tmp_path / "walk-scene")  # a scene folder proposed beside the file
    assert dlg.values()["unit"] is None  # "guess"
    dlg.unit.setCurrentText("mm")
    dlg.frames.setValue(5)
    v = dlg.values()
    assert (v["unit"], v["asf"], v["amc_fps"], v["frames"], v["fps"]) == ("mm", None, None, 5, 30.0)
    dlg.file.setText(str(tmp_path / "dance.amc"))
    assert dlg.asf.isEnabled() and dlg.amc_fps.isEnabled() and not dlg.unit.isEnabled()
    dlg.asf.setText("/skeletons/dance.asf")
    dlg.amc_fps.setValue(60.0)
    v = dlg.values()
    assert (v["unit"], v["asf"], v["amc_fps"]) == (None, "/skeletons/dance.asf", 60.0)
    assert any("is not a file" in p for p in check_import(v))


def test_the_file_menus_import_opens_the_import(window, monkeypatch):
    """File > Import motion capture… hands the window to the import."""
    import wombat_gui.import_mocap as module

    seen = []
    monkeypatch.setattr(module, "import_from_window", lambda w: seen.append(w))
    file_menu = window.menuBar().actions()[0].menu()
    assert window.act_import_mocap in file_menu.actions()
    window.act_import_mocap.trigger()
    assert seen == [window]
