"""The Run plots dock over the project's runs: plots ranged to the runs' frames, the table of runs sorted,
with each run's state, runs renamed and deleted from it; and the Filter tab during a run: busy while
the run prepares, one frames/s figure, Follow letting go when the user moves the frame."""

from __future__ import annotations

import types

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import QPoint, Qt  # noqa: E402
from PySide6.QtTest import QTest  # noqa: E402

from core.app.runs import COMPARISON_COLUMNS, frames_per_second, run_body  # noqa: E402
from core.evaluate.protocol import evaluate_run  # noqa: E402
from core.project.file import load_project, new_project  # noqa: E402
from core.tracking.params import FilterParams  # noqa: E402
from core.tracking.result import TrackResult  # noqa: E402

#: the window answers every unsaved-changes question with "discard" (see conftest.py)
QUIET_DIALOGS = True

#: a few seconds a run
SMALL = FilterParams().with_annealing(particles=16, layers=3, elites=2)
#: about 0.2 s a frame: a run lasts long enough to act during it
SLOW = FilterParams().with_annealing(particles=100, layers=10)


@pytest.fixture(scope="module")
def scene60(make_walk_scene):
    """A scene of 60 walk frames (4 cm voxels, small cameras): the sequence a short run is a part of."""
    return make_walk_scene(60, 0.04, (160, 120))


def _add_run(proj, Q, J, name, frames, seconds=0.1, particles=16):
    """Store a run of the walk's own states at ``frames`` in the project (no tracking), ``seconds`` a frame."""
    params = FilterParams().with_annealing(particles=particles, layers=2)
    res = TrackResult.empty(Q.shape[1], J.shape[1], 2, {"fps": 30.0, "params": params.to_dict()})
    for k in frames:
        res.append(
            k,
            types.SimpleNamespace(
                state=Q[k],
                points=J[k],
                weight=0.5,
                diagnostics=np.zeros((2, 7)),
                partition_of_layer=[0, 0],
                evaluations=1,
                seconds=seconds,
            ),
        )
    name, path = proj.new_run_path(name)
    res.save(path)
    proj.add_run(name, path, params)
    return res


@pytest.fixture
def runs_project(scene60, tmp_path):
    """A project over the 60 frames with three stored runs: ``short`` (frames 10-14), ``long`` (0-11)
    and ``tail`` (20-22, stopped)."""
    folder, Q, J = scene60
    proj = new_project(tmp_path / "walk60.wombat.json", folder)
    _add_run(proj, Q, J, "short", range(10, 15), seconds=0.5, particles=40)
    _add_run(proj, Q, J, "long", range(12), seconds=0.1, particles=8)
    _add_run(proj, Q, J, "tail", range(20, 23), seconds=0.2, particles=100)
    proj.end_run("tail", "stopped", note="cancelled: frames 20-22, 3 of 10, 1.0 s")
    return proj.path


@pytest.fixture
def small_project(window, project_file):
    """The 6-frame walk project open, with small filter parameters (saved)."""
    window.open_project(project_file)
    window.doc.set_parameters(SMALL)
    assert window.doc.save()
    return project_file


def _table(plots):
    plots.tabs.setCurrentWidget(plots.table_page)  # the table fills when shown
    plots.flush()
    return plots.table_values()


def _column(key):
    return [k for k, _h in COMPARISON_COLUMNS].index(key)


# -- the plots ---------------------------------------------------------------------------------


def test_the_plots_span_the_runs_frames_not_the_sequence(window, runs_project):
    doc, plots = window.doc, window.run_plots
    assert window.open_project(runs_project) and doc.n_frames == 60
    doc.set_run("short")
    doc.set_frame(12)
    plots.flush()
    assert plots.x_range == (10.0, 14.0)  # a 5-frame run in a 60-frame sequence fills the plots
    for p in (plots.weight_plot, plots.error_plot):
        lo, hi = p.viewRange()[0]
        assert lo <= 10 and hi >= 14 and hi - lo < 4 * 1.2
    assert [m.value() for m in plots.markers] == [12, 12]  # the current frame's line is drawn
    assert all(m.isVisible() and m.scene() is not None for m in plots.markers)
    plots.set_compare("tail")  # the compared run's frames are included
    plots.flush()
    assert plots.x_range == (10.0, 22.0)
    np.testing.assert_array_equal(plots.curves["weight2"].getData()[0], [20, 21, 22])
    plots.set_compare(None)
    doc.set_run(None)  # no run shown: the whole sequence
    plots.flush()
    assert plots.x_range == (0.0, 59.0)


# -- the table ----------------------------------------------------------------------------------


def test_the_table_sorts_numbers_as_numbers_and_shows_the_states(window, runs_project):
    doc, plots = window.doc, window.run_plots
    assert window.open_project(runs_project)
    values = _table(plots)
    assert [v["name"] for v in values] == ["short", "long", "tail"]  # the project's order at first
    assert [v["status"] for v in values] == ["finished", "finished", "stopped"]
    assert plots.table.item(2, _column("status")).text() == "stopped"
    plots.sort_by("frames")
    assert [v["frames"] for v in plots.table_values()] == [3, 5, 12]  # not "12" < "3" < "5"
    plots.sort_by("particles", descending=True)
    assert [v["name"] for v in plots.table_values()] == ["tail", "short", "long"]
    plots.sort_by("fps")
    assert [v["fps"] for v in plots.table_values()] == pytest.approx([2.0, 5.0, 10.0])
    # a click on the header sorts too, and a refresh (a run changed) keeps the order
    header = plots.table.horizontalHeader()
    x = header.sectionViewportPosition(_column("frames")) + header.sectionSize(_column("frames")) // 2
    QTest.mouseClick(header.viewport(), Qt.MouseButton.LeftButton, pos=QPoint(x, header.height() // 2))
    assert header.sortIndicatorSection() == _column("frames")
    frames = [v["frames"] for v in plots.table_values()]
    assert frames in ([3, 5, 12], [12, 5, 3])
    doc.runs_changed.emit()
    plots.flush()
    assert [v["frames"] for v in plots.table_values()] == frames


def test_the_table_shows_the_protocols_errors_of_each_run(window, scene60, tmp_path):
    """A 45-frame run whose joints sit 4 cm off the truth, fixed in each joint's segment: raw 4 cm, corrected
    about 0 after the 1 s calibration window; a 5-frame run lies within the window: its corrected cell is empty."""
    from core.app.runs import COLUMN_TIPS
    from core.evaluate.protocol import segment_rotations
    from core.model.default import default_body

    folder, Q, J = scene60
    body = default_body()
    moved = J - np.einsum("tjik,k->tji", segment_rotations(body, Q), [0.0, 0.04, 0.0])
    proj = new_project(tmp_path / "walk60.wombat.json", folder)
    _add_run(proj, Q, moved, "long", range(5, 50))
    _add_run(proj, Q, moved, "short", range(10, 15))
    doc, plots = window.doc, window.run_plots
    assert window.open_project(proj.path)
    values = {v["name"]: v for v in _table(plots)}
    for name in ("long", "short"):
        report = evaluate_run(doc.runs[name], doc.truth.positions, body, doc.truth.fps, angles=False)
        v = values[name]
        assert v["mean_cm"] == pytest.approx(4.0, abs=1e-6)
        assert v["corrected_cm"] == report["corrected"]["overall"]["mean"]
        assert v["aligned_cm"] == report["aligned"]["overall"]["mean"]
        assert v["lost_s"] == report["lost"]["seconds_lost"] == 0.0
    assert values["long"]["corrected_cm"] == pytest.approx(0.0, abs=1e-3)
    assert 0.0 < values["long"]["aligned_cm"] < 4.0
    # the short run: an empty cell, and its tooltip says why
    row = [v["name"] for v in plots.table_values()].index("short")
    cell = plots.table.item(row, _column("corrected_cm"))
    assert values["short"]["corrected_cm"] is None and cell.text() == "–"
    assert "calibration window" in cell.toolTip()
    assert plots.table.item(row, _column("aligned_cm")).text() == f"{values['short']['aligned_cm']:.2f}"
    # each error column's header explains it
    for key in ("mean_cm", "p95_cm", "max_cm", "corrected_cm", "aligned_cm", "lost_s"):
        assert plots.table.horizontalHeaderItem(_column(key)).toolTip() == COLUMN_TIPS[key]
    # the new columns sort as numbers, the empty cell last
    plots.sort_by("corrected_cm")
    assert [v["name"] for v in plots.table_values()] == ["long", "short"]
    plots.sort_by("aligned_cm", descending=True)
    got = [v["aligned_cm"] for v in plots.table_values()]
    assert got == sorted(got, reverse=True)
    # a refresh with nothing changed evaluates no run again
    before = {r["name"]: r for r in plots.rows}
    doc.runs_changed.emit()
    plots.flush()
    rows = plots.refresh_table()
    assert len(rows) == 2 and all(r is before[r["name"]] for r in rows)


def test_a_run_is_renamed_and_deleted_from_the_table(window, runs_project):
    doc, plots = window.doc, window.run_plots
    assert window.open_project(runs_project)
    _table(plots)
    asked = []
    plots.ask_text = lambda title, label, text: asked.append((title, text)) or "short, 40 particles"
    assert plots.select_run("short") and plots.rename_button.isEnabled()
    plots.rename_button.click()
    assert asked == [("Rename run", "short")]
    assert list(doc.runs) == ["short, 40 particles", "long", "tail"]
    assert [v["name"] for v in plots.table_values()][0] == "short, 40 particles"
    assert plots.selected_run() == "short, 40 particles"
    proj = load_project(runs_project)
    assert proj.runs[0]["name"] == "short, 40 particles" and proj.resolve(proj.runs[0]["file"]).is_file()
    # a refused name: the document says why, nothing changes
    plots.ask_text = lambda *_a: "a/b"
    assert not plots.rename_run("long") and "path separator" in window.dialogs.errors[-1]
    plots.ask_text = lambda *_a: None  # cancelled
    assert not plots.rename_run("long") and "long" in doc.runs
    # delete, keeping the file, then deleting it
    tail_file = proj.resolve(proj.run_entry("tail")["file"])
    choices = []
    plots.ask_choice = lambda title, text, options: choices.append(options) or options[1]
    assert plots.delete_run("tail")
    assert "tail" not in doc.runs and tail_file.is_file()
    assert [r["name"] for r in load_project(runs_project).runs] == ["short, 40 particles", "long"]
    long_file = proj.resolve(proj.run_entry("long")["file"])
    plots.ask_choice = lambda title, text, options: options[0]
    assert plots.select_run("long")
    plots.delete_button.click()
    assert not long_file.exists() and [r["name"] for r in load_project(runs_project).runs] == ["short, 40 particles"]
    plots.ask_choice = lambda title, text, options: options[-1]  # cancelled
    assert not plots.delete_run("short, 40 particles") and "short, 40 particles" in doc.runs
    plots.flush()
    assert [v["name"] for v in plots.table_values()] == ["short, 40 particles"]
    assert choices and len(choices[0]) == 3


def test_the_context_menu_offers_rename_and_delete(window, runs_project, qtbot):
    plots = window.run_plots
    assert window.open_project(runs_project)
    _table(plots)
    rect = plots.table.visualItemRect(plots.table.item(1, 0))
    plots.table.customContextMenuRequested.emit(rect.center())
    menu = plots.table_menu
    assert [a.text() for a in menu.actions()] == ["Show", "Rename…", "Delete…"]
    assert all(a.isEnabled() for a in menu.actions())
    plots.ask_choice = lambda title, text, options: options[1]
    menu.actions()[2].trigger()
    menu.close()
    assert "long" not in window.doc.runs


# -- a run from the Filter tab -------------------------------------------------------------------


def test_a_run_is_busy_while_it_prepares_and_one_frames_per_second_is_shown(window, small_project, qtbot):
    panel, doc, plots = window.filter_panel, window.doc, window.run_plots
    panel.set_range(1, 3)
    assert window.start_run()
    assert panel.progress.isVisible() and (panel.progress.minimum(), panel.progress.maximum()) == (0, 0)  # busy
    assert panel.preparing and "preparing…" in panel.status.text()
    assert panel.progress.format() == "preparing…"
    qtbot.waitUntil(lambda: not panel.preparing, timeout=120_000)
    qtbot.waitUntil(lambda: panel.progress.maximum() == 3 or not panel.running, timeout=120_000)
    assert panel.progress.maximum() == 3  # the normal range from the first frame on
    qtbot.waitUntil(lambda: not panel.running, timeout=120_000)
    assert (panel.progress.value(), panel.progress.maximum()) == (3, 3)
    name = panel.last_job.name
    fps = frames_per_second(doc.runs[name])
    assert f"{fps:.2f} frames/s" in panel.status.text()
    values = _table(plots)
    (row,) = [i for i, v in enumerate(values) if v["name"] == name]
    assert values[row]["fps"] == pytest.approx(fps)
    assert plots.table.item(row, _column("fps")).text() == f"{fps:.2f}"  # the same figure in both places
    assert values[row]["status"] == "finished"


def test_a_cancelled_run_is_stopped_in_the_table(window, small_project, qtbot):
    panel, doc, plots = window.filter_panel, window.doc, window.run_plots
    doc.set_parameters(SLOW)
    panel.set_range(0, doc.n_frames - 1)
    plots.tabs.setCurrentWidget(plots.table_page)
    assert window.start_run()
    job = panel.worker.job
    plots.flush()
    (row,) = [v for v in plots.table_values() if v["name"] == job.name] or [{"status": "running"}]
    assert row["status"] == "running"
    qtbot.waitUntil(lambda: job.done >= 1, timeout=120_000)
    window.cancel_run()
    qtbot.waitUntil(lambda: not panel.running, timeout=120_000)
    assert job.status == "cancelled" and job.done < doc.n_frames
    plots.flush()
    (row,) = [v for v in plots.table_values() if v["name"] == job.name]
    assert row["status"] == "stopped"
    # the protocol's errors evaluated again over all the frames kept, once the run ended
    res = doc.runs[job.name]
    report = evaluate_run(res, doc.truth.positions, run_body(res), doc.truth.fps, angles=False)
    assert row["aligned_cm"] == report["aligned"]["overall"]["mean"]
    assert row["lost_s"] == report["lost"]["seconds_lost"]
    i = [v["name"] for v in plots.table_values()].index(job.name)
    assert "evaluated again" not in plots.table.item(i, _column("aligned_cm")).toolTip()
    assert load_project(small_project).run_entry(job.name)["status"] == "stopped"


def test_moving_the_frame_lets_go_of_a_followed_run(window, small_project, qtbot):
    panel, doc = window.filter_panel, window.doc
    doc.set_parameters(SLOW)
    panel.set_range(0, doc.n_frames - 1)
    assert not panel.let_go()  # no run: nothing to let go of
    assert panel.follow_check.isChecked()
    assert window.start_run()
    job = panel.worker.job
    qtbot.waitUntil(lambda: doc.run_name == job.name, timeout=120_000)  # followed: shown from its first frame
    assert panel.let_go()  # the window calls it when the user moves the frame
    doc.set_frame(5)
    assert not panel.follow_check.isChecked()
    assert "Follow off: you moved the frame" in panel.status.text()
    seen = job.done
    qtbot.waitUntil(lambda: len(doc.runs[job.name]) > seen or not panel.running, timeout=120_000)
    assert doc.frame == 5  # a frame finished since did not take the view back
    assert "Follow off" in panel.status.text() or not panel.running
    window.cancel_run()
    qtbot.waitUntil(lambda: not panel.running, timeout=120_000)
    assert doc.frame == 5
    assert panel.follow_check.isChecked()  # back for the next run


def test_the_windows_jobs_run_one_per_turn_of_the_event_loop(qtbot):
    """The plots' redraw, a frame's take-in and a run's recording wait for a turn of their own: given
    together, they run in order, each once, with the loop's timers served between two of them."""
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QWidget

    from wombat_gui.turns import OnePerTurn

    turns = OnePerTurn()
    owner, gone = QWidget(), QWidget()
    ran = []
    ticks = []
    tick = QTimer()
    tick.setInterval(0)
    tick.timeout.connect(lambda: ticks.append(len(ran)))

    def a():
        ran.append("a")

    def b():
        ran.append("b")

    def c():
        ran.append("c")

    def d():
        ran.append("d")

    tick.start()
    turns.call(owner, a)
    turns.call(owner, b)
    turns.call(owner, a)  # waits already: keeps its place, runs once
    turns.call(gone, d)
    gone.deleteLater()  # its widget gone before its turn: dropped
    turns.call(owner, c)
    turns.cancel(c)
    assert turns.pending(a) and turns.pending(d) and not turns.pending(c)
    qtbot.waitUntil(lambda: not turns.pending(d))
    qtbot.wait(50)
    tick.stop()
    assert ran == ["a", "b"]
    assert 1 in ticks  # a timer's turn came between the two jobs
    owner.deleteLater()
