"""The weighting function: kernel vs numpy twin, perfect match, overlap detection, forms."""

import numpy as np
import pytest

from core.model.body import Body, Box, EvalPoint, JointAxis, Placement, Segment
from core.model.default import build_default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.model.shapes import rasterise_body
from core.measure.weight import Observation, Scorer, WeightParams, combine, count_numpy

V = 0.02


def _observe(body, state, voxel=V, margin=0.3):
    """The grid the body fills in ``state`` (its own rasterised points)."""
    T, _ = forward_kinematics_batch(body, state[None])
    raster = rasterise_body(body, voxel)
    # the kernel works on float32 points; a self-made observation must round the same way, or
    # points exactly on a voxel boundary (a lattice posed onto a lattice) land on the other side
    pts = raster.points.astype(np.float32).astype(np.float64)
    Ts = T[0][raster.segment]
    world = np.einsum("pij,pj->pi", Ts[:, :3, :3], pts) + Ts[:, :3, 3]
    lo = np.floor(world.min(0) / voxel) * voxel - margin
    shape = tuple(np.ceil((world.max(0) + margin - lo) / voxel).astype(int) + 1)
    occ = np.zeros(shape, np.uint8)
    idx = np.floor((world - lo) / voxel + 0.5).astype(int)
    occ[tuple(idx.T)] = 1
    return occ, lo


@pytest.fixture(scope="module")
def body():
    return build_default_body()


@pytest.fixture(scope="module")
def scene(body):
    q = synthetic_walk(body, 10)[4]
    occ, lo = _observe(body, q)
    return q, occ, lo


@pytest.mark.parametrize("margin", [0.0, 0.05, 0.5])
def test_kernel_matches_numpy_twin(body, scene, margin):
    q, occ, lo = scene
    obs = Observation(occ, lo, V, margin=margin)
    rng = np.random.default_rng(1)
    Q = body.clip(q + rng.normal(0, 0.08, (60, body.n_dofs)))
    T, _ = forward_kinematics_batch(body, Q)
    scorer = Scorer(body, V)
    fast = scorer.counts(obs, T)
    slow = count_numpy(T, scorer.raster, obs)
    for name in ("hits_first", "hits_any", "model", "overlap"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
    # again, with the scratch grids already used (marks must not leak between calls)
    again = scorer.counts(obs, T)
    np.testing.assert_array_equal(again.hits_first, slow.hits_first)


def test_many_particles_reload_scratch(body, scene):
    """More particles than marks per scratch load (1023) still count exactly."""
    q, occ, lo = scene
    obs = Observation(occ, lo, V)
    Q = body.clip(q + np.random.default_rng(2).normal(0, 0.03, (2500, body.n_dofs)))
    T, _ = forward_kinematics_batch(body, Q)
    scorer = Scorer(body, V)
    fast = scorer.counts(obs, T)
    idx = np.array([0, 1022, 1023, 1024, 2047, 2499])
    slow = count_numpy(T[idx], scorer.raster, obs)
    np.testing.assert_array_equal(fast.hits_first[idx], slow.hits_first)
    np.testing.assert_array_equal(fast.model[idx], slow.model)


@pytest.mark.parametrize("form", ["dice", "thesis"])
def test_perfect_match_weighs_one_and_worse_poses_less(body, scene, form):
    q, occ, lo = scene
    obs = Observation(occ, lo, V)
    scorer = Scorer(body, V, WeightParams(form=form))
    if form == "dice":
        assert scorer.weigh(obs, q[None])[0] == pytest.approx(1.0)
    else:
        # the model's own parts overlap a little (clavicles inside the thorax), and
        # with overlap detection the later part's points there count as unexplained
        assert 0.85 < scorer.weigh(obs, q[None])[0] < 1.0
        no_detection = Scorer(body, V, WeightParams(form=form, overlap_detection=False))
        assert no_detection.weigh(obs, q[None])[0] == pytest.approx(1.0)
    off = q.copy()
    off[body.dof("root.tx")] += 0.1
    bent = q.copy()
    bent[body.dof("elbow_r.rx")] += np.radians(60)
    w = scorer.weigh(obs, np.stack([q, bent, off]))
    assert w[0] > w[1] > w[2] > 0.0
    assert np.all((w >= 0) & (w <= 1))


def test_weight_falls_with_distance(body, scene):
    q, occ, lo = scene
    obs = Observation(occ, lo, V)
    scorer = Scorer(body, V)
    Q = np.repeat(q[None], 6, axis=0)
    Q[:, body.dof("root.ty")] += np.linspace(0, 0.25, 6)
    w = scorer.weigh(obs, Q)
    assert np.all(np.diff(w) < 0)


def _two_boxes(gap):
    """Two 10 cm cubes side by side along x, their centres ``gap`` metres apart (no DOFs but the root)."""
    a = Segment(
        "a", None, "root", axes=(JointAxis("tx", -1, 1),), shapes=(Box(0.1, 0.1, 0.1),), points=(EvalPoint("pa"),)
    )
    b = Segment("b", "a", "jb", anchor=Placement((gap, 0.0, 0.0)), shapes=(Box(0.1, 0.1, 0.1),))
    return Body([a, b], name="boxes")


def test_overlap_detection_counts_each_observed_voxel_once():
    body = _two_boxes(0.0)  # both boxes on the same voxels
    occ = np.ones((5, 5, 5), np.uint8)  # exactly one 10 cm cube at 2 cm
    obs = Observation(occ, origin=(-0.04, -0.04, -0.04), voxel_size=V, margin=0.0)
    scorer = Scorer(body, V)
    c = scorer.state_counts(obs, np.zeros((1, 1)))
    assert c.n_points.tolist() == [125, 125]
    assert c.hits_first[0].tolist() == [125, 0]  # the first part claims every voxel
    assert c.hits_any[0].tolist() == [125, 125]
    assert c.overlap[0].tolist() == [0, 125]
    with_detection = combine(c, WeightParams(overlap_detection=True))[0]
    without = combine(c, WeightParams(overlap_detection=False))[0]
    assert with_detection == pytest.approx(2 * 125 / (125 + 125))  # |M| counts the cube once
    assert without == pytest.approx(1.0)  # 2*250/(250+125) clipped: both parts "explain" the cube
    penalised = combine(c, WeightParams(self_overlap_penalty=0.5))[0]
    assert penalised == pytest.approx(1.0 - 0.5 * 125 / 250)


def test_part_volumes_make_a_hidden_part_cost_its_volume():
    """Two cubes observed side by side. With |M| the volume the parts cover together, the second cube
    hidden inside the first costs nothing but the voxels it leaves unexplained; counted with the
    parts' own volumes it also costs its own volume, and the true pose wins by more."""
    occ = np.zeros((10, 5, 5), np.uint8)
    occ[:] = 1  # both cubes observed
    obs = Observation(occ, origin=(-0.04, -0.04, -0.04), voxel_size=V, margin=0.0)
    hidden = Scorer(_two_boxes(0.0), V).state_counts(obs, np.zeros((1, 1)))
    true = Scorer(_two_boxes(0.1), V).state_counts(obs, np.zeros((1, 1)))
    union, own = WeightParams(), WeightParams(part_volumes=True)
    assert combine(true, union)[0] == pytest.approx(1.0) == combine(true, own)[0]
    assert combine(hidden, union)[0] == pytest.approx(2 * 125 / (125 + 250))
    assert combine(hidden, own)[0] == pytest.approx(2 * 125 / (250 + 250))
    # on the hidden part alone: it explains nothing either way, and is charged its volume
    b = np.array([False, True])
    assert combine(hidden, union, parts=b)[0] == 0.0 == combine(hidden, own, parts=b)[0]


def test_thesis_form_ignores_unexplained_voxels():
    body = _two_boxes(0.1)
    occ = np.zeros((15, 5, 5), np.uint8)
    occ[:5] = 1  # only the first cube is observed ...
    occ[10:] = 1  # ... and another one nobody explains
    obs = Observation(occ, origin=(-0.04, -0.04, -0.04), voxel_size=V, margin=0.0)
    c = Scorer(body, V).state_counts(obs, np.zeros((1, 1)))
    assert c.hits_first[0].tolist() == [125, 0]
    thesis = combine(c, WeightParams(form="thesis"))[0]
    assert thesis == pytest.approx(0.5)  # half the model's points explained
    masked = combine(c, WeightParams(form="thesis", part_weights=(1.0, 0.0)))[0]
    assert masked == pytest.approx(1.0)  # the mask looks at part a only
    dice = combine(c, WeightParams())[0]
    assert dice == pytest.approx(2 * 125 / (250 + 250))  # the unexplained cube costs
    # restricted to part a, Dice still sees the voxels nobody claimed
    part_a = combine(c, WeightParams(), parts=np.array([True, False]))[0]
    assert part_a == pytest.approx(2 * 125 / (125 + 250))
    scores = c.part_scores()
    np.testing.assert_allclose(scores[0], [1.0, 0.0])


def test_params_validation_and_errors(body, scene):
    with pytest.raises(ValueError, match="form"):
        WeightParams(form="magic")
    with pytest.raises(ValueError, match="penalty"):
        WeightParams(self_overlap_penalty=-1)
    with pytest.raises(ValueError, match="part weights"):
        WeightParams(part_weights=(0.0, 0.0))
    q, occ, lo = scene
    scorer = Scorer(body, V)
    with pytest.raises(ValueError, match="voxels"):
        scorer.counts(Observation(occ, lo, 0.03), np.zeros((1, body.n_segments, 4, 4)))
    with pytest.raises(ValueError, match="transforms"):
        scorer.counts(Observation(occ, lo, V), np.zeros((1, 3, 4, 4)))
    with pytest.raises(ValueError, match=r"\(X, Y, Z\)"):
        Observation(np.zeros((3, 3)), lo, V)


def test_empty_observation(body):
    obs = Observation(np.zeros((4, 4, 4), np.uint8), (0, 0, 0), V)
    w = Scorer(body, V).weigh(obs, body.rest_state()[None])
    assert w[0] == 0.0


def test_dice_kernel_gives_the_numpy_expression_bit_for_bit():
    """The Dice form is combined by a kernel (integer sums); the expression it replaces, written out."""
    from core.measure.weight import PartCounts

    rng = np.random.default_rng(3)
    N, S = 300, 18
    hits = rng.integers(0, 400, (N, S)).astype(np.int32)
    model = (hits + rng.integers(0, 200, (N, S))).astype(np.int32)
    zero = np.zeros((N, S), np.int32)
    params = WeightParams(form="dice")
    for n_occupied in (0, 900, 5000, 40_000):
        counts = PartCounts(hits, hits, model, zero, n_points=np.full(S, 500), n_occupied=n_occupied)
        for parts in (None, np.arange(S) < 5, np.arange(S) == 7, np.zeros(S, bool)):
            sel = np.ones(S, bool) if parts is None else parts
            h = hits[:, sel].sum(axis=1).astype(np.float64)
            if parts is None:
                denom = model.sum(axis=1) + n_occupied
            else:
                denom = model[:, sel].sum(axis=1) + np.maximum(n_occupied - hits[:, ~sel].sum(axis=1), 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                want = np.clip(np.where(denom > 0, 2.0 * h / denom, 0.0), 0.0, 1.0)
            got = combine(counts, params, parts)
            assert got.tobytes() == want.tobytes(), (n_occupied, parts)


@pytest.mark.parametrize("dtype", [np.bool_, np.uint8, np.float32])
def test_observation_keeps_the_occupied_box_and_its_margin(dtype):
    occ = np.zeros((20, 30, 40), dtype)
    occ[3, 5:9, 30] = 1
    occ[11, 7, 2] = 2
    obs = Observation(occ, (1.0, 2.0, 3.0), 0.1, margin=0.15)  # two voxels of margin, cut at the grid's border
    assert obs.offset.tolist() == [1, 3, 0] and obs.occupancy.shape == (13, 8, 33)
    np.testing.assert_allclose(obs.origin, [1.1, 2.3, 3.0])
    assert obs.n_occupied == 5 and obs.occupancy.sum() == 5 and obs.occupancy.dtype == np.uint8
    assert obs.occupancy[3 - 1, 5 - 3, 30] == 1 and obs.occupancy[11 - 1, 7 - 3, 2] == 1
    empty = Observation(np.zeros((4, 4, 4), dtype), (0.0, 0.0, 0.0), 0.1)
    assert empty.n_occupied == 0 and empty.occupancy.shape == (1, 1, 1)
