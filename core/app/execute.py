"""Tracking a prepared run into a sink: the result file, a copy in memory, or both.

:func:`execute` runs the filter over the frames of a :class:`~core.app.prepare.Prepared`
run and hands every finished frame to a **sink**. :func:`run` is the whole
run of a :class:`~core.app.spec.RunSpec`: open the volumes, open the sink (which
says what it holds of the run already), :func:`~core.app.prepare.prepare`,
:func:`execute`. Every front end (the workbench's runs, ``wombat track``,
sweeps, benchmarks) calls :func:`run`.

**The result file** (:class:`ResultFile`). Its folder is created and checked
writable before any work (:func:`core.tracking.result.prepare_output`). The
result is saved atomically every ``save_every`` frames, at the end, and when
the run is left by an exception (Ctrl-C, an error in a callback): the file
always holds every frame finished, except after a hard kill, which loses at
most the frames since the last save. A save that fails stops the run with
:class:`~core.errors.ResultFileError` naming the file: the frames tracked are
then written to a rescue file in the system's temporary folder (named in the
message; move it to the result's name and resume), and the result file keeps
what its last save wrote. Each saved frame carries the random state after it,
so a resumed run goes on bit for bit.

**In memory** (:class:`MemorySink`): a copy of the frames as they come, safe
to read from another thread (:meth:`MemorySink.snapshot`) — the workbench's live
views, and tests. :class:`Tee` hands the frames to several sinks in turn.
"""

from __future__ import annotations

import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from core.app.prepare import Prepared, open_volumes, prepare
from core.app.spec import RunSpec
from core.errors import ResultFileError
from core.tracking.result import TrackResult, prepare_output


class Sink:
    """Where a run's frames go; every method may be left as it is (nothing).

    The calls, in order: :meth:`open` before the run is prepared, :meth:`start`
    before the first frame, :meth:`add` after each frame (``result`` holds it
    already), then :meth:`end` once the run is through, or :meth:`abort` when it
    is left by an exception (which is raised again after).
    """

    def open(self, spec: RunSpec) -> TrackResult | None:
        """Get ready for ``spec``'s run; returns what the sink holds of it already (to resume), or ``None``."""
        return None

    def start(self, prepared: Prepared) -> None:
        """Before the first frame."""

    def add(self, result: TrackResult, frame: int, r) -> None:
        """After frame ``frame`` (its :class:`~core.tracking.tracker.FrameResult` ``r``) was appended to ``result``."""

    def end(self, result: TrackResult) -> None:
        """The run is through (``result.meta["finished"]`` says whether it tracked its whole range)."""

    def abort(self, result: TrackResult, exc: BaseException) -> None:
        """The run is left by ``exc``: keep what can be kept, raise nothing."""


class _SaveFailed(ResultFileError):
    """A save during a run failed (the message says where the frames went)."""


def rescue_path(out) -> Path:
    """Where the frames of a run whose result ``out`` cannot be saved go: the system's temporary folder."""
    out = Path(out)
    return Path(tempfile.gettempdir()) / f"{out.stem}.rescued-{time.strftime('%Y%m%d-%H%M%S')}{out.suffix or '.npz'}"


def _save_failed(result: TrackResult, out: Path, exc: ResultFileError, saved: int) -> _SaveFailed:
    """The error of a failed save, after writing ``result`` to a rescue file (if that can be written)."""
    kept = f"{out} keeps the {saved} frames of its last save" if saved else f"{out} was not written"
    try:
        rescue = rescue_path(out)
        result.save(rescue)
    except (ResultFileError, OSError):
        return _SaveFailed(
            f"cannot save the result ({exc.reason}); {kept}, and no rescue copy could be written either", out
        )
    return _SaveFailed(
        f"cannot save the result ({exc.reason}); the {len(result)} frames tracked so far were "
        f"written to {rescue} instead ({kept}): move it to {out.name} and resume the run",
        out,
    )


class ResultFile(Sink):
    """The run's result file: saved every ``save_every`` frames, at the end and when the run is left.

    :meth:`open` creates the file's folder and checks it writable
    (:func:`~core.tracking.result.prepare_output`) and, when the run resumes,
    loads the unfinished result. See the module's docstring for failed saves.
    """

    def __init__(self, path, save_every: int = 10):
        self.path = Path(path)
        self.save_every = int(save_every)
        self.saved = 0  # frames the file holds
        self._opened = False
        self._added = 0

    def open(self, spec: RunSpec) -> TrackResult | None:
        self.path = prepare_output(self.path)
        self._opened = True
        if spec.resume and self.path.is_file():
            return TrackResult.load(self.path)
        return None

    def start(self, prepared: Prepared) -> None:
        if not self._opened:
            self.path = prepare_output(self.path)
            self._opened = True
        self.saved = len(prepared.result) if prepared.resumed else 0
        self._added = 0

    def save(self, result: TrackResult) -> None:
        """Write ``result`` (atomically); a failure raises the error of a failed save, after the rescue."""
        out = self.path
        try:
            try:
                result.save(out)
            except ResultFileError:
                out.parent.mkdir(parents=True, exist_ok=True)  # the folder was removed: once more
                result.save(out)
        except (ResultFileError, OSError) as exc:
            if not isinstance(exc, ResultFileError):
                exc = ResultFileError(exc.strerror or str(exc), out)
            raise _save_failed(result, out, exc, self.saved) from None
        self.saved = len(result)

    def add(self, result: TrackResult, frame: int, r) -> None:
        self._added += 1
        if self._added % self.save_every == 0:
            self.save(result)

    def end(self, result: TrackResult) -> None:
        self.save(result)

    def abort(self, result: TrackResult, exc: BaseException) -> None:
        # left by Ctrl-C or a callback's error: keep every frame finished (each one is whole,
        # with the random state after it, so the run resumes bit for bit)
        if isinstance(exc, _SaveFailed) or len(result) <= self.saved:
            return
        try:
            result.save(self.path)
        except (ResultFileError, OSError):
            pass  # the error that ended the run is the one to report


class MemorySink(Sink):
    """A copy of the run's result as the frames come, safe to read from any thread.

    It starts as the prepared result (a resumed run's frames, or none) with
    ``meta`` (extra keys, e.g. ``{"live": True}``) added; :attr:`body` is the
    model tracked with and :attr:`total` the frames the run will hold, once
    the run has started.
    """

    def __init__(self, meta: dict | None = None):
        self.extra = dict(meta or {})
        self.body = None
        self.total = 0
        self._lock = threading.Lock()
        self._result: TrackResult | None = None

    def start(self, prepared: Prepared) -> None:
        res = prepared.result
        with self._lock:
            self.body, self.total = prepared.body, prepared.total
            self._result = replace(res, meta={**res.meta, **self.extra})

    def add(self, result: TrackResult, frame: int, r) -> None:
        with self._lock:
            if len(self._result) == 0:
                self._result.diagnostics = np.zeros((0,) + r.diagnostics.shape)
            self._result.append(frame, r)

    @property
    def done(self) -> int:
        """Frames the copy holds."""
        with self._lock:
            return 0 if self._result is None else len(self._result)

    def snapshot(self) -> TrackResult | None:
        """The frames so far, as a result of their own (``None`` before the first frame)."""
        with self._lock:
            # append() replaces the arrays, never writes into them: sharing them is safe
            if self._result is None or len(self._result) == 0:
                return None
            return replace(self._result, meta=dict(self._result.meta))


class Tee(Sink):
    """Several sinks, each called in turn; :meth:`open` returns the first that holds something."""

    def __init__(self, *sinks: Sink):
        self.sinks = sinks

    def open(self, spec: RunSpec) -> TrackResult | None:
        held = [s.open(spec) for s in self.sinks]
        return next((h for h in held if h is not None), None)

    def start(self, prepared: Prepared) -> None:
        for s in self.sinks:
            s.start(prepared)

    def add(self, result: TrackResult, frame: int, r) -> None:
        for s in self.sinks:
            s.add(result, frame, r)

    def end(self, result: TrackResult) -> None:
        for s in self.sinks:
            s.end(result)

    def abort(self, result: TrackResult, exc: BaseException) -> None:
        for s in self.sinks:
            s.abort(result, exc)


def execute(
    prepared: Prepared,
    sink: Sink | None = None,
    progress: Callable[[int, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    on_frame=None,
) -> TrackResult:
    """Track the frames of ``prepared`` into ``sink`` (default: none; the result is returned either way).

    ``progress(done, total)`` and ``on_frame(k, frame_result)`` after each frame (after the sink
    took it); ``should_stop()`` is asked between frames. ``result.meta["finished"]`` says whether
    the whole range was tracked.
    """
    from core.tracking.tracker import CONFIDENCE_WINDOW, Tracker

    sink = Sink() if sink is None else sink
    spec, frames = prepared.spec, prepared.volumes.frames
    result = prepared.result
    tracker = Tracker(prepared.body, frames.voxel_size, spec.params, fps=frames.fps)
    if prepared.resumed:
        # continue the random stream where the interrupted run left it: bit for bit the same result
        tracker.rng.bit_generator.state = prepared.rng_state
        tracker.reference_shares = dict(prepared.reference_shares)
        tracker.recent_weights = [float(w) for w in result.weights[-CONFIDENCE_WINDOW:]]
        ref = result.meta.get("confidence_reference")
        tracker.confidence_reference = None if ref is None else np.asarray(ref, dtype=float)
    total = prepared.total
    sink.start(prepared)

    def keep(k, r):
        if len(result) == 0:
            result.diagnostics = np.zeros((0,) + r.diagnostics.shape)
        result.append(k, r)
        result.meta["rng_state"] = tracker.rng.bit_generator.state
        if tracker.reference_shares:
            result.meta["recovery_reference"] = dict(tracker.reference_shares)
        if tracker.confidence_reference is not None:
            result.meta["confidence_reference"] = [float(x) for x in tracker.confidence_reference]
        sink.add(result, k, r)
        if progress is not None:
            progress(len(result), total)
        if on_frame is not None:
            on_frame(k, r)

    try:
        tracker.run(
            frames,
            prepared.state,
            indices=prepared.todo,
            on_frame=keep,
            should_stop=should_stop,
            before=prepared.before,
        )
    except BaseException as exc:
        sink.abort(result, exc)
        raise
    result.meta["finished"] = len(result) == prepared.stop - prepared.start
    sink.end(result)
    return result


def run(
    spec: RunSpec,
    sink: Sink | None = None,
    progress: Callable[[int, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    on_frame=None,
) -> TrackResult:
    """The whole run of ``spec``: open the volumes, open the sink, prepare, execute.

    The sink defaults to the result file ``spec.out`` (:class:`ResultFile`, saved every
    ``spec.save_every`` frames); a spec without ``out`` runs into memory only. The order of
    the checks: the names (when ``spec`` was made), the volumes and the frame range, the
    output, a resumed run's parameters, then the truth.
    """
    if sink is None:
        sink = Sink() if spec.out is None else ResultFile(spec.out, spec.save_every)
    with open_volumes(spec) as volumes:
        previous = sink.open(spec)
        prepared = prepare(spec, previous=previous, volumes=volumes)
        return execute(prepared, sink, progress=progress, should_stop=should_stop, on_frame=on_frame)
