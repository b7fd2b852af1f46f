"""The workbench document: what the workbench shows, headless (thesis A.3.1).

One :class:`Document` holds the open :class:`~core.project.file.Project`, its volume
sequence, truth joints, camera rig and runs, the current frame and the pose shown
there, the display flags of the 3-D view's layers, and whether there are unsaved
changes. Setters validate, change the field, and emit a psygnal event; the Qt
views in ``wombat_gui`` write through these setters and redraw from the events,
keeping no state of their own (the napari pattern, STYLE.md). No Qt here, so the
document is tested and scripted without a display.

Errors in the files a user hands us (:class:`core.errors.WombatError`) never
propagate out of :meth:`Document.open_project`: it returns ``False``, keeps the
project that was open, stores the message in :attr:`Document.last_error` and emits
:attr:`Document.error`.

The pose shown at a frame comes, in this order, from the shown run (by default the
latest run of the project) if it has that frame, else from the truth joints through
inverse kinematics (cached per frame, warm-started from a neighbouring frame so
that stepping costs a few ms instead of a cold solve's ~0.3 s), else the body's rest
pose. :attr:`Document.pose_source` says which.

Runs made in the workbench (:meth:`Document.start_run`) are a
:class:`core.app.runs.FilterRun` whose :meth:`~core.app.runs.FilterRun.execute` the GUI
calls in a worker thread. The document itself is only ever touched from its own
(the GUI's) thread: :meth:`Document.follow_run`, called there after each finished
frame, shows the running run's latest frame; :meth:`Document.finish_run` records
it in the project. The run is entered in the project (saved) as it starts,
unfinished, so that a crash of the program leaves it resumable
(``wombat track PROJECT --resume --name NAME``). While a run is going the
project cannot be replaced.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from psygnal import Signal

from core.errors import ProjectFileError, WombatError

#: The layers of the 3-D view, in drawing order.
LAYERS = ("voxels", "model", "points", "truth", "cameras", "floor")
VOXEL_STYLES = ("cubes", "surface")
MODEL_COLOURINGS = ("parts", "fit")


#: the built-in parameter sets every project offers (names -> :func:`core.tracking.params.preset`)
PRESET_SETS = {"wombat (preset)": "wombat", "thesis (preset)": "thesis"}


@dataclass(frozen=True)
class LayerState:
    """Display flags of one layer: shown or not, opacity in [0, 1]."""

    visible: bool = True
    opacity: float = 1.0


DEFAULT_LAYERS = {
    "voxels": LayerState(True, 0.5),
    "model": LayerState(True, 1.0),
    "points": LayerState(True, 1.0),
    "truth": LayerState(True, 1.0),
    "cameras": LayerState(True, 1.0),
    "floor": LayerState(True, 1.0),
}


class Document:
    """The headless workbench document.

    Events (psygnal)
    ----------------
    project_changed()       a project was opened, created or closed (everything changed)
    path_changed(str)       the project's file changed (save as)
    frame_changed(int)      the current frame (grid, pose and weight changed with it)
    pose_changed()          the shown pose (state, transforms, points, weight)
    layer_changed(str)      a layer's visibility or opacity, or "voxel_style"
    dirty_changed(bool)     unsaved changes appeared or were saved
    gold_changed()          a gold pose was stored or deleted (saved to the project at once)
    body_changed()          the shown model changed as a running run became the shown one (its model
                            is adapted to the subject); the project is the same otherwise
    parameters_changed()    the filter parameters or the named parameter sets changed
    runs_changed()          a run started, grew by a frame, finished, or the shown run changed
    error(str)              a user-facing error message
    """

    project_changed = Signal()
    path_changed = Signal(str)
    frame_changed = Signal(int)
    pose_changed = Signal()
    layer_changed = Signal(str)
    dirty_changed = Signal(bool)
    gold_changed = Signal()
    body_changed = Signal()
    parameters_changed = Signal()
    runs_changed = Signal()
    error = Signal(str)

    def __init__(self):
        self.project = None
        self.body = None
        self.volumes = None
        self.truth = None
        self.rig = None
        self.runs: dict = {}            # name -> TrackResult
        self._run_bodies: dict = {}     # name -> the (adapted) model a run was tracked with
        self.project_body = None        # the project's own model
        self.run_name: str | None = None
        self.untitled = False
        self.warnings: list[str] = []
        self.last_error: str | None = None
        self._layers = dict(DEFAULT_LAYERS)
        self._voxel_style = "cubes"
        self._dirty = False
        self._frame = 0
        self._grid = None
        self._state = None
        self._T = None
        self._P = None
        self._weight = float("nan")
        self._pose_source = "none"
        self._ik_cache: dict[int, np.ndarray] = {}
        self._scorer = None
        self.active_run = None          # the FilterRun going (or finished, not yet recorded)
        self._followed = 0              # frames of the active run shown so far

    # -- project lifecycle ------------------------------------------------------
    def open_project(self, path) -> bool:
        """Open the project file ``path``; ``False`` (and :attr:`error`) on a broken project."""
        from core.project.file import load_project

        if self.run_going:
            return self._fail("A filter run is going: cancel it before opening another project.")
        try:
            project = load_project(path)
            problems = [p for p in project.check() if not p.startswith("run ")]
            if problems:
                raise ProjectFileError("; ".join(problems), path)
            self._install(project, untitled=False)
        except WombatError as exc:
            return self._fail(f"Cannot open the project: {exc}")
        return True

    def new_project(self, volumes, path=None, model=None, truth=None) -> bool:
        """Start a project over the volume sequence ``volumes`` (scene folder or ``.h5``).

        With ``path`` the project file is written at once; without, the project is
        *untitled* and dirty until :meth:`save_as`.
        """
        from core.project.file import Project, _relative_to, new_project

        if self.run_going:
            return self._fail("A filter run is going: cancel it before creating a project.")
        try:
            if path is not None:
                project = new_project(path, volumes, model=model, truth=truth)
                self._install(project, untitled=False)
            else:
                volumes = Path(volumes)
                if not volumes.exists():
                    raise ProjectFileError(f"volumes {volumes} do not exist", None)
                folder = volumes if volumes.is_dir() else volumes.parent
                project = Project(folder / "untitled.wombat.json", volumes=_relative_to(volumes, folder))
                if model is not None:
                    project.model = _relative_to(Path(model), folder)
                if truth is not None:
                    project.truth = _relative_to(Path(truth), folder)
                elif volumes.is_dir() and (volumes / "truth.npz").is_file():
                    project.truth = "truth.npz"
                self._install(project, untitled=True)
                self._set_dirty(True)
        except WombatError as exc:
            return self._fail(f"Cannot create the project: {exc}")
        return True

    def set_model(self, path) -> bool:
        """Use the body model file ``path`` for the project (e.g. just saved in the model editor).

        The model is loaded and checked first; gold poses made for a model with
        other DOFs would no longer fit, so such a change is refused. The shown
        frame is kept and the project marked unsaved.
        """
        import copy

        from core.model.xml import load_body
        from core.project.file import _relative_to

        if self.project is None:
            return self._fail("Open or create a project first: there is no project to give the model to.")
        if self.run_going:
            return self._fail("A filter run is going: cancel it before changing the model.")
        try:
            body = load_body(path)
        except (WombatError, OSError) as exc:
            return self._fail(f"Cannot use the model: {exc}")
        if self.project.gold and body.n_dofs != self.project_body.n_dofs:
            return self._fail(f"Cannot use the model {path}: it has {body.n_dofs} DOFs, the project's gold poses "
                              f"were made for {self.project_body.n_dofs}")
        project = copy.copy(self.project)
        project.model = _relative_to(Path(path), project.path.parent)
        frame = self._frame
        try:
            self._install(project, untitled=self.untitled)
        except WombatError as exc:
            return self._fail(f"Cannot use the model: {exc}")
        self._set_dirty(True)
        if frame < self.n_frames:
            self.set_frame(frame)
        return True

    def close_project(self) -> None:
        """Close the project (unsaved changes are lost: the caller asks first; a run going must be ended first)."""
        if self.run_going:
            raise WombatError("a filter run is going: cancel it and wait for it to end first")
        self._close_files()
        self.project = self.body = self.truth = self.rig = None
        self.runs, self.run_name, self.untitled, self.warnings = {}, None, False, []
        self._frame, self._grid, self._state, self._T, self._P = 0, None, None, None, None
        self._weight, self._pose_source = float("nan"), "none"
        self._set_dirty(False)
        self.project_changed.emit()

    def save(self) -> bool:
        """Save the project to its file (an untitled project needs :meth:`save_as`)."""
        if self.project is None:
            return self._fail("There is no project to save.")
        if self.untitled:
            return self._fail("The project has no file yet: use Save As.")
        try:
            self.project.save()
        except (WombatError, OSError) as exc:
            return self._fail(f"Cannot save the project: {exc}")
        self._set_dirty(False)
        return True

    def save_as(self, path) -> bool:
        """Save the project to ``path``, which becomes its file (relative paths are rebased)."""
        if self.project is None:
            return self._fail("There is no project to save.")
        path = Path(path)
        try:
            self.project.save(path)     # rebases the relative paths onto the new folder
        except (WombatError, OSError) as exc:
            return self._fail(f"Cannot save the project as {path}: {exc}")
        self.untitled = False
        self._set_dirty(False)
        self.path_changed.emit(str(path))
        return True

    @property
    def path(self) -> Path | None:
        return None if self.project is None else self.project.path

    @property
    def title(self) -> str:
        if self.project is None:
            return "no project"
        return "untitled" if self.untitled else self.project.path.name

    # -- dirty flag ---------------------------------------------------------------
    @property
    def dirty(self) -> bool:
        """Unsaved changes to the project."""
        return self._dirty

    def mark_dirty(self) -> None:
        self._set_dirty(True)

    def set_parameters(self, params) -> None:
        """Replace the project's filter parameters (a :class:`FilterParams`); unsaved until :meth:`save`."""
        if self.project is None:
            raise WombatError("no project is open")
        self.project.parameters = params
        self._scorer = None
        self._set_dirty(True)
        self.parameters_changed.emit()
        self._update_pose()

    # -- named parameter sets --------------------------------------------------------
    @property
    def parameter_sets(self) -> list[str]:
        """Names of the project's parameter sets, sorted, then the built-in presets (:data:`PRESET_SETS`)."""
        return [] if self.project is None else sorted(self.project.parameter_sets) + list(PRESET_SETS)

    def save_parameter_set(self, name: str) -> bool:
        """Store the current filter parameters as the set ``name``; the project file is written at once."""
        if self.project is None:
            return self._fail("There is no project to store parameters in.")
        if self.untitled:
            return self._fail("The project has no file yet: use Save As before storing parameter sets.")
        if name.strip() in PRESET_SETS:
            return self._fail(f"{name.strip()!r} is a built-in preset: store the parameters under another name.")
        try:
            self.project.set_parameter_set(name, self.project.parameters)
        except (WombatError, OSError, ValueError) as exc:
            return self._fail(f"Cannot store the parameter set: {exc}")
        self._set_dirty(False)        # the whole project was just written
        self.parameters_changed.emit()
        return True

    def load_parameter_set(self, name: str) -> bool:
        """Make the set ``name`` the current filter parameters (unsaved until :meth:`save`)."""
        if self.project is not None and name in PRESET_SETS:
            from core.tracking.params import preset

            self.set_parameters(preset(PRESET_SETS[name]))
            return True
        if self.project is None or name not in self.project.parameter_sets:
            return self._fail(f"There is no parameter set {name!r}.")
        self.set_parameters(self.project.parameter_sets[name])
        return True

    def delete_parameter_set(self, name: str) -> bool:
        """Remove the set ``name`` (saved at once); ``False`` if there is none."""
        if self.project is None or name not in self.project.parameter_sets:
            return False
        try:
            if self.untitled:
                del self.project.parameter_sets[name]
            else:
                self.project.delete_parameter_set(name)
                self._set_dirty(False)
        except (WombatError, OSError) as exc:
            return self._fail(f"Cannot save the project: {exc}")
        self.parameters_changed.emit()
        return True

    # -- filter runs -------------------------------------------------------------------
    @property
    def run_going(self) -> bool:
        """A run was started and has not been recorded yet (:meth:`finish_run`)."""
        return self.active_run is not None

    def start_run(self, start: int = 0, stop: int | None = None, params=None, init: str | None = None,
                  adapt: bool | None = None, name: str | None = None, threads: int | None = None):
        """Prepare a run of the filter over frames ``start:stop`` (``stop`` exclusive, ``None``: to the end).

        Returns the :class:`core.app.runs.FilterRun` (``None`` and :attr:`error` when it
        cannot start); the caller runs its ``execute()`` (in a worker thread), calls
        :meth:`follow_run` after each frame and :meth:`finish_run` at the end.
        The parameters default to the project's; ``threads`` is passed on to the run.
        """
        from core.app.runs import FilterRun

        if self.project is None:
            return self._fail("There is no project to run the filter on.") or None
        if self.untitled:
            return self._fail("The project has no file yet: use Save As before running the filter "
                              "(runs are stored beside it).") or None
        if self.run_going:
            return self._fail("A filter run is going already.") or None
        try:
            job = FilterRun(self.project, params or self.project.parameters, start, stop, init=init,
                            adapt=adapt, truth=self.truth, name=name, threads=threads)
        except (WombatError, ValueError, TypeError, OSError) as exc:
            return self._fail(f"Cannot start the run: {exc}") or None
        try:        # entered in the project as it starts: a crash during the run leaves it resumable
            job.register()
        except (WombatError, ValueError, OSError) as exc:
            return self._fail(f"Cannot start the run: {exc}") or None
        self._set_dirty(False)        # the project was written with the run's entry
        self.active_run, self._followed = job, 0
        self.runs_changed.emit()
        return job

    def follow_run(self, show: bool = True) -> bool:
        """Take in the frames the active run finished since the last call; ``True`` if there were new ones.

        The run becomes the shown run at its first frame; with ``show`` (and while
        it is the shown run) the current frame follows its latest frame.
        """
        job = self.active_run
        snap = None if job is None else job.snapshot()
        if snap is None or len(snap) == self._followed:
            return False
        first = self._followed == 0
        self._followed = len(snap)
        self.runs[job.name] = snap
        if first:
            self._run_bodies[job.name] = job.body
        if show and (first or self.run_name == job.name):
            self._show_run_frame(job.name, int(snap.frames[-1]))
        elif self.run_name == job.name:
            self._update_pose()
        self.runs_changed.emit()
        return True

    def _show_run_frame(self, name: str, k: int) -> None:
        """Show run ``name`` at frame ``k`` (which it has) in one step: the pose comes from the run,
        never from a cold inverse-kinematics solve of the frame the document was at.

        A change of model is announced with ``body_changed``, not ``project_changed``: the
        views redraw the model without rebuilding everything (and the camera stays), so
        the window keeps responding while the run goes.
        """
        body = self._body_for(name)
        body_changed = body is not self.body
        self.run_name = name
        if body_changed:
            self.body, self._ik_cache, self._scorer = body, {}, None
        frame_changed = k != self._frame
        if frame_changed:
            self._frame = k
            self._grid = self.volumes.frame(k)
            self._obs = None
        self._update_pose()
        if body_changed:
            self.body_changed.emit()
        if frame_changed:
            self.frame_changed.emit(k)

    def finish_run(self, show: bool = True):
        """Record the ended active run in the project (saved) and show it; returns the run (or ``None``).

        Frames not yet followed are taken in first (with ``show``, the current
        frame moves to the last of them). A cancelled run keeps the frames it
        finished; a failed one reports its error (and keeps nothing if it
        finished no frame).
        """
        from core.tracking.result import TrackResult

        job = self.active_run
        if job is None:
            return None
        if job.running:
            raise WombatError("the run is still going")
        self.follow_run(show=show)
        self.active_run = None
        try:
            result = job.finish()
        except (WombatError, OSError) as exc:
            result = None
            self._fail(f"Cannot record the run {job.name}: {exc}")
        if result is None:
            self.runs.pop(job.name, None)
            self._run_bodies.pop(job.name, None)
            if self.run_name == job.name:
                self.set_run(list(self.runs)[-1] if self.runs else None)
        else:
            try:        # the stored file (as a later session opens it)
                result = TrackResult.load(job.path)
            except WombatError as exc:
                self.warnings.append(str(exc))
            shown = self.runs.get(job.name)
            self.runs[job.name] = result
            self._set_dirty(False)        # add_run wrote the whole project
            same = shown is not None and np.array_equal(shown.frames, result.frames) \
                and np.array_equal(shown.states, result.states)
            if self.run_name == job.name and not same:      # (the same poses: nothing to redraw)
                self._update_pose()
        if job.status == "failed":
            self._fail(f"The run {job.name} failed: {job.error}")
        self.runs_changed.emit()
        return job

    # -- frames --------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return 0 if self.volumes is None else len(self.volumes)

    @property
    def fps(self) -> float:
        return 30.0 if self.volumes is None else float(self.volumes.fps)

    @property
    def frame(self) -> int:
        return self._frame

    @property
    def grid(self):
        """The current frame's :class:`~core.volume.grid.VoxelGrid` (``None`` without a project)."""
        return self._grid

    def set_frame(self, k: int) -> None:
        """Show frame ``k`` (clamped into the sequence)."""
        if self.volumes is None:
            return
        k = int(min(max(int(k), 0), self.n_frames - 1))
        if k == self._frame and self._grid is not None:
            return
        self._frame = k
        self._load_frame()
        self.frame_changed.emit(k)

    def next_frame(self, wrap: bool = False) -> None:
        if self.n_frames:
            k = self._frame + 1
            self.set_frame(0 if (wrap and k >= self.n_frames) else k)

    def prev_frame(self) -> None:
        self.set_frame(self._frame - 1)

    # -- pose ----------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray | None:
        return None if self._state is None else self._state.copy()

    @property
    def transforms(self) -> np.ndarray | None:
        """World transforms ``(S, 4, 4)`` of the shown pose's segments."""
        return self._T

    @property
    def points(self) -> np.ndarray | None:
        """Evaluation points ``(J, 3)`` of the shown pose."""
        return self._P

    @property
    def weight(self) -> float:
        """Weight of the shown pose against the current frame (NaN without a frame)."""
        return self._weight

    @property
    def pose_source(self) -> str:
        """Where the shown pose comes from: ``"run <name>"``, ``"truth (IK)"``, ``"edited"`` or ``"rest"``."""
        return self._pose_source

    def truth_joints(self) -> np.ndarray | None:
        """Truth joints ``(J, 3)`` of the current frame (``None`` without truth or past its end)."""
        if self.truth is None or self._frame >= self.truth.n_frames:
            return None
        return self.truth.positions[self._frame]

    def set_state(self, state) -> None:
        """Show the pose ``state`` at the current frame (e.g. edited by hand)."""
        if self.body is None:
            raise WombatError("no project is open")
        q = self.body.clip(self.body.check_state(state))
        self._set_pose(q, "edited")

    # -- gold poses (thesis 5.3.1) ----------------------------------------------------
    @property
    def gold_frames(self) -> list[int]:
        """The frames with a gold pose, sorted."""
        return [] if self.project is None else sorted(self.project.gold_states())

    def gold_state(self, frame: int) -> np.ndarray | None:
        """The gold pose of ``frame`` (``None`` if it has none)."""
        return None if self.project is None else self.project.gold_states().get(int(frame))

    def save_gold(self) -> bool:
        """Store the shown pose as the current frame's gold pose; the project file is written at once."""
        if self.project is None or self._state is None:
            return self._fail("There is no pose to store.")
        if self.untitled:
            return self._fail("The project has no file yet: use Save As before storing gold poses.")
        try:
            self.project.set_gold(self._frame, self._state)
        except (WombatError, OSError) as exc:
            return self._fail(f"Cannot store the gold pose: {exc}")
        self._set_dirty(False)        # the whole project was just written: file and memory agree
        self.gold_changed.emit()
        return True

    def delete_gold(self, frame: int) -> bool:
        """Remove the gold pose of ``frame`` (saved at once); ``False`` if there was none."""
        if self.project is None or str(int(frame)) not in self.project.gold:
            return False
        del self.project.gold[str(int(frame))]
        if not self.untitled:
            try:
                self.project.save()
            except (WombatError, OSError) as exc:
                return self._fail(f"Cannot save the project: {exc}")
            self._set_dirty(False)
        self.gold_changed.emit()
        return True

    def pose_from_truth(self) -> bool:
        """Show the pose inverse kinematics finds for the current frame's truth joints."""
        joints = self.truth_joints()
        if self.body is None or joints is None or not np.isfinite(joints).any():
            return False
        self._set_pose(self._ik(self._frame, joints), "truth (IK)")
        return True

    def open_run(self, path) -> bool:
        """Show a tracking result on its own volumes (e.g. one run of a sweep).

        An untitled project over the run's volumes and truth is opened with the
        run attached and selected; False (and ``error`` emitted) when the run or
        its files cannot be read.
        """
        from core.tracking.result import TrackResult

        try:
            result = TrackResult.load(path)
            volumes = result.meta.get("volumes")
            if not volumes:
                raise WombatError(f"{path}: the result does not name its volumes")
        except WombatError as exc:
            return self._fail(f"Cannot open the run: {exc}")
        if not self.new_project(volumes, truth=result.meta.get("truth")):
            return False
        name = Path(path).stem
        self.project.runs.append({"name": name, "file": str(Path(path).resolve()), "parameters": result.meta.get("params", {})})
        if result.states.shape[1:] != (self.body.n_dofs,):
            return self._fail(f"Cannot show the run {name!r}: its states belong to another model")
        self.runs[name] = result
        self.set_run(name)
        self.project_changed.emit()
        return True

    def set_run(self, name: str | None) -> None:
        """Take the shown poses from run ``name`` (``None``: truth or rest).

        A run is shown with the model it was tracked with (adapted to the
        subject, stored in the result), so its points sit where the run put them.
        """
        if name is not None and name not in self.runs:
            raise WombatError(f"no run named {name!r} in the project")
        self.run_name = name
        body = self._body_for(name)
        if body is not self.body:
            self.body = body
            self._ik_cache = {}
            self._scorer = None
            self.project_changed.emit()
        self._update_pose()
        self.runs_changed.emit()

    def _body_for(self, name: str | None):
        """The model to show run ``name`` with: its own (adapted) one, else the project's."""
        base = getattr(self, "project_body", None) or self.body
        run = self.runs.get(name) if name else None
        xml = None if run is None else run.meta.get("model_xml")
        if not xml:
            return base
        cached = self._run_bodies.get(name)
        if cached is None:
            from core.model.xml import loads_body

            try:
                cached = loads_body(xml.encode("utf-8"), f"run {name}")
            except WombatError:
                cached = base
            if cached.n_dofs != base.n_dofs:
                cached = base
            self._run_bodies[name] = cached
        return cached

    # -- layers ----------------------------------------------------------------------
    def layer(self, name: str) -> LayerState:
        self._check_layer(name)
        return self._layers[name]

    def set_visible(self, name: str, visible: bool) -> None:
        self._set_layer(name, visible=bool(visible))

    def set_opacity(self, name: str, opacity: float) -> None:
        opacity = float(opacity)
        if not 0.0 <= opacity <= 1.0:
            raise ValueError(f"opacity must be in [0, 1], got {opacity}")
        self._set_layer(name, opacity=opacity)

    @property
    def voxel_style(self) -> str:
        return self._voxel_style

    @property
    def part_scores(self):
        """Per segment, the share of its points on observed voxels for the shown pose (NaN: no points)."""
        return getattr(self, "_part_scores", None)

    @property
    def model_colouring(self) -> str:
        return getattr(self, "_model_colouring", "parts")

    def set_model_colouring(self, mode: str) -> None:
        """``"parts"`` (a colour per part) or ``"fit"`` (red to green by each part's overlap)."""
        if mode not in MODEL_COLOURINGS:
            raise WombatError(f"model colouring must be one of {', '.join(MODEL_COLOURINGS)}, got {mode!r}")
        if mode != self.model_colouring:
            self._model_colouring = mode
            self.layer_changed.emit("model")

    def set_voxel_style(self, style: str) -> None:
        if style not in VOXEL_STYLES:
            raise ValueError(f"voxel style must be one of {', '.join(VOXEL_STYLES)}, got {style!r}")
        if style != self._voxel_style:
            self._voxel_style = style
            self.layer_changed.emit("voxel_style")

    # -- internals -----------------------------------------------------------------
    def _check_layer(self, name: str) -> None:
        if name not in self._layers:
            raise ValueError(f"no layer {name!r}; layers are {', '.join(LAYERS)}")

    def _set_layer(self, name: str, **change) -> None:
        self._check_layer(name)
        new = replace(self._layers[name], **change)
        if new != self._layers[name]:
            self._layers[name] = new
            self.layer_changed.emit(name)

    def _set_dirty(self, dirty: bool) -> None:
        if dirty != self._dirty:
            self._dirty = dirty
            self.dirty_changed.emit(dirty)

    def _fail(self, message: str) -> bool:
        self.last_error = message
        self.error.emit(message)
        return False

    def _close_files(self) -> None:
        if self.volumes is not None:
            try:
                self.volumes.close()
            except Exception:  # noqa: BLE001 - closing a broken file must not stop closing the project
                pass
        self.volumes = None

    def _install(self, project, untitled: bool) -> None:
        """Load everything ``project`` names; raises WombatError before anything is replaced."""
        from core.mocap import load_truth_npz
        from core.tracking.result import TrackResult
        from core.volume.scene import Frames

        body = project.body()
        volumes = Frames(project.resolve(project.volumes))
        try:
            if len(volumes) == 0:
                raise ProjectFileError("the volume sequence has no frames", project.path)
            truth = None if project.truth is None else load_truth_npz(project.resolve(project.truth))
        except WombatError:
            volumes.close()
            raise
        warnings = []
        if truth is not None and truth.n_frames != len(volumes):
            warnings.append(f"the truth has {truth.n_frames} frames, the volumes {len(volumes)}")
        rig = None
        vol_path = project.resolve(project.volumes)
        rig_path = vol_path / "rig.yaml" if vol_path.is_dir() else None
        if rig_path is not None and rig_path.is_file():
            from core.volume.cameras import load_rig

            try:
                rig = load_rig(rig_path)
            except WombatError as exc:
                warnings.append(str(exc))
        runs = {}
        for r in project.runs:
            try:
                res = TrackResult.load(project.resolve(r["file"]))
                if res.states.shape[1:] != (body.n_dofs,):
                    raise WombatError(f"run {r['name']!r} has states of another model")
                runs[r["name"]] = res
            except WombatError as exc:
                warnings.append(f"run {r['name']!r}: {exc}")
        # all loaded: replace the old project
        self._close_files()
        self.project, self.body, self.volumes, self.truth, self.rig = project, body, volumes, truth, rig
        self.project_body = body
        self.runs = runs
        self._run_bodies = {}
        self.run_name = list(runs)[-1] if runs else None
        self.body = self._body_for(self.run_name)
        self.untitled = untitled
        self.warnings = warnings
        self.last_error = None
        self._ik_cache = {}
        self._scorer = None
        self._frame = 0
        self._set_dirty(False)
        self._load_frame()
        self.project_changed.emit()

    def _load_frame(self) -> None:
        self._grid = self.volumes.frame(self._frame)
        self._obs = None
        self._update_pose()

    def _update_pose(self) -> None:
        if self.body is None:
            return
        k = self._frame
        run = self.runs.get(self.run_name) if self.run_name else None
        if run is not None and k in run.frames:
            i = int(np.flatnonzero(run.frames == k)[-1])
            self._set_pose(run.states[i], f"run {self.run_name}")
            return
        joints = self.truth_joints()
        if joints is not None and np.isfinite(joints).any():
            self._set_pose(self._ik(k, joints), "truth (IK)")
            return
        self._set_pose(self.body.rest_state(), "rest")

    def _ik(self, k: int, joints) -> np.ndarray:
        from core.model.ik import solve_ik

        if k in self._ik_cache:
            return self._ik_cache[k]
        near = min(self._ik_cache, key=lambda j: abs(j - k), default=None)
        result = None
        if near is not None and abs(near - k) <= 5:
            result = solve_ik(self.body, joints, x0=self._ik_cache[near], restarts=0)
            if result.max_error > 0.02:
                result = None
        if result is None:
            result = solve_ik(self.body, joints)
        self._ik_cache[k] = result.state
        return result.state

    def _set_pose(self, state, source: str) -> None:
        from core.model.kinematics import forward_kinematics_numpy

        self._state = np.asarray(state, dtype=float).copy()
        # one pose: the numpy twin is a few times faster than the parallel kernel's start-up
        T, P = forward_kinematics_numpy(self.body, self._state[None])
        self._T, self._P = T[0], P[0]
        self._pose_source = source
        self._weight = self._weigh()
        self.pose_changed.emit()

    def _weigh(self) -> float:
        from core.measure.weight import Observation, Scorer, combine

        if self._grid is None or self._state is None:
            return float("nan")
        try:
            if self._scorer is None or abs(self._scorer.voxel_size - self._grid.voxel_size) > 1e-12:
                self._scorer = Scorer(self.body, self._grid.voxel_size, self.project.parameters.weighting)
            if getattr(self, "_obs", None) is None:
                self._obs = Observation.from_grid(self._grid)
            counts = self._scorer.counts(self._obs, self._T[None])
            self._part_scores = counts.part_scores(self._scorer.params.overlap_detection)[0]
            return float(combine(counts, self._scorer.params)[0])
        except (WombatError, ValueError) as exc:
            self.warnings.append(f"weight: {exc}")
            return float("nan")
