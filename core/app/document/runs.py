"""Filter runs in the document: the running run followed frame by frame, recorded, opened, shown,
renamed and deleted."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from core.errors import WombatError


class RunsMixin:
    """The runs' part of :class:`~core.app.document.Document`."""

    # -- filter runs -------------------------------------------------------------------
    @property
    def run_going(self) -> bool:
        """A run was started and has not been recorded yet (:meth:`finish_run`)."""
        return self.active_run is not None

    def start_run(
        self,
        start: int = 0,
        stop: int | None = None,
        params=None,
        init: str | None = None,
        adapt: bool | None = None,
        name: str | None = None,
        threads: int | None = None,
    ):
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
            return (
                self._fail(
                    "The project has no file yet: use Save As before running the filter (runs are stored beside it)."
                )
                or None
            )
        if self.run_going:
            return self._fail("A filter run is going already.") or None
        try:
            job = FilterRun(
                self.project,
                params or self.project.parameters,
                start,
                stop,
                init=init,
                adapt=adapt,
                truth=self.truth,
                name=name,
                threads=threads,
            )
        except (WombatError, ValueError, TypeError, OSError) as exc:
            return self._fail(f"Cannot start the run: {exc}") or None
        try:  # entered in the project as it starts: a crash during the run leaves it resumable
            job.register()
        except (WombatError, ValueError, OSError) as exc:
            return self._fail(f"Cannot start the run: {exc}") or None
        self._set_dirty(False)  # the project was written with the run's entry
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
            try:  # the stored file (as a later session opens it)
                result = TrackResult.load(job.path)
            except WombatError as exc:
                self.warnings.append(str(exc))
            shown = self.runs.get(job.name)
            self.runs[job.name] = result
            self._set_dirty(False)  # add_run wrote the whole project
            same = (
                shown is not None
                and np.array_equal(shown.frames, result.frames)
                and np.array_equal(shown.states, result.states)
            )
            if self.run_name == job.name and not same:  # (the same poses: nothing to redraw)
                self._update_pose()
        if job.status == "failed":
            self._fail(f"The run {job.name} failed: {job.error}")
        self.runs_changed.emit()
        return job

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
        self.project.runs.append(
            {"name": name, "file": str(Path(path).resolve()), "parameters": result.meta.get("params", {})}
        )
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

    # -- the project's runs: state, rename, delete ----------------------------------------
    @property
    def run_statuses(self) -> dict[str, str]:
        """``{name: state}`` of the project's runs (:func:`core.app.runs.run_status`: running, finished,
        stopped or failed); the run going in this program is ``running``."""
        from core.app.runs import run_status

        if self.project is None:
            return {}
        going = None if self.active_run is None else self.active_run.name
        return {r["name"]: run_status(r, running=r["name"] == going) for r in self.project.runs}

    def _check_run_change(self, name: str, what: str) -> str | None:
        """Why run ``name`` cannot be renamed or deleted now (``None``: it can)."""
        if self.project is None:
            return f"There is no project to {what} a run in."
        if self.untitled:
            return f"The project has no file yet: use Save As before you {what} a run."
        if self.project.run_entry(name) is None:
            return f"There is no run named {name!r} in the project."
        if self.active_run is not None and self.active_run.name == name:
            return f"The run {name!r} is going: cancel it and let it end before you {what} it."
        return None

    def rename_run(self, old: str, new: str) -> bool:
        """Give run ``old`` the name ``new``; the project is saved at once.

        ``new`` must be a valid run name (:func:`core.project.file.check_run_name`)
        that no other run has. The run's file is renamed with it (``runs/<new>.npz``)
        when it lies in the project's folder and is named after the run; a file
        elsewhere keeps its name. ``False`` (and :attr:`error`) when refused.
        """
        from core.project.file import check_run_name

        why = self._check_run_change(old, "rename")
        if why is not None:
            return self._fail(why)
        if new == old:
            return True
        try:
            check_run_name(new)
        except ValueError as exc:
            return self._fail(f"Cannot rename the run: {exc}")
        if self.project.run_entry(new) is not None:
            return self._fail(f"Cannot rename the run: there is a run named {new!r} already.")
        entry = self.project.run_entry(old)
        path = self.project.resolve(entry["file"])
        target = None
        if self.project.inside(path) and path.stem == old and path.is_file():
            target = path.with_name(f"{new}.npz")
            if os.path.lexists(target):
                return self._fail(f"Cannot rename the run: {target} exists already (not a run of the project).")
        old_file = entry["file"]
        try:
            if target is not None:
                os.rename(path, target)
                entry["file"] = self.project.relative(target)
            entry["name"] = new
            self.project.save()
        except (WombatError, OSError) as exc:
            entry["name"], entry["file"] = old, old_file
            if target is not None and target.exists() and not path.exists():
                os.rename(target, path)
            return self._fail(f"Cannot rename the run {old!r}: {exc}")
        self._set_dirty(False)  # the whole project was just written
        self.runs = {(new if k == old else k): v for k, v in self.runs.items()}
        if old in self._run_bodies:
            self._run_bodies[new] = self._run_bodies.pop(old)
        if self.run_name == old:
            self.run_name = new
            self._update_pose()  # the pose source names the run
        self.runs_changed.emit()
        return True

    def delete_run(self, name: str, delete_file: bool) -> bool:
        """Remove run ``name`` from the project (saved at once); with ``delete_file`` its file too.

        A file is deleted only when it lies in the project's folder (a run read from
        elsewhere is refused with ``delete_file``); without, the file is kept. The
        shown run, if it was this one, becomes the latest other run. ``False`` (and
        :attr:`error`) when refused.
        """
        why = self._check_run_change(name, "delete")
        if why is not None:
            return self._fail(why)
        path = self.project.resolve(self.project.run_entry(name)["file"])
        if delete_file and os.path.lexists(path) and not self.project.inside(path):
            return self._fail(
                f"Cannot delete the file of the run {name!r}: {path} lies outside the project's folder "
                "(remove the run from the project and keep its file, or delete the file yourself)."
            )
        entries = list(self.project.runs)
        try:
            self.project.remove_run(name)
        except (WombatError, OSError) as exc:
            self.project.runs = entries  # as it was (the file was not written)
            return self._fail(f"Cannot delete the run {name!r}: {exc}")
        self._set_dirty(False)  # the whole project was just written
        if delete_file and os.path.lexists(path):
            try:
                path.unlink()
            except OSError as exc:
                self._fail(f"The run {name!r} is out of the project, but its file {path} stays: {exc.strerror or exc}")
        self.runs.pop(name, None)
        self._run_bodies.pop(name, None)
        if self.run_name == name:
            self.set_run(list(self.runs)[-1] if self.runs else None)  # emits runs_changed
        else:
            self.runs_changed.emit()
        return True
