"""The current frame, the pose shown there (a run's, truth through inverse kinematics, or rest), its weight,
and gold poses."""

from __future__ import annotations

import numpy as np

from core.errors import WombatError


class PosesMixin:
    """The frames', poses' and gold poses' part of :class:`~core.app.document.Document`."""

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
        self._set_dirty(False)  # the whole project was just written: file and memory agree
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

    # -- pose internals -------------------------------------------------------------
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
