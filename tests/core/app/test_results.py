"""Results of poses that were not tracked (gold poses): built whole, with the diagnostics' own width."""

import numpy as np

from core.app import poses_result
from core.model.default import default_body
from core.model.kinematics import forward_kinematics_batch
from core.tracking.apf import DIAGNOSTICS


def test_poses_result_has_every_array_of_a_result(tmp_path):
    from core.tracking.result import TrackResult

    body = default_body()
    states = np.stack([body.rest_state(), body.rest_state()])
    r = poses_result(body, [3, 7], states, [0.5, 0.25], {"kind": "gold poses", "point_names": list(body.point_names)})
    assert r.frames.dtype == np.int64 and list(r.frames) == [3, 7] and len(r) == 2
    np.testing.assert_array_equal(r.points, forward_kinematics_batch(body, states)[1])
    assert r.diagnostics.shape == (2, 0, len(DIAGNOSTICS)) and r.partition_of_layer.shape == (0,)
    assert r.evaluations.dtype == np.int64 and r.recovered.dtype == np.int64 and not r.seconds.any()
    r.save(tmp_path / "g.npz")
    back = TrackResult.load(tmp_path / "g.npz")
    np.testing.assert_array_equal(back.states, states)
    np.testing.assert_array_equal(back.weights, [0.5, 0.25])
