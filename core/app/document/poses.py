"""The current frame, the pose shown there, its weight, hand edits and gold poses.

The pose shown at a frame comes, in this order, from

1. the frame's unsaved hand edits (``"edited"``): edits are kept per frame, so going to
   another frame and back brings them back (:attr:`PosesMixin.edited_frames`); a pose the
   workbench proposed (:mod:`.assist`) is an edit too, ``"proposed"`` until it is changed;
2. the frame's gold pose (``"gold"``): it is what an annotator made for that frame, so it
   wins over a run's estimate there (the run's error against it is in the run plots and
   ``wombat eval``); a run's pose at a gold frame is still one click away, as a start for
   editing, and the gold pose can always be loaded again (:meth:`PosesMixin.show_gold`);
3. the shown run's pose (``"run <name>"``) where the run has the frame;
4. the truth joints through inverse kinematics (``"truth (IK)"``);
5. the body's rest pose (``"rest"``).

:attr:`PosesMixin.pose_source` says which. A hand edit that brings the pose back to
what 2.–5. give is no edit any more. Unsaved edits count as unsaved changes (the
document's ``dirty`` flag is raised by an edit, and lowered again when the last edit is
saved as a gold pose or undone and the project in memory is the file's); they are not part
of the project file, so a *Save* does not keep them: ``edited_frames`` says which remain.

Gold poses are written to the project file at once, alone: only the file's ``"gold"`` entry
changes (:meth:`core.project.file.Project.write_gold`), so storing or deleting one leaves
every other unsaved change unsaved. An untitled project (no file yet) cannot hold them.
"""

from __future__ import annotations

import numpy as np
from psygnal import Signal

from core.errors import WombatError


class PosesMixin:
    """The frames', poses', hand edits' and gold poses' part of :class:`~core.app.document.Document`.

    Events (psygnal, besides the document's)
    ----------------------------------------
    edits_changed()     the frames with unsaved hand edits changed (:attr:`edited_frames`)
    """

    edits_changed = Signal()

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
        """Where the shown pose comes from: ``"edited"`` (``"proposed"`` for an untouched proposal, an edit
        too), ``"gold"``, ``"run <name>"``, ``"truth (IK)"`` or ``"rest"`` (``"none"`` without a project)."""
        return self._pose_source

    def truth_joints(self) -> np.ndarray | None:
        """Truth joints ``(J, 3)`` of the current frame (``None`` without truth or past its end)."""
        if self.truth is None or self._frame >= self.truth.n_frames:
            return None
        return self.truth.positions[self._frame]

    def set_state(self, state) -> None:
        """Show the pose ``state`` at the current frame as a hand edit (kept for the frame until saved
        as its gold pose or undone); the pose the frame has without edits is no edit."""
        if self.body is None:
            raise WombatError("no project is open")
        q = self.body.clip(self.body.check_state(state))
        edits = self._edit_table()
        k = self._frame
        base = getattr(self, "_base_pose", None)
        if base is not None and np.array_equal(q, base[0]):
            had = edits.pop(k, None) is not None
            self._set_pose(q, base[1])
            if had:
                self._edits_settled()
            return
        was = self._edit_source(k) if k in edits else None
        edits[k] = q
        self._set_dirty(True)
        source = self._edit_source(k)
        self._set_pose(q, source)
        if was != source:  # a new edit, or a proposal touched (or put back by an undo)
            self.edits_changed.emit()

    # -- hand edits ---------------------------------------------------------------
    @property
    def edited_frames(self) -> list[int]:
        """The frames with unsaved hand edits, sorted."""
        return sorted(self._edit_table())

    def edited_state(self, frame: int) -> np.ndarray | None:
        """The unsaved hand-edited pose of ``frame`` (``None`` if it has none)."""
        q = self._edit_table().get(int(frame))
        return None if q is None else q.copy()

    def discard_edit(self, frame: int | None = None) -> bool:
        """Forget the hand edits of ``frame`` (default: the current one); ``False`` if it had none.

        At the current frame the pose it has without edits is shown again.
        """
        k = self._frame if frame is None else int(frame)
        if self._edit_table().pop(k, None) is None:
            return False
        getattr(self, "_proposals", {}).pop(k, None)
        if k == self._frame and self.body is not None:
            self._update_pose()
        self._edits_settled()
        return True

    def _edit_table(self) -> dict[int, np.ndarray]:
        """Frame -> edited state, of the open project's copy in memory: another project, the same one
        opened again, or none starts afresh. The copy is told by its gold poses' dict, which a model
        change (:meth:`set_model`, a shallow copy of the project) keeps, so edits outlive it."""
        owner = None if self.project is None else self.project.gold
        if getattr(self, "_edits_of", None) is not owner or not hasattr(self, "_edits"):
            self._edits, self._edits_of = {}, owner
        return self._edits

    def _edits_settled(self) -> None:
        """An edit went (saved as gold, undone, discarded): no edits left and the project as in its
        file means no unsaved changes."""
        self.edits_changed.emit()
        if self._edits or not self.dirty or self.untitled or self.project is None:
            return
        from core.project.file import load_project

        try:
            disk = load_project(self.project.path)
        except (WombatError, OSError):
            return
        ours, theirs = self.project.to_dict(), disk.to_dict()
        ours.pop("gold", None)
        theirs.pop("gold", None)
        if ours == theirs:
            self._set_dirty(False)

    # -- gold poses (thesis 5.3.1) ----------------------------------------------------
    @property
    def gold_frames(self) -> list[int]:
        """The frames with a gold pose, sorted."""
        return [] if self.project is None else sorted(self.project.gold_states())

    def gold_state(self, frame: int) -> np.ndarray | None:
        """The gold pose of ``frame`` (``None`` if it has none)."""
        return None if self.project is None else self.project.gold_states().get(int(frame))

    def save_gold(self, frame: int | None = None, state=None) -> bool:
        """Store ``state`` (default: the shown pose) as the gold pose of ``frame`` (default: the current one).

        Only the gold entry of the project file is written (at once); other unsaved changes stay
        unsaved. The frame's hand edits are then saved: the frame shows its gold pose. ``False``
        (and ``error``) without a pose, for an untitled project, or when the file cannot be written.
        """
        k = self._frame if frame is None else int(frame)
        if state is None:
            state = None if k != self._frame else self._state
        if self.project is None or self.body is None or state is None:
            return self._fail("There is no pose to store.")
        if self.untitled:
            return self._fail("The project has no file yet: use Save As before storing gold poses.")
        try:
            q = self.body.check_state(state)
            self.project.set_gold(k, q)
        except (WombatError, ValueError, OSError) as exc:
            return self._fail(f"Cannot store the gold pose of frame {k}: {exc}")
        self.gold_changed.emit()
        edits = self._edit_table()
        if k in edits and np.array_equal(edits[k], q):
            del edits[k]
            self._edits_settled()
        if k == self._frame:
            self._update_pose()
        return True

    def delete_gold(self, frame: int | None = None) -> bool:
        """Remove the gold pose of ``frame`` (default: the current one) from the project file at once,
        alone, as :meth:`save_gold` stores one; ``False`` if there was none (or ``error``)."""
        k = self._frame if frame is None else int(frame)
        if self.project is None or str(k) not in self.project.gold:
            return False
        if self.untitled:
            del self.project.gold[str(k)]
        else:
            try:
                self.project.delete_gold(k)
            except (WombatError, OSError) as exc:
                return self._fail(f"Cannot delete the gold pose of frame {k}: {exc}")
        self.gold_changed.emit()
        if k == self._frame:
            self._update_pose()
        return True

    def show_gold(self, frame: int | None = None) -> bool:
        """Go to ``frame`` (default: stay) and show its gold pose; ``False`` if it has none.

        The frame's unsaved hand edits give way to the gold pose (as an edit back to it would).
        """
        if self.volumes is None:
            return False
        k = self._frame if frame is None else int(frame)
        gold = self.gold_state(k)
        if gold is None or self.body is None or gold.shape != (self.body.n_dofs,):
            return False
        self.set_frame(k)
        if self._pose_source != "gold":
            self.set_state(gold)
        return True

    def truth_state(self) -> np.ndarray | None:
        """The pose inverse kinematics finds for the current frame's truth joints (``None`` without them)."""
        joints = self.truth_joints()
        if self.body is None or joints is None or not np.isfinite(joints).any():
            return None
        return np.array(self._ik(self._frame, joints), dtype=float)

    def pose_from_truth(self) -> bool:
        """Show the truth's pose by inverse kinematics (an edit where the frame has another pose)."""
        state = self.truth_state()
        if state is None:
            return False
        self.set_state(state)
        return True

    # -- pose internals -------------------------------------------------------------
    def _load_frame(self) -> None:
        self._grid = self.volumes.frame(self._frame)
        self._obs = None
        self._update_pose()

    def _update_pose(self) -> None:
        if self.body is None:
            return
        k = self._frame
        state, source = self._frame_pose(k)
        self._base_pose = (np.asarray(state, dtype=float).copy(), source)
        edited = self._edit_table().get(k)
        if edited is not None and edited.shape == (self.body.n_dofs,):
            self._set_pose(edited, self._edit_source(k))
        else:
            self._set_pose(state, source)

    def _edit_source(self, k: int) -> str:
        """The source of frame ``k``'s edit: ``"proposed"`` for an untouched proposal
        (:class:`~core.app.document.assist.AssistMixin`), else ``"edited"``."""
        is_proposed = getattr(self, "is_proposed", None)
        return "proposed" if is_proposed is not None and is_proposed(k) else "edited"

    def _frame_pose(self, k: int) -> tuple[np.ndarray, str]:
        """The pose frame ``k`` has without hand edits, and where it comes from (see the module's order)."""
        gold = self.gold_state(k)
        if gold is not None and gold.shape == (self.body.n_dofs,):
            return self.body.clip(gold), "gold"
        run = self.runs.get(self.run_name) if self.run_name else None
        if run is not None and k in run.frames:
            i = int(np.flatnonzero(run.frames == k)[-1])
            return run.states[i], f"run {self.run_name}"
        joints = self.truth_joints()
        if joints is not None and np.isfinite(joints).any():
            return self._ik(k, joints), "truth (IK)"
        return self.body.rest_state(), "rest"

    def _ik(self, k: int, joints) -> np.ndarray:
        """The truth's pose at frame ``k``: from :class:`~core.app.document.ik.TruthPoses`, which solves
        every frame in the background outwards from the one shown (a frame not reached yet is solved
        here, warm-started from a solved neighbour)."""
        from core.app.document.ik import TruthPoses, replace

        cache = self._ik_cache
        if not isinstance(cache, TruthPoses) or cache.body is not self.body or cache.stopped:
            replace(cache)  # a new model (a run's) or a new truth: its poses anew
            cache = self._ik_cache = TruthPoses(self.body, self.truth.positions, focus=k, owner=self)
        return cache.get(k, joints)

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
        from core.measure.weight import Scorer, combine, observe

        if self._grid is None or self._state is None:
            return float("nan")
        try:
            if self._scorer is None or abs(self._scorer.voxel_size - self._grid.voxel_size) > 1e-12:
                self._scorer = Scorer(self.body, self._grid.voxel_size, self.project.parameters.weighting)
            if getattr(self, "_obs", None) is None:
                self._obs = observe(self._grid, self.project.parameters.weighting)
            counts = self._scorer.counts(self._obs, self._T[None])
            self._part_scores = counts.part_scores(self._scorer.params.overlap_detection)[0]
            return float(combine(counts, self._scorer.params)[0])
        except (WombatError, ValueError) as exc:
            self.warnings.append(f"weight: {exc}")
            return float("nan")
