"""The ``wombat`` command's entry point: core's command line, with the workbench's commands.

:func:`main` is :func:`core.cli.main` given :data:`FRONT_END`, the functions that carry out
the three commands core's parser declares for the workbench: ``wombat gui [PROJECT]
[--frame K] [--screenshot FILE.png] [--size WxH] [--settings FILE.ini]`` (also ``wombat`` alone) opens
the workbench window (the bundled demo project when none is named and none was open
before; PROJECT may be a folder holding one ``*.wombat.json``); ``wombat model-editor
[FILE] [--screenshot FILE.png]`` opens the body model editor; ``wombat bench --gui`` times
the window (:mod:`wombat_gui.bench`). The command line is parsed once, by core's parser,
and ``wombat --help`` lists them all.

The entry point lives here, not in ``core``, because ``core`` never imports the GUI. This
module imports nothing of Qt, pyqtgraph or VTK itself, and the three commands import them
only once they run: an install without the ``gui`` extra (``pip install wombat``) runs
every other command, and these say in one line that the extra is missing and how to add it.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

DEMO_PROJECT = Path(__file__).resolve().parents[1] / "projects" / "demo" / "demo.wombat.json"

#: the packages of the ``gui`` extra (pyproject.toml) that the window needs, as they are imported
GUI_PACKAGES = ("PySide6", "pyqtgraph", "vtk")
#: how to add the ``gui`` extra to an install without it
GUI_INSTALL = "pip install 'wombat[gui]'"


def has_display() -> bool:
    """Whether Qt can show a window here (an X or Wayland display, or a headless Qt platform)."""
    return bool(
        os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
        or os.environ.get("QT_QPA_PLATFORM") in ("offscreen", "minimal", "vnc")
    )


def missing_gui_packages() -> list[str]:
    """The packages of :data:`GUI_PACKAGES` that cannot be imported here (looked up, not imported)."""
    missing = []
    for name in GUI_PACKAGES:
        if name in sys.modules:
            found = sys.modules[name] is not None
        else:
            try:
                found = importlib.util.find_spec(name) is not None
            except (ImportError, ValueError):
                found = False
        if not found:
            missing.append(name)
    return missing


def _gui_missing(command: str) -> bool:
    """Whether the GUI extra is missing; if it is, say so in one line on stderr."""
    missing = missing_gui_packages()
    if missing:
        print(
            f"wombat {command}: the GUI is not installed ({', '.join(missing)} missing); install the gui extra "
            f"with {GUI_INSTALL} (`wombat --help` lists the commands that run without it)",
            file=sys.stderr,
        )
    return bool(missing)


def _window_possible(screenshot) -> bool:
    """Whether a window can be shown: a display, or a ``screenshot`` to render offscreen (then Qt and
    VTK are switched to offscreen rendering through OSMesa). False: no display and nothing to render."""
    if os.environ.get("QT_QPA_PLATFORM") == "offscreen":  # VTK must render offscreen too (OSMesa)
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
    if has_display():
        return True
    if screenshot is None:
        return False
    os.environ["QT_QPA_PLATFORM"] = "offscreen"
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
    return True


def gui(args) -> int:
    """``wombat gui [PROJECT] [--frame K] [--screenshot FILE.png] [--settings FILE.ini]``, parsed.

    A project that cannot be found raises :class:`core.errors.WombatError` (one line, status 1,
    from :func:`core.cli.main`). Without a display and a screenshot it runs the headless demo.
    """
    from core import cli

    if _gui_missing("gui"):
        return 1
    project = args.project
    if project is not None:
        from core.project.file import find_project_file

        project = str(find_project_file(project))
    if not _window_possible(args.screenshot):
        print(
            "wombat: no display (DISPLAY is not set). Run it under a display, or `xvfb-run -a scripts/run`, "
            "or write a picture with `scripts/run gui --screenshot out.png`. Running the headless demo "
            "instead.",
            file=sys.stderr,
        )
        return cli.main(["demo"])
    from wombat_gui.app import make_settings, run_gui

    settings = make_settings(args.settings) if args.settings else None
    if project is None:  # the last project if it is still there, else the bundled demo
        last = (settings if settings is not None else make_settings()).value("last_project")
        project = str(last) if last and Path(str(last)).is_file() else str(DEMO_PROJECT)
    return int(
        run_gui(project=project, frame=args.frame, screenshot=args.screenshot, settings=settings, size=args.size) or 0
    )


def model_editor(args) -> int:
    """``wombat model-editor [FILE] [--screenshot FILE.png]``, parsed."""
    if _gui_missing("model-editor"):
        return 1
    if not _window_possible(args.screenshot):
        print(
            "wombat model-editor: no display (DISPLAY is not set). Run it under a display, or "
            "`xvfb-run -a scripts/run model-editor`, or write a picture with --screenshot out.png.",
            file=sys.stderr,
        )
        return 2
    from wombat_gui.model_editor import run_model_editor

    return int(run_model_editor(path=args.model, screenshot=args.screenshot) or 0)


def bench_gui(args) -> int:
    """``wombat bench --gui [--json] [--sections frame,playback,pose,run,editor] [--project FILE]``, parsed."""
    if _gui_missing("bench --gui"):
        return 1
    from wombat_gui.bench import SECTIONS, format_result, run_gui_bench

    spec = args.sections if args.sections is not None else ",".join(SECTIONS)
    sections = tuple(s.strip() for s in spec.split(",") if s.strip())
    try:
        result = run_gui_bench(sections, project=args.project)
    except (ValueError, RuntimeError) as exc:
        print(f"wombat bench --gui: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(result, indent=2) if args.json else format_result(result))
    return 0


#: what :func:`main` hands core's command line: the workbench's commands, by their names in
#: :data:`core.cli.FRONT_END_COMMANDS`
FRONT_END = {"gui": gui, "model-editor": model_editor, "bench --gui": bench_gui}


def main(argv=None) -> int:
    """The ``wombat`` console script: :func:`core.cli.main` with the workbench's commands."""
    from core import cli

    return cli.main(argv, front_end=FRONT_END)


if __name__ == "__main__":
    sys.exit(main())
