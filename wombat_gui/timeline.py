"""The timeline under the 3-D view: frame slider, jump-to box, step buttons and playback."""

from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QSlider, QSpinBox, QWidget


class Timeline(QWidget):
    """Frame slider, jump-to spin box, step buttons and play/pause at the sequence's fps."""

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        row = QHBoxLayout(self)
        row.setContentsMargins(6, 2, 6, 2)
        self.prev_button = QPushButton("◀")
        self.play_button = QPushButton("Play")
        self.next_button = QPushButton("▶")
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.spin = QSpinBox()
        self.label = QLabel()
        for b in (self.prev_button, self.play_button, self.next_button):
            b.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.prev_button.setToolTip("previous frame (Left)")
        self.next_button.setToolTip("next frame (Right)")
        self.play_button.setToolTip("play / pause (Space)")
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        for w in (self.prev_button, self.play_button, self.next_button):
            row.addWidget(w)
        row.addWidget(self.slider, 1)
        row.addWidget(QLabel("Frame"))
        row.addWidget(self.spin)
        row.addWidget(self.label)
        self.timer = QTimer(self)
        self.timer.timeout.connect(lambda: self.doc.next_frame(wrap=True))
        self.prev_button.clicked.connect(self.doc.prev_frame)
        self.next_button.clicked.connect(self.doc.next_frame)
        self.play_button.clicked.connect(self.toggle_play)
        self.slider.valueChanged.connect(self.doc.set_frame)
        self.spin.valueChanged.connect(self.doc.set_frame)
        document.project_changed.connect(self.refresh)
        document.frame_changed.connect(lambda _k: self.refresh())
        self.refresh()

    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def toggle_play(self) -> None:
        if self.playing:
            self.timer.stop()
        elif self.doc.n_frames > 1:
            self.timer.start(max(1, round(1000.0 / self.doc.fps)))
        self.play_button.setText("Pause" if self.playing else "Play")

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
