"""Weighing only what moves (Scorer.fixed) and the coarse grid (Scorer.coarse, coarsen)."""

import numpy as np
import pytest

from core.measure.weight import (
    FixedParts,
    Observation,
    Scorer,
    WeightParams,
    coarsen,
    combine,
    count_numpy,
    moved_parts,
)
from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.tracking.schemes import HierarchicalScheme, names_to_mask

V = 0.02
FIELDS = ("hits_first", "hits_any", "model", "overlap")


@pytest.fixture(scope="module")
def body():
    return build_default_body()


@pytest.fixture(scope="module")
def frame(body):
    """The body's own voxels in one pose of the walk, with speckle, and another pose as the base."""
    Q = synthetic_walk(body, 12)
    scorer = Scorer(body, V)
    T, _ = forward_kinematics_batch(body, Q[3][None])
    r = scorer.raster
    pts = r.points.astype(np.float32).astype(np.float64)
    world = np.einsum("pij,pj->pi", T[0][r.segment][:, :3, :3], pts) + T[0][r.segment][:, :3, 3]
    lo = np.floor(world.min(0) / V) * V - 0.3
    shape = tuple(np.ceil((world.max(0) + 0.3 - lo) / V).astype(int) + 1)
    occ = np.zeros(shape, np.uint8)
    occ[tuple(np.floor((world - lo) / V + 0.5).astype(int).T)] = 1
    rng = np.random.default_rng(3)
    occ[rng.random(shape) < 0.01] = 1
    return Observation(occ, lo, V), Q[8]


def _partitions(body):
    """The hierarchical scheme's partitions, and DOF sets that move a part before fixed ones in segment
    order (the thorax with head and arms, while pelvis and legs hold) or a single joint mid-chain."""
    out = [(p.name, p.dofs) for p in HierarchicalScheme().partitions(body)]
    out.append(("thoracic", names_to_mask(body, ["thoracic"], "test")))
    out.append(("elbow_l", names_to_mask(body, ["elbow_l"], "test")))
    out.append(("hip_r+shoulder_l", names_to_mask(body, ["hip_r", "shoulder_l"], "test")))
    return out


def _states(body, base, dofs, rng, n, spread):
    """``n`` states equal to ``base`` but in ``dofs``: half near it, half anywhere in the limits."""
    X = np.repeat(base[None], n, axis=0)
    near = body.clip(base + rng.normal(0, spread, (n, body.n_dofs)))
    wide = body.random_states(rng, n, translation_spread=0.3)
    X[: n // 2, dofs] = near[: n // 2, dofs]
    X[n // 2 :, dofs] = wide[n // 2 :, dofs]
    return X


def test_moved_parts_follow_the_tree(body):
    elbow = moved_parts(body, names_to_mask(body, ["elbow_l"], "test"))
    assert [body.segment_names[s] for s in np.flatnonzero(elbow)] == ["forearm_l", "hand_l"]
    assert moved_parts(body, names_to_mask(body, ["root"], "test")).all()
    assert not moved_parts(body, np.zeros(body.n_dofs, bool)).any()
    with pytest.raises(ValueError, match="DOF mask"):
        moved_parts(body, np.ones(3, bool))


@pytest.mark.parametrize("form", ["dice", "thesis"])
def test_counts_and_weights_equal_the_full_count(body, frame, form):
    obs, base = frame
    params = WeightParams(form=form, self_overlap_penalty=0.3)
    scorer = Scorer(body, V, params)
    rng = np.random.default_rng(7)
    for name, dofs in _partitions(body):
        X = _states(body, base, dofs, rng, 40, 0.3)
        fixed = scorer.fixed(obs, base, dofs)
        got = fixed.counts(X)
        T, _ = forward_kinematics_batch(body, X)
        want = scorer.counts(obs, T)
        twin = count_numpy(T[:6], scorer.raster, obs)
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f"{name}: {f}")
            np.testing.assert_array_equal(getattr(got, f)[:6], getattr(twin, f), err_msg=f"{name}: {f} (numpy)")
        parts = HierarchicalScheme().partitions(body)
        for sel in [None] + [p.parts for p in parts]:
            np.testing.assert_array_equal(fixed.weigh(X, sel), combine(want, params, sel), err_msg=name)
            np.testing.assert_array_equal(fixed.weigh(X, sel), scorer.weigh(obs, X, sel), err_msg=name)


def test_moving_parts_take_voxels_from_fixed_ones_and_lose_them(body, frame):
    """A moving left arm (or leg) on the voxels of the trunk before it and of the right arm (leg) after it:
    the claims go by segment order."""
    obs, base = frame
    scorer = Scorer(body, V)
    for names in (["shoulder_l", "elbow_l"], ["hip_l", "knee_l"]):
        dofs = names_to_mask(body, names, "test")
        X = _states(body, base, dofs, np.random.default_rng(11), 60, 0.8)
        got, want = scorer.fixed(obs, base, dofs).counts(X), scorer.state_counts(obs, X)
        held = ~moved_parts(body, dofs)
        # the fixed parts' counts do change with the moving ones (else the test would prove nothing)
        changed = [f for f in FIELDS if (getattr(want, f)[:, held] != getattr(want, f)[0, held]).any()]
        assert changed == ["hits_first", "model", "overlap"], names
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f"{names}: {f}")


def test_states_off_the_base_are_counted_the_full_way(body, frame):
    obs, base = frame
    scorer = Scorer(body, V)
    dofs = names_to_mask(body, ["hip_l", "knee_l"], "test")
    X = _states(body, base, dofs, np.random.default_rng(5), 20, 0.3)
    X[::3, body.dof("root.tx")] += 1e-9  # a held DOF off by a rounding
    X[1, body.dof("shoulder_r.rx")] += 0.5
    before = scorer.evaluations
    got = scorer.fixed(obs, base, dofs).counts(X)
    want = scorer.state_counts(obs, X)
    assert scorer.evaluations - before == 2 * len(X)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f)
    # every state holding the same other values: they become the base
    fixed = scorer.fixed(obs, base, dofs)
    Y = X.copy()
    Y[:, body.dof("root.tx")] = base[body.dof("root.tx")] + 0.01
    Y[:, body.dof("shoulder_r.rx")] = base[body.dof("shoulder_r.rx")]
    got = fixed.counts(Y)
    assert fixed.base[body.dof("root.tx")] == Y[0, body.dof("root.tx")]
    want = scorer.state_counts(obs, Y)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f)


def test_fixed_checks_its_inputs(body, frame):
    obs, base = frame
    scorer = Scorer(body, V)
    with pytest.raises(ValueError, match="base state"):
        scorer.fixed(obs, base[:-1], np.zeros(body.n_dofs, bool))
    with pytest.raises(ValueError, match="DOF mask"):
        scorer.fixed(obs, base, np.zeros(2, bool))
    with pytest.raises(ValueError, match="states must be"):
        FixedParts(scorer, obs, base, np.zeros(body.n_dofs, bool)).counts(base)
    coarse = Observation(obs.occupancy, obs.origin, 2 * V)
    with pytest.raises(ValueError, match="voxels"):
        scorer.fixed(coarse, base, np.zeros(body.n_dofs, bool))


def test_coarsen_keeps_blocks_at_least_half_full():
    occ = np.zeros((4, 4, 2), np.uint8)
    occ[0:2, 0:2, 0:2] = 1  # a full block
    occ[2, 0, 0] = occ[3, 1, 1] = occ[2, 1, 0] = occ[3, 0, 1] = 1  # half of the next
    occ[0, 2, 0] = occ[1, 3, 1] = occ[0, 3, 0] = 1  # three of eight: empty
    obs = Observation(occ, (0.0, 0.0, 0.0), 0.02, margin=0.0)
    c = coarsen(obs, 2, margin=0.0)
    assert c.voxel_size == pytest.approx(0.04)
    assert c.n_occupied == 2
    np.testing.assert_allclose(c.origin, [0.01, 0.01, 0.01])
    np.testing.assert_array_equal(c.occupancy[:, :, 0], [[1], [1]])
    with pytest.raises(ValueError, match="coarse factor"):
        coarsen(obs, 5)
    with pytest.raises(ValueError, match="coarse factor"):
        coarsen(obs, True)


def test_coarse_scorer_weighs_the_coarse_grid_and_counts_in_the_parent(body, frame):
    obs, base = frame
    scorer = Scorer(body, V)
    coarse = scorer.coarse(2)
    assert scorer.coarse(2) is coarse and coarse.voxel_size == pytest.approx(2 * V)
    assert len(coarse.points) < len(scorer.points) / 6
    cobs = coarse.coarse_observation(obs)
    assert coarse.coarse_observation(obs) is cobs and cobs.voxel_size == pytest.approx(2 * V)
    q = synthetic_walk(body, 12)[3]
    X = np.stack([q, base, body.clip(q + 0.3)])
    before = scorer.evaluations
    w = coarse.weigh(cobs, X)
    assert scorer.evaluations - before == 3
    assert w[0] > 0.8 and w[0] > w[1] > w[2]  # the pose the voxels were made from weighs best, coarse too
    dofs = names_to_mask(body, ["hip_l", "knee_l"], "test")
    Y = _states(body, base, dofs, np.random.default_rng(2), 10, 0.3)
    np.testing.assert_array_equal(coarse.fixed(cobs, base, dofs).weigh(Y), coarse.weigh(cobs, Y))
    with pytest.raises(ValueError, match="Scorer.coarse"):
        scorer.coarse_observation(obs)
