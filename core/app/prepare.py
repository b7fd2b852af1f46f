"""Everything a run needs before its first frame: the volumes, the model, the first pose, the metadata.

:func:`prepare` tracks nothing and writes nothing: it opens the volumes, checks
the frame range and the truth, adapts the model
(:data:`core.app.modes.ADAPTATIONS`), places it at the first frame
(:data:`core.app.modes.START_MODES`) and writes down what the result's
``meta`` records. Given the unfinished result of an interrupted run, it
continues that one instead (its own model, its last states, its random state).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.app.modes import Start
from core.app.spec import RunSpec
from core.errors import ResultFileError, VolumeFileError
from core.model.body import Body
from core.tracking.params import FilterParams
from core.tracking.result import TrackResult


def default_truth_path(volumes) -> Path | None:
    """``truth.npz`` of a scene folder, if there is one."""
    p = Path(volumes)
    t = p / "truth.npz" if p.is_dir() else p.parent / "truth.npz"
    return t if t.is_file() else None


def frame_range(start: int, stop: int | None, n: int, clamp: bool = True) -> tuple[int, int]:
    """The frames ``start:stop`` of a sequence of ``n`` frames (``stop`` ``None``: to the end), checked.

    ``ValueError`` for an empty range or one outside the sequence; a ``stop`` past the end
    is cut to ``n`` with ``clamp``, refused without.
    """
    start = int(start)
    if stop is not None and int(stop) > n and not clamp and start < int(stop):
        raise ValueError(
            f"frame range {start}:{stop} reaches past the end of the sequence, which has {n} "
            f"frames (0 to {n - 1}): give a range within it, e.g. {min(max(start, 0), n - 1)}:{n}"
        )
    stop = n if stop is None else min(int(stop), n)
    if not 0 <= start < stop:
        raise ValueError(f"frame range {start}:{stop} is empty or outside the sequence's {n} frames")
    return start, stop


@dataclass
class Volumes:
    """A run's volume sequence, open, with its frame range checked against it (``start:stop``)."""

    frames: object  # core.volume.scene.Frames
    start: int
    stop: int

    def close(self) -> None:
        self.frames.close()

    def __enter__(self) -> "Volumes":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_volumes(spec: RunSpec) -> Volumes:
    """Open ``spec``'s volumes and check its frame range (``ValueError``) and that the range has voxels
    (:class:`~core.errors.VolumeFileError`)."""
    from core.volume.scene import Frames

    frames = Frames(spec.volumes)
    try:
        start, stop = frame_range(spec.start, spec.stop, len(frames), spec.clamp)
        frames.check_not_empty(start, stop)
    except BaseException:
        frames.close()
        raise
    return Volumes(frames, start, stop)


@dataclass
class Prepared:
    """A run ready for its first frame (:func:`prepare`); :func:`core.app.execute` tracks it.

    Attributes
    ----------
    spec : RunSpec
    volumes : Volumes
        The open sequence and the checked range ``start:stop``.
    body : Body
        The model tracked with (adapted; a resumed run's own).
    state : (D,) ndarray
        The pose the first frame to track starts from.
    before : (D,) ndarray or None
        The estimate before it (a resumed run's: the motion prior).
    result : TrackResult
        What the frames are appended to: empty, with the run's ``meta``, or the resumed run.
    todo : list of int
        The frames to track.
    rng_state : dict or None
        A resumed run's random state (the stream goes on where it stopped).
    reference_shares : dict
        A resumed run's limb-recovery reference.
    """

    spec: RunSpec
    volumes: Volumes
    body: Body
    state: np.ndarray
    before: np.ndarray | None
    result: TrackResult
    todo: list
    rng_state: dict | None = None
    reference_shares: dict = field(default_factory=dict)
    owns_volumes: bool = False

    @property
    def resumed(self) -> bool:
        return self.rng_state is not None

    @property
    def meta(self) -> dict:
        return self.result.meta

    @property
    def start(self) -> int:
        return self.volumes.start

    @property
    def stop(self) -> int:
        return self.volumes.stop

    @property
    def total(self) -> int:
        """Frames the result holds once the run is through: those it has and those to track."""
        return len(self.result) + len(self.todo)

    def close(self) -> None:
        """Close the volumes if :func:`prepare` opened them."""
        if self.owns_volumes:
            self.volumes.close()

    def __enter__(self) -> "Prepared":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def prepare(spec: RunSpec, previous: TrackResult | None = None, volumes: Volumes | None = None) -> Prepared:
    """The run of ``spec`` made ready: no tracking, no writing.

    ``previous`` is what the output holds of this run already (a resumed run's
    unfinished result, see :meth:`core.app.execute.ResultFile.open`): it must
    have been made with the same parameters (:class:`~core.errors.ResultFileError`),
    and if it has frames the run continues it. ``volumes`` are the open volumes
    (:func:`open_volumes`); without, they are opened here and closed by
    :meth:`Prepared.close` (use ``with prepare(spec) as p:``).
    """
    own = volumes is None
    volumes = open_volumes(spec) if own else volumes
    if not own and frame_range(spec.start, spec.stop, len(volumes.frames), spec.clamp) != (volumes.start, volumes.stop):
        raise ValueError(
            f"the volumes were opened for frames {volumes.start}:{volumes.stop}, not those of the "
            f"run ({spec.start}:{'' if spec.stop is None else spec.stop})"
        )
    try:
        if previous is not None:
            _check_same_params(spec, previous)
        if previous is not None and len(previous):
            prepared = _resumed(spec, previous, volumes)
        else:
            prepared = _fresh(spec, volumes)
    except BaseException:
        if own:
            volumes.close()
        raise
    prepared.owns_volumes = own
    return prepared


def _check_same_params(spec: RunSpec, previous: TrackResult) -> None:
    try:  # runs saved before a field existed carry its default
        saved = FilterParams.from_dict(previous.meta.get("params") or {}).to_dict()
    except ValueError:
        saved = None
    if saved != spec.params.to_dict():
        raise ResultFileError("cannot resume: the run was made with other parameters", spec.out)


def _resumed(spec: RunSpec, previous: TrackResult, volumes: Volumes) -> Prepared:
    from core.model.xml import loads_body

    missing = [key for key in ("model_xml", "rng_state") if key not in previous.meta]
    if missing:
        raise ResultFileError(
            f"is not a tracking run that can be continued (no {' or '.join(missing)} in it): cannot resume it", spec.out
        )
    body = loads_body(previous.meta["model_xml"].encode("utf-8"), str(spec.out))
    last = int(previous.frames[-1])
    return Prepared(
        spec,
        volumes,
        body,
        previous.states[-1],
        # a re-started last frame gives no motion prior (as in the run that made it)
        previous.states[-2] if len(previous) >= 2 and not previous.restarted[-1] else None,
        previous,
        [k for k in range(volumes.start, volumes.stop) if k > last],
        rng_state=previous.meta["rng_state"],
        reference_shares=dict(previous.meta.get("recovery_reference", {})),
    )


def load_truth_joints(spec: RunSpec, body: Body, stop: int, n: int):
    """``(path, joints)``: the truth of ``spec`` and, if the start or the adaptation needs them, its joints
    ``(T, J, 3)`` (checked: enough frames, the model's evaluation points); ``joints`` ``None`` otherwise."""
    from core.mocap import load_truth_npz

    path = default_truth_path(spec.volumes) if spec.truth is None else spec.truth
    if not spec.needs_truth:
        return path, None
    if path is None:
        raise VolumeFileError(
            "init/adapt from truth needs truth joints (--truth), and the volumes have none next to them", spec.volumes
        )
    t = load_truth_npz(path)
    if t.n_frames < stop:
        raise VolumeFileError(f"the truth has {t.n_frames} frames, the volumes {n}", path)
    if tuple(t.names) != tuple(body.point_names):
        raise VolumeFileError(
            f"the truth's joints {list(t.names)} are not the model's evaluation points {list(body.point_names)}", path
        )
    return path, t.positions


def _fresh(spec: RunSpec, volumes: Volumes) -> Prepared:
    from core.model.default import default_body
    from core.model.xml import dumps_body
    from core.volume.scene import software_version

    frames, start, stop = volumes.frames, volumes.start, volumes.stop
    body = default_body() if spec.body is None else spec.body
    truth_path, joints = load_truth_joints(spec, body, stop, len(frames))
    s = Start(body, start, frames, spec.params, joints, spec.gold)
    info_adapt = {"kind": spec.adapt}
    s = spec.adaptation.apply(s, info_adapt)
    state, info_init = spec.start_mode.place(s)
    body, params = s.body, spec.params
    meta = {
        "dof_names": list(body.dof_names),
        "point_names": list(body.point_names),
        "fps": frames.fps,
        "voxel_size": frames.voxel_size,
        "params": params.to_dict(),
        "seed": params.annealing.seed,
        "software": {"wombat": software_version()},
        "model_xml": dumps_body(body).decode("utf-8"),
        "init": info_init,
        "adapt": info_adapt,
        "volumes": str(Path(spec.volumes).resolve()),
        "truth": None if truth_path is None else str(Path(truth_path).resolve()),
        "range": [start, stop],
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
        "finished": False,
    }
    result = TrackResult.empty(body.n_dofs, body.n_points, 0, meta)
    return Prepared(spec, volumes, body, state, None, result, list(range(start, stop)))
