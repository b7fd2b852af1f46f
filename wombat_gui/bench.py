"""``wombat bench --gui``: how long the workbench's interactive steps take, on the bundled demo.

The test suite checks what the window does; how fast it does it depends on the
machine, its load and the renderer (OSMesa, in software, when there is no
display), so those figures are measured here and written down in
docs/performance.md, never asserted. Sections:

``frame``   changing frame: the document and the 3-D scene taking in the frame's
            voxels and pose, then the render; and a frame whose pose is not
            cached yet (warm-started inverse kinematics of the truth).
            ``frame_change_ms``: the whole change (set_frame and the render) with
            the truth's poses not solved yet (each solved on demand, no
            background IK) and solved (the background IK done), and where the
            time goes: the volume read, the IK, the weight, the scene's update
            per layer, the render.
``playback``  *Play* in the timeline for a few seconds: frames shown per second of
            wall time (``playback_fps``), frames skipped to keep time, the fps.
``pose``    a Pose-tab slider step: the state, the weight and the widgets, then
            the render.
``run``     a filter run from the Filter tab (frames 1-4, 40 particles x 6
            layers), with *Follow* on and off: the longest gap of the event loop
            (a 10 ms timer), the longest step of taking in a finished frame, the
            slowest 3-D render.
``editor``  the model editor's preview of the default model: a test-pose slider
            step with the redraw, a shape field edit with the redraw, and a slider
            step with the rasterised voxels at 2 cm shown.

The demo project is copied to a temporary folder first (the run section stores
its runs there; ``--project FILE`` times another project in place); the
settings go to an ini file in that folder, never to the user's.
Without a display Qt draws offscreen and VTK through OSMesa, as in the tests.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

SECTIONS = ("frame", "playback", "pose", "run", "editor")

#: the filter run the ``run`` section times: frames that take about as long as the window's redraw
#: of one (software rendering), not a run faster than any display
RUN_ANNEALING = {"particles": 40, "layers": 6, "elites": 2}


def _headless_defaults() -> None:
    """Without a display, draw offscreen (Qt) and through OSMesa (VTK), as the tests do."""
    from wombat_gui.launcher import has_display

    if not has_display():
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    if os.environ.get("QT_QPA_PLATFORM") == "offscreen":
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")


def _quiet_offscreen_warnings():
    """Drop the offscreen platform's "This plugin does not support ..." notes, pass on the rest;
    returns the handler it replaced (to put back)."""
    from PySide6.QtCore import qInstallMessageHandler

    def handler(_mode, _context, message: str) -> None:
        if not message.startswith("This plugin does not support"):
            print(message, file=sys.stderr)

    return qInstallMessageHandler(handler)


def _stats(ms: list[float]) -> dict:
    return {"median_ms": round(statistics.median(ms), 1), "max_ms": round(max(ms), 1), "n": len(ms)}


def _wait_until(app, condition, timeout_s: float) -> bool:
    from PySide6.QtTest import QTest

    end = time.perf_counter() + timeout_s
    while not condition():
        if time.perf_counter() > end:
            return False
        QTest.qWait(10)
    return True


def _spin(seconds: float, until=None) -> None:
    """Run the event loop for ``seconds`` (or until ``until()`` is true, checked every 20 ms), as the
    window's own loop runs: ``QEventLoop.exec`` lets other threads have the GIL while it waits, which
    ``QTest.qWait`` does not (a background thread would crawl)."""
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    end = time.perf_counter() + seconds

    def check():
        if time.perf_counter() >= end or (until is not None and until()):
            loop.quit()

    poll = QTimer()
    poll.setInterval(20)
    poll.timeout.connect(check)
    poll.start()
    loop.exec()
    poll.stop()


def _show(widget, size) -> None:
    from PySide6.QtTest import QTest

    widget.resize(*size)
    widget.show()
    QTest.qWaitForWindowExposed(widget)
    QTest.qWait(200)  # the first drawing is done


def bench_frame(window, passes: int = 1) -> dict:
    """Frame changes on the open project: ``set_frame`` (document + scene) and the render, per frame."""
    doc, view = window.doc, window.view
    counts = []
    for k in range(doc.n_frames):  # first visits solve IK and warm up the pipelines
        doc.set_frame(k)
        counts.append(int(doc.grid.count))
    doc.set_frame(0)
    view.render_window.Render()
    take, render, total = [], [], []
    for _ in range(passes):
        for k in range(1, doc.n_frames):
            t0 = time.perf_counter()
            doc.set_frame(k)  # the view takes in the frame (its redraw is deferred)
            t1 = time.perf_counter()
            view.render_window.Render()
            t2 = time.perf_counter()
            take.append((t1 - t0) * 1000)
            render.append((t2 - t1) * 1000)
            total.append((t2 - t0) * 1000)
        doc.set_frame(0)
    uncached = []
    _on_demand_ik(doc)
    for k in range(1, doc.n_frames):  # pose not cached: warm-started IK each step
        t0 = time.perf_counter()
        doc.set_frame(k)
        uncached.append((time.perf_counter() - t0) * 1000)
    return {
        "frames": doc.n_frames,
        "voxels_mean": round(statistics.fmean(counts)),
        "voxel_size_m": float(doc.grid.voxel_size),
        "view_px": list(view.render_window.GetSize()),
        "frame_change": _stats(total),
        "take_in": _stats(take),
        "render": _stats(render),
        "uncached_pose": _stats(uncached),
        "frame_change_ms": {
            "ik_not_cached": _frame_changes(window, cached=False),
            "ik_cached": _cached_changes(window),
        },
        "background_ik": bench_background_ik(window),
    }


#: the steps of a frame change timed apart: (label, object path, method)
_STEPS = (
    ("volume_read", "volumes", "frame"),
    ("ik", "doc", "_ik"),
    ("weight", "doc", "_weigh"),
    ("scene_voxels", "scene", "_update_voxels"),
    ("scene_pose", "scene", "update_pose"),  # the parts' matrices and colours, the evaluation points
    ("scene_spheres", "scene", "_set_points"),  # evaluation points (within scene_pose) and truth joints
)


class EventLoopGaps:
    """The gaps between the ticks of a 10 ms timer, from now until :meth:`stop`: how long the event
    loop was kept from serving input (the longest is the window's longest stall)."""

    def __init__(self):
        from PySide6.QtCore import QTimer

        self.gaps: list[tuple[float, float]] = []
        self._last = time.perf_counter()
        self._timer = QTimer()
        self._timer.setInterval(10)
        self._timer.timeout.connect(self._tick)
        self._timer.start()

    def _tick(self) -> None:
        now = time.perf_counter()
        self.gaps.append((self._last, now))
        self._last = now

    def stop(self) -> None:
        self._timer.stop()

    def figures(self) -> dict:
        """``ticks`` and ``longest_stall_ms``."""
        return {"ticks": len(self.gaps), "longest_stall_ms": _longest(self.gaps)}


def _on_demand_ik(doc) -> None:
    """Forget the truth's poses and solve them on demand only (no background worker)."""
    from core.app.document.ik import TruthPoses, replace

    replace(doc._ik_cache)
    if doc.truth is not None:
        doc._ik_cache = TruthPoses(doc.body, doc.truth.positions, start=False, owner=doc)


def _cached_changes(window) -> dict:
    """The truth's poses solved in the background first, then the frame changes timed."""
    from core.app.document.ik import TruthPoses

    doc = window.doc
    if doc.truth is not None:
        poses = TruthPoses(doc.body, doc.truth.positions, focus=doc.frame, owner=doc)
        doc._ik_cache = poses
        poses.wait(300)
    return _frame_changes(window, cached=True)


def _frame_changes(window, cached: bool) -> dict:
    """Frame changes 1..n-1 (set_frame, then the render the view asked for), with where the time goes."""
    doc, view = window.doc, window.view
    scene = view.scene
    owners = {"doc": doc, "scene": scene, "volumes": doc.volumes}
    if not cached:
        _on_demand_ik(doc)
    spans: dict[str, list] = {label: [] for label, _, _ in _STEPS}
    for label, owner, name in _STEPS:
        _timed(owners[owner], name, spans[label])
    total, steps, render = [], {label: [] for label in spans}, []
    doc.set_frame(0)
    view.render_now()
    try:
        for k in range(1, doc.n_frames):
            marks = {label: len(v) for label, v in spans.items()}
            t0 = time.perf_counter()
            doc.set_frame(k)
            t1 = time.perf_counter()
            view.render_now()  # the redraw the frame change asked for
            t2 = time.perf_counter()
            total.append((t2 - t0) * 1000)
            render.append((t2 - t1) * 1000)
            for label, v in spans.items():
                steps[label].append(sum(b - a for a, b in v[marks[label] :]) * 1000)
    finally:
        for _label, owner, name in _STEPS:
            delattr(owners[owner], name)
    out = {"total": _stats(total), "render": _stats(render)}
    for label, ms in steps.items():
        out[label] = {"median_ms": round(statistics.median(ms), 1), "max_ms": round(max(ms), 1), "n": len(ms)}
    out["ik_solved_before"] = cached
    return out


def bench_background_ik(window) -> dict:
    """The truth's poses solved anew in the background while the event loop idles: how long all frames
    take, and the event loop's longest gap (a 10 ms timer) meanwhile."""

    from core.app.document.ik import TruthPoses

    doc = window.doc
    if doc.truth is None:
        return {}
    _spin(0.3)  # the redraws asked for before are done
    gaps = EventLoopGaps()
    t0 = time.perf_counter()
    poses = TruthPoses(doc.body, doc.truth.positions, focus=doc.frame, owner=doc)
    doc._ik_cache = poses
    _spin(600, until=lambda: not poses.running)
    wall = time.perf_counter() - t0
    gaps.stop()
    return {"frames": len(poses), "seconds": round(wall, 2), **gaps.figures()}


def bench_playback(app, window, seconds: float = 3.0) -> dict:
    """*Play* in the timeline for ``seconds`` (the truth's poses solved first): frames shown per second of
    wall time, frames skipped to keep time."""
    from PySide6.QtTest import QTest

    doc, timeline = window.doc, window.timeline
    poses = doc._ik_cache
    if hasattr(poses, "wait"):
        poses.wait(300)
    doc.set_frame(0)
    QTest.qWait(200)
    renders = []
    _timed(window.view, "render_now", renders)
    try:
        timeline.toggle_play()
        t0 = time.perf_counter()
        _spin(seconds)
        wall = time.perf_counter() - t0
        shown, skipped, rate_text = timeline.shown, timeline.skipped, timeline.rate_label.text()
        timeline.toggle_play()
    finally:
        delattr(window.view, "render_now")
    return {
        "seconds": round(wall, 2),
        "fps": doc.fps,
        "frames_shown": shown,
        "frames_skipped": skipped,
        "playback_fps": round(shown / wall, 1),
        "renders": len(renders),
        "label": rate_text,
    }


def bench_pose(window, moves: int = 30) -> dict:
    """Pose-tab slider steps of ``knee_r.rx``: the document's part (state, weight, widgets) and the render."""
    panel, view = window.pose_panel, window.view
    i = panel.dof_index("knee_r.rx")
    panel.sliders[i].setValue(-100)
    view.render_now()
    doc_part, render, total = [], [], []
    for k in range(moves):
        t0 = time.perf_counter()
        panel.sliders[i].setValue(-200 - 20 * (k % 30))  # set_state -> weight -> widgets
        t1 = time.perf_counter()
        view.render_now()  # the deferred redraw
        t2 = time.perf_counter()
        doc_part.append((t1 - t0) * 1000)
        render.append((t2 - t1) * 1000)
        total.append((t2 - t0) * 1000)
    return {"slider_step": _stats(total), "document": _stats(doc_part), "render": _stats(render)}


def _timed(obj, name, into) -> None:
    """Replace the method ``obj.name`` by one that records its (start, end) in ``into``."""
    method = getattr(obj, name)

    def timed(*args, **kwargs):
        t = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            into.append((t, time.perf_counter()))

    setattr(obj, name, timed)


def _longest(intervals) -> float:
    return round(max((b - a for a, b in intervals), default=0.0) * 1000, 1)


def _timed_run(app, window, first: int, last: int, follow: bool) -> dict:
    """Run frames ``first..last`` from the Filter tab, recording the event loop's gaps (a 10 ms timer),
    the 3-D renders and the steps that take in a frame."""
    from PySide6.QtTest import QTest

    panel, view, doc, plots = window.filter_panel, window.view, window.doc, window.run_plots
    panel.follow_check.setChecked(follow)
    renders, steps = [], []
    patched = [(view, "render_now", renders)] + [
        (obj, name, steps)
        for obj, name in ((doc, "follow_run"), (doc, "finish_run"), (plots, "refresh"), (plots, "refresh_frame"))
    ]
    for obj, name, into in patched:
        _timed(obj, name, into)

    panel.set_range(first, last)
    QTest.qWait(300)  # the project's drawing is done: measure the run alone
    gaps = EventLoopGaps()
    t0 = time.perf_counter()
    try:
        if not window.start_run():
            raise RuntimeError("the filter run did not start")
        if not _wait_until(app, lambda: not panel.running, 600):
            raise RuntimeError("the filter run did not finish in 10 minutes")
        wall = time.perf_counter() - t0
    finally:
        gaps.stop()
        for obj, name, _ in patched:
            delattr(obj, name)
    plots.flush()
    n = last - first + 1
    out = {"frames": n, "seconds": round(wall, 2), **gaps.figures()}
    if follow:
        out |= {"longest_take_in_ms": _longest(steps), "slowest_render_ms": _longest(renders), "renders": len(renders)}
    return out


def bench_run(app, window, first: int = 1, last: int = 4, adapt: bool | None = None) -> dict:
    """A filter run from the Filter tab, followed in the 3-D view and not followed (``adapt``: the
    panel's *Adapt model*; None leaves it as the panel sets it, on when the project has truth)."""
    from core.tracking.params import FilterParams

    params = FilterParams().with_annealing(**RUN_ANNEALING)
    window.doc.set_parameters(params)
    if adapt is not None:
        window.filter_panel.adapt_check.setChecked(adapt)
    followed = _timed_run(app, window, first, last, follow=True)
    window.doc.set_frame(0)
    not_followed = _timed_run(app, window, first, last, follow=False)
    return {
        "particles": params.annealing.particles,
        "layers": params.annealing.layers,
        "scheme": params.partitioning.scheme,
        "adapt": window.filter_panel.adapt_check.isChecked(),
        "followed": followed,
        "not_followed": not_followed,
    }


def bench_editor(editor, moves: int = 20, edits: int = 10, voxel_moves: int = 5) -> dict:
    """The model editor's preview of the default model: slider steps, a shape field edit, voxels at 2 cm."""
    pv = editor.preview
    if not editor.new_from_default():
        raise RuntimeError("the model editor did not open the default model")
    editor.session.select("shank_r")
    pv.render_now()
    name = next(iter(pv.sliders))
    lo, hi = pv.sliders[name].minimum(), pv.sliders[name].maximum()

    def step(k: int) -> None:
        pv.sliders[name].setValue(lo + (hi - lo) * (k % 10 + 1) // 12)  # (rebuilt when the model changes)
        pv.render_now()

    def timed(fn, n: int) -> list[float]:
        times = []
        for k in range(n):
            t0 = time.perf_counter()
            fn(k)
            times.append((time.perf_counter() - t0) * 1000)
        return times

    slider_ms = timed(step, moves)
    dims = editor.shapes_panel.shape_rows[0][0]
    key = next(iter(dims))
    base = float(dims[key].value())

    def edit(k: int) -> None:
        editor.shapes_panel.shape_rows[0][0][key].enter(round(base * (1.02 if k % 2 == 0 else 1.0), 4))
        pv.render_now()

    edit_ms = timed(edit, edits)
    pv.voxel_size.setValue(0.02)
    pv.show_box.setCurrentText("model + voxels")
    pv.render_now()
    voxel_ms = timed(step, voxel_moves)
    voxels = int(pv.scene.n_voxels)
    pv.show_box.setCurrentText("model")
    editor.session.undo_stack.setClean()
    return {
        "dof": name,
        "slider_step": _stats(slider_ms),
        "field": f"shank_r shape 1 {key}",
        "field_edit": _stats(edit_ms),
        "voxels_at_2cm": voxels,
        "slider_step_with_voxels": _stats(voxel_ms),
    }


def run_gui_bench(
    sections=SECTIONS,
    project=None,
    frame_passes: int = 1,
    pose_moves: int = 30,
    playback_seconds: float = 3.0,
    run_frames=(1, 4),
    run_adapt: bool | None = None,
    editor_moves: int = 20,
    editor_edits: int = 10,
    editor_voxel_moves: int = 5,
) -> dict:
    """Open the workbench (and the model editor) and time ``sections``: on a copy of the bundled demo
    project, or on ``project`` itself (the ``run`` section stores its runs in it)."""
    unknown = set(sections) - set(SECTIONS)
    if unknown:
        raise ValueError(f"unknown section(s) {sorted(unknown)}; choose from {', '.join(SECTIONS)}")
    _headless_defaults()
    from PySide6.QtCore import qInstallMessageHandler
    from PySide6.QtGui import QGuiApplication

    from wombat_gui.app import _app

    app = _app()
    previous_handler = _quiet_offscreen_warnings()
    try:
        result, errors = _run_sections(
            app,
            sections,
            project,
            frame_passes,
            pose_moves,
            playback_seconds,
            run_frames,
            run_adapt,
            editor_moves,
            editor_edits,
            editor_voxel_moves,
        )
    finally:
        qInstallMessageHandler(previous_handler)
    from numba import get_num_threads

    result |= {
        "qt_platform": QGuiApplication.platformName(),
        "cpus": os.cpu_count(),
        "threads": get_num_threads(),
        "machine": platform.machine(),
        "python": platform.python_version(),
    }
    if errors:
        result["errors"] = errors
    return result


def _run_sections(
    app,
    sections,
    project,
    frame_passes,
    pose_moves,
    playback_seconds,
    run_frames,
    run_adapt,
    editor_moves,
    editor_edits,
    editor_voxel_moves,
) -> tuple[dict, list[str]]:
    from PySide6.QtCore import QSettings

    from wombat_gui.dialogs import Dialogs, quiet
    from wombat_gui.launcher import DEMO_PROJECT
    from wombat_gui.main_window import MainWindow

    errors: list[str] = []
    result: dict = {}
    with tempfile.TemporaryDirectory(prefix="wombat-bench-gui-") as tmp:
        copied = project is None
        if copied:
            shutil.copytree(DEMO_PROJECT.parent, Path(tmp) / "demo")
            project = Path(tmp) / "demo" / DEMO_PROJECT.name
        settings = QSettings(str(Path(tmp) / "settings.ini"), QSettings.Format.IniFormat)
        if {"frame", "playback", "pose", "run"} & set(sections):
            window = MainWindow(settings=settings, dialogs=quiet(Dialogs, errors))
            try:
                _show(window, (1000, 700))
                if not window.open_project(str(project)):
                    raise RuntimeError(f"cannot open the project {project}: {'; '.join(errors)}")
                result["project"] = "the bundled demo (a copy)" if copied else str(project)
                result["render_window"] = window.view.render_window.GetClassName()
                if "frame" in sections:
                    result["frame"] = bench_frame(window, frame_passes)
                if "playback" in sections:
                    result["playback"] = bench_playback(app, window, playback_seconds)
                if "pose" in sections:
                    window.doc.set_frame(0)
                    result["pose"] = bench_pose(window, pose_moves)
                if "run" in sections:
                    window.doc.set_frame(0)
                    result["run"] = bench_run(app, window, *run_frames, adapt=run_adapt)
            finally:
                window.filter_panel.shutdown()
                window.doc.discard_changes()
                window.close()
                window.deleteLater()
                app.processEvents()
        if "editor" in sections:
            from wombat_gui.model_editor import EditorDialogs, ModelEditorWindow

            editor = ModelEditorWindow(dialogs=quiet(EditorDialogs, errors))
            try:
                _show(editor, (1400, 900))
                result["editor"] = bench_editor(editor, editor_moves, editor_edits, editor_voxel_moves)
                result.setdefault("render_window", editor.preview.render_window.GetClassName())
            finally:
                editor.session.undo_stack.setClean()
                editor.close()
                editor.deleteLater()
                app.processEvents()
    return result, errors


def format_result(r: dict) -> str:
    """The figures as lines of text."""
    lines = [
        f"GUI responsiveness on {r.get('project', 'the model editor')} "
        f"({r['qt_platform']} Qt platform, {r.get('render_window', '?')}, "
        f"{r['cpus']} CPUs), medians over the steps (max):"
    ]

    def ms(s: dict) -> str:
        return f"{s['median_ms']:.1f} ms (max {s['max_ms']:.1f}, n={s['n']})"

    if "frame" in r:
        f = r["frame"]
        lines += [
            f"  frame change, set_frame + render ({f['frames']} frames, {f['voxels_mean']} voxels a frame at "
            f"{f['voxel_size_m'] * 100:g} cm, {f['view_px'][0]}x{f['view_px'][1]} px): {ms(f['frame_change'])}",
            f"    of it taking in the frame {ms(f['take_in'])}, the render {ms(f['render'])}",
            f"  frame change, pose not cached (warm-started IK, no render): {ms(f['uncached_pose'])}",
        ]
    if "frame" in r and "frame_change_ms" in r["frame"]:
        for key, what in (("ik_not_cached", "truth's IK not solved yet"), ("ik_cached", "truth's IK solved")):
            c = r["frame"]["frame_change_ms"][key]
            parts = ", ".join(
                f"{label} {c[label]['median_ms']:.1f}"
                for label in ("volume_read", "ik", "weight", "scene_voxels", "scene_pose", "scene_spheres", "render")
            )
            lines.append(f"  frame change with the render, {what}: {ms(c['total'])}; medians: {parts} ms")
    if "frame" in r and r["frame"].get("background_ik"):
        b = r["frame"]["background_ik"]
        lines.append(
            f"  the truth's IK of all {b['frames']} frames in the background: {b['seconds']:.1f} s, the event "
            f"loop's longest gap meanwhile {b['longest_stall_ms']:.0f} ms ({b['ticks']} ticks of a 10 ms timer)"
        )
    if "playback" in r:
        b = r["playback"]
        lines.append(
            f"  playback: {b['playback_fps']:.1f} frames shown a second of {b['fps']:g} fps over {b['seconds']:.1f} s "
            f"({b['frames_shown']} shown, {b['frames_skipped']} skipped, {b['renders']} renders; "
            f"the timeline said {b['label']!r})"
        )
    if "pose" in r:
        p = r["pose"]
        lines += [
            f"  pose slider step, set_state + weight + render: {ms(p['slider_step'])}",
            f"    of it the document and widgets {ms(p['document'])}, the render {ms(p['render'])}",
        ]
    if "run" in r:
        u = r["run"]
        fo, nf = u["followed"], u["not_followed"]
        lines += [
            f"  filter run from the panel, {fo['frames']} frames, {u['particles']} particles x "
            f"{u['layers']} layers ({u['scheme']}{', model adapted first' if u['adapt'] else ''}):",
            f"    followed: {fo['seconds']:.1f} s, {fo['ticks']} ticks of a 10 ms timer, longest stall "
            f"{fo['longest_stall_ms']:.0f} ms; longest step taking in a frame {fo['longest_take_in_ms']:.0f} ms; "
            f"slowest of {fo['renders']} renders {fo['slowest_render_ms']:.0f} ms",
            f"    not followed: {nf['seconds']:.1f} s, {nf['ticks']} ticks, longest stall "
            f"{nf['longest_stall_ms']:.0f} ms",
        ]
    if "editor" in r:
        e = r["editor"]
        lines += [
            f"  model editor preview (default model): test-pose slider ({e['dof']}) with the redraw "
            f"{ms(e['slider_step'])}",
            f"    field edit ({e['field']}) with the redraw {ms(e['field_edit'])}",
            f"    slider with the voxels at 2 cm shown ({e['voxels_at_2cm']} voxels) "
            f"{ms(e['slider_step_with_voxels'])}",
        ]
    for err in r.get("errors", []):
        lines.append(f"  error shown: {err}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """``wombat bench --gui [--json] [--sections frame,playback,pose,run,editor] [--project FILE]``."""
    parser = argparse.ArgumentParser(
        prog="wombat bench --gui", description="time the workbench's interactive steps on the bundled demo"
    )
    parser.add_argument("--json", action="store_true", help="print a JSON object")
    parser.add_argument(
        "--sections", default=",".join(SECTIONS), help=f"comma-separated, from {', '.join(SECTIONS)} (default: all)"
    )
    parser.add_argument(
        "--project",
        help="time this project instead of a copy of the bundled demo (the run section stores its runs in it)",
    )
    args = parser.parse_args(argv)
    sections = tuple(s.strip() for s in args.sections.split(",") if s.strip())
    try:
        result = run_gui_bench(sections, project=args.project)
    except (ValueError, RuntimeError) as exc:
        print(f"wombat bench --gui: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(result, indent=2) if args.json else format_result(result))
    return 0
