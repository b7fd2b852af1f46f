"""Tests of forward kinematics (core.model.kinematics, core.model._kernels) and rotations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.errors import StateError
from core.model.body import AXES, Body, EvalPoint, JointAxis, Placement, Segment
from core.model.default import build_default_body
from core.model.kinematics import eval_points, forward_kinematics, forward_kinematics_batch, forward_kinematics_numpy
from core.model.rotations import (
    angle_difference,
    euler_zyx,
    euler_zyx_batch,
    matrix_to_euler_zyx,
    transform,
    wrap_angle,
)


# ----------------------------------------------------------------------------- helpers


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def hom(R=np.eye(3), t=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def naive_fk(body: Body, q):
    """Independent reference: one 4x4 product per segment, from the segments' own description."""
    q = np.asarray(q, dtype=float)
    T = []
    for _s, seg in enumerate(body.segments):
        v = dict.fromkeys(AXES, 0.0)
        for ax in seg.axes:
            v[ax.axis] = ax.value if ax.locked else q[body.dof(f"{seg.joint}.{ax.axis}")]
        ar = seg.anchor.rotation
        anchor = hom(Rz(ar[2]) @ Ry(ar[1]) @ Rx(ar[0]), seg.anchor.translation)
        local = anchor @ hom(t=(v["tx"], v["ty"], v["tz"])) @ hom(Rz(v["rz"]) @ Ry(v["ry"]) @ Rx(v["rx"]))
        parent = np.eye(4) if seg.parent is None else T[body.segment_index(seg.parent)]
        T.append(parent @ local)
    T = np.array(T)
    P = np.array([(T[s] @ np.append(p, 1.0))[:3] for s, p in zip(body.point_segment, body.point_local)])
    return T, P.reshape(-1, 3)


def random_body(rng: np.random.Generator, n_segments: int, chain: bool = True) -> Body:
    """A random body with random anchors (rotated too), random joint axes, some locked at nonzero values."""

    def axes(root):
        out = []
        names = AXES if root else AXES[3:]
        for a in names:
            r = rng.random()
            if r < 0.2:
                continue  # absent
            lo, hi = sorted(rng.uniform(-2.5, 2.5, 2))
            if r < 0.45:
                out.append(JointAxis(a, lo, hi, locked=True, value=float(rng.uniform(-1, 1))))
            else:
                out.append(JointAxis(a, lo, hi))
        rng.shuffle(out)
        return tuple(out)

    segs = []
    for i in range(n_segments):
        parent = None if i == 0 else (f"s{i - 1}" if chain else f"s{rng.integers(0, i)}")
        anchor = Placement(tuple(rng.uniform(-0.4, 0.4, 3)), tuple(rng.uniform(-math.pi, math.pi, 3)))
        pts = tuple(EvalPoint(f"p{i}_{k}", tuple(rng.uniform(-0.3, 0.3, 3))) for k in range(rng.integers(0, 3)))
        segs.append(Segment(f"s{i}", parent, anchor=anchor, axes=axes(i == 0), points=pts))
    body = Body(segs, name="random")
    assert body.n_dofs > 0
    return body


@pytest.fixture(scope="module")
def default():
    return build_default_body()


# ----------------------------------------------------------------------------- numba vs numpy vs naive


@pytest.mark.parametrize("seed", range(3))
def test_kernel_matches_numpy_on_default_body(default, seed):
    rng = np.random.default_rng(seed)
    Q = default.random_states(rng, 64, translation_spread=1.0)
    T1, P1 = forward_kinematics_batch(default, Q)
    T2, P2 = forward_kinematics_numpy(default, Q)
    assert T1.shape == (64, 18, 4, 4) and P1.shape == (64, 15, 3)
    np.testing.assert_allclose(T1, T2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(P1, P2, rtol=0, atol=1e-9)


@pytest.mark.parametrize("n", [1, 5, 63, 64, 200])
def test_serial_and_parallel_kernels_agree(default, n):
    """Small batches go through the serial kernel, large ones through the parallel one: same result."""
    from core.model import _kernels
    from core.model.kinematics import SERIAL_BELOW

    Q = default.random_states(np.random.default_rng(n), n, translation_spread=1.0)
    T1, P1 = forward_kinematics_batch(default, Q)
    T2, P2 = forward_kinematics_numpy(default, Q)
    np.testing.assert_allclose(T1, T2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(P1, P2, rtol=0, atol=1e-9)
    args = (
        default.parents,
        default.anchor_R,
        default.anchor_t,
        default.dof_index,
        default.dof_fixed,
        default.point_segment,
        default.point_local,
    )
    Ts, Ps = np.empty_like(T1), np.empty_like(P1)
    Tp, Pp = np.empty_like(T1), np.empty_like(P1)
    _kernels.fk_serial(Q, *args, Ts, Ps)
    _kernels.fk_batch(Q, *args, Tp, Pp)
    np.testing.assert_array_equal(Ts, Tp)
    np.testing.assert_array_equal(Ps, Pp)
    assert SERIAL_BELOW > 1


def test_kernel_matches_numpy_outside_limits(default):
    # FK does not clip: wild states give the same answer in both implementations
    Q = np.random.default_rng(11).uniform(-10, 10, size=(32, default.n_dofs))
    T1, P1 = forward_kinematics_batch(default, Q)
    T2, P2 = forward_kinematics_numpy(default, Q)
    np.testing.assert_allclose(T1, T2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(P1, P2, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("chain", [True, False], ids=["chain", "tree"])
def test_kernel_matches_numpy_and_naive_on_random_bodies(seed, chain):
    rng = np.random.default_rng(1000 + seed)
    body = random_body(rng, int(rng.integers(1, 8)), chain=chain)
    assert np.any(body.anchor_R != np.eye(3))  # nonzero anchor rotations
    Q = rng.uniform(-3, 3, size=(10, body.n_dofs))
    T1, P1 = forward_kinematics_batch(body, Q)
    T2, P2 = forward_kinematics_numpy(body, Q)
    np.testing.assert_allclose(T1, T2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(P1, P2, rtol=0, atol=1e-9)
    for n in range(len(Q)):
        Tn, Pn = naive_fk(body, Q[n])
        np.testing.assert_allclose(T1[n], Tn, rtol=0, atol=1e-9)
        np.testing.assert_allclose(P1[n], Pn, rtol=0, atol=1e-9)


def test_random_bodies_have_locked_nonzero_axes():
    # guard for the test above: the generator does produce locked axes with nonzero values
    rng = np.random.default_rng(1000)
    found = False
    for _ in range(10):
        body = random_body(rng, 5)
        found |= bool(np.any((body.dof_index < 0) & (body.dof_fixed != 0)))
    assert found


def test_naive_reference_matches_default_body(default):
    rng = np.random.default_rng(5)
    Q = default.random_states(rng, 4, translation_spread=0.5)
    T, P = forward_kinematics_batch(default, Q)
    for n in range(4):
        Tn, Pn = naive_fk(default, Q[n])
        np.testing.assert_allclose(T[n], Tn, atol=1e-12)
        np.testing.assert_allclose(P[n], Pn, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_transforms_are_rigid(default, seed):
    Q = default.random_states(np.random.default_rng(seed), 16)
    T, _ = forward_kinematics_batch(default, Q)
    R = T[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_array_equal(T[..., 3, :], np.broadcast_to([0, 0, 0, 1.0], T[..., 3, :].shape))


def test_anchor_and_point_overrides(default):
    rng = np.random.default_rng(9)
    Q = default.random_states(rng, 8)
    at = default.anchor_t * rng.uniform(0.8, 1.2, size=default.anchor_t.shape)
    pl = default.point_local + rng.uniform(-0.05, 0.05, size=default.point_local.shape)
    T1, P1 = forward_kinematics_batch(default, Q, anchor_t=at, point_local=pl)
    T2, P2 = forward_kinematics_numpy(default, Q, anchor_t=at, point_local=pl)
    np.testing.assert_allclose(T1, T2, atol=1e-9)
    np.testing.assert_allclose(P1, P2, atol=1e-9)
    _, P0 = forward_kinematics_batch(default, Q)
    assert not np.allclose(P0, P1)
    # the body itself is untouched
    np.testing.assert_array_equal(forward_kinematics_batch(default, Q)[1], P0)


@pytest.mark.parametrize("kw", [{"anchor_t": np.zeros((17, 3))}, {"point_local": np.zeros((15, 2))}])
def test_override_shape_errors(default, kw):
    with pytest.raises(StateError, match="do not match the body's shapes"):
        forward_kinematics_batch(default, default.rest_state()[None], **kw)


# ----------------------------------------------------------------------------- hand-computed cases


def test_rest_state_of_translation_only_body_is_accumulated_translation():
    segs = [
        Segment(
            "r",
            None,
            anchor=Placement((0.1, 0.2, 0.9)),
            axes=(JointAxis("rz", -1, 1), JointAxis("tx", -1, 1)),
            points=(EvalPoint("r0", (0.0, 0.0, 0.05)),),
        ),
        Segment(
            "a",
            "r",
            anchor=Placement((0.0, 0.0, 0.3)),
            axes=(JointAxis("rx", -1, 1),),
            points=(EvalPoint("a0", (0.01, 0.02, 0.03)),),
        ),
        Segment("b", "a", anchor=Placement((0.2, -0.1, 0.0)), axes=(JointAxis("ry", -1, 1),)),
        Segment(
            "c",
            "r",
            anchor=Placement((-0.15, 0.0, -0.2)),
            axes=(JointAxis("rz", -1, 1),),
            points=(EvalPoint("c0", (0.0, 0.4, 0.0)),),
        ),
        Segment("d", "b", anchor=Placement((0.0, 0.05, 0.05)), points=(EvalPoint("d0"),)),
    ]
    body = Body(segs)
    T, P = forward_kinematics(body, body.rest_state())
    acc = {
        "r": [0.1, 0.2, 0.9],
        "a": [0.1, 0.2, 1.2],
        "b": [0.3, 0.1, 1.2],
        "c": [-0.05, 0.2, 0.7],
        "d": [0.3, 0.15, 1.25],
    }
    for name, t in acc.items():
        np.testing.assert_allclose(T[body.segment_index(name)], hom(t=t), atol=1e-15)
    assert body.segment_names == ("r", "a", "b", "d", "c")  # depth first
    expect = {"r0": [0.1, 0.2, 0.95], "a0": [0.11, 0.22, 1.23], "c0": [-0.05, 0.6, 0.7], "d0": [0.3, 0.15, 1.25]}
    for name, p in expect.items():
        np.testing.assert_allclose(P[body.point(name)], p, atol=1e-15)


def planar_arm():
    return Body(
        [
            Segment("base", None),  # fixed root: no DOFs
            Segment("upper", "base", joint="shoulder", axes=(JointAxis("rz", -4, 4),), points=(EvalPoint("shoulder"),)),
            Segment(
                "lower",
                "upper",
                joint="elbow",
                anchor=Placement((0.3, 0.0, 0.0)),
                axes=(JointAxis("rz", -4, 4),),
                points=(EvalPoint("elbow"), EvalPoint("hand", (0.2, 0.0, 0.0))),
            ),
        ]
    )


@pytest.mark.parametrize(
    "a, b",
    [
        (0.0, 0.0),
        (math.pi / 2, 0.0),
        (0.0, math.pi / 2),
        (math.pi / 2, -math.pi / 2),
        (math.pi / 6, math.pi / 3),
        (-2.0, 1.3),
        (math.pi, math.pi),
    ],
)
def test_planar_two_link_arm(a, b):
    body = planar_arm()
    assert body.dof_names == ("shoulder.rz", "elbow.rz")
    T, P = forward_kinematics(body, [a, b])
    np.testing.assert_allclose(P[0], [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(P[1], [0.3 * math.cos(a), 0.3 * math.sin(a), 0.0], atol=1e-15)
    np.testing.assert_allclose(
        P[2], [0.3 * math.cos(a) + 0.2 * math.cos(a + b), 0.3 * math.sin(a) + 0.2 * math.sin(a + b), 0.0], atol=1e-15
    )
    np.testing.assert_allclose(T[2, :3, :3], Rz(a + b), atol=1e-15)


def test_planar_arm_random_batch():
    body = planar_arm()
    rng = np.random.default_rng(2)
    Q = rng.uniform(-4, 4, size=(100, 2))
    _, P = forward_kinematics_batch(body, Q)
    a, b = Q[:, 0], Q[:, 1]
    np.testing.assert_allclose(P[:, 2, 0], 0.3 * np.cos(a) + 0.2 * np.cos(a + b), atol=1e-14)
    np.testing.assert_allclose(P[:, 2, 1], 0.3 * np.sin(a) + 0.2 * np.sin(a + b), atol=1e-14)
    np.testing.assert_allclose(P[:, 2, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(P[:, 2] - P[:, 1], axis=1), 0.2, atol=1e-14)


def _single_joint():
    return Body(
        [
            Segment(
                "j",
                None,
                axes=(JointAxis("rz"), JointAxis("rx"), JointAxis("ry")),
                points=(EvalPoint("e", (0.1, 0.2, 0.3)),),
            )
        ]
    )


@pytest.mark.parametrize("seed", range(5))
def test_single_joint_rotation_is_rz_ry_rx(seed):
    rx, ry, rz = np.random.default_rng(seed).uniform(-math.pi, math.pi, 3)
    body = _single_joint()
    assert body.dof_names == ("j.rx", "j.ry", "j.rz")
    T, P = forward_kinematics(body, [rx, ry, rz])
    R = T[0, :3, :3]
    expect = Rz(rz) @ Ry(ry) @ Rx(rx)
    np.testing.assert_allclose(R, expect, atol=1e-15)
    np.testing.assert_allclose(R, euler_zyx(rx, ry, rz), atol=1e-15)
    np.testing.assert_allclose(P[0], expect @ [0.1, 0.2, 0.3], atol=1e-15)
    # the composition order matters: the other order gives another matrix
    assert not np.allclose(R, Rx(rx) @ Ry(ry) @ Rz(rz))


@pytest.mark.parametrize("axis, R", [("rx", Rx), ("ry", Ry), ("rz", Rz)])
def test_elementary_rotations_are_right_handed(axis, R):
    body = Body([Segment("j", None, axes=(JointAxis(axis),))])
    T, _ = forward_kinematics(body, [math.pi / 2])
    np.testing.assert_allclose(T[0, :3, :3], R(math.pi / 2), atol=1e-15)
    # a quarter turn about z takes x to y, about x takes y to z, about y takes z to x
    src, dst = {"rx": (1, 2), "ry": (2, 0), "rz": (0, 1)}[axis]
    np.testing.assert_allclose(T[0, :3, :3] @ np.eye(3)[src], np.eye(3)[dst], atol=1e-15)


@pytest.mark.parametrize("rotated_anchor", [False, True])
def test_root_translation_moves_everything(default, rotated_anchor):
    body = default
    if rotated_anchor:
        body = default.with_segment("pelvis", anchor=Placement((0.0, 0.0, 0.92), (0.2, -0.4, 1.1)))
    rng = np.random.default_rng(4)
    q = body.random_states(rng, 1)[0]
    q[:3] = 0.0
    d = np.array([0.7, -1.3, 0.4])
    q2 = q.copy()
    q2[[body.dof("root.tx"), body.dof("root.ty"), body.dof("root.tz")]] = d
    T1, P1 = forward_kinematics(body, q)
    T2, P2 = forward_kinematics(body, q2)
    shift = body.anchor_R[0] @ d  # the translation is taken in the anchor frame
    if not rotated_anchor:
        np.testing.assert_allclose(shift, d)
    np.testing.assert_allclose(P2 - P1, np.broadcast_to(shift, P1.shape), atol=1e-12)
    np.testing.assert_allclose(T2[:, :3, 3] - T1[:, :3, 3], np.broadcast_to(shift, (body.n_segments, 3)), atol=1e-12)
    np.testing.assert_allclose(T2[:, :3, :3], T1[:, :3, :3], atol=1e-15)


def test_joint_rotation_moves_only_its_subtree(default):
    q = default.rest_state()
    T0, P0 = forward_kinematics(default, q)
    q[default.dof("elbow_r.rx")] = 1.0
    T1, P1 = forward_kinematics(default, q)
    moved = set(default.subtree(default.segment_index("forearm_r")))
    for s in range(default.n_segments):
        same = np.allclose(T0[s], T1[s], atol=1e-15)
        assert same == (s not in moved), default.segment_names[s]
    np.testing.assert_allclose(P1[default.point("elbow_r")], P0[default.point("elbow_r")], atol=1e-15)


# ----------------------------------------------------------------------------- outputs and edge cases


def test_outputs_filled_in_place(default):
    rng = np.random.default_rng(6)
    Q = default.random_states(rng, 5)
    out_T = np.full((5, 18, 4, 4), np.nan)
    out_P = np.full((5, 15, 3), np.nan)
    T, P = forward_kinematics_batch(default, Q, out_T, out_P)
    assert T is out_T and P is out_P
    Tr, Pr = forward_kinematics_numpy(default, Q)
    np.testing.assert_allclose(out_T, Tr, atol=1e-9)
    np.testing.assert_allclose(out_P, Pr, atol=1e-9)
    # reused for another batch: overwritten completely
    Q2 = default.random_states(rng, 5)
    forward_kinematics_batch(default, Q2, out_T=out_T, out_P=out_P)
    np.testing.assert_allclose(out_P, forward_kinematics_numpy(default, Q2)[1], atol=1e-9)


def test_only_one_output_given(default):
    Q = default.rest_state()[None]
    out_P = np.empty((1, 15, 3))
    T, P = forward_kinematics_batch(default, Q, out_P=out_P)
    assert P is out_P and T.shape == (1, 18, 4, 4)


@pytest.mark.parametrize("which", ["T", "P"])
@pytest.mark.parametrize("problem", ["shape", "dtype", "fortran", "readonly", "strided"])
def test_bad_outputs_raise(default, which, problem):
    N = 3
    shape = (N, 18, 4, 4) if which == "T" else (N, 15, 3)
    if problem == "shape":
        arr = np.empty((N + 1,) + shape[1:])
    elif problem == "dtype":
        arr = np.empty(shape, dtype=np.float32)
    elif problem == "fortran":
        arr = np.asfortranarray(np.empty(shape))
    elif problem == "readonly":
        arr = np.empty(shape)
        arr.setflags(write=False)
    else:
        arr = np.empty((2 * N,) + shape[1:])[::2]
    kw = {"out_T": arr} if which == "T" else {"out_P": arr}
    with pytest.raises(StateError, match=f"out_{which} must be a writeable C-contiguous float64 array"):
        forward_kinematics_batch(default, np.zeros((N, default.n_dofs)), **kw)


def test_empty_batch(default):
    Q = np.zeros((0, default.n_dofs))
    T, P = forward_kinematics_batch(default, Q)
    assert T.shape == (0, 18, 4, 4) and P.shape == (0, 15, 3)
    T2, P2 = forward_kinematics_numpy(default, Q)
    assert T2.shape == (0, 18, 4, 4) and P2.shape == (0, 15, 3)


@pytest.mark.parametrize("fk", [forward_kinematics_batch, forward_kinematics_numpy])
def test_batch_state_errors(default, fk):
    with pytest.raises(StateError, match=r"expected \(N, D\) with D = 39"):
        fk(default, default.rest_state())
    with pytest.raises(StateError, match="expected"):
        fk(default, np.zeros((2, 38)))
    bad = np.zeros((2, 39))
    bad[1, 7] = np.nan
    with pytest.raises(StateError, match="NaN"):
        fk(default, bad)


def test_single_state_errors(default):
    with pytest.raises(StateError, match=r"expected \(D,\)"):
        forward_kinematics(default, np.zeros((1, 39)))
    with pytest.raises(StateError, match="infinite"):
        forward_kinematics(default, np.full(39, np.inf))


def test_single_equals_batch_row(default):
    rng = np.random.default_rng(8)
    Q = default.random_states(rng, 7)
    T, P = forward_kinematics_batch(default, Q)
    for n in range(7):
        Tn, Pn = forward_kinematics(default, Q[n])
        assert Tn.shape == (18, 4, 4) and Pn.shape == (15, 3)
        np.testing.assert_array_equal(Tn, T[n])
        np.testing.assert_array_equal(Pn, P[n])
        np.testing.assert_array_equal(eval_points(default, Q[n]), P[n])


def test_non_contiguous_and_integer_states(default):
    Q = np.zeros((4, 2 * default.n_dofs))[:, ::2]  # strided view
    Q[:, default.dof("root.tz")] = 0.5
    _, P = forward_kinematics_batch(default, Q)
    np.testing.assert_allclose(P[:, 0], [[0, 0, 1.42]] * 4, atol=1e-15)
    _, Pi = forward_kinematics_batch(default, np.zeros((2, 39), dtype=np.int32))
    np.testing.assert_allclose(Pi[0], forward_kinematics(default, np.zeros(39))[1])


def test_body_without_points_or_dofs():
    body = Body([Segment("only", None, anchor=Placement((1.0, 2.0, 3.0)))])
    T, P = forward_kinematics_batch(body, np.zeros((3, 0)))
    assert P.shape == (3, 0, 3)
    np.testing.assert_allclose(T, np.broadcast_to(hom(t=(1, 2, 3)), (3, 1, 4, 4)))


# ----------------------------------------------------------------------------- rotations


@pytest.mark.parametrize("seed", range(4))
def test_matrix_to_euler_inverts_euler_zyx(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        rx, rz = rng.uniform(-math.pi, math.pi, 2)
        ry = rng.uniform(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3)
        out = matrix_to_euler_zyx(euler_zyx(rx, ry, rz))
        np.testing.assert_allclose(angle_difference(out, [rx, ry, rz]), 0.0, atol=1e-9)


@pytest.mark.parametrize("ry", [math.pi / 2, -math.pi / 2])
def test_matrix_to_euler_gimbal_lock_still_reproduces_matrix(ry):
    rng = np.random.default_rng(0)
    for rx, rz in rng.uniform(-math.pi, math.pi, size=(10, 2)):
        R = euler_zyx(rx, ry, rz)
        ang = matrix_to_euler_zyx(R)
        assert ang[0] == 0.0 and ang[1] == pytest.approx(ry)
        np.testing.assert_allclose(euler_zyx(*ang), R, atol=1e-9)


def test_matrix_to_euler_of_any_rotation_reproduces_it():
    rng = np.random.default_rng(1)
    for _ in range(50):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        if np.linalg.det(Q) < 0:
            Q[:, 0] *= -1
        ang = matrix_to_euler_zyx(Q)
        assert -math.pi / 2 <= ang[1] <= math.pi / 2
        np.testing.assert_allclose(euler_zyx(*ang), Q, atol=1e-12)


def test_euler_batch_matches_single():
    rng = np.random.default_rng(3)
    A = rng.uniform(-4, 4, size=(5, 7, 3))
    B = euler_zyx_batch(A)
    assert B.shape == (5, 7, 3, 3)
    for i in range(5):
        for j in range(7):
            np.testing.assert_allclose(B[i, j], euler_zyx(*A[i, j]), atol=1e-15)
            np.testing.assert_allclose(B[i, j], Rz(A[i, j, 2]) @ Ry(A[i, j, 1]) @ Rx(A[i, j, 0]), atol=1e-15)


def test_transform_helper():
    T = transform((1, 2, 3), (0.3, -0.2, 0.1))
    np.testing.assert_allclose(T, hom(euler_zyx(0.3, -0.2, 0.1), (1, 2, 3)))


def test_wrap_angle_and_difference():
    a = np.array([-math.pi, math.pi, 3 * math.pi, -0.5, 7.0])
    w = wrap_angle(a)
    assert np.all((w >= -math.pi) & (w < math.pi))
    np.testing.assert_allclose(w, [-math.pi, -math.pi, -math.pi, -0.5, 7.0 - 2 * math.pi])
    assert angle_difference(math.radians(179), math.radians(-179)) == pytest.approx(math.radians(-2))
    assert angle_difference(math.radians(-179), math.radians(179)) == pytest.approx(math.radians(2))
    assert angle_difference(0.3, 0.1) == pytest.approx(0.2)
