"""The truth's poses by inverse kinematics, solved for every frame in a background thread.

:class:`TruthPoses` holds one state per frame of the truth, for one body. A
worker thread (plain :mod:`threading`, no Qt) solves the frames in order of
their distance from the *focus* (the frame the document shows), each
warm-started from the nearest frame solved within :data:`WARM_REACH` frames, so
that stepping or playing through the sequence finds its poses already there.
A frame asked for before the worker reached it is solved at once in the asking
thread (:meth:`TruthPoses.get`), the same way, and the worker moves its focus
there.

The solver (:func:`core.model.ik.solve_ik`) poses its Jacobian batches with the
serial forward-kinematics kernel, compiled ``nogil``, but the rest is numpy on
small arrays and Python, so the worker holds the GIL most of the time. Every call
of the GUI thread into Qt or VTK gives the GIL up and must wait up to one switch
interval to get it back (0.005 s by default: a redraw of a few hundred calls
would take seconds), so while a worker runs the interval is lowered to
:data:`SWITCH_INTERVAL`, as during a filter run, and put back when the last
worker ends.

A warm start that ends further than :data:`core.model.ik.WARM_ACCEPT` metres from the truth
is solved again cold (random restarts): :func:`core.model.ik.solve_ik_warm`.
"""

from __future__ import annotations

import sys
import threading
import weakref

import numpy as np

#: frames a warm start reaches: a frame further than this from every solved frame is solved cold
WARM_REACH = 5

#: Python's thread switch interval while a worker runs, seconds
SWITCH_INTERVAL = 0.0005

_switch_lock = threading.Lock()
_switch_users = 0
_switch_saved: float | None = None


def _switch_enter() -> None:
    global _switch_users, _switch_saved
    with _switch_lock:
        if _switch_users == 0:
            _switch_saved = sys.getswitchinterval()
            sys.setswitchinterval(min(_switch_saved, SWITCH_INTERVAL))
        _switch_users += 1


def _switch_leave() -> None:
    global _switch_users
    with _switch_lock:
        _switch_users -= 1
        if _switch_users == 0 and _switch_saved is not None:
            if sys.getswitchinterval() == min(_switch_saved, SWITCH_INTERVAL):  # nobody else changed it since
                sys.setswitchinterval(_switch_saved)


#: owner (a document) -> its live TruthPoses: a new one for the same owner stops the one before
_LIVE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def solve_frame(body, joints, x0=None) -> np.ndarray:
    """The state of ``body`` whose evaluation points match ``joints`` (warm-started from ``x0`` if given)."""
    from core.model.ik import solve_ik_warm

    return solve_ik_warm(body, joints, x0).state


class TruthPoses:
    """The IK states of every truth frame for one body, filled in by a worker thread.

    Parameters
    ----------
    body : Body
        The model posed (immutable; shared with the document).
    joints : (T, J, 3) ndarray
        The truth's joints per frame; frames without a finite joint are skipped.
    focus : int
        The frame to start from; the worker goes outwards from it.
    start : bool
        Start the worker at once (``False``: solve on demand only, until :meth:`start`).
    owner : object, optional
        Whose poses these are (the document): a new ``TruthPoses`` of the same owner stops this one,
        however the owner dropped it.

    All methods may be called from any thread.
    """

    def __init__(self, body, joints, focus: int = 0, start: bool = True, owner=None):
        self.body = body
        self._joints = np.asarray(joints, dtype=float)
        self._states: dict[int, np.ndarray] = {}
        self._lock = threading.Lock()
        self._stop = False
        self._focus = int(focus)
        self._busy: set[int] = set()  # frames being solved now (by any thread)
        n = len(self._joints)
        self._todo = {k for k in range(n) if np.isfinite(self._joints[k]).any()}
        self._thread: threading.Thread | None = None
        self._thread_done = False
        if owner is not None:
            previous = _LIVE.get(owner)
            if previous is not None:
                previous.stop(wait=False)
            _LIVE[owner] = self
        if start:
            self.start()

    # -- lifecycle -------------------------------------------------------------
    def start(self) -> None:
        """Start the worker (once; nothing happens after :meth:`stop`)."""
        with self._lock:
            if self._thread is not None or self._stop:
                return
            self._thread_done = False
            self._thread = threading.Thread(target=self._work, name="wombat-truth-ik", daemon=True)
            _switch_enter()
            self._thread.start()

    def stop(self, wait: bool = True, timeout: float | None = 10.0) -> None:
        """Stop the worker after the frame it is solving; with ``wait``, until it has ended."""
        with self._lock:
            self._stop = True
            thread = self._thread
        if wait and thread is not None and thread is not threading.current_thread():
            thread.join(timeout)

    @property
    def running(self) -> bool:
        """The worker is alive (it ends when every frame is solved or on :meth:`stop`)."""
        t = self._thread
        return t is not None and t.is_alive()

    @property
    def stopped(self) -> bool:
        return self._stop

    def clear(self) -> None:
        """Forget every solved frame (the worker, if running, solves them again)."""
        with self._lock:
            self._states.clear()
            n = len(self._joints)
            self._todo = {k for k in range(n) if np.isfinite(self._joints[k]).any()}
            restart = self._thread is not None and self._thread_done and not self._stop
            if restart:
                self._thread = None
        if restart:
            self.start()

    # -- reads -------------------------------------------------------------------
    def __contains__(self, k) -> bool:
        with self._lock:
            return int(k) in self._states

    def __len__(self) -> int:
        with self._lock:
            return len(self._states)

    @property
    def n_frames(self) -> int:
        return len(self._joints)

    def solved(self) -> list[int]:
        """The frames solved so far, sorted."""
        with self._lock:
            return sorted(self._states)

    def peek(self, k: int) -> np.ndarray | None:
        """The state of frame ``k`` if solved already, else ``None`` (never solves)."""
        with self._lock:
            s = self._states.get(int(k))
        return None if s is None else s.copy()

    def set_focus(self, k: int) -> None:
        """Solve outwards from frame ``k`` from now on."""
        with self._lock:
            self._focus = int(k)

    def get(self, k: int, joints=None) -> np.ndarray:
        """The state of frame ``k``: the stored one, else solved now in this thread (and stored).

        ``joints`` (J, 3) replaces the stored truth of frame ``k`` for the solve (the document passes
        the joints it shows).
        """
        k = int(k)
        with self._lock:
            self._focus = k
            s = self._states.get(k)
            if s is not None:
                return s.copy()
            x0 = self._warm_start(k)
            self._busy.add(k)
        try:
            target = self._joints[k] if joints is None else np.asarray(joints, dtype=float)
            state = solve_frame(self.body, target, x0)
        finally:
            with self._lock:
                self._busy.discard(k)
        with self._lock:
            self._states.setdefault(k, state)
            self._todo.discard(k)
            return self._states[k].copy()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until the worker has ended (every frame solved, or stopped); ``False`` on timeout."""
        t = self._thread
        if t is None:
            return not self._todo
        t.join(timeout)
        return not t.is_alive()

    # -- the worker ----------------------------------------------------------------
    def _warm_start(self, k: int):
        """The state of the solved frame nearest ``k`` within :data:`WARM_REACH` (lock held)."""
        near = min(self._states, key=lambda j: (abs(j - k), j), default=None)
        if near is None or abs(near - k) > WARM_REACH:
            return None
        return self._states[near]

    def _next(self):
        """The frame to solve next and its warm start, or ``None`` when done or stopped (lock held)."""
        todo = self._todo - self._busy - self._states.keys()
        if self._stop or not todo:
            return None
        f = self._focus
        k = min(todo, key=lambda j: (abs(j - f), j))
        return k, self._warm_start(k)

    def _work(self) -> None:
        try:  # the switch interval was lowered by start()
            self._solve_all()
        finally:
            _switch_leave()

    def _solve_all(self) -> None:
        while True:
            with self._lock:
                job = self._next()
                if job is None:
                    self._thread_done = True
                    return
                k, x0 = job
                self._busy.add(k)
            try:
                state = solve_frame(self.body, self._joints[k], x0)
            except Exception:  # noqa: BLE001 - a frame IK cannot fit is solved on demand (and reported) later
                state = None
            with self._lock:
                self._busy.discard(k)
                self._todo.discard(k)
                if state is not None and not self._stop:
                    self._states.setdefault(k, state)


def replace(cache) -> dict:
    """Stop ``cache`` if it is a :class:`TruthPoses` (a project closed or replaced); an empty cache."""
    if isinstance(cache, TruthPoses):
        cache.stop()
    return {}
