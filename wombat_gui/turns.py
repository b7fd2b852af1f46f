"""The window's costly jobs one per turn of the event loop (:data:`TURNS`): the Run plots' redraws, the
Filter panel's taking in of finished frames, the 3-D view's renders.

While a run is followed, a frame's take-in, the plots' redraw and the 3-D render fall due together;
run in one turn they stall the window for their sum. Given to :data:`TURNS`, each runs in a turn of
its own, with input and timers served in between, so the longest stall is the slowest job.
"""

from __future__ import annotations

import shiboken6
from PySide6.QtCore import QTimer


class OnePerTurn:
    """Runs the jobs given to it (the windows' costly redraws and take-ins) one per turn of the event loop.

    A job is a callable with the widget it belongs to (a job whose widget was deleted is dropped); one
    given again while it waits keeps its place. Each job runs from a 0 ms timer, and the timer, started
    again from within, waits for the loop's next pass: timers due (a 10 ms tick, the 3-D view's
    render) and input are served between two jobs, so the window's longest stall is its slowest job,
    not the sum of the jobs that fell due together.
    """

    def __init__(self):
        self._queue: list = []  # (owner, job)
        self._timer: QTimer | None = None

    def call(self, owner, job) -> None:
        """Run ``job()`` in a turn of its own (after the jobs waiting), unless it waits already."""
        if all(j != job for _o, j in self._queue):
            self._queue.append((owner, job))
        if self._timer is None:
            self._timer = QTimer()
            self._timer.setSingleShot(True)
            self._timer.setInterval(0)
            self._timer.timeout.connect(self._next)
        if not self._timer.isActive():
            self._timer.start()

    def cancel(self, job) -> None:
        """Drop ``job`` if it waits."""
        self._queue = [(o, j) for o, j in self._queue if j != job]

    def pending(self, job) -> bool:
        return any(j == job for _o, j in self._queue)

    def _next(self) -> None:
        while self._queue:
            owner, job = self._queue.pop(0)
            if shiboken6.isValid(owner):
                job()
                break
        if self._queue:
            self._timer.start()


#: The window's costly jobs, one per turn of the event loop.
TURNS = OnePerTurn()
