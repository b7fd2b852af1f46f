"""The timeline: playback that keeps time (skipping, never queueing), the user's moves, the gold marks."""

from __future__ import annotations

import time

import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import QPoint, Qt  # noqa: E402

from core.app.document import Document  # noqa: E402
from wombat_gui.timeline import Timeline  # noqa: E402


@pytest.fixture
def doc(project_file):
    d = Document()
    assert d.open_project(project_file)
    yield d
    d.close_project()


@pytest.fixture
def timeline(qtbot, doc):
    t = Timeline(doc)
    qtbot.addWidget(t)
    t.resize(800, 60)
    t.show()
    qtbot.waitExposed(t)
    yield t
    if t.playing:
        t.toggle_play()


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_playback_skips_frames_when_drawing_is_slow_and_never_goes_back(timeline, doc):
    clock = FakeClock()
    timeline.clock = clock
    shown = []

    def slow_redraw(k):  # every frame change takes 100 ms of the (fake) clock: three frames' time at 30 fps
        shown.append(k)
        clock.now += 0.1

    doc.frame_changed.connect(slow_redraw)
    timeline.toggle_play()
    assert timeline.playing and timeline.play_button.text() == "Pause"
    timeline.timer.stop()  # the test drives the ticks itself
    for _ in range(12):
        clock.now += 1 / 60  # a tick every half frame
        timeline.advance()
    steps = [(b - a) % doc.n_frames for a, b in zip([0] + shown, shown)]
    assert len(shown) >= 4
    assert all(s >= 3 for s in steps[1:])  # frames skipped to keep time ...
    assert all(s < doc.n_frames for s in steps)  # ... forwards only
    assert len(shown) <= 12  # never more changes than ticks: nothing queued
    assert timeline.skipped == sum(s - 1 for s in steps) and timeline.shown == len(shown)
    assert 7 < timeline.rate < 10  # about one frame every 117 ms
    text = timeline.rate_label.text()
    assert text.startswith("playing ") and "of 30 fps, skipping" in text


def test_playback_at_full_speed_does_not_skip(timeline, doc):
    clock = FakeClock()
    timeline.clock = clock
    shown = []
    doc.frame_changed.connect(shown.append)
    timeline.toggle_play()
    timeline.timer.stop()
    for _ in range(2 * (doc.n_frames + 3)):  # more than a whole pass: wraps to frame 0
        clock.now += 1 / 60
        timeline.advance()
    assert shown[: doc.n_frames + 2] == [1, 2, 3, 4, 5, 0, 1, 2]
    assert timeline.skipped == 0
    clock.now += 0.3
    timeline._show_rate()
    assert "skipping" not in timeline.rate_label.text() and "of 30 fps" in timeline.rate_label.text()
    timeline.toggle_play()
    assert not timeline.playing and timeline.rate_label.text() == ""


def test_playback_with_the_real_timer_skips_a_slow_redraw(qtbot, timeline, doc):
    shown = []

    def slow_redraw(k):
        shown.append(k)
        time.sleep(0.1)

    doc.frame_changed.connect(slow_redraw)
    timeline.toggle_play()
    qtbot.waitUntil(lambda: len(shown) >= 4, timeout=10000)
    timeline.toggle_play()
    doc.frame_changed.disconnect(slow_redraw)
    assert timeline.skipped > 0
    steps = [(b - a) % doc.n_frames for a, b in zip([0] + shown, shown)]
    assert all(0 < s < doc.n_frames for s in steps)


def test_user_moved_on_the_users_moves_only(qtbot, timeline, doc):
    moved = []
    timeline.user_moved.connect(moved.append)
    doc.set_frame(3)  # the document's own change
    assert moved == [] and timeline.slider.value() == 3
    timeline.slider.triggerAction(timeline.slider.SliderAction.SliderSingleStepAdd)  # as a key or wheel does
    assert moved == [4] and doc.frame == 4
    qtbot.mouseClick(timeline.prev_button, Qt.MouseButton.LeftButton)
    assert moved == [4, 3] and doc.frame == 3
    qtbot.mouseClick(timeline.next_button, Qt.MouseButton.LeftButton)
    timeline.spin.setValue(1)
    assert moved == [4, 3, 4, 1] and doc.frame == 1
    timeline.step(-5)  # clamped to frame 0
    assert moved[-1] == 0
    timeline.step(-1)  # nothing moves at frame 0
    assert moved == [4, 3, 4, 1, 0]
    clock = FakeClock()
    timeline.clock = clock
    timeline.toggle_play()
    timeline.timer.stop()
    clock.now += 0.1
    timeline.advance()  # playback moves the frame: not the user
    assert doc.frame == 3 and moved == [4, 3, 4, 1, 0]


def test_gold_marks_ticks_tooltip_and_click(qtbot, timeline, doc):
    marks = timeline.marks
    assert marks.gold == [] and "none yet" in marks.toolTip()
    for k in (1, 4):
        doc.set_frame(k)
        assert doc.save_gold()
    assert marks.gold == [1, 4]
    tip = marks.toolTip()
    assert "gold pose" in tip and "frames 1, 4" in tip and "click" in tip
    x1, x4 = marks.x_of(1), marks.x_of(4)
    assert 0 < x1 < x4 < marks.width()
    image = marks.grab().toImage()
    assert image.pixelColor(x4, 2).red() > 200 and image.pixelColor(x4, 2).blue() < 100  # a yellow tick
    assert image.pixelColor((x1 + x4) // 2, 2) != image.pixelColor(x4, 2)  # nothing between ticks
    moved = []
    timeline.user_moved.connect(moved.append)
    doc.set_frame(0)
    qtbot.mouseClick(marks, Qt.MouseButton.LeftButton, pos=QPoint(x4 + 2, 4))
    assert doc.frame == 4 and moved == [4]
    qtbot.mouseClick(marks, Qt.MouseButton.LeftButton, pos=QPoint((x1 + x4) // 2, 4))  # between: nothing
    assert doc.frame == 4 and moved == [4]
    assert doc.delete_gold(4)
    assert marks.gold == [1]


def test_marks_show_the_shown_runs_frames(qtbot, project_with_run):
    path, name = project_with_run
    d = Document()
    assert d.open_project(path)
    t = Timeline(d)
    qtbot.addWidget(t)
    t.resize(800, 60)
    t.show()
    qtbot.waitExposed(t)
    assert d.run_name == name
    assert t.marks.spans() == [(0, 2)]
    assert f"run {name!r}: 0–2" in t.marks.toolTip()
    image = t.marks.grab().toImage()
    h = t.marks.height()
    inside, outside = image.pixelColor(t.marks.x_of(1), h - 2), image.pixelColor(t.marks.x_of(4), h - 2)
    assert inside.blue() > 200 and inside != outside  # a blue bar under frames 0-2 only
    d.close_project()
