"""An install without the ``gui`` extra: every command runs but the window's, which say in one line how to add it.

The commands run as the ``wombat`` console script does (``wombat_gui.launcher:main``), in a
subprocess of this venv where PySide6, pyqtgraph and VTK cannot be imported: a
``sitecustomize`` on ``PYTHONPATH`` puts None into ``sys.modules`` for them, so an import of
any of them (or of a submodule) fails as it would in ``pip install wombat``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what the gui extra brings, by import name (shiboken6 and vtkmodules come with PySide6 and vtk)
BLOCKED = ("PySide6", "shiboken6", "pyqtgraph", "vtk", "vtkmodules")
#: the ``wombat`` console script, as pyproject.toml declares it
WOMBAT = "from wombat_gui.launcher import main; raise SystemExit(main())"


@pytest.fixture(scope="module")
def headless_env(tmp_path_factory):
    site = tmp_path_factory.mktemp("headless")
    (site / "sitecustomize.py").write_text(f"import sys\nfor name in {BLOCKED!r}:\n    sys.modules[name] = None\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(site), str(ROOT), env.get("PYTHONPATH", "")) if p)
    env["QT_QPA_PLATFORM"] = "offscreen"  # a display would not help: the window is not installed
    env.pop("WOMBAT_SETTINGS", None)
    return env


def wombat(env, *args, timeout=300):
    return subprocess.run(
        [sys.executable, "-c", WOMBAT, *map(str, args)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_the_gui_packages_are_an_extra():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {"PySide6-Essentials", "pyqtgraph", "vtk"}
    assert not {d.split(">")[0].split("=")[0].strip() for d in project["dependencies"]} & names
    assert {d.split(">")[0].strip() for d in project["optional-dependencies"]["gui"]} == names
    assert project["scripts"]["wombat"] == "wombat_gui.launcher:main"
    assert 'WOMBAT_INSTALL_TARGET=".[gui,test]"' in (ROOT / "scripts" / "setup.sh").read_text()


def test_the_blocking_holds(headless_env):
    code = (
        "import importlib\n"
        f"for name in {BLOCKED!r} + ('PySide6.QtWidgets', 'vtkmodules.vtkRenderingCore'):\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except ImportError:\n"
        "        continue\n"
        "    raise SystemExit(name + ' was imported')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], env=headless_env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr


def test_help_version_and_model_check_run(headless_env):
    r = wombat(headless_env, "--help")
    assert r.returncode == 0, r.stderr
    assert "gui" in r.stdout and "model-editor" in r.stdout and "track" in r.stdout
    r = wombat(headless_env, "--version")
    assert r.returncode == 0 and r.stdout.splitlines()[0].startswith("wombat "), r.stdout + r.stderr
    r = wombat(headless_env, "model", "check", ROOT / "resources" / "models" / "human39.xml")
    assert r.returncode == 0, r.stderr
    assert "is valid" in r.stdout and "39 DOFs" in r.stdout


def test_track_runs(headless_env, tmp_path):
    out = tmp_path / "run.npz"
    r = wombat(
        headless_env,
        "track",
        "--volumes",
        ROOT / "projects" / "demo" / "scene",
        "--out",
        out,
        "--frames",
        "0:2",
        "--particles",
        "10",
        "--layers",
        "2",
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert out.is_file() and "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "argv",
    [["gui"], [], ["gui", "projects/demo", "--frame", "3"], ["model-editor"], ["bench", "--gui", "--sections", "pose"]],
    ids=["gui", "bare", "gui-project", "model-editor", "bench-gui"],
)
def test_the_window_says_the_extra_is_missing(headless_env, argv):
    r = wombat(headless_env, *argv, timeout=120)
    assert r.returncode == 1 and r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert "not installed" in lines[0] and "pip install 'wombat[gui]'" in lines[0]
    assert lines[0].startswith(
        "wombat " + (" ".join(argv[:2]) if argv[:1] == ["bench"] else argv[0] if argv else "gui")
    )
