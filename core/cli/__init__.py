"""The ``wombat`` command: one parser for every command, the window's included.

::

    wombat                         the workbench window (as ``wombat gui``; core alone: the demo)
    wombat --version               wombat's version, and Python's, numpy's and numba's
    wombat gui [PROJECT] [--frame K] [--screenshot FILE.png] [--size WxH] [--settings FILE.ini]   the workbench
    wombat model-editor [FILE] [--screenshot FILE.png]                              the body model editor
    wombat demo [--frames N]       headless demo of the body model
    wombat model check FILE [--json]
    wombat model default [--height M] [--out FILE]
    wombat model from-run RUN.npz [--out MODEL.xml]   the model a run tracked with (adapted to its subject)
    wombat scene from-mocap FILE --out DIR [--fps 30] [--start S] [--frames N] [--voxel 0.02] ...
    wombat scene from-video --rig RIG --camera DIR ... --bounds ... --out DIR
    wombat scene export-npz DIR OUT.npz | import-npz IN.npz [--truth T.npz] --out DIR | info DIR
    wombat track PROJECT [--frames a:b] [--particles N] [--layers M] [--survival A] [--seed S] ...
    wombat track --volumes V [--truth T] --init truth --adapt truth --out R
    wombat eval R [--truth T] [--json]
    wombat export R OUT [--format mat|csv|json|npz|c3d|trc|bvh]   (the format from OUT's suffix by default)
    wombat refine R [--out NEW] [--threshold C] [--max-span S]     (go back over a run's unsure frames)
    wombat project new FILE --volumes V [--model M] [--truth T]
    wombat benchmark accuracy MOCAPFILE --out DIR [--frames N] [filter options]
    wombat bench [--json] [--scene DIR]
    wombat bench --gui [--json] [--sections ...] [--project FILE]   the workbench's timings

:func:`build_parser` declares all of them, with their options, so that the command line is
parsed once and ``wombat --help`` lists every command. Three of them are the workbench's
(:data:`FRONT_END_COMMANDS`): core never imports the GUI, so :func:`main` hands them, parsed,
to the functions of the front end that started it. The ``wombat`` console script is
:func:`wombat_gui.launcher.main`, which passes its own; it imports Qt only when a window is
wanted, so an install without the GUI extra runs every other command, and these three say in
one line how to add it. Called without a front end (``python -m core.cli``), they say that
the ``wombat`` command runs them.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from core.errors import WombatError


#: the tree printed by ``model check`` indents this many levels at most; deeper segments show their depth
TREE_INDENT_LEVELS = 10


def _tree_lines(segments: list[dict]) -> list[str]:
    """The lines of ``model check``'s tree: one per segment (parents first), indented by depth.

    Indentation stops at :data:`TREE_INDENT_LEVELS` levels, so a chain thousands of segments deep prints
    lines of bounded width; a deeper segment's name is prefixed by its depth, e.g. ``[14] hand``.
    """
    depth: dict[str, int] = {}
    lines = []
    for seg in segments:
        d = 0 if seg["parent"] is None else depth[seg["parent"]] + 1
        depth[seg["name"]] = d
        indent = min(d, TREE_INDENT_LEVELS)
        name = seg["name"] if d <= TREE_INDENT_LEVELS else f"[{d}] {seg['name']}"
        dofs = ", ".join(x.split(".", 1)[1] for x in seg["dofs"]) or "-"
        shapes = ", ".join(seg["shapes"]) or "-"
        width = max(24 - 2 * indent, 0)
        lines.append(f"  {'  ' * indent}{name:<{width}} joint {seg['joint']:<14} dofs {dofs:<18} shapes {shapes}")
    return lines


def _cmd_model_check(args) -> int:
    from core.model.xml import load_body

    try:
        body = load_body(args.file)
    except WombatError as exc:
        if args.json:
            print(json.dumps({"valid": False, "file": str(args.file), "error": str(exc)}))
        else:
            print(f"invalid model: {exc}", file=sys.stderr)
        return 1
    summary = body.summary()
    if args.json:
        print(json.dumps({"valid": True, "file": str(args.file), **summary}, indent=2))
        return 0
    print(f"{args.file}: model {body.name!r} is valid")
    print(f"  {body.n_segments} segments, {body.n_dofs} DOFs, {body.n_points} evaluation points")
    for line in _tree_lines(summary["segments"]):
        print(line)
    print(f"  evaluation points: {', '.join(summary['eval_points']) or '-'}")
    return 0


def _cmd_model_default(args) -> int:
    from core.model.adapt import scale_to_height
    from core.model.default import build_default_body
    from core.model.xml import dumps_body, save_body

    body = build_default_body()
    if args.height is not None:
        body = scale_to_height(body, args.height)
    if args.out:
        save_body(body, args.out)
        print(f"wrote {args.out}: {body.n_segments} segments, {body.n_dofs} DOFs")
    else:
        sys.stdout.write(dumps_body(body).decode("utf-8"))
    return 0


def model_of_run(path):
    """The model a run (a result ``.npz``) tracked with, read from its ``meta["model_xml"]``: for a run
    that adapted the model, the adapted one. ``ModelFileError`` naming the file when it is no readable
    result or holds no model."""
    from core.errors import ModelFileError
    from core.model.xml import loads_body
    from core.tracking.result import TrackResult

    try:
        result = TrackResult.load(path)
    except WombatError as exc:
        raise ModelFileError(f"not a run with a model: {getattr(exc, 'reason', exc)}", str(path)) from None
    xml = result.meta.get("model_xml")
    if not isinstance(xml, str) or not xml.strip():
        raise ModelFileError("the run holds no model (its meta has no model_xml)", str(path))
    return loads_body(xml.encode("utf-8"), f"{path} (the run's model_xml)")


def _cmd_model_from_run(args) -> int:
    from core.model.xml import dumps_body, save_body

    body = model_of_run(args.run)
    if args.out:
        save_body(body, args.out)
        print(f"wrote {args.out}: model {body.name!r} of {args.run}, {body.n_segments} segments, {body.n_dofs} DOFs")
    else:
        sys.stdout.write(dumps_body(body).decode("utf-8"))
    return 0


def _cmd_bench(args) -> int:
    from core.cli.bench import run_bench

    if args.sections is not None or args.project is not None:
        print(
            "wombat bench: error: --sections and --project time the workbench window: they go with --gui",
            file=sys.stderr,
        )
        return 2
    result = run_bench(scene=args.scene)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        width = max(map(len, result))
        for k, v in result.items():
            print(f"{k:>{width}}: {v}")
    return 0


def _cmd_demo(args) -> int:
    """A headless tour of the body model on a walk the project makes itself."""
    from core.model.adapt import body_height, fit_to_joints, scale_to_height
    from core.model.default import DEFAULT_MODEL_PATH, default_body
    from core.model.ik import solve_ik
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.model.shapes import rasterise_body

    t0 = time.perf_counter()
    body = default_body()
    print(
        f"wombat demo — model {DEFAULT_MODEL_PATH.name}: {body.n_segments} segments, {body.n_dofs} DOFs, "
        f"{body.n_points} evaluation points, {body_height(body):.2f} m tall"
    )
    n = args.frames
    Q = synthetic_walk(body, n, fps=30.0)
    T, P = forward_kinematics_batch(body, Q)
    print(f"walk: {n} frames at 30 fps, pelvis moves {P[-1, 0, 1] - P[0, 0, 1]:.2f} m along +y")
    voxel = 0.02
    raster = rasterise_body(body, voxel)
    counts = []
    for k in range(n):
        world = raster.posed(T[k])
        counts.append(len(np.unique(np.floor(world / voxel).astype(np.int64), axis=0)))
    print(
        f"rasterised at {voxel * 100:.0f} cm: {len(raster.points)} model points, "
        f"{min(counts)}–{max(counts)} occupied voxels per frame"
    )
    errors = []
    t_ik = time.perf_counter()
    for k in range(0, n, max(1, n // 10)):
        r = solve_ik(body, P[k])
        errors.append(r.max_error)
    t_ik = (time.perf_counter() - t_ik) / len(errors)
    print(
        f"inverse kinematics on {len(errors)} frames: worst joint off by {max(errors) * 1000:.2f} mm "
        f"({t_ik * 1000:.0f} ms per frame)"
    )
    subject = scale_to_height(body, 1.62)
    _, Ps = forward_kinematics_batch(subject, synthetic_walk(subject, 1))
    fit = fit_to_joints(body, Ps[0], height=1.62)
    print(
        f"adaptation to a 1.62 m subject from its height and one frame of joints: "
        f"height {body_height(fit.body):.3f} m, "
        f"worst joint off by {np.nanmax(fit.errors) * 1000:.2f} mm"
    )
    print(f"done in {time.perf_counter() - t0:.1f} s. Next: `wombat model check {DEFAULT_MODEL_PATH}`, `wombat bench`.")
    return 0


def make_demo_project(folder, frames: int = 60) -> Path:
    """The bundled demo project: a scene carved from the project's own synthetic walk.

    ``projects/demo`` is made with ``wombat demo make-project projects/demo``:
    the default model walks (core.model.motion), its evaluation points drive
    the capsule body, 8 virtual cameras carve it at 2 cm, and a project file
    names the scene and its truth. Nothing from the shared mocap data goes in.
    """
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.project.file import new_project
    from core.volume.scene import scene_from_joints

    folder = Path(folder)
    body = default_body()
    _, joints = forward_kinematics_batch(body, synthetic_walk(body, frames, fps=30.0))
    scene_from_joints(
        joints,
        30.0,
        folder / "scene",
        description={"source": {"kind": "synthetic walk", "frames": frames, "made_by": "wombat demo make-project"}},
    )
    return new_project(folder / "demo.wombat.json", folder / "scene").path


def _cmd_make_demo(args) -> int:
    path = make_demo_project(args.folder, args.frames)
    print(f"wrote demo project {path}")
    return 0


#: The commands the workbench's front end carries out. :func:`build_parser` declares them and their
#: options like any other; :func:`main` calls the function its ``front_end`` maps the name to.
FRONT_END_COMMANDS = ("gui", "model-editor", "bench --gui")

#: What each front-end command does, for the line that says the ``wombat`` command runs it.
_FRONT_END_DOES = {
    "gui": "opens the workbench window",
    "model-editor": "opens the body model editor",
    "bench --gui": "times the workbench window",
}


def front_end_command(args: argparse.Namespace) -> str | None:
    """The :data:`FRONT_END_COMMANDS` entry the parsed ``args`` ask for, or None for a core command."""
    command = getattr(args, "command", None)
    if command in ("gui", "model-editor"):
        return command
    if command == "bench" and getattr(args, "gui", False):
        return "bench --gui"
    return None


def _version() -> str:
    """wombat's version: the installed distribution's, else the ``pyproject.toml`` of this checkout."""
    from importlib import metadata

    try:
        return metadata.version("wombat")
    except metadata.PackageNotFoundError:
        pass
    try:
        import tomllib

        with open(Path(__file__).resolve().parents[2] / "pyproject.toml", "rb") as f:
            return str(tomllib.load(f)["project"]["version"])
    except (OSError, KeyError, ValueError):
        return "unknown"


def version_text() -> str:
    """What ``wombat --version`` prints: ``wombat X.Y.Z``, then the Python, numpy and numba versions."""
    from importlib import metadata

    try:
        numba = metadata.version("numba")
    except metadata.PackageNotFoundError:
        numba = "not installed"
    return f"wombat {_version()}\nPython {platform.python_version()}, numpy {np.__version__}, numba {numba}"


def window_size(text: str) -> tuple[int, int]:
    """``"1366x768"`` as ``(1366, 768)``; argparse's error for anything else or a size out of 320..16384."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give the size as WIDTHxHEIGHT, e.g. 1366x768") from None
    if not (320 <= w <= 16384 and 240 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"{text!r}: width 320..16384 and height 240..16384 pixels")
    return w, h


class _VersionAction(argparse.Action):
    """``--version``: print :func:`version_text` and exit (the versions are looked up only then)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def _add_front_end_parsers(sub) -> None:
    """``gui`` and ``model-editor``: declared here, carried out by the front end (:func:`main`)."""
    gui = sub.add_parser(
        "gui",
        help="the workbench window (`wombat` alone opens it too)",
        description="the workbench window: a project's volumes, the model's pose, the filter and its runs",
    )
    gui.add_argument(
        "project",
        nargs="?",
        help="project file (.wombat.json), or a folder holding one (default: the last one, else the bundled demo)",
    )
    gui.add_argument("--frame", type=int, help="frame to show")
    gui.add_argument("--screenshot", metavar="FILE.png", help="render the window at --frame into this PNG and exit")
    gui.add_argument("--settings", metavar="FILE.ini", help="keep the window's settings in this file")
    gui.add_argument(
        "--size",
        type=window_size,
        metavar="WxH",
        help="lay the window out for a screen of this size, e.g. 1366x768 (default: the screen's)",
    )
    editor = sub.add_parser(
        "model-editor",
        help="the body model editor",
        description="the body model editor: build a model's scene graph, save it as XML",
    )
    editor.add_argument("model", nargs="?", help="body model file (.xml) to open (default: a new, empty model)")
    editor.add_argument("--screenshot", metavar="FILE.png", help="draw the window into this PNG and exit")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wombat",
        description="working environment for model-based tracking",
        epilog="`wombat` alone opens the workbench window (wombat gui); each command has its own --help.",
    )
    parser.add_argument(
        "--version", action=_VersionAction, help="print wombat's version (and Python's, numpy's, numba's) and exit"
    )
    sub = parser.add_subparsers(dest="command")
    _add_front_end_parsers(sub)

    demo = sub.add_parser("demo", help="headless demo of the body model")
    demo.add_argument("--frames", type=int, default=60, help="frames of the walk (default 60)")
    demo.set_defaults(func=_cmd_demo)
    dsub = demo.add_subparsers(dest="demo_command")
    mk = dsub.add_parser("make-project", help="build the bundled demo project (projects/demo)")
    mk.add_argument("folder")
    mk.add_argument("--frames", type=int, default=60)
    mk.set_defaults(func=_cmd_make_demo)

    model = sub.add_parser("model", help="body model files")
    msub = model.add_subparsers(dest="model_command", required=True)
    check = msub.add_parser("check", help="validate a model file and describe it")
    check.add_argument("file")
    check.add_argument("--json", action="store_true", help="print a JSON object")
    check.set_defaults(func=_cmd_model_check)
    default = msub.add_parser("default", help="write the default model (optionally scaled to a height)")
    default.add_argument("--height", type=float, help="standing height in metres")
    default.add_argument("--out", help="file to write (default: standard output)")
    default.set_defaults(func=_cmd_model_default)
    from_run = msub.add_parser(
        "from-run",
        help="write the model a run tracked with (its adapted model), to open in the model editor",
        description="write the model a run tracked with, as the run recorded it (meta model_xml): after an "
        "adaptation (--adapt truth, volume, ...) the subject's calibrated model",
    )
    from_run.add_argument("run", metavar="RUN.npz", help="a tracking result")
    from_run.add_argument("--out", metavar="MODEL.xml", help="file to write (default: standard output)")
    from_run.set_defaults(func=_cmd_model_from_run)

    from core.cli import (
        benchmark as cli_benchmark,
        refine as cli_refine,
        rig as cli_rig,
        scene as cli_scene,
        track as cli_track,
    )

    cli_scene.add_parser(sub)
    cli_rig.add_parser(sub)
    cli_track.add_parsers(sub)
    cli_refine.add_parser(sub)
    cli_benchmark.add_parser(sub)

    bench = sub.add_parser("bench", help="measure the core kernels (--gui: the workbench window)")
    bench.add_argument("--json", action="store_true", help="print a JSON object")
    which = bench.add_mutually_exclusive_group()
    which.add_argument("--scene", help="scene folder to time tracking on (default: the project's own walk)")
    which.add_argument(
        "--gui",
        action="store_true",
        help="time the workbench window instead (frame change, pose slider, a filter run, the "
        "model editor) on a copy of the bundled demo",
    )
    bench.add_argument(
        "--sections", help="with --gui: comma-separated, from frame, playback, pose, run, editor (default: all)"
    )
    bench.add_argument(
        "--project",
        help="with --gui: time this project instead of a copy of the bundled demo "
        "(the run section stores its runs in it)",
    )
    bench.set_defaults(func=_cmd_bench)
    return parser


FrontEnd = Mapping[str, Callable[[argparse.Namespace], int]]


def _no_front_end(name: str) -> Callable[[argparse.Namespace], int]:
    def refuse(args) -> int:
        print(
            f"wombat {name} {_FRONT_END_DOES[name]}: run it as the `wombat` command (scripts/run {name})",
            file=sys.stderr,
        )
        return 2

    return refuse


def main(argv=None, front_end: FrontEnd | None = None) -> int:
    """Parse ``argv`` (default: ``sys.argv[1:]``) once and run the command; returns the exit status.

    ``front_end`` maps the names of :data:`FRONT_END_COMMANDS` to the functions that carry them out
    (``wombat_gui.launcher`` passes its own); each gets the parsed arguments. Without one of them, that
    command says the ``wombat`` command runs it (status 2). No command: ``gui`` when the front end has
    it, else ``demo``. A typed error, a refused file or an interrupt is one line on stderr, status 1
    (130 for an interrupt), from the front end's commands as from core's.
    """
    front_end = front_end or {}
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["gui"] if "gui" in front_end else ["demo"])
    name = front_end_command(args)
    run = args.func if name is None else front_end.get(name) or _no_front_end(name)
    try:
        return int(run(args) or 0)
    except (WombatError, ValueError) as exc:  # our typed errors, and validation of parameters
        print(f"wombat: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a file the system refused (permissions, a full disk): the file and the reason
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"wombat: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("wombat: interrupted", file=sys.stderr)
        return 130
