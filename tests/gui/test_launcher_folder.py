"""`wombat gui FOLDER`: a folder holding one project file opens it; otherwise a one-line error."""

import shutil

from wombat_gui import app, launcher


def test_a_folder_with_one_project_opens_it(tmp_path, monkeypatch):
    opened = []
    monkeypatch.setattr("wombat_gui.app.run_gui", lambda project=None, **kw: opened.append(project) or 0)
    monkeypatch.setattr(launcher, "_window_possible", lambda screenshot: True)
    demo = launcher.DEMO_PROJECT.parent
    assert launcher.main(["gui", str(demo)]) == 0
    assert opened == [str(launcher.DEMO_PROJECT)]


def test_a_folder_without_or_with_several_projects_is_an_error(tmp_path, capsys):
    for argv in (["gui", str(tmp_path)], [str(tmp_path)]):
        main = launcher.main if argv[0] == "gui" else app.main
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert str(tmp_path) in err and "without a project file" in err and "Traceback" not in err
    shutil.copy(launcher.DEMO_PROJECT, tmp_path / "a.wombat.json")
    shutil.copy(launcher.DEMO_PROJECT, tmp_path / "b.wombat.json")
    assert launcher.main(["gui", str(tmp_path)]) == 1
    assert "2 project files (a.wombat.json, b.wombat.json)" in capsys.readouterr().err
