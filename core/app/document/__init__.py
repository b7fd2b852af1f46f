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

The pose shown at a frame comes, in this order, from the frame's unsaved hand edit,
else its gold pose, else the shown run (by default the latest run of the project) if
it has that frame, else the truth joints through inverse kinematics (solved for
every frame in a background thread, :mod:`.ik`), else the body's rest pose.
:attr:`Document.pose_source` says which (:mod:`.poses` says why gold comes first).

Runs made in the workbench (:meth:`Document.start_run`) are a
:class:`core.app.runs.FilterRun` whose :meth:`~core.app.runs.FilterRun.execute` the GUI
calls in a worker thread. The document itself is only ever touched from its own
(the GUI's) thread: :meth:`Document.follow_run`, called there after each finished
frame, shows the running run's latest frame; :meth:`Document.finish_run` records
it in the project. The run is entered in the project (saved) as it starts,
unfinished, so that a crash of the program leaves it resumable
(``wombat track PROJECT --resume --name NAME``). While a run is going the
project cannot be replaced.

The class is composed from one module per concern: :mod:`.poses` (frames, the shown
pose and its weight, gold poses), :mod:`.assist` (fitting the pose to the voxels, proposed
poses: propagation, interpolation), :mod:`.runs`, :mod:`.parameters` and :mod:`.layers`;
this module holds its events, the project's lifecycle and the shared internals.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from psygnal import Signal

from core.app.document import ik
from core.app.document.assist import AssistMixin
from core.app.document.layers import DEFAULT_LAYERS, LAYERS, MODEL_COLOURINGS, VOXEL_STYLES, LayerState, LayersMixin
from core.app.document.parameters import PRESET_SETS, ParametersMixin
from core.app.document.poses import PosesMixin
from core.app.document.runs import RunsMixin
from core.errors import ProjectFileError, WombatError

__all__ = ["DEFAULT_LAYERS", "LAYERS", "MODEL_COLOURINGS", "PRESET_SETS", "VOXEL_STYLES", "Document", "LayerState"]


class Document(PosesMixin, AssistMixin, RunsMixin, ParametersMixin, LayersMixin):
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
    edits_changed()         the frames with unsaved hand edits of the pose changed (:attr:`edited_frames`)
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
        self.runs: dict = {}  # name -> TrackResult
        self._run_bodies: dict = {}  # name -> the (adapted) model a run was tracked with
        self.project_body = None  # the project's own model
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
        self.active_run = None  # the FilterRun going (or finished, not yet recorded)
        self._followed = 0  # frames of the active run shown so far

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
        from core.tracking.params import preset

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
                project = Project(
                    folder / "untitled.wombat.json", volumes=_relative_to(volumes, folder), parameters=preset("wombat")
                )  # the parameters `project new` gives a new project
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
            return self._fail(
                f"Cannot use the model {path}: it has {body.n_dofs} DOFs, the project's gold poses "
                f"were made for {self.project_body.n_dofs}"
            )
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
        self._ik_cache = ik.replace(self._ik_cache)  # stops the background IK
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
            self.project.save(path)  # rebases the relative paths onto the new folder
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

    def discard_changes(self) -> None:
        """Forget the unsaved changes, the hand edits of poses included (the project is closed without
        saving: nothing asks)."""
        for k in self.edited_frames:
            self.discard_edit(k)
        self._set_dirty(False)

    # -- internals -----------------------------------------------------------------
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
        self._ik_cache = ik.replace(self._ik_cache)  # the old project's background IK stops
        self._scorer = None
        self._frame = 0
        self._set_dirty(False)
        self._load_frame()
        self.project_changed.emit()
