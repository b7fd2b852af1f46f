"""Partitions, transition spreads, particle seeding and whole tracking runs on a small synthetic walk."""

from dataclasses import replace

import numpy as np
import pytest

from core.model.default import default_body
from core.model.kinematics import forward_kinematics_batch
from core.tracking.params import AnnealingParams, FilterParams, PartitionParams, TransitionParams
from core.tracking.schemes import THESIS_FIRST_PARTITION, parts_of, resolve_partitions
from core.tracking.tracker import Tracker, transition_sigma


@pytest.fixture(scope="module")
def body():
    return default_body()


def _scheme(scheme, partitions=()):
    return replace(FilterParams(), partitioning=PartitionParams(scheme=scheme, partitions=partitions))


def _names(body, mask):
    return [n for n, m in zip(body.dof_names, mask) if m]


def _segments(body, mask):
    return [s.name for s, m in zip(body.segments, mask) if m]


# -- partitions -------------------------------------------------------------------------


def test_global_partition(body):
    parts = resolve_partitions(body, _scheme("global"))
    assert len(parts) == 1
    assert parts[0].dofs.dtype == bool and parts[0].dofs.all() and parts[0].dofs.shape == (body.n_dofs,)
    assert parts[0].parts is None  # weighed on the whole body


def test_thesis_partitions(body):
    parts = resolve_partitions(body, _scheme("thesis"))
    assert len(parts) == 2
    a, b = parts[0].dofs, parts[1].dofs
    assert np.all(a ^ b), "every DOF in exactly one partition"
    first = _names(body, a)
    for n in body.dof_names:
        j = n.split(".")[0]
        assert (n in first) == (j in THESIS_FIRST_PARTITION), n
    assert {"root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz"} <= set(first)
    assert all(f"{j}.{a}" in first for j in ("shoulder_l", "shoulder_r", "hip_l", "hip_r") for a in ("rx", "ry", "rz"))
    assert "knee_l.rx" not in first and "elbow_r.rx" not in first
    assert _segments(body, parts[0].parts) == [
        "pelvis",
        "abdomen",
        "thorax",
        "upperarm_l",
        "upperarm_r",
        "thigh_l",
        "thigh_r",
    ]
    assert np.all(parts[0].parts ^ parts[1].parts)


def test_custom_partitions(body):
    parts = resolve_partitions(body, _scheme("custom", (("root", "hip_l.rx"), ("knee_l", "knee_r.rx"))))
    assert [p.name for p in parts] == ["partition 1", "partition 2", "rest"]
    assert _names(body, parts[0].dofs) == ["root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz", "hip_l.rx"]
    assert _names(body, parts[1].dofs) == ["knee_l.rx", "knee_r.rx"]
    assert parts[2].dofs.sum() == body.n_dofs - 9
    assert np.all(np.sum([p.dofs for p in parts], axis=0) == 1)
    assert _segments(body, parts[1].parts) == ["shank_l", "shank_r"]


def test_custom_partitions_covering_everything_have_no_rest(body):
    first = tuple(n for n in body.dof_names if n.startswith("root."))
    rest = tuple(n for n in body.dof_names if not n.startswith("root."))
    parts = resolve_partitions(body, _scheme("custom", (first, rest)))
    assert [p.name for p in parts] == ["partition 1", "partition 2"]


def test_custom_unknown_name(body):
    with pytest.raises(ValueError, match="'kneee_l'"):
        resolve_partitions(body, _scheme("custom", (("root",), ("kneee_l",))))
    with pytest.raises(ValueError, match="'knee_l.ry'"):
        resolve_partitions(body, _scheme("custom", (("knee_l.ry",),)))


def test_custom_dof_in_two_partitions(body):
    with pytest.raises(ValueError, match="hip_l.rx"):
        resolve_partitions(body, _scheme("custom", (("root", "hip_l"), ("hip_l.rx",))))


def test_parts_of_includes_dofless_children(body):
    b = body.with_segment("hand_l", axes=())  # a fixed hand: no DOFs of its own
    assert "wrist_l.rx" not in b.dof_names
    own = parts_of(b, np.array([n == "elbow_l.rx" for n in b.dof_names]))
    assert _segments(b, own) == ["forearm_l", "hand_l"], "the fixed hand is weighed with the forearm"
    assert _segments(body, parts_of(body, np.array([n == "elbow_l.rx" for n in body.dof_names]))) == ["forearm_l"]


def test_transition_sigma(body):
    p = replace(
        FilterParams(), transition=TransitionParams(angular_speed=2.4, root_angular_speed=7.0, linear_speed=0.9)
    )
    s = transition_sigma(body, p, 30.0)
    assert s.shape == (body.n_dofs,)
    for n, v in zip(body.dof_names, s):
        joint, axis = n.split(".")
        want = 0.9 if axis.startswith("t") else 7.0 if joint == "root" else 2.4
        assert v == pytest.approx(want / 30.0), n
    np.testing.assert_allclose(transition_sigma(body, p, 60.0), s / 2)


def test_seed_particles(body):
    p = replace(
        FilterParams(),
        annealing=AnnealingParams(particles=4000, seed=2),
        transition=TransitionParams(linear_speed=1.5, wide_fraction=0.25, wide_factor=3.0),
    )
    tr = Tracker(body, 0.04, p, fps=30.0)
    centre = body.rest_state()
    active = np.zeros(body.n_dofs, bool)
    active[:3] = True  # root translation: limits far away, no reflection
    S = tr.seed_particles(centre, active)
    assert S.shape == (4000, body.n_dofs)
    np.testing.assert_array_equal(S[0], centre)
    np.testing.assert_array_equal(S[:, ~active], np.broadcast_to(centre[~active], (4000, (~active).sum())))
    narrow, wide = S[1:3000, 0], S[3000:, 0]
    assert narrow.std() == pytest.approx(0.05, rel=0.05)
    assert wide.std() == pytest.approx(0.15, rel=0.08)
    assert np.all(body.within_limits(S))


# -- tracking the walk --------------------------------------------------------------------


def _track(walk6, **annealing):
    body, Q, frames, J = walk6
    scheme = annealing.pop("scheme", "global")
    p = replace(
        FilterParams(),
        partitioning=PartitionParams(scheme=scheme),
        annealing=AnnealingParams(**{"particles": 40, "layers": 6, "seed": 0, **annealing}),
    )
    tracker = Tracker(body, 0.02, p, fps=30.0)
    seen = []
    results = tracker.run(frames, Q[0], on_frame=lambda k, r: seen.append(k))
    assert seen == list(range(len(frames)))
    return tracker, results


def _mean_error(results, J):
    P = np.stack([r.points for r in results])
    return np.linalg.norm(P - J, axis=2).mean(axis=1)


def test_tracks_the_walk(walk6):
    """40 particles x 6 layers from the true first pose follow the walk.

    Measured (seed 0): 0.7, 2.6, 6.1, 7.0, 8.3, 9.4 cm per frame, 5.7 cm on average
    (20 seeds: 5.9 cm on average, 7.4 cm the worst). Standing still would be 23 cm
    off by the last frame. 240 particles a frame are few for 39 DOFs: the error
    grows frame by frame (the truth weighs more than the estimates), so the bound
    is 8 cm, not the ~5 cm a larger search reaches (200 x 20: 1.5-2 cm).
    """
    body, Q, frames, J = walk6
    tracker, results = _track(walk6)
    assert len(results) == 6
    err = _mean_error(results, J)
    _, J0 = forward_kinematics_batch(body, np.repeat(Q[:1], 6, 0))
    still = np.linalg.norm(J0 - J, axis=2).mean(axis=1)
    assert err[0] < 0.02
    assert err.mean() < 0.08, err
    assert err[-1] < 0.65 * still[-1], (err, still)
    for r in results:
        assert r.state.shape == (body.n_dofs,) and r.points.shape == (15, 3)
        assert np.all(body.within_limits(r.state))
        assert 0.4 < r.weight <= 1.0
        assert r.diagnostics.shape == (6, 7)
        np.testing.assert_array_equal(r.partition_of_layer, np.zeros(6))
        assert r.evaluations == 40 + 5 * 35 + 1  # layers (elites not re-weighed) + the estimate
        assert r.seconds > 0
        np.testing.assert_allclose(r.diagnostics[:, 4], 0.5, atol=1e-3)


def test_same_seed_bit_for_bit(walk6):
    _, a = _track(walk6, seed=3)
    _, b = _track(walk6, seed=3)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.state, y.state)
        np.testing.assert_array_equal(x.points, y.points)
        assert x.weight == y.weight
        np.testing.assert_array_equal(x.diagnostics[:, :6], y.diagnostics[:, :6])
    _, c = _track(walk6, seed=4)
    assert not np.array_equal(a[-1].state, c[-1].state)


def test_thesis_scheme_tracks(walk6):
    body, Q, frames, J = walk6
    _, results = _track(walk6, scheme="thesis")
    err = _mean_error(results, J)
    assert err.mean() < 0.08, err  # measured 4.9 cm (seed 0); 4.8 on average over 20 seeds, 7.2 the worst
    for r in results:
        assert r.diagnostics.shape == (12, 7)
        np.testing.assert_array_equal(r.partition_of_layer, [0] * 6 + [1] * 6)
        assert r.evaluations == 2 * (40 + 5 * 35) + 1


def test_run_indices_and_stop(walk6):
    body, Q, frames, J = walk6
    p = FilterParams().with_annealing(particles=10, layers=2, elites=1)
    tr = Tracker(body, 0.02, p, fps=30.0)
    calls = []

    def stop():
        calls.append(1)
        return len(calls) > 2

    res = tr.run(frames, Q[3], indices=[3, 4, 5], should_stop=stop)
    assert len(res) == 2 and len(calls) == 3


def test_motion_prior_predicts_within_limits(body):
    p = FilterParams()
    off = Tracker(body, 0.04, p)
    q0 = body.rest_state()
    q1 = q0.copy()
    i = body.dof("knee_l.rx")
    q1[i] = q0[i] + 0.2
    assert off.predict(q1, q0) is q1  # velocity 0: no prediction
    on = Tracker(body, 0.04, replace(p, transition=replace(p.transition, velocity=0.5)))
    pred = on.predict(q1, q0)
    assert pred[i] == pytest.approx(np.clip(q1[i] + 0.1, body.lower[i], body.upper[i]))
    assert np.all(body.within_limits(on.predict(body.upper, body.lower)))
    assert np.array_equal(on.predict(q1, None), q1)


def test_velocity_out_of_range_refused():
    with pytest.raises(ValueError, match="velocity"):
        TransitionParams(velocity=1.5)
