"""A whole tracking run: :func:`track`, the keyword form of :func:`core.app.run`.

The run itself — opening the volumes, initialising, adapting, tracking, saving as
it goes, resuming, rescuing the frames of a failed save — is the application
layer's (:mod:`core.app`); this module keeps the one-call form that scripts and
tests use, with the same arguments and behaviour.
"""

from __future__ import annotations

from typing import Callable

from core.app import ADAPTATIONS, DEFAULT_ADAPTATION, DEFAULT_START, START_MODES, RunSpec, run
from core.app.prepare import default_truth_path, frame_range
from core.app.execute import rescue_path
from core.model.body import Body
from core.tracking.params import FilterParams
from core.tracking.result import TrackResult

__all__ = ["ADAPTS", "INITS", "default_truth_path", "frame_range", "rescue_path", "track"]

#: The start modes and adaptations by name (:data:`core.app.START_MODES`, :data:`core.app.ADAPTATIONS`).
INITS = tuple(START_MODES)
ADAPTS = tuple(ADAPTATIONS)


def track(
    volumes,
    out,
    params: FilterParams = FilterParams(),
    body: Body | None = None,
    truth=None,
    init: str = DEFAULT_START,
    adapt: str = DEFAULT_ADAPTATION,
    gold: dict | None = None,
    start: int = 0,
    stop: int | None = None,
    resume: bool = False,
    save_every: int = 10,
    progress: Callable[[int, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    on_frame=None,
    clamp: bool = True,
) -> TrackResult:
    """Track frames ``start:stop`` of ``volumes`` and save the result to ``out`` as it goes.

    The arguments are those of :class:`core.app.RunSpec` (``out`` the result file; with
    ``resume`` an unfinished one is continued), and the callbacks those of
    :func:`core.app.execute`: ``progress(done, total)``, ``should_stop()``,
    ``on_frame(k, frame_result)``.
    """
    spec = RunSpec(
        volumes,
        out,
        params,
        body=body,
        truth=truth,
        init=init,
        adapt=adapt,
        gold=gold,
        start=start,
        stop=stop,
        resume=resume,
        save_every=save_every,
        clamp=clamp,
    )
    return run(spec, progress=progress, should_stop=should_stop, on_frame=on_frame)
