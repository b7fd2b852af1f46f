"""The timeline under the 3-D view: frame slider with the gold poses and the shown run marked, jump-to
box, step buttons and playback that keeps time.

Playback goes by the clock, not by the timer's ticks: frame ``start + round(elapsed · fps)``
(wrapping at the end), so a redraw slower than a frame's time skips frames
instead of slowing the motion down, and ticks never queue up (a ``QTimer`` at
the sequence's fps; a tick that finds the frame due already shown does
nothing). The rate reached is shown next to the fps ("playing 12.3 of 30 fps,
skipping").

:attr:`Timeline.user_moved` is emitted when the user moves to a frame (slider,
spin box, step buttons, a click on a gold mark, :meth:`Timeline.step`), never
when the document changes the frame by itself (a run followed, playback, a
project opened).
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np
from PySide6.QtCore import QPoint, QRect, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QPainter, QPen
from core.evaluate.confidence import UNSURE_BELOW, unsure_frames
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QSpinBox,
    QStyle,
    QStyleOptionSlider,
    QToolTip,
    QVBoxLayout,
    QWidget,
)

#: colours of the marks: gold poses, the shown run's frames
GOLD_COLOUR = QColor(235, 190, 40)
RUN_COLOUR = QColor(80, 150, 235)
#: colours of the marks: frames with unsaved hand edits, frames where the shown run is unsure
EDIT_COLOUR = QColor(245, 130, 40)
UNSURE_COLOUR = QColor(225, 50, 50)
#: colour of the marks of frames with a proposed pose (Pose tab: Propagate, Interpolate) not yet accepted
PROPOSED_COLOUR = QColor(170, 110, 235)
#: pixels from a gold mark within which a click goes to it
CLICK_REACH_PX = 5


class FrameMarks(QWidget):
    """A thin strip above the slider: a tick at every gold frame, a bar under the shown run's frames, red
    ticks on it where the run is unsure of a joint (its confidence below :data:`UNSURE_BELOW`), and short
    orange ticks at the frames with unsaved hand edits (violet where the edit is a proposed pose not yet
    accepted or changed).

    Clicking at (or within :data:`CLICK_REACH_PX` of) a gold tick emits ``clicked(frame)``.
    """

    clicked = Signal(int)

    def __init__(self, document, slider: QSlider, parent=None):
        super().__init__(parent)
        self.doc = document
        self.slider = slider
        self.gold: list[int] = []
        self.run_frames = np.zeros(0, int)
        self.run_name: str | None = None
        self.unsure = np.zeros(0, int)
        self.edited: list[int] = []
        self.proposed: list[int] = []
        self.setFixedHeight(9)
        self.setMouseTracking(True)
        for signal in (document.gold_changed, document.project_changed, document.runs_changed, document.edits_changed):
            signal.connect(self.refresh)
        self.refresh()

    def refresh(self) -> None:
        doc = self.doc
        self.gold = list(doc.gold_frames)
        run = doc.runs.get(doc.run_name) if doc.run_name else None
        self.run_name = doc.run_name if run is not None else None
        self.run_frames = np.zeros(0, int) if run is None else np.unique(np.asarray(run.frames, int))
        self.unsure = np.zeros(0, int) if run is None else unsure_frames(run)
        proposed = getattr(doc, "proposed_frames", [])
        self.proposed = list(proposed)
        self.edited = [k for k in doc.edited_frames if k not in set(proposed)]
        self.setToolTip(self.describe())
        self.update()

    def describe(self) -> str:
        """The tooltip: what the marks mean and where they are."""
        lines = []
        if self.gold:
            shown = ", ".join(str(k) for k in self.gold[:30]) + (" …" if len(self.gold) > 30 else "")
            lines.append(f"Yellow ticks: the {len(self.gold)} gold pose(s), at frames {shown}; click one to go there.")
        else:
            lines.append("Yellow ticks mark the frames with a gold pose (none yet: Pose tab, Save as gold pose).")
        if len(self.run_frames):
            spans = ", ".join(f"{a}–{b}" if a != b else f"{a}" for a, b in self.spans())
            lines.append(f"Blue bar: the frames of the shown run {self.run_name!r}: {spans}.")
        else:
            lines.append("A blue bar marks the frames of the shown run (no run is shown).")
        if len(self.unsure):
            shown = ", ".join(str(k) for k in self.unsure[:30]) + (" …" if len(self.unsure) > 30 else "")
            lines.append(
                f"Red ticks: {len(self.unsure)} frame(s) where the run is unsure of a joint "
                f"(confidence below {UNSURE_BELOW:g}), worth checking by hand: {shown}."
            )
        if self.edited:
            shown = ", ".join(str(k) for k in self.edited[:30]) + (" …" if len(self.edited) > 30 else "")
            lines.append(f"Orange ticks: unsaved hand edits (not stored as gold poses) at frames {shown}.")
        if self.proposed:
            shown = ", ".join(str(k) for k in self.proposed[:30]) + (" …" if len(self.proposed) > 30 else "")
            lines.append(f"Violet ticks: proposed poses to accept or correct (Pose tab) at frames {shown}.")
        return "\n".join(lines)

    def spans(self) -> list[tuple[int, int]]:
        """The shown run's frames as runs of consecutive frames ``(first, last)``."""
        f = self.run_frames
        if not len(f):
            return []
        breaks = np.flatnonzero(np.diff(f) > 1)
        starts = np.r_[0, breaks + 1]
        ends = np.r_[breaks, len(f) - 1]
        return [(int(f[a]), int(f[b])) for a, b in zip(starts, ends)]

    def x_of(self, frame: int) -> int:
        """The x (in this strip) of the slider's handle centre at ``frame``."""
        s = self.slider
        opt = QStyleOptionSlider()
        s.initStyleOption(opt)
        style = s.style()
        groove = style.subControlRect(QStyle.ComplexControl.CC_Slider, opt, QStyle.SubControl.SC_SliderGroove, s)
        handle = style.subControlRect(QStyle.ComplexControl.CC_Slider, opt, QStyle.SubControl.SC_SliderHandle, s)
        span = max(1, groove.width() - handle.width())
        x = groove.x() + handle.width() // 2
        x += QStyle.sliderPositionFromValue(s.minimum(), s.maximum(), int(frame), span, opt.upsideDown)
        return self.mapFromGlobal(s.mapToGlobal(QPoint(x, 0))).x()

    def frame_at(self, x: int) -> int | None:
        """The gold frame whose tick is nearest ``x`` (within :data:`CLICK_REACH_PX`), else ``None``."""
        best = None
        for k in self.gold:
            d = abs(self.x_of(k) - x)
            if d <= CLICK_REACH_PX and (best is None or d < best[0]):
                best = (d, k)
        return None if best is None else best[1]

    def paintEvent(self, _event) -> None:
        if self.doc.n_frames == 0:
            return
        p = QPainter(self)
        h = self.height()
        for a, b in self.spans():
            xa, xb = self.x_of(a), self.x_of(b)
            p.fillRect(QRect(xa - 1, h - 3, max(2, xb - xa + 2), 3), RUN_COLOUR)
        p.setPen(QPen(UNSURE_COLOUR, 2))
        for k in self.unsure:
            x = self.x_of(int(k))
            p.drawLine(x, h - 4, x, h - 1)
        p.setPen(QPen(GOLD_COLOUR, 2))
        for k in self.gold:
            x = self.x_of(k)
            p.drawLine(x, 0, x, h - 1)
        p.setPen(QPen(EDIT_COLOUR, 2))
        for k in self.edited:
            x = self.x_of(k)
            p.drawLine(x, 0, x, 3)
        p.setPen(QPen(PROPOSED_COLOUR, 2))
        for k in self.proposed:
            x = self.x_of(k)
            p.drawLine(x, 0, x, 3)
        p.end()

    def mousePressEvent(self, event) -> None:
        k = self.frame_at(int(event.position().x()))
        if k is not None and event.button() == Qt.MouseButton.LeftButton:
            self.clicked.emit(k)
            event.accept()
        else:
            super().mousePressEvent(event)

    def mouseMoveEvent(self, event) -> None:
        k = self.frame_at(int(event.position().x()))
        self.setCursor(Qt.CursorShape.PointingHandCursor if k is not None else Qt.CursorShape.ArrowCursor)
        if k is not None:
            QToolTip.showText(event.globalPosition().toPoint(), f"gold pose at frame {k}: click to go there", self)
        super().mouseMoveEvent(event)


class Timeline(QWidget):
    """Frame slider (with :class:`FrameMarks` above it), jump-to spin box, step buttons and playback.

    Signals
    -------
    user_moved(int)   the user moved to this frame (not emitted when the document changes the frame)

    ``clock`` (seconds, monotonic) may be replaced, e.g. by a test's fake clock.
    """

    user_moved = Signal(int)

    #: seconds over which the rate shown is measured
    RATE_WINDOW_S = 1.5

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.clock = time.monotonic
        self._playing = False
        row = QHBoxLayout(self)
        row.setContentsMargins(6, 2, 6, 2)
        self.prev_button = QPushButton("◀")
        self.play_button = QPushButton("Play")
        self.next_button = QPushButton("▶")
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.marks = FrameMarks(document, self.slider)
        self.spin = QSpinBox()
        self.label = QLabel()
        self.rate_label = QLabel()
        self.rate_label.setMinimumWidth(1)  # its text never widens the window
        self.rate_label.setToolTip("frames shown per second while playing; frames are skipped when drawing is slower")
        for b in (self.prev_button, self.play_button, self.next_button):
            b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.prev_button.setToolTip("previous frame (Left)")
        self.next_button.setToolTip("next frame (Right)")
        self.play_button.setToolTip("play / pause (Space); frames are skipped to keep time when drawing is slow")
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        for w in (self.prev_button, self.play_button, self.next_button):
            row.addWidget(w)
        column = QVBoxLayout()
        column.setContentsMargins(0, 0, 0, 0)
        column.setSpacing(0)
        column.addWidget(self.marks)
        column.addWidget(self.slider)
        row.addLayout(column, 1)
        row.addWidget(QLabel("Frame"))
        row.addWidget(self.spin)
        row.addWidget(self.label)
        row.addWidget(self.rate_label)
        self.timer = QTimer(self)
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(self.advance)
        self.prev_button.clicked.connect(lambda: self.step(-1))
        self.next_button.clicked.connect(lambda: self.step(1))
        self.play_button.clicked.connect(self.toggle_play)
        self.slider.valueChanged.connect(self._user_set)  # refresh blocks these: only the user's changes
        self.spin.valueChanged.connect(self._user_set)
        self.marks.clicked.connect(self._user_set)
        document.project_changed.connect(self.refresh)
        document.frame_changed.connect(lambda _k: self.refresh())
        self._reset_playback()
        self.refresh()

    # -- the user's moves ------------------------------------------------------------
    def _user_set(self, k: int) -> None:
        before = self.doc.frame
        self.doc.set_frame(k)
        if self.playing:
            self._anchor()
        if self.doc.frame != before:
            self.user_moved.emit(self.doc.frame)

    def step(self, delta: int) -> None:
        """Move ``delta`` frames as the user (the step buttons; for the window's Left/Right keys)."""
        self._user_set(self.doc.frame + int(delta))

    # -- playback --------------------------------------------------------------------
    @property
    def playing(self) -> bool:
        return self._playing

    @property
    def shown(self) -> int:
        """Frames shown by playback since Play (the first included)."""
        return self._shown

    @property
    def skipped(self) -> int:
        """Frames skipped by playback since Play to keep time."""
        return self._skipped

    @property
    def rate(self) -> float:
        """Frames shown per second over the last :data:`RATE_WINDOW_S` s of playback (NaN before)."""
        times = self._recent
        if len(times) < 2 or times[-1] - times[0] <= 0:
            return float("nan")
        return (len(times) - 1) / (times[-1] - times[0])

    def toggle_play(self) -> None:
        if self.playing:
            self._playing = False
            self.timer.stop()
        elif self.doc.n_frames > 1:
            self._reset_playback()
            self._playing = True
            self.timer.start(max(1, round(1000.0 / self.doc.fps)))  # a tick a frame; the clock says which
        self.play_button.setText("Pause" if self.playing else "Play")
        self._show_rate()

    def _reset_playback(self) -> None:
        self._shown = 0
        self._skipped = 0
        self._skipping = deque()  # times of the recent skips
        self._recent = deque()  # times of the recent frames shown
        self._last_label = float("-inf")
        self._anchor()

    def _anchor(self) -> None:
        """Count playback's time from now at the frame shown."""
        self._start_frame = self.doc.frame
        self._start_time = self.clock()
        self._played = 0  # frames advanced since the anchor (not wrapped)

    def _played_frame(self) -> int:
        return (self._start_frame + self._played) % max(1, self.doc.n_frames)

    def advance(self) -> None:
        """One tick of playback: show the frame due by the clock, skipping those there was no time for."""
        n = self.doc.n_frames
        if n <= 1:
            if self.playing:
                self.toggle_play()
            return
        if self.doc.frame != self._played_frame():  # moved elsewhere meanwhile (a run followed): go on from there
            self._anchor()
        now = self.clock()
        due = int(round((now - self._start_time) * self.doc.fps))
        if due <= self._played:  # the frame due is shown already: never back, never twice
            self._show_rate(now)
            return
        skipped = due - self._played - 1
        self._played = due
        self.doc.set_frame(self._played_frame())
        self._shown += 1
        if skipped > 0:
            self._skipped += skipped
            self._skipping.append(now)
        self._recent.append(now)
        self._show_rate(now)

    def _show_rate(self, now: float | None = None) -> None:
        if not self.playing:
            self.rate_label.setText("")
            return
        now = self.clock() if now is None else now
        for q in (self._recent, self._skipping):
            while q and now - q[0] > self.RATE_WINDOW_S:
                q.popleft()
        if 0 <= now - self._last_label < 0.25:  # the label changes four times a second at most
            return
        self._last_label = now
        rate = self.rate
        fps = self.doc.fps
        if not np.isfinite(rate):
            self.rate_label.setText(f"playing at {fps:g} fps")
        else:
            skipping = ", skipping" if self._skipping else ""
            self.rate_label.setText(f"playing {rate:.1f} of {fps:g} fps{skipping}")

    # -- the document's changes ----------------------------------------------------------
    def refresh(self) -> None:
        n = self.doc.n_frames
        if n == 0 and self.playing:
            self.toggle_play()
        for w in (self.slider, self.spin):
            w.blockSignals(True)
            w.setRange(0, max(0, n - 1))
            w.setValue(self.doc.frame)
            w.setEnabled(n > 0)
            w.blockSignals(False)
        for b in (self.prev_button, self.play_button, self.next_button):
            b.setEnabled(n > 0)
        self.label.setText(f"/ {max(0, n - 1)}  ({self.doc.fps:g} fps)" if n else "")
