"""Filter runs made from the workbench, headless (thesis A.3.1).

Three pieces the workbench's Filter panel is a thin view over, each usable and
tested without Qt:

* **The parameter schema.** :func:`parameter_groups` lists the filter's
  parameters in the thesis's groups (rasterisation, weighting, partitioning,
  annealing, plus the transition between frames), generated from the fields of
  the frozen dataclasses of :mod:`core.tracking.params` and their declarations
  there (:data:`~core.tracking.params.PARAMETERS`: label, unit, help, choices):
  a field added there appears in the panel with no change here. :func:`with_value` changes one
  field and validates the whole set (``ValueError`` with the dataclass's own
  message), so a view can refuse a value and keep the last valid parameters.
* **A run's bookkeeping.** :class:`FilterRun` names a new run of a project,
  runs it (:func:`core.app.run`) over a frame range in the calling
  thread (the workbench calls :meth:`FilterRun.execute` from a worker thread),
  keeps a thread-safe copy of the frames finished so far for the live views
  (:meth:`FilterRun.snapshot`), can be cancelled between frames, and on
  :meth:`FilterRun.finish` records the run, with its parameters, in the project
  (which is saved). A cancelled run keeps the frames it finished.
  :meth:`FilterRun.register` enters the run in the project as it starts (the
  workbench does so): if the program dies during the run, the project still
  lists it, unfinished, and ``wombat track PROJECT --resume --name NAME``
  continues it.
* **Comparison.** :func:`run_errors` and :func:`comparison_rows` evaluate runs
  against the truth with :func:`core.evaluate.joints.error_table` (the raw
  error) and :func:`run_protocol` with the evaluation protocol
  (:func:`core.evaluate.protocol.evaluate_run`: corrected and aligned errors,
  seconds lost; never joint angles);
  :func:`layer_series` and :func:`sequence_series` are the arrays the live plots
  draw (thesis figs. 5.2, 5.6, 5.7).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, fields, replace

import numpy as np

from core.app import DEFAULT_ADAPTATION, MemorySink, ResultFile, RunSpec, Tee, best_available_start, run
from core.tracking.apf import DIAGNOSTICS
from core.tracking.params import GROUP_TITLES, PARAMETERS, FilterParams
from core.tracking.result import TrackResult

# -- the parameter schema ------------------------------------------------------------------

#: The groups of the panel, in order: (key, title). ``rasterisation`` is not a field of
#: :class:`FilterParams` (the model is rasterised at the observation's voxel size); the
#: others are its fields, in the order the thesis's workbench shows them.
GROUPS = (
    ("rasterisation", "Rasterisation"),
    *((g, GROUP_TITLES[g]) for g in ("weighting", "partitioning", "annealing", "transition")),
)


@dataclass(frozen=True)
class Field:
    """One parameter as a view shows it.

    ``kind`` is ``"int"``, ``"float"``, ``"bool"``, ``"choice"`` (one of
    ``choices``), ``"text"`` (a tuple field edited as text, see
    :func:`text_value`) or ``"info"`` (read only). ``label`` (with the unit),
    ``choices`` and ``tip`` come from the field's declaration,
    :data:`core.tracking.params.PARAMETERS`.
    """

    group: str
    name: str
    label: str
    kind: str
    value: object
    choices: tuple = ()
    tip: str = ""


def _kind(param, value) -> str:
    if param is not None and param.choices:
        return "choice"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, tuple) or value is None:
        return "text"
    return "info"


def field_text(value) -> str:
    """A tuple field as editable text: partitions ``"root; hip_l knee_l"``, numbers ``"1, 2, 3"``, ``""`` for none."""
    if value is None or value == ():
        return ""
    if all(isinstance(v, (tuple, list)) for v in value):
        return "; ".join(" ".join(str(n) for n in p) for p in value)
    return ", ".join(f"{float(v):g}" for v in value)


def text_value(group: str, name: str, text: str):
    """The value of a tuple field from its text (:func:`field_text`'s inverse)."""
    text = str(text).strip()
    if name == "partitions":
        return tuple(tuple(p.replace(",", " ").split()) for p in text.split(";") if p.strip())
    if not text or text.lower() == "none":
        return None
    try:
        return tuple(float(v) for v in text.replace(";", ",").split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{name} must be numbers separated by commas, got {text!r}") from None


def parameter_groups(params: FilterParams, voxel_size: float | None = None) -> list[tuple[str, str, list[Field]]]:
    """``[(key, title, [Field, ...]), ...]`` for :data:`GROUPS`, generated from ``params``'s dataclasses.

    ``voxel_size`` (metres, the observation's) fills the rasterisation group,
    which is read only: the model is rasterised at the volumes' voxel size.
    """
    vs = "–" if voxel_size is None else f"{voxel_size * 100:g} cm"
    groups = [
        (
            "rasterisation",
            "Rasterisation",
            [
                Field(
                    "rasterisation",
                    "voxel_size",
                    "voxel size",
                    "info",
                    vs,
                    tip="The model's parts are rasterised at the volumes' voxel size (set when the scene was made).",
                )
            ],
        )
    ]
    titles = dict(GROUPS)
    for f in fields(params):
        sub = getattr(params, f.name)
        declared = PARAMETERS.get(f.name, {})
        items = []
        for g in fields(sub):
            value, param = getattr(sub, g.name), declared.get(g.name)
            kind = _kind(param, value)
            label = param.title(g.name) if param is not None else g.name.replace("_", " ")
            tip = param.help.replace("``", "") if param is not None else ""
            items.append(
                Field(
                    f.name,
                    g.name,
                    label,
                    kind,
                    field_text(value) if kind == "text" else value,
                    param.choices if param is not None else (),
                    tip,
                )
            )
        groups.append((f.name, titles.get(f.name, f.name.capitalize()), items))
    order = [k for k, _ in GROUPS]
    groups.sort(key=lambda g: order.index(g[0]) if g[0] in order else len(order))
    return groups


def with_value(params: FilterParams, group: str, name: str, value) -> FilterParams:
    """``params`` with one field changed, validated; ``ValueError`` (the field's message) when invalid.

    Text of a tuple field is parsed with :func:`text_value`; a whole number given
    to a float field is taken as a float.
    """
    sub = getattr(params, group, None)
    if sub is None or name not in {f.name for f in fields(sub)}:
        raise ValueError(f"no parameter {group}.{name}")
    current = getattr(sub, name)
    if isinstance(value, str) and (isinstance(current, tuple) or current is None):
        value = text_value(group, name, value)
    elif isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    try:
        return replace(params, **{group: replace(sub, **{name: value})})
    except TypeError as exc:  # e.g. a comparison of a str with a number inside a check
        raise ValueError(f"{name}: {exc}") from None


# -- a run ------------------------------------------------------------------------------------


def default_init(project, truth, start: int) -> str:
    """How a run from ``start`` starts by default, the best available (:func:`core.app.best_available_start`):
    a gold pose there, else the truth (IK), else the rest pose."""
    return best_available_start(int(start), truth, None if project is None else project.gold_states())


class FilterRun:
    """One tracking run of a project over frames ``start:stop`` (bookkeeping; no Qt).

    Create it in the thread that owns the project, call :meth:`execute` in any
    thread (it blocks until the run ends), read :meth:`snapshot` and
    :attr:`done` from any thread while it runs, :meth:`cancel` from any thread,
    and call :meth:`finish` back in the project's thread once :meth:`execute`
    returned. The run itself is :func:`core.app.run` of :attr:`spec` (checked
    when the job is made) into the project's run file and a live copy.

    Parameters
    ----------
    project : Project
        A project with a file (the run is stored in its ``runs/`` folder).
    params : FilterParams
    start, stop : int
        The frame range, ``stop`` exclusive (``None``: to the end).
    init : str, optional
        A start mode of :data:`core.app.START_MODES` (default: :func:`default_init`).
    adapt : bool, optional
        Adapt the segment lengths to the truth's first frame (default: when there is truth).
    truth : MotionData, optional
        The project's truth joints (for ``init`` and ``adapt`` and the display model).
    name : str, optional
        Run name (default: the next free ``run-NNN``).
    threads : int, optional
        Threads of the parallel kernels in the thread that calls :meth:`execute`
        (default: numba's, all cores). The workbench leaves one core to the window.
    """

    def __init__(
        self,
        project,
        params: FilterParams,
        start: int = 0,
        stop: int | None = None,
        init: str | None = None,
        adapt: bool | None = None,
        truth=None,
        name: str | None = None,
        threads: int | None = None,
    ):
        if project is None:
            raise ValueError("no project is open")
        self.project, self.truth = project, truth
        start = int(start)
        init = default_init(project, truth, start) if init is None else init
        self.adapt = (truth is not None) if adapt is None else bool(adapt)
        spec = RunSpec(
            project.resolve(project.volumes),
            None,
            params,
            body=project.body(),
            truth=project.resolve(project.truth),
            init=init,
            adapt=DEFAULT_ADAPTATION if self.adapt else "none",
            gold=project.gold_states(),
            start=start,
            stop=stop,
        )
        if spec.stop is not None and spec.stop <= spec.start:
            raise ValueError(f"the frame range {spec.start} to {spec.stop - 1} is empty")
        # the project's truth, not a scene's truth.npz beside the volumes, is what the workbench offers
        if spec.start_mode.needs_truth and truth is None:
            raise ValueError("the project has no truth to start from: start from a gold pose or the rest pose")
        if spec.adaptation.needs_truth and truth is None:
            raise ValueError("the project has no truth to adapt the model to")
        self.threads = None if threads is None else max(1, int(threads))
        self.name, self.path = project.new_run_path(name)
        self.spec = replace(spec, out=self.path)
        self.status = "ready"  # ready, running, finished, cancelled, failed
        self.error: str | None = None
        self.result: TrackResult | None = None
        self.started: float | None = None  # time.perf_counter() when execute() began
        self.ended: float | None = None
        self.registered = False  # entered in the project as it starts (register())
        self._cancel = threading.Event()
        self._live = MemorySink({"live": True})

    # -- the run's settings (its spec) ----------------------------------------------------
    params = property(lambda self: self.spec.params)
    start = property(lambda self: self.spec.start)
    stop = property(lambda self: self.spec.stop)
    init = property(lambda self: self.spec.init)
    truth_path = property(lambda self: self.spec.truth)
    gold = property(lambda self: self.spec.gold)
    base_body = property(lambda self: self.spec.body)

    @property
    def volumes(self):
        return self.spec.volumes

    @volumes.setter
    def volumes(self, path) -> None:
        self.spec = replace(self.spec, volumes=path)

    @property
    def body(self):
        """The model tracked with (adapted), once :meth:`execute` has prepared the run; ``None`` before."""
        return self._live.body

    @property
    def total(self) -> int:
        """Frames to track (known once :meth:`execute` has prepared the run)."""
        return self._live.total

    def register(self) -> None:
        """Enter the run in the project as it starts (``"status": "running"``, saved at once), in the
        project's thread before :meth:`execute`; :meth:`finish` then marks it ended (or removes it)."""
        self.project.start_run(
            self.name, self.path, self.params, self.start, self.stop, init=self.init, adapt=self.spec.adapt
        )
        self.registered = True

    # -- from any thread -------------------------------------------------------------
    def cancel(self) -> None:
        """Ask the run to stop after the frame it is tracking (it keeps the frames finished)."""
        self._cancel.set()

    @property
    def cancel_requested(self) -> bool:
        return self._cancel.is_set()

    @property
    def running(self) -> bool:
        return self.status == "running"

    @property
    def done(self) -> int:
        """Frames finished so far."""
        return self._live.done

    def snapshot(self) -> TrackResult | None:
        """The frames finished so far, as a result of their own (``None`` before the first frame)."""
        return self._live.snapshot()

    def frames_per_second(self) -> float:
        """The run's speed so far as :func:`frames_per_second` defines it (``0.0`` before its first frame)."""
        return frames_per_second(self.snapshot()) or 0.0

    def elapsed(self) -> float:
        """Seconds of wall time since :meth:`execute` began, preparation included (``0.0`` before)."""
        if self.started is None:
            return 0.0
        return (self.ended if self.ended is not None else time.perf_counter()) - self.started

    # -- in the worker ---------------------------------------------------------------------
    def execute(self, on_frame=None) -> TrackResult | None:
        """Track the frames (blocks); ``on_frame(k)`` after each finished frame, in this thread.

        Never raises for a failed run: :attr:`status` becomes ``"failed"`` and
        :attr:`error` holds the message.
        """
        from core.errors import WombatError

        self.status, self.started = "running", time.perf_counter()
        try:
            if self.threads is not None:
                import numba

                numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))  # this thread's
            sink = Tee(ResultFile(self.path, self.spec.save_every), self._live)
            frame_done = None if on_frame is None else (lambda k, r: on_frame(int(k)))
            self.result = run(self.spec, sink, on_frame=frame_done, should_stop=self._cancel.is_set)
            self.status = "cancelled" if self._cancel.is_set() and len(self.result) < self.total else "finished"
        except (WombatError, ValueError, OSError) as exc:
            self.status, self.error = "failed", str(exc)
        except Exception as exc:  # noqa: BLE001 - a worker must report, not die silently
            self.status, self.error = "failed", f"{exc.__class__.__name__}: {exc}"
        finally:
            self.ended = time.perf_counter()
        return self.result

    # -- back in the project's thread ---------------------------------------------------------
    def finish(self, note: str = "") -> TrackResult | None:
        """Record the run in the project (which is saved) and return its result.

        A run that tracked its whole range is marked ``"finished"``; a cancelled
        (or failed) one is recorded with the frames it finished, as ``"stopped"``;
        a run that finished no frame (or failed before the first) is not recorded
        (a registered entry is removed), and its file is removed. ``None`` then.
        """
        if self.status == "running":
            raise RuntimeError("the run is still going")
        result = self.result
        if result is None or len(result) == 0:
            registered = self.registered and self.project.run_entry(self.name) is not None
            if self.path.is_file() and (registered or self.project.run_entry(self.name) is None):
                self.path.unlink()
            if registered:
                self.project.remove_run(self.name)
            return None
        elapsed = (self.ended or time.perf_counter()) - (self.started or 0.0)
        text = note or (
            f"{self.status}: frames {int(result.frames[0])}-{int(result.frames[-1])}, "
            f"{len(result)} of {self.total}, {elapsed:.1f} s"
        )
        if self.project.run_entry(self.name) is None:
            self.project.add_run(self.name, self.path, self.params, note=text)
        status = "finished" if self.status == "finished" and result.meta.get("finished", True) else "stopped"
        self.project.end_run(self.name, status, note=text, tracked=len(result))
        return result


# -- comparison and plot data ---------------------------------------------------------------------


def frames_per_second(result: TrackResult | None) -> float | None:
    """How fast a run tracks: frames tracked per second of tracking time, ``None`` without frames.

    The tracking time is the sum of the frames' own wall times (``result.seconds``:
    the filter's search of each frame), so preparing the run (opening the volumes,
    placing the first pose, adapting and rasterising the model, compiling the
    kernels on a first run) and writing the file are not counted: the figure
    compares runs of different lengths and parameters, a 5-frame run with a
    60-frame one. The workbench's status line and its table of runs both show
    this figure.
    """
    if result is None or len(result) == 0:
        return None
    seconds = float(np.sum(result.seconds))
    return len(result) / seconds if seconds > 0 else None


#: What the table of runs says of a run, from its project entry (:func:`run_status`).
RUN_STATES = ("running", "finished", "stopped", "failed")


def run_status(entry: dict | None, running: bool = False) -> str | None:
    """A run's state for the table: ``running`` (``running``: the run going in this program), else its
    project entry's status — ``failed`` for a run that stopped on an error, as its note records;
    ``None`` without an entry."""
    from core.project.file import run_status as entry_status

    if running:
        return "running"
    if entry is None:
        return None
    status = entry_status(entry)
    if status == "stopped" and str(entry.get("note", "")).startswith("failed"):
        return "failed"
    return status


#: Seconds at a run's start on which the table's corrected error fits its offsets (``evaluate_run``'s default).
CALIBRATION_S = 1.0

#: Columns of :func:`comparison_rows`: (key, header).
COMPARISON_COLUMNS = (
    ("name", "run"),
    ("status", "status"),
    ("frames", "frames"),
    ("mean_cm", "raw mean (cm)"),
    ("p95_cm", "p95 (cm)"),
    ("max_cm", "max (cm)"),
    ("corrected_cm", "corrected (cm)"),
    ("aligned_cm", "aligned (cm)"),
    ("lost_s", "lost (s)"),
    ("seconds", "time (s)"),
    ("fps", "frames/s"),
    ("particles", "particles"),
    ("layers", "layers"),
    ("survival", "α"),
    ("diffusion", "diffusion"),
    ("scheme", "partitions"),
    ("seed", "seed"),
)


#: What each error column of :data:`COMPARISON_COLUMNS` means, one sentence each (the headers' tooltips).
COLUMN_TIPS = {
    "mean_cm": "Raw error: the mean distance between the tracked and the true joints over every frame and joint.",
    "p95_cm": "Raw error: the 95th percentile of the distances between the tracked and the true joints.",
    "max_cm": "Raw error: the largest distance between a tracked and a true joint.",
    "corrected_cm": (
        "Corrected error: the mean distance after one constant offset per joint in its segment's frame, "
        f"fitted on the run's first {CALIBRATION_S:g} s and not scored there (definition taken apart from tracking)."
    ),
    "aligned_cm": (
        "Aligned error: the mean distance after moving the tracked joints rigidly onto the truth in each frame "
        "(the error of the pose's shape, wherever it stands)."
    ),
    "lost_s": "Seconds with some joint lost: more than 15 cm off for longer than 1/3 s.",
}


def _padded_truth(result: TrackResult, truth) -> np.ndarray:
    """The truth's joints indexed by frame number up to the run's last frame (NaN past the truth's end)."""
    n = max(int(np.max(result.frames)) + 1, truth.n_frames)
    t = np.full((n, *truth.positions.shape[1:]), np.nan)
    t[: truth.n_frames] = truth.positions
    return t


#: The keys of :func:`run_protocol`'s figures, columns of :data:`COMPARISON_COLUMNS`.
PROTOCOL_KEYS = ("corrected_cm", "aligned_cm", "lost_s")


def run_protocol(result: TrackResult, truth, body, calibration_s: float = CALIBRATION_S) -> tuple[dict, dict]:
    """The protocol's figures of a run for the table: ``corrected_cm``, ``aligned_cm`` (overall means) and
    ``lost_s`` (seconds with some joint lost), and for each figure that is ``None`` the reason.

    :func:`core.evaluate.protocol.evaluate_run` without angles, on ``body`` (the run's own model) at the
    truth's frame rate; frames past the truth's end count as unknown.

    Returns
    -------
    figures, notes : dict, dict
        ``{key: value or None}`` and ``{key: why it is None}``.
    """
    from core.evaluate.protocol import evaluate_run

    keys = PROTOCOL_KEYS
    if truth is None:
        return dict.fromkeys(keys), dict.fromkeys(keys, "no truth: the project names no truth file")
    if result is None or len(result) == 0:
        return dict.fromkeys(keys), dict.fromkeys(keys, "the run has no frames")
    if result.point_names and tuple(result.point_names) != tuple(truth.names):
        return dict.fromkeys(keys), dict.fromkeys(keys, "the run's evaluation points are not the truth's joints")
    if body is None:
        return dict.fromkeys(keys), dict.fromkeys(keys, "the run's model is not known: its states fit no model")
    try:
        report = evaluate_run(
            result, _padded_truth(result, truth), body, truth.fps, calibration_s=calibration_s, angles=False
        )
    except ValueError as exc:
        return dict.fromkeys(keys), dict.fromkeys(keys, f"not evaluated: {exc}")
    figures = {
        "corrected_cm": report["corrected"]["overall"]["mean"],
        "aligned_cm": report["aligned"]["overall"]["mean"],
        "lost_s": round(float(report["lost"]["seconds_lost"]), 3),
    }
    notes = {}
    if figures["corrected_cm"] is None:
        cal = report["calibration"]
        if cal["frames"] == len(result):
            notes["corrected_cm"] = (
                f"the run's {len(result)} frames lie within the {cal['seconds']:g} s calibration window "
                f"(frames f - f0 < {cal['seconds'] * report['fps']:g}) that fits the offsets: nothing left to score"
            )
        else:
            notes["corrected_cm"] = "no known truth after the calibration window"
    if figures["aligned_cm"] is None:
        notes["aligned_cm"] = "no frame with three known joints"
    return figures, notes


def run_errors(result: TrackResult, truth) -> dict | None:
    """:func:`error_table` of ``result``'s points against ``truth`` at its frames (``None``: no comparable truth).

    Frames past the truth's end count as unknown (NaN).
    """
    from core.evaluate.joints import error_table

    if truth is None or result is None or len(result) == 0:
        return None
    if result.point_names and tuple(result.point_names) != tuple(truth.names):
        return None
    if result.points.shape[1] != len(truth.names):
        return None
    frames = np.asarray(result.frames)
    t = np.full(result.points.shape, np.nan)
    ok = frames < truth.n_frames
    t[ok] = truth.positions[frames[ok]]
    return error_table(result.points, t, list(truth.names), frames=frames)


def _params_of(result: TrackResult) -> FilterParams | None:
    try:
        return FilterParams.from_dict(result.meta.get("params", {}))
    except (ValueError, TypeError):
        return None


def _layers(result: TrackResult, a):
    """The run's layers per partition: ``a.layers``, or e.g. ``"7 (trunk 14)"`` when the first partition
    (the trunk, :attr:`PartitionParams.trunk_factor`) annealed a different number, as the run recorded."""
    if a is None:
        return None
    counts = np.bincount(np.asarray(result.partition_of_layer, np.int64)) if len(result.partition_of_layer) else []
    if len(counts) > 1 and counts[0] != counts[-1]:
        return f"{a.layers} (trunk {int(counts[0])})"
    return a.layers


def run_body(result: TrackResult):
    """The model a run tracked with: its own (``model_xml``), else the default model (``None``: neither fits)."""
    from core.errors import WombatError
    from core.model.default import default_body
    from core.model.xml import loads_body

    xml = result.meta.get("model_xml")
    if xml:
        try:
            return loads_body(xml.encode("utf-8"), "the run's model")
        except WombatError:
            return None
    body = default_body()
    return body if result.states.shape[1] == body.n_dofs else None


def comparison_rows(
    runs: dict, truth, statuses: dict | None = None, bodies: dict | None = None, protocol: dict | None = None
) -> list[dict]:
    """One row per run (``{name: TrackResult}``, in order), keyed by :data:`COMPARISON_COLUMNS`, and ``notes``.

    Raw errors (cm, over all frames and joints, from :func:`run_errors`) are
    ``None`` without truth; ``corrected_cm``, ``aligned_cm`` and ``lost_s`` are
    :func:`run_protocol`'s on the run's model (``bodies``: name -> the model;
    a run not in it: :func:`run_body`), ``None`` without truth or, for
    ``corrected_cm``, when the run lies within the calibration window;
    ``notes`` says why a cell is empty (key -> text). ``protocol`` (name ->
    ``(figures, notes)`` as :func:`run_protocol` returns them) gives a run's
    figures instead of evaluating it (a view that evaluates a growing run only
    now and then). ``seconds`` is the
    tracking time summed over the frames and ``fps`` :func:`frames_per_second`.
    ``status`` comes from ``statuses`` (name -> :func:`run_status`; ``None``
    where it has none).
    """
    rows = []
    statuses = statuses or {}
    bodies, protocol = bodies or {}, protocol or {}
    for name, res in runs.items():
        table = run_errors(res, truth)
        if name in protocol:
            figures, notes = dict(protocol[name][0]), dict(protocol[name][1])
        elif truth is None or len(res) == 0:
            figures, notes = run_protocol(res, truth, None)
        else:
            figures, notes = run_protocol(res, truth, bodies[name] if name in bodies else run_body(res))
        if table is None and truth is None:
            notes.update(dict.fromkeys(("mean_cm", "p95_cm", "max_cm"), "no truth: the project names no truth file"))
        seconds = float(np.sum(res.seconds)) if len(res) else 0.0
        p = _params_of(res)
        a = None if p is None else p.annealing
        rows.append(
            {
                "name": name,
                "status": statuses.get(name),
                "frames": len(res),
                "mean_cm": None if table is None else table["mean_cm"],
                "p95_cm": None if table is None else table["p95_cm"],
                "max_cm": None if table is None else table["max_cm"],
                **figures,
                "seconds": round(seconds, 3),
                "fps": frames_per_second(res),
                "particles": None if a is None else a.particles,
                "layers": _layers(res, a),
                "survival": None if a is None else a.survival,
                "diffusion": None if a is None else a.diffusion,
                "scheme": None if p is None else p.partitioning.scheme,
                "seed": None if a is None else a.seed,
                "notes": notes,
            }
        )
    return rows


def layer_series(result: TrackResult | None, frame: int) -> dict | None:
    """The per-layer diagnostics of ``frame`` (``None`` if the run lacks it): arrays over the layers.

    Keys: ``layer`` (1, 2, ... in the order searched), the columns of
    :data:`core.tracking.apf.DIAGNOSTICS` (``best``, ``mean``, ``std``,
    ``beta``, ``alpha``, ...), and ``partition`` (the partition each layer searched).
    """
    if result is None or len(result) == 0:
        return None
    hit = np.flatnonzero(np.asarray(result.frames) == int(frame))
    if len(hit) == 0:
        return None
    d = np.asarray(result.diagnostics[int(hit[-1])], dtype=float)
    out = {"layer": np.arange(1, d.shape[0] + 1)}
    for j, key in enumerate(DIAGNOSTICS):
        out[key] = d[:, j]
    part = np.asarray(result.partition_of_layer)
    out["partition"] = part if len(part) == d.shape[0] else np.zeros(d.shape[0], np.int64)
    return out


def sequence_series(result: TrackResult | None, truth=None) -> dict | None:
    """Per frame of a run: ``frames``, ``weights`` and ``error_cm`` (mean over joints; NaN without truth)."""
    if result is None or len(result) == 0:
        return None
    frames = np.asarray(result.frames)
    table = run_errors(result, truth)
    err = np.full(len(frames), np.nan)
    if table is not None:
        err = np.array([np.nan if v is None else v for v in table["per_frame_cm"]], dtype=float)
    return {"frames": frames, "weights": np.asarray(result.weights, dtype=float), "error_cm": err}
