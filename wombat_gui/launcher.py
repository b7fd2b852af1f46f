"""The ``wombat`` command's entry point.

``wombat`` with no arguments, or ``wombat gui [PROJECT] [--frame K]
[--screenshot FILE.png]``, opens the workbench window (the bundled demo
project when none is named and none was open before; PROJECT may be a folder
holding one ``*.wombat.json``); ``wombat model-editor
[FILE] [--screenshot FILE.png]`` opens the body model editor; everything else is
the headless command line of :mod:`core.cli`. The entry point lives here,
not in ``core``, because ``core`` never imports the GUI; this module imports
Qt only when a window is wanted.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

DEMO_PROJECT = Path(__file__).resolve().parents[1] / "projects" / "demo" / "demo.wombat.json"


def has_display() -> bool:
    """Whether Qt can show a window here (an X or Wayland display, or a headless Qt platform)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
                or os.environ.get("QT_QPA_PLATFORM") in ("offscreen", "minimal", "vnc"))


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


def gui(argv) -> int:
    """``wombat gui [PROJECT] [--frame K] [--screenshot FILE.png]``."""
    from core import cli

    parser = argparse.ArgumentParser(prog="wombat gui", description="the workbench window")
    parser.add_argument("project", nargs="?", help="project file, or a folder holding one *.wombat.json "
                                                   "(default: the last one, else the demo)")
    parser.add_argument("--frame", type=int)
    parser.add_argument("--screenshot", help="render the window at --frame into this PNG and exit")
    args = parser.parse_args(argv)
    if args.project is not None:
        from core.errors import WombatError
        from core.project import find_project_file

        try:
            args.project = str(find_project_file(args.project))
        except WombatError as exc:
            print(f"wombat: {exc}", file=sys.stderr)
            return 1
    if not _window_possible(args.screenshot):
        print("wombat: no display (DISPLAY is not set). Run it under a display, or `xvfb-run -a scripts/run`, "
              "or write a picture with `scripts/run gui --screenshot out.png`. Running the headless demo "
              "instead.", file=sys.stderr)
        return cli.main(["demo"])
    from wombat_gui.app import make_settings, run_gui

    project = args.project
    if project is None:  # the last project if it is still there, else the bundled demo
        last = make_settings().value("last_project")
        project = str(last) if last and Path(str(last)).is_file() else str(DEMO_PROJECT)
    return int(run_gui(project=project, frame=args.frame, screenshot=args.screenshot) or 0)


def model_editor(argv) -> int:
    """``wombat model-editor [FILE] [--screenshot FILE.png]``."""
    parser = argparse.ArgumentParser(prog="wombat model-editor",
                                     description="the body model editor: build a model's scene graph, save it as XML")
    parser.add_argument("model", nargs="?", help="body model file (.xml) to open (default: a new, empty model)")
    parser.add_argument("--screenshot", help="draw the window into this PNG and exit")
    args = parser.parse_args(argv)
    if not _window_possible(args.screenshot):
        print("wombat model-editor: no display (DISPLAY is not set). Run it under a display, or "
              "`xvfb-run -a scripts/run model-editor`, or write a picture with --screenshot out.png.",
              file=sys.stderr)
        return 2
    from wombat_gui.model_editor import run_model_editor

    return int(run_model_editor(path=args.model, screenshot=args.screenshot) or 0)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] == "gui":
        return gui(argv[1:])
    if argv[0] == "model-editor":
        return model_editor(argv[1:])
    if argv[0] == "bench" and "--gui" in argv[1:]:     # the workbench's timings (wombat_gui.bench)
        from wombat_gui.bench import main as bench_gui

        return bench_gui([a for a in argv[1:] if a != "--gui"])
    from core import cli

    return cli.main(argv)


if __name__ == "__main__":
    sys.exit(main())
