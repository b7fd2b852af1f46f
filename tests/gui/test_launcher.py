"""The `wombat` entry point: the window for no arguments and `gui`, core's command line otherwise."""

from wombat_gui import launcher


def test_screenshot_of_the_bundled_demo(tmp_path, monkeypatch):
    monkeypatch.setenv("WOMBAT_SETTINGS", str(tmp_path / "settings.ini"))
    out = tmp_path / "demo.png"
    assert launcher.main(["gui", str(launcher.DEMO_PROJECT), "--frame", "12", "--screenshot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_other_commands_go_to_core(capsys):
    from core.model.default import DEFAULT_MODEL_PATH

    assert launcher.main(["model", "check", str(DEFAULT_MODEL_PATH)]) == 0
    assert "39 DOFs" in capsys.readouterr().out


def test_no_display_falls_back_to_the_demo(monkeypatch, capsys):
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr("core.cli._cmd_demo", lambda args: 0)
    assert launcher.main([]) == 0
    assert "no display" in capsys.readouterr().err


def test_the_launcher_runs_every_command_core_declares_for_the_window():
    from core import cli

    assert tuple(launcher.FRONT_END) == cli.FRONT_END_COMMANDS


def test_bench_help_names_the_gui_bench_s_sections(capsys):
    import pytest

    from wombat_gui.bench import SECTIONS

    with pytest.raises(SystemExit):
        launcher.main(["bench", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert f"from {', '.join(SECTIONS)} (default: all)" in help_text


def test_without_the_gui_extra_the_window_s_commands_say_so_in_one_line(monkeypatch, capsys):
    monkeypatch.setattr(launcher, "missing_gui_packages", lambda: ["vtk"])
    for argv in ([], ["gui"], ["model-editor"], ["bench", "--gui"]):
        assert launcher.main(argv) == 1
        out, err = capsys.readouterr()
        assert out == "" and len(err.splitlines()) == 1
        assert "(vtk missing)" in err and "pip install 'wombat[gui]'" in err


def test_the_gui_packages_are_found_here():
    assert launcher.missing_gui_packages() == []


def test_gui_settings_file_gives_the_last_project(tmp_path, monkeypatch):
    """`--settings FILE.ini` (as `python -m wombat_gui.app` had it): the window keeps its settings there, and
    without a project it reopens that file's last project."""
    from PySide6.QtCore import QSettings

    opened = []
    monkeypatch.setattr(
        "wombat_gui.app.run_gui",
        lambda project=None, settings=None, **kw: opened.append((project, settings.fileName())) or 0,
    )
    last = tmp_path / "last.wombat.json"
    last.write_text("{}")
    ini = tmp_path / "s.ini"
    s = QSettings(str(ini), QSettings.Format.IniFormat)
    s.setValue("last_project", str(last))
    s.sync()
    assert launcher.main(["gui", "--settings", str(ini), "--screenshot", str(tmp_path / "x.png")]) == 0
    assert opened == [(str(last), str(ini))]
