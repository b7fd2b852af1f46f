"""The application layer: what every front end (the workbench, ``wombat track``, sweeps, benchmarks) calls.

A run is described once, by a frozen :class:`RunSpec` (volumes, frames, start,
adaptation, parameters, output, resume), checked when it is made.
:func:`prepare` makes it ready without tracking or writing anything (the
model adapted, the first pose, the result's metadata); :func:`execute` tracks
it into a sink (:class:`ResultFile`, :class:`MemorySink`, several at once with
:class:`Tee`); :func:`run` does both for a spec. How a run starts and how
the model is adapted are registries (:data:`START_MODES`, :data:`ADAPTATIONS`):
a new way is one entry there, and the command line and the workbench offer it.

::

    from core.app import RunSpec, run
    result = run(RunSpec("projects/demo/scene", "out/r.npz", preset("wombat"), stop=10))
"""

from core.app.execute import MemorySink, ResultFile, Sink, Tee, execute, rescue_path, run
from core.app.modes import (
    ADAPTATIONS,
    DEFAULT_ADAPTATION,
    DEFAULT_START,
    START_MODES,
    Adaptation,
    StartMode,
    best_available_start,
)
from core.app.prepare import Prepared, Volumes, default_truth_path, frame_range, open_volumes, prepare
from core.app.results import gold_result, poses_result
from core.app.spec import RunSpec

__all__ = [
    "ADAPTATIONS",
    "Adaptation",
    "DEFAULT_ADAPTATION",
    "DEFAULT_START",
    "MemorySink",
    "Prepared",
    "ResultFile",
    "RunSpec",
    "START_MODES",
    "Sink",
    "StartMode",
    "Tee",
    "Volumes",
    "best_available_start",
    "default_truth_path",
    "execute",
    "frame_range",
    "gold_result",
    "open_volumes",
    "poses_result",
    "prepare",
    "rescue_path",
    "run",
]
