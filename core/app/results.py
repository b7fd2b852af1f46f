"""Results that were not tracked: poses given frame by frame (a project's gold poses), as a :class:`TrackResult`."""

from __future__ import annotations

import numpy as np

from core.tracking.apf import DIAGNOSTICS
from core.tracking.result import TrackResult


def poses_result(body, frames, states, weights, meta: dict) -> TrackResult:
    """A result holding the poses ``states`` ``(T, D)`` at ``frames`` ``(T,)`` with their ``weights`` ``(T,)``.

    The evaluation points are the poses' (forward kinematics of ``body``); there
    are no annealing layers (``diagnostics`` ``(T, 0, len(DIAGNOSTICS))``), no
    evaluations, no time and no recovered limbs.
    """
    from core.model.kinematics import forward_kinematics_batch

    states = np.asarray(states, dtype=float)
    _, points = forward_kinematics_batch(body, states)
    n = len(states)
    return TrackResult(
        frames=np.asarray(frames, np.int64),
        states=states,
        points=points,
        weights=np.asarray(weights, dtype=float),
        diagnostics=np.zeros((n, 0, len(DIAGNOSTICS))),
        partition_of_layer=np.zeros(0, np.int64),
        evaluations=np.zeros(n, np.int64),
        seconds=np.zeros(n),
        recovered=np.zeros(n, np.int64),
        meta=meta,
    )


def gold_result(project) -> TrackResult:
    """The project's gold poses as a result (states, evaluation points, weights), for exporting."""
    from core.measure.weight import Observation, Scorer
    from core.model.xml import dumps_body
    from core.volume.scene import Frames

    body = project.body()
    gold = project.gold_states()
    if not gold:
        raise ValueError(f"{project.path}: the project has no gold poses")
    frames = sorted(gold)
    states = np.array([body.check_state(gold[k]) for k in frames])
    with Frames(project.resolve(project.volumes)) as volumes:
        project.check_gold(len(volumes))
        scorer = Scorer(body, volumes.voxel_size, project.parameters.weighting)
        weights = np.array(
            [scorer.weigh(Observation.from_grid(volumes.frame(k)), s[None])[0] for k, s in zip(frames, states)]
        )
        fps = volumes.fps
    return poses_result(
        body,
        frames,
        states,
        weights,
        {
            "kind": "gold poses",
            "dof_names": list(body.dof_names),
            "point_names": list(body.point_names),
            "fps": fps,
            "project": str(project.path),
            "model_xml": dumps_body(body).decode("utf-8"),
        },
    )
