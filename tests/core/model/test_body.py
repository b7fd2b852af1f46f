"""Tests of the static body model (core.model.body): construction, validation, state vectors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from core.errors import ModelError, StateError
from core.model.body import (
    AXES,
    Body,
    Box,
    EllipticCylinder,
    Ellipsoid,
    EvalPoint,
    JointAxis,
    Placement,
    Segment,
    Sphere,
)
from core.model.kinematics import forward_kinematics

DEG = math.pi / 180.0


# ----------------------------------------------------------------------------- helpers


def _root(name="root", **kw):
    kw.setdefault(
        "axes",
        (
            JointAxis("tx", -1.0, 1.0),
            JointAxis("ty", -1.0, 1.0),
            JointAxis("tz", -1.0, 1.0),
            JointAxis("rx", -math.pi, math.pi, circular=True),
            JointAxis("ry", -math.pi / 2, math.pi / 2),
            JointAxis("rz", -math.pi, math.pi, circular=True),
        ),
    )
    return Segment(name, None, **kw)


def small_body() -> Body:
    """root -> a -> b, root -> c; a few locked axes, points on every segment but c."""
    return Body(
        [
            _root(points=(EvalPoint("p_root"),), shapes=(Sphere(0.1),)),
            Segment(
                "a",
                "root",
                joint="ja",
                anchor=Placement((0.0, 0.0, 0.3)),
                axes=(JointAxis("rz", -0.5, 0.7), JointAxis("rx", -1.0, 2.0), JointAxis("ry", locked=True, value=0.25)),
                shapes=(Box(0.1, 0.1, 0.3, Placement((0, 0, 0.15))),),
                points=(EvalPoint("p_a", (0.0, 0.0, 0.3)),),
            ),
            Segment(
                "b",
                "a",
                anchor=Placement((0.0, 0.0, 0.3)),
                axes=(JointAxis("rx", -2.0, 0.1),),
                points=(EvalPoint("p_b", (0.0, 0.1, 0.0)),),
            ),
            Segment("c", "root", anchor=Placement((0.2, 0.0, 0.0), (0.1, 0.2, 0.3)), axes=(JointAxis("ry", 0.2, 0.9),)),
        ],
        name="small",
    )


def random_tree_segments(rng: np.random.Generator, n: int) -> list[Segment]:
    """A random tree of ``n`` segments (given parents first), named s0..s{n-1}."""
    segs = [_root("s0")]
    for i in range(1, n):
        parent = f"s{rng.integers(0, i)}"
        segs.append(
            Segment(
                f"s{i}", parent, anchor=Placement(tuple(rng.uniform(-0.3, 0.3, 3))), axes=(JointAxis("rx", -1.0, 1.0),)
            )
        )
    return segs


# ----------------------------------------------------------------------------- validation


def test_duplicate_segment_names():
    with pytest.raises(ModelError, match="duplicate segment name 'a'"):
        Body([_root(), Segment("a", "root"), Segment("a", "root")])


def test_missing_parent():
    with pytest.raises(ModelError, match="segment 'a': parent 'nowhere' does not exist"):
        Body([_root(), Segment("a", "nowhere")])


def test_cycle_is_reported():
    with pytest.raises(ModelError, match=r"'a', 'b' form a cycle"):
        Body([_root(), Segment("a", "b"), Segment("b", "a")])


def test_longer_cycle_hanging_off_nothing():
    with pytest.raises(ModelError, match="cycle"):
        Body([_root(), Segment("ok", "root"), Segment("x", "z"), Segment("y", "x"), Segment("z", "y")])


def test_own_parent():
    with pytest.raises(ModelError, match="'a' is its own parent"):
        Body([_root(), Segment("a", "a")])


def test_two_roots():
    with pytest.raises(ModelError, match=r"2 root segments \(root, other\); exactly one"):
        Body([_root(), Segment("other", None), Segment("a", "root")])


def test_no_root():
    with pytest.raises(ModelError, match="no root segment"):
        Body([Segment("a", "b"), Segment("b", "a")])


def test_empty_body_has_no_root():
    with pytest.raises(ModelError, match="no root segment"):
        Body([])


@pytest.mark.parametrize("axis", ["tx", "ty", "tz"])
@pytest.mark.parametrize("locked", [False, True])
def test_translation_axis_on_non_root(axis, locked):
    with pytest.raises(ModelError, match=f"segment 'a': only the root may translate \\(axis {axis}\\)"):
        Body([_root(), Segment("a", "root", axes=(JointAxis(axis, -1.0, 1.0, locked=locked),))])


@pytest.mark.parametrize("axis", AXES)
def test_lower_above_upper(axis):
    with pytest.raises(ModelError, match=f"axis {axis}: lower limit .* is above upper limit"):
        JointAxis(axis, 0.5, 0.4)


def test_lower_above_upper_message_in_degrees_for_angles():
    with pytest.raises(ModelError, match=r"lower limit 30 deg is above upper limit 10 deg"):
        JointAxis("rx", 30 * DEG, 10 * DEG)
    with pytest.raises(ModelError, match=r"lower limit 0.5 m is above upper limit 0.25 m"):
        JointAxis("tx", 0.5, 0.25)


def test_equal_limits_allowed():
    ax = JointAxis("rx", 0.3, 0.3)
    assert ax.lower == ax.upper == 0.3


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", ["lower", "upper", "value"])
def test_non_finite_axis_numbers(field, bad):
    with pytest.raises(ModelError, match=f"axis rx: {field} must be finite"):
        JointAxis("rx", **{field: bad})


def test_unknown_axis():
    with pytest.raises(ModelError, match="unknown joint axis 'rw'"):
        JointAxis("rw")


@pytest.mark.parametrize("axis", ["tx", "ty", "tz"])
def test_circular_translation_rejected(axis):
    with pytest.raises(ModelError, match="a translation cannot be circular"):
        JointAxis(axis, circular=True)


SHAPE_CASES = [
    (EllipticCylinder, ("r1", "r2", "h"), "elliptic cylinder"),
    (Ellipsoid, ("a", "b", "c"), "ellipsoid"),
    (Box, ("sx", "sy", "sz"), "box"),
    (Sphere, ("r",), "sphere"),
]


@pytest.mark.parametrize("bad", [0.0, -0.0, -0.05, math.nan, math.inf])
@pytest.mark.parametrize("cls, fields, label", SHAPE_CASES, ids=[c[2] for c in SHAPE_CASES])
def test_shape_sizes_must_be_positive(cls, fields, label, bad):
    for k, f in enumerate(fields):
        sizes = [0.1] * len(fields)
        sizes[k] = bad
        with pytest.raises(ModelError, match=f"{label} {f} must be a positive length"):
            cls(*sizes)


def test_shape_sizes_are_floats():
    s = EllipticCylinder(1, 1, 2)
    assert (s.r1, s.r2, s.h) == (1.0, 1.0, 2.0) and isinstance(s.r1, float)


def test_duplicate_point_names_across_segments():
    with pytest.raises(ModelError, match="duplicate evaluation point name.*: p"):
        Body([_root(points=(EvalPoint("p"),)), Segment("a", "root", points=(EvalPoint("p", (0, 0, 1)),))])


def test_duplicate_point_names_in_one_segment():
    with pytest.raises(ModelError, match="duplicate evaluation point name.*: q"):
        Body([_root(points=(EvalPoint("q"), EvalPoint("q", (1, 0, 0))))])


def test_empty_point_name():
    with pytest.raises(ModelError, match="non-empty name"):
        EvalPoint("")


def test_duplicate_joint_names():
    with pytest.raises(ModelError, match="segments 'a' and 'b' use the same joint name 'knee'"):
        Body([_root(), Segment("a", "root", joint="knee"), Segment("b", "a", joint="knee")])


def test_joint_name_clashing_with_default_joint_name():
    # segment "b" has no joint name, so its joint is called "b" -- and "a" already uses that
    with pytest.raises(ModelError, match="same joint name 'b'"):
        Body([_root(), Segment("a", "root", joint="b"), Segment("b", "root")])


@pytest.mark.parametrize("axis", AXES)
def test_duplicate_axis_in_segment(axis):
    with pytest.raises(ModelError, match=f"segment 'a': axis {axis} given twice"):
        Segment("a", "root", axes=(JointAxis(axis), JointAxis("rz" if axis != "rz" else "rx"), JointAxis(axis)))


@pytest.mark.parametrize("name", ["", "   "])
def test_segment_needs_name(name):
    with pytest.raises(ModelError, match="non-empty name"):
        Segment(name)


@pytest.mark.parametrize("v", [(0, 0), (0, 0, 0, 0), (0, math.nan, 0), ("a", 0, 0), None])
def test_placement_rejects_bad_vectors(v):
    with pytest.raises(ModelError, match="placement translation: expected three"):
        Placement(translation=v)
    with pytest.raises(ModelError, match="placement rotation: expected three"):
        Placement(rotation=v)


def test_unknown_lookups_raise_model_error():
    body = small_body()
    with pytest.raises(ModelError, match="no segment named 'zz' in body 'small'"):
        body.segment("zz")
    with pytest.raises(ModelError, match="no DOF named 'a.rx'"):  # the joint of segment a is "ja"
        body.dof("a.rx")
    with pytest.raises(ModelError, match="no evaluation point named 'p_c'"):
        body.point("p_c")


# ----------------------------------------------------------------------------- topology


@pytest.mark.parametrize("seed", range(8))
def test_topological_order_from_scrambled_input(seed):
    rng = np.random.default_rng(seed)
    segs = random_tree_segments(rng, int(rng.integers(2, 15)))
    scrambled = [segs[i] for i in rng.permutation(len(segs))]
    body = Body(scrambled)
    assert body.parents[0] == -1
    assert all(0 <= body.parents[i] < i for i in range(1, body.n_segments))
    # same tree: every segment's parent index points to the segment named as its parent
    assert sorted(body.segment_names) == sorted(s.name for s in segs)
    for i, s in enumerate(body.segments):
        if s.parent is not None:
            assert body.segment_names[body.parents[i]] == s.parent
    # a body from the unscrambled list has the same parent relation
    ref = Body(segs)
    assert {(s.name, s.parent) for s in ref.segments} == {(s.name, s.parent) for s in body.segments}


def test_depth_first_order_children_in_given_order():
    body = Body(
        [
            Segment("b2", "b"),
            Segment("a", "root"),
            Segment("b", "root"),
            _root(),
            Segment("a1", "a"),
            Segment("b1", "b"),
        ]
    )
    assert body.segment_names == ("root", "a", "a1", "b", "b2", "b1")
    assert body.parents.tolist() == [-1, 0, 1, 0, 3, 3]


def test_children_and_subtree():
    body = Body(
        [
            _root(),
            Segment("a", "root"),
            Segment("a1", "a"),
            Segment("a2", "a"),
            Segment("a11", "a1"),
            Segment("b", "root"),
        ]
    )
    idx = body.segment_index
    assert body.segment_names == ("root", "a", "a1", "a11", "a2", "b")
    assert body.children(idx("root")) == [idx("a"), idx("b")]
    assert body.children(idx("a")) == [idx("a1"), idx("a2")]
    assert body.children(idx("a11")) == []
    assert body.subtree(idx("root")) == list(range(6))
    assert body.subtree(idx("a")) == [idx("a"), idx("a1"), idx("a11"), idx("a2")]
    assert body.subtree(idx("a1")) == [idx("a1"), idx("a11")]
    assert body.subtree(idx("b")) == [idx("b")]


@pytest.mark.parametrize("seed", range(5))
def test_subtree_matches_ancestor_walk(seed):
    rng = np.random.default_rng(100 + seed)
    body = Body(random_tree_segments(rng, 12))
    for s in range(body.n_segments):
        expect = []
        for i in range(body.n_segments):
            j = i
            while j >= 0 and j != s:
                j = body.parents[j]
            if j == s:
                expect.append(i)
        assert body.subtree(s) == expect
        assert body.children(s) == [i for i in range(body.n_segments) if body.parents[i] == s]


# ----------------------------------------------------------------------------- state vector


def test_dof_order_and_names():
    body = small_body()
    assert body.dof_names == (
        "root.tx",
        "root.ty",
        "root.tz",
        "root.rx",
        "root.ry",
        "root.rz",
        "ja.rx",
        "ja.rz",  # ry is locked; rz given before rx but sorted
        "b.rx",  # joint name defaults to the segment name
        "c.ry",
    )
    assert body.n_dofs == 10
    assert body.dof("ja.rz") == 7
    assert body.dof_segment.tolist() == [0] * 6 + [1, 1, 2, 3]
    assert body.dof_axis.tolist() == [0, 1, 2, 3, 4, 5, 3, 5, 3, 4]
    assert body.is_rotation().tolist() == [False] * 3 + [True] * 7
    np.testing.assert_allclose(body.lower, [-1, -1, -1, -math.pi, -math.pi / 2, -math.pi, -1.0, -0.5, -2.0, 0.2])
    np.testing.assert_allclose(body.upper, [1, 1, 1, math.pi, math.pi / 2, math.pi, 2.0, 0.7, 0.1, 0.9])
    assert body.circular.tolist() == [False, False, False, True, False, True, False, False, False, False]
    # the dof_index table maps (segment, axis) to the state
    for d in range(body.n_dofs):
        assert body.dof_index[body.dof_segment[d], body.dof_axis[d]] == d
    assert np.count_nonzero(body.dof_index >= 0) == body.n_dofs


def test_axes_sorted_within_segment():
    seg = Segment("x", axes=(JointAxis("rz"), JointAxis("tx"), JointAxis("rx"), JointAxis("ty")))
    assert [a.axis for a in seg.axes] == ["tx", "ty", "rx", "rz"]
    assert seg.axis("rx").axis == "rx" and seg.axis("ry") is None


def test_locked_axes_are_excluded_and_used_as_fixed_values():
    body = small_body()
    a = body.segment_index("a")
    assert "ja.ry" not in body.dof_names
    assert body.dof_index[a, AXES.index("ry")] == -1
    assert body.dof_fixed[a, AXES.index("ry")] == 0.25
    # the same body with ry free: setting it to 0.25 gives the same pose
    free = body.with_segment(
        "a", axes=(JointAxis("rz", -0.5, 0.7), JointAxis("rx", -1.0, 2.0), JointAxis("ry", -1.0, 1.0))
    )
    assert free.dof_names[6:9] == ("ja.rx", "ja.ry", "ja.rz")
    rng = np.random.default_rng(7)
    for q in body.random_states(rng, 5):
        q_free = np.concatenate([q[:7], [0.25], q[7:]])
        T1, P1 = forward_kinematics(body, q)
        T2, P2 = forward_kinematics(free, q_free)
        np.testing.assert_allclose(T1, T2, atol=1e-12)
        np.testing.assert_allclose(P1, P2, atol=1e-12)
        # and it differs from ry = 0, so the locked value matters
        q_zero = q_free.copy()
        q_zero[7] = 0.0
        assert not np.allclose(forward_kinematics(free, q_zero)[1], P1)


def test_locked_root_translation_value_used():
    body = Body(
        [Segment("r", axes=(JointAxis("tx", locked=True, value=0.4), JointAxis("tz", -1, 1)), points=(EvalPoint("p"),))]
    )
    assert body.dof_names == ("r.tz",)
    _, P = forward_kinematics(body, [0.3])
    np.testing.assert_allclose(P, [[0.4, 0.0, 0.3]], atol=1e-15)


def test_arrays_are_read_only():
    body = small_body()
    for a in (
        body.parents,
        body.anchor_R,
        body.anchor_t,
        body.dof_index,
        body.dof_fixed,
        body.lower,
        body.upper,
        body.circular,
        body.point_local,
    ):
        with pytest.raises(ValueError):
            a[(0,) * a.ndim] = 1


def test_check_state_accepts_lists_and_returns_float64():
    body = small_body()
    q = body.check_state([0] * body.n_dofs)
    assert q.dtype == np.float64 and q.shape == (10,)
    Q = body.check_state(np.zeros((3, 10), dtype=np.float32), batch=True)
    assert Q.dtype == np.float64 and Q.shape == (3, 10)


@pytest.mark.parametrize(
    "shape, batch",
    [((9,), False), ((11,), False), ((1, 10), False), ((), False), ((10,), True), ((2, 9), True), ((2, 2, 10), True)],
)
def test_check_state_shape_errors(shape, batch):
    body = small_body()
    with pytest.raises(StateError, match=r"state has shape .*expected .*D = 10 for body 'small'"):
        body.check_state(np.zeros(shape), batch=batch)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("batch", [False, True])
def test_check_state_non_finite(bad, batch):
    body = small_body()
    q = np.zeros((4, 10) if batch else 10)
    q[(1, 3) if batch else 3] = bad
    with pytest.raises(StateError, match="NaN or infinite"):
        body.check_state(q, batch=batch)


def test_rest_state_clipped_into_limits():
    body = small_body()
    rest = body.rest_state()
    expect = np.zeros(10)
    expect[body.dof("c.ry")] = 0.2  # 0 is below its lower limit
    np.testing.assert_array_equal(rest, expect)
    assert body.within_limits(rest)


def test_wrap_circular_only():
    body = small_body()
    q = np.zeros(10)
    q[3] = 1.5 * math.pi  # root.rx, circular
    q[5] = -1.25 * math.pi  # root.rz, circular
    q[4] = 1.5 * math.pi  # root.ry, not circular
    q[6] = 7.0  # ja.rx, not circular
    w = body.wrap(q)
    assert w[3] == pytest.approx(-0.5 * math.pi)
    assert w[5] == pytest.approx(0.75 * math.pi)
    assert w[4] == 1.5 * math.pi and w[6] == 7.0
    assert q[3] == 1.5 * math.pi  # input untouched


@pytest.mark.parametrize(
    "a, expect",
    [
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (0.0, 0.0),
        (2 * math.pi, 0.0),
        (-3 * math.pi, -math.pi),
        (3.0, 3.0),
        (-3.2, 2 * math.pi - 3.2),
        (10.0, 10.0 - 4 * math.pi),
    ],
)
def test_wrap_into_half_open_interval(a, expect):
    body = small_body()
    q = np.zeros(10)
    q[3] = a
    assert body.wrap(q)[3] == pytest.approx(expect, abs=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_wrap_random_batch(seed):
    body = small_body()
    rng = np.random.default_rng(seed)
    q = rng.uniform(-50, 50, size=(200, 10))
    w = body.wrap(q)
    c = body.circular
    assert np.all(w[:, c] >= -math.pi) and np.all(w[:, c] < math.pi)
    # same angle: differs by a multiple of 2 pi
    k = (q[:, c] - w[:, c]) / (2 * math.pi)
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    np.testing.assert_array_equal(w[:, ~c], q[:, ~c])


@pytest.mark.parametrize("seed", range(3))
def test_clip(seed):
    body = small_body()
    rng = np.random.default_rng(seed)
    q = rng.uniform(-10, 10, size=(100, 10))
    c = body.clip(q)
    nc = ~body.circular
    np.testing.assert_array_equal(c[:, nc], np.clip(q[:, nc], body.lower[nc], body.upper[nc]))
    np.testing.assert_allclose(c[:, body.circular], body.wrap(q)[:, body.circular])
    assert np.all(body.within_limits(c))
    # clipping is idempotent and leaves states within limits alone
    np.testing.assert_array_equal(body.clip(c), c)
    inside = body.random_states(rng, 20)
    np.testing.assert_array_equal(body.clip(inside), body.wrap(inside))


def test_difference_shortest_way_round_for_circular():
    body = small_body()
    a = np.zeros(10)
    b = np.zeros(10)
    a[[3, 5, 4, 6]] = 179 * DEG
    b[[3, 5, 4, 6]] = -179 * DEG
    d = body.difference(a, b)
    assert d[3] == pytest.approx(-2 * DEG)  # root.rx, circular
    assert d[5] == pytest.approx(-2 * DEG)  # root.rz, circular
    assert d[4] == pytest.approx(358 * DEG)  # root.ry, plain
    assert d[6] == pytest.approx(358 * DEG)  # ja.rx, plain
    d2 = body.difference(b, a)
    assert d2[3] == pytest.approx(2 * DEG) and d2[4] == pytest.approx(-358 * DEG)


@pytest.mark.parametrize("seed", range(3))
def test_difference_random(seed):
    body = small_body()
    rng = np.random.default_rng(seed)
    a = rng.uniform(-7, 7, size=(50, 10))
    b = rng.uniform(-7, 7, size=(50, 10))
    d = body.difference(a, b)
    c = body.circular
    np.testing.assert_array_equal(d[:, ~c], a[:, ~c] - b[:, ~c])
    assert np.all(np.abs(d[:, c]) <= math.pi)
    k = (a[:, c] - b[:, c] - d[:, c]) / (2 * math.pi)
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    # b + d reaches a (modulo 2 pi on circular DOFs)
    np.testing.assert_allclose(body.wrap(b + d), body.wrap(a), atol=1e-9)


def test_within_limits():
    body = small_body()
    q = body.rest_state()
    assert body.within_limits(q)
    q2 = q.copy()
    q2[body.dof("ja.rx")] = 2.0 + 1e-13  # within the tolerance
    assert body.within_limits(q2)
    q2[body.dof("ja.rx")] = 2.0 + 1e-6
    assert not body.within_limits(q2)
    q3 = q.copy()
    q3[3] = 100.0  # circular DOFs are never out of limits
    assert body.within_limits(q3)
    batch = np.stack([q, q2, q3])
    assert body.within_limits(batch).tolist() == [True, False, True]


@pytest.mark.parametrize("seed", range(3))
def test_random_states(seed):
    body = small_body()
    Q = body.random_states(np.random.default_rng(seed), 500)
    assert Q.shape == (500, 10)
    assert np.all(Q >= body.lower) and np.all(Q <= body.upper)
    assert np.all(body.within_limits(Q))
    # reproducible and actually spread out over the ranges
    np.testing.assert_array_equal(Q, body.random_states(np.random.default_rng(seed), 500))
    span = (Q.max(0) - Q.min(0)) / (body.upper - body.lower)
    assert np.all(span > 0.9)


def test_random_states_translation_spread():
    body = small_body()
    rng = np.random.default_rng(3)
    centre = body.rest_state()
    centre[:3] = [0.5, -0.2, 0.95]
    Q = body.random_states(rng, 300, translation_spread=0.1, centre=centre)
    assert np.all(np.abs(Q[:, :3] - centre[:3]) <= 0.1)
    assert np.all(Q[:, 2] <= 1.0)  # clipped at the upper limit of tz
    assert np.all(body.within_limits(Q))
    Q0 = body.random_states(rng, 300, translation_spread=0.05)
    assert np.all(np.abs(Q0[:, :3]) <= 0.05)
    assert (Q0[:, 6].max() - Q0[:, 6].min()) > 2.5  # angles still over their full range


# ----------------------------------------------------------------------------- equality, derived bodies


def test_equality_and_hash():
    a, b = small_body(), small_body()
    assert a is not b and a == b and hash(a) == hash(b)
    assert a != Body(a.segments, name="other")
    assert a.replace_segments(a.segments) == a
    changed = a.with_segment("b", axes=(JointAxis("rx", -2.0, 0.2),))
    assert changed != a
    assert changed.segment("b").axes[0].upper == 0.2 and a.segment("b").axes[0].upper == 0.1
    assert (a == "small") is False
    assert len({a, b, changed}) == 2


def test_equality_follows_the_state_layout():
    root, a, b, c = small_body().segments
    # parents after children, siblings in the same order: same tree, same order, equal
    assert Body([b, a, c, root], name="small") == small_body()
    # siblings swapped: the DOFs come in another order, so the bodies differ
    swapped = Body([root, c, a, b], name="small")
    assert swapped.segment_names == ("root", "c", "a", "b")
    assert swapped.dof_names[6:] == ("c.ry", "ja.rx", "ja.rz", "b.rx")
    assert swapped != small_body()


def test_segments_are_frozen():
    body = small_body()
    with pytest.raises(AttributeError):
        body.segments[0].name = "x"  # type: ignore[misc]


def test_points():
    body = small_body()
    assert body.point_names == ("p_root", "p_a", "p_b")
    assert body.n_points == 3
    assert body.point("p_b") == 2
    assert body.point_segment.tolist() == [0, 1, 2]
    np.testing.assert_array_equal(body.point_local, [[0, 0, 0], [0, 0, 0.3], [0, 0.1, 0]])


def test_body_without_points():
    body = Body([Segment("only", axes=(JointAxis("rz"),))])
    assert body.n_points == 0 and body.point_local.shape == (0, 3)


def test_summary_and_repr():
    body = small_body()
    s = body.summary()
    assert s["name"] == "small"
    assert s["dofs"] == 10
    assert s["dof_names"] == list(body.dof_names)
    assert s["eval_points"] == ["p_root", "p_a", "p_b"]
    assert [seg["name"] for seg in s["segments"]] == ["root", "a", "b", "c"]
    assert s["segments"][1] == {
        "name": "a",
        "parent": "root",
        "joint": "ja",
        "dofs": ["ja.rx", "ja.rz"],
        "shapes": ["box"],
    }
    assert s["segments"][0]["shapes"] == ["sphere"] and s["segments"][0]["parent"] is None
    assert s["segments"][3]["shapes"] == [] and s["segments"][3]["dofs"] == ["c.ry"]
    assert json.loads(json.dumps(s)) == s  # plain data
    assert repr(body) == "Body('small', segments=4, dofs=10, points=3)"


def test_placement_matrix():
    p = Placement((1.0, 2.0, 3.0), (0.1, -0.2, 0.3))
    M = p.matrix()
    assert M.shape == (4, 4)
    np.testing.assert_array_equal(M[3], [0, 0, 0, 1])
    np.testing.assert_array_equal(M[:3, 3], [1, 2, 3])
    R = M[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0)
