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
