"""The Filter dock and the Run plots dock: parameters, parameter sets, runs in the background, plots, comparison."""

from __future__ import annotations

import threading

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import QTimer  # noqa: E402

from core.app.runs import COMPARISON_COLUMNS, run_body  # noqa: E402
from core.evaluate.joints import error_table  # noqa: E402
from core.evaluate.protocol import evaluate_run  # noqa: E402
from core.project.file import load_project  # noqa: E402
from core.tracking.params import FilterParams  # noqa: E402
from core.tracking.result import TrackResult  # noqa: E402
from wombat_gui.filter_panel import RunWorker  # noqa: E402

#: the window answers every unsaved-changes question with "discard" (see conftest.py)
QUIET_DIALOGS = True

#: a few seconds a run
SMALL = FilterParams().with_annealing(particles=16, layers=3, elites=2)
#: for watching the window during a run: frames that take about as long as the window's redraw of
#: one (software rendering), not the pile-up of a run faster than any display (the defaults,
#: 100 particles x 20 layers, take ~0.5 s a frame); how long the window stalls is measured by
#: `wombat bench --gui` (docs/performance.md), not asserted
TIMED = FilterParams().with_annealing(particles=40, layers=6, elites=2)


@pytest.fixture
def small_project(window, project_file):
    """The walk project open, with small filter parameters (saved)."""
    window.open_project(project_file)
    window.doc.set_parameters(SMALL)
    assert window.doc.save()
    return project_file


def run_and_wait(window, qtbot, first, last, timeout=120_000):
    panel = window.filter_panel
    panel.set_range(first, last)
    assert window.start_run()
    qtbot.waitUntil(lambda: not panel.running, timeout=timeout)
    window.run_plots.flush()
    return window.doc.runs[window.doc.run_name]


def test_the_tree_is_generated_from_the_parameters(window, small_project):
    panel, doc = window.filter_panel, window.doc
    groups = [c.name() for c in panel.params.children()]
    assert groups == ["rasterisation", "weighting", "partitioning", "annealing", "transition"]
    assert panel.parameter("rasterisation", "voxel_size").value() == "2 cm"
    p = doc.project.parameters
    for group in ("weighting", "partitioning", "annealing", "transition"):
        sub = getattr(p, group)
        for item in panel.params.child(group).children():
            value = getattr(sub, item.name())
            if isinstance(value, tuple) or value is None:
                continue
            assert item.value() == value, (group, item.name())
    assert panel.parameter("annealing", "diffusion").opts["limits"] == ["constant", "variance", "covariance"]
    from core.app.modes import by_priority
    from core.tracking.params import PARAMETERS

    survival = panel.parameter("annealing", "survival")  # titled and explained as declared
    assert survival.opts["title"] == "survival rate α"
    assert survival.opts["tip"] == PARAMETERS["annealing"]["survival"].help.replace("``", "")
    starts = [panel.init_combo.itemData(i) for i in range(panel.init_combo.count())]
    assert starts == ["default", *(m.name for m in by_priority())] == ["default", "gold", "truth", "rest", "auto"]
    labels = [panel.init_combo.itemText(i) for i in range(panel.init_combo.count())]
    assert labels[0] == "best available" and labels[-1] == "from the volume"
    assert panel.set_parameter("annealing", "layers", 4)  # a valid edit goes to the document
    assert doc.project.parameters.annealing.layers == 4 and doc.dirty
    assert panel.set_parameter("weighting", "overlap_detection", False)
    assert doc.project.parameters.weighting.overlap_detection is False


def test_an_invalid_value_is_refused_and_the_last_valid_kept(window, small_project, qtbot):
    panel, doc = window.filter_panel, window.doc
    before = doc.project.parameters
    assert not panel.set_parameter("annealing", "survival", 1.5)
    assert "survival rate alpha must be in (0, 1)" in panel.message.text()
    assert doc.project.parameters == before
    qtbot.waitUntil(lambda: panel.parameter("annealing", "survival").value() == before.annealing.survival)
    assert not panel.set_parameter("annealing", "particles", 1)
    assert "particles must be a whole number from 2" in panel.message.text()
    qtbot.waitUntil(lambda: panel.parameter("annealing", "particles").value() == before.annealing.particles)
    assert doc.project.parameters == before
    assert panel.set_parameter("annealing", "particles", 20)  # a valid one clears the message
    assert panel.message.text() == "" and doc.project.parameters.annealing.particles == 20


def test_a_parameter_set_is_saved_and_reloaded_with_the_project(window, small_project):
    panel, doc = window.filter_panel, window.doc
    panel.set_parameter("annealing", "layers", 2)
    panel.set_parameter("partitioning", "scheme", "thesis")
    panel.set_combo.setEditText("two layers, thesis")
    panel.save_set_button.click()
    assert not doc.dirty  # written at once
    assert "two layers, thesis" in load_project(small_project).parameter_sets
    panel.set_parameter("annealing", "layers", 7)
    assert window.open_project(small_project)  # reopen: the set is back
    assert [panel.set_combo.itemText(i) for i in range(panel.set_combo.count())] == [
        "two layers, thesis",
        "wombat (preset)",
        "thesis (preset)",
    ]  # the presets always offered
    panel.set_combo.setCurrentText("two layers, thesis")
    assert panel.load_set_button.isEnabled()
    panel.load_set_button.click()
    assert doc.project.parameters.annealing.layers == 2
    assert panel.parameter("annealing", "layers").value() == 2  # the tree follows the document
    assert panel.parameter("partitioning", "scheme").value() == "thesis"
    panel.set_combo.setCurrentText("wombat (preset)")
    assert panel.load_set_button.isEnabled() and not panel.delete_set_button.isEnabled()
    panel.load_set_button.click()
    assert panel.parameter("partitioning", "scheme").value() == "hierarchical"


def counted_run(window, qtbot, monkeypatch, first, last):
    """Run frames ``first..last`` from the panel, counting the turns of the event loop (ticks of a 10 ms
    QTimer) while the worker is inside the run: ``(ticks, frames done at each of them, the run's thread)``."""
    panel = window.filter_panel
    inside, seen, threads = [False], [], []
    run = RunWorker.run

    def counted(worker):
        threads.append(threading.get_ident())
        inside[0] = True
        try:
            run(worker)
        finally:
            inside[0] = False

    def tick():
        if inside[0] and panel.worker is not None:
            seen.append(panel.worker.job.done)

    timer = QTimer()
    timer.setInterval(10)
    timer.timeout.connect(tick)
    panel.set_range(first, last)
    qtbot.wait(300)  # the opened project's first drawing is done
    with monkeypatch.context() as patch:
        patch.setattr(RunWorker, "run", counted)
        timer.start()
        assert window.start_run()
        qtbot.waitUntil(lambda: not panel.running, timeout=120_000)
        timer.stop()
    window.run_plots.flush()
    return len(seen), seen, threads[0]


def test_a_run_from_the_panel_keeps_the_window_responsive(window, small_project, qtbot, monkeypatch):
    """The run goes in a worker thread, the event loop keeps turning while it does, and the 3-D view
    follows the finished frames. (How long the window stalls: `wombat bench --gui`.)"""
    panel, doc, plots = window.filter_panel, window.doc, window.run_plots
    doc.set_parameters(TIMED)
    shown = []
    doc.pose_changed.connect(lambda: shown.append((doc.frame, doc.pose_source)))
    ticks, seen, thread = counted_run(window, qtbot, monkeypatch, 1, 4)
    assert thread != threading.main_thread().ident  # not in the GUI thread
    assert ticks >= 4 and 0 in seen  # the loop turned during the run
    assert window.act_run.isEnabled() and not window.act_cancel.isEnabled()
    name = doc.run_name
    result = doc.runs[name]
    assert list(result.frames) == [1, 2, 3, 4]
    # the run is stored in the project with its parameters, and the project saved
    proj = load_project(small_project)
    assert proj.runs[-1]["name"] == name and proj.runs[-1]["parameters"] == TIMED.to_dict()
    stored = TrackResult.load(proj.resolve(proj.runs[-1]["file"]))
    np.testing.assert_array_equal(stored.states, result.states)
    assert not doc.dirty
    # the 3-D view followed the run as frames finished (frames done while the window was busy drawing
    # are skipped to the newest)
    followed = [k for k, src in shown if src == f"run {name}"]
    assert followed[0] >= 1 and followed[-1] == 4 and followed == sorted(followed)
    assert len(set(followed)) >= 2
    assert doc.frame == 4 and np.allclose(doc.state, result.states[-1])
    assert "finished, 4 of 4 frames" in panel.status.text() and "frames/s" in panel.status.text()
    # the plots hold the run's diagnostics at the current frame and its series
    c = plots.curves
    d = result.diagnostics[-1]
    for key, col in (("best", 0), ("mean", 1), ("beta", 3), ("alpha", 4)):
        x, y = c[key].getData()
        np.testing.assert_array_equal(x, np.arange(1, d.shape[0] + 1))
        np.testing.assert_array_equal(y, d[:, col])
    np.testing.assert_allclose(c["upper"].getData()[1], d[:, 1] + d[:, 2])
    np.testing.assert_allclose(c["lower"].getData()[1], d[:, 1] - d[:, 2])
    x, y = c["weight"].getData()
    np.testing.assert_array_equal(x, result.frames)
    np.testing.assert_array_equal(y, result.weights)
    table = error_table(result.points, doc.truth.positions[result.frames], list(doc.truth.names), result.frames)
    np.testing.assert_allclose(c["error"].getData()[1], table["per_frame_cm"])
    assert plots.markers[0].value() == 4
    assert plots.alpha_target.value() == pytest.approx(TIMED.annealing.survival)
    doc.set_frame(2)  # stepping shows that frame's layers
    plots.flush()
    np.testing.assert_array_equal(c["best"].getData()[1], result.diagnostics[1][:, 0])
    assert plots.markers[1].value() == 2


def test_without_following_the_event_loop_turns_during_every_frame(window, small_project, qtbot, monkeypatch):
    """Not followed, the window has next to nothing to do during a run: its event loop turns while each
    frame is being tracked (ticks are seen with 0, 1, 2 and 3 frames done). (How long it stalls at
    most: `wombat bench --gui`.)"""
    panel, doc, plots = window.filter_panel, window.doc, window.run_plots
    doc.set_parameters(TIMED)
    panel.follow_check.setChecked(False)
    frame = doc.frame
    ticks, seen, thread = counted_run(window, qtbot, monkeypatch, 1, 4)
    assert thread != threading.main_thread().ident
    assert set(seen) >= {0, 1, 2, 3} and ticks >= 4
    assert doc.frame == frame  # the view stayed where it was
    name = panel.last_job.name
    result = doc.runs[name]
    assert len(result) == 4 and doc.run_name != name
    plots.set_compare(name)  # its plots are there all the same
    plots.flush()
    np.testing.assert_array_equal(plots.curves["weight2"].getData()[1], result.weights)


def test_cancel_keeps_the_frames_finished(window, small_project, qtbot):
    panel, doc = window.filter_panel, window.doc
    doc.set_parameters(FilterParams().with_annealing(particles=100, layers=10))  # ~0.2 s a frame
    panel.set_range(0, doc.n_frames - 1)
    assert window.start_run()
    assert panel.running and not window.act_run.isEnabled() and window.act_cancel.isEnabled()
    assert not panel.tree.isEnabled() and not panel.run_button.isEnabled()  # no edits while it goes
    job = panel.worker.job
    qtbot.waitUntil(lambda: job.done >= 1, timeout=120_000)
    window.act_cancel.trigger()  # Esc
    assert "cancelling" in panel.status.text()
    qtbot.waitUntil(lambda: not panel.running, timeout=120_000)
    assert job.status == "cancelled"
    n = job.done
    assert 1 <= n < doc.n_frames
    assert len(doc.runs[job.name]) == n
    proj = load_project(small_project)
    assert proj.runs[-1]["name"] == job.name and "cancelled" in proj.runs[-1]["note"]
    assert len(TrackResult.load(proj.resolve(proj.runs[-1]["file"]))) == n
    assert f"cancelled, {n} of {doc.n_frames} frames" in panel.status.text()
    assert window.act_run.isEnabled() and not window.act_cancel.isEnabled()


def test_two_runs_overlaid_and_compared(window, small_project, qtbot):
    panel, doc, plots = window.filter_panel, window.doc, window.run_plots
    a = run_and_wait(window, qtbot, 0, 2)
    name_a = doc.run_name
    panel.set_parameter("annealing", "seed", 7)
    panel.set_parameter("annealing", "particles", 24)
    b = run_and_wait(window, qtbot, 1, 3)
    name_b = doc.run_name
    assert name_a != name_b and list(b.frames) == [1, 2, 3]
    plots.set_compare(name_a)
    doc.set_frame(2)  # both runs have frame 2
    plots.flush()
    c = plots.curves
    np.testing.assert_array_equal(c["best"].getData()[1], b.diagnostics[1][:, 0])
    np.testing.assert_array_equal(c["best2"].getData()[1], a.diagnostics[2][:, 0])
    np.testing.assert_array_equal(c["weight2"].getData()[0], a.frames)
    np.testing.assert_array_equal(c["weight2"].getData()[1], a.weights)
    plots.tabs.setCurrentWidget(plots.table_page)  # the table fills when shown
    values = plots.table_values()
    assert [v["name"] for v in values] == [name_a, name_b]
    truth = doc.truth
    for v, res in zip(values, (a, b)):
        t = error_table(res.points, truth.positions[res.frames], list(truth.names), res.frames)
        assert (v["mean_cm"], v["p95_cm"], v["max_cm"]) == (t["mean_cm"], t["p95_cm"], t["max_cm"])
        assert v["frames"] == 3
        report = evaluate_run(res, truth.positions, run_body(res), truth.fps, angles=False)
        assert v["aligned_cm"] == report["aligned"]["overall"]["mean"]
        assert v["lost_s"] == report["lost"]["seconds_lost"]
        assert v["corrected_cm"] is None  # 3 frames lie within the 1 s calibration window
    assert values[0]["particles"] == 16 and values[1]["particles"] == 24 and values[1]["seed"] == 7
    assert plots.table.item(0, 3).text() == f"{values[0]['mean_cm']:.2f}"  # shown in cm, 2 decimals
    corrected = [k for k, _h in COMPARISON_COLUMNS].index("corrected_cm")
    assert "calibration window" in plots.table.item(0, corrected).toolTip()
    plots.set_compare(None)
    assert c["best2"].getData()[1] is None or len(c["best2"].getData()[1]) == 0
    plots.run_combo.setCurrentText(name_a)  # pick the shown run
    assert doc.run_name == name_a and doc.pose_source == f"run {name_a}"


def test_runs_need_a_saved_project(window, walk_scene, qtbot):
    folder, _, _ = walk_scene
    assert window.doc.new_project(folder)  # untitled
    window.dialogs.answers = ["Cancel"]
    assert not window.filter_panel.start()  # the window offers Save As (cancelled here): nothing runs
    assert window.dialogs.questions[-1][0] == "Save the project first"
    assert window.doc.start_run(0, 2) is None and "Save As" in window.doc.last_error  # the document refuses too
