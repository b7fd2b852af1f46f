"""Tests of the default 39-DOF human model (core.model.default, resources/models/human39.xml)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.model.default import DEFAULT_MODEL_PATH, EVAL_JOINTS, build_default_body, default_body
from core.model.kinematics import forward_kinematics, forward_kinematics_batch
from core.model.shapes import rasterise_body

V = 0.01
MIRROR = np.diag([-1.0, 1.0, 1.0])

DESIGN_ORDER = [
    "pelvis",
    "thorax",
    "head",
    "shoulder_l",
    "elbow_l",
    "wrist_l",
    "shoulder_r",
    "elbow_r",
    "wrist_r",
    "hip_l",
    "knee_l",
    "ankle_l",
    "hip_r",
    "knee_r",
    "ankle_r",
]

DOF_NAMES = (
    [
        "root.tx",
        "root.ty",
        "root.tz",
        "root.rx",
        "root.ry",
        "root.rz",
        "lumbar.rx",
        "lumbar.ry",
        "thoracic.rz",
        "neck.rx",
        "neck.rz",
    ]
    + [
        f"{j}_{s}.{a}"
        for s in "lr"
        for j, a in [
            ("clavicle", "ry"),
            ("clavicle", "rz"),
            ("shoulder", "rx"),
            ("shoulder", "ry"),
            ("shoulder", "rz"),
            ("elbow", "rx"),
            ("wrist", "rx"),
            ("wrist", "ry"),
        ]
    ]
    + [
        f"{j}_{s}.{a}"
        for s in "lr"
        for j, a in [("hip", "rx"), ("hip", "ry"), ("hip", "rz"), ("knee", "rx"), ("ankle", "rx"), ("ankle", "ry")]
    ]
)

#: limits from the table in default.py's docstring: right side (and centre) in degrees, root translation in m
TABLE = {
    "root.tx": (-10, 10),
    "root.ty": (-10, 10),
    "root.tz": (-2, 3),
    "root.rx": (-180, 180),
    "root.ry": (-90, 90),
    "root.rz": (-180, 180),
    "lumbar.rx": (-60, 30),
    "lumbar.ry": (-35, 35),
    "thoracic.rz": (-45, 45),
    "neck.rx": (-60, 50),
    "neck.rz": (-80, 80),
    "hip_r.rx": (-20, 125),
    "hip_r.ry": (-45, 25),
    "hip_r.rz": (-40, 45),
    "knee_r.rx": (-125, 5),
    "ankle_r.rx": (-45, 25),
    "ankle_r.ry": (-25, 20),
    "clavicle_r.ry": (-30, 10),
    "clavicle_r.rz": (-20, 20),
    "shoulder_r.rx": (-45, 110),
    "shoulder_r.ry": (-110, 20),
    "shoulder_r.rz": (-45, 45),
    "elbow_r.rx": (-5, 155),
    "wrist_r.ry": (-60, 60),
    "wrist_r.rx": (-30, 20),
}
#: total ranges of thesis table 2.1 (degrees)
TOTALS = {
    "hip_r.rx": 145,
    "hip_r.ry": 70,
    "hip_r.rz": 85,
    "knee_r.rx": 130,
    "ankle_r.rx": 70,
    "ankle_r.ry": 45,
    "clavicle_r.ry": 40,
    "clavicle_r.rz": 40,
    "shoulder_r.rx": 155,
    "shoulder_r.ry": 130,
    "shoulder_r.rz": 90,
    "elbow_r.rx": 160,
    "wrist_r.ry": 120,
    "wrist_r.rx": 50,
}


def table_limits(name: str) -> tuple[float, float]:
    """(lower, upper) in state units (radians, metres) for any DOF of the default model."""
    joint, axis = name.split(".")
    if joint.endswith("_l"):
        lo, hi = TABLE[f"{joint[:-2]}_r.{axis}"]
        if axis in ("ry", "rz"):
            lo, hi = -hi, -lo
    else:
        lo, hi = TABLE[name]
    if axis.startswith("t"):
        return float(lo), float(hi)
    return math.radians(lo), math.radians(hi)


def swap_side(name: str) -> str:
    """``hip_l.rx`` <-> ``hip_r.rx``, ``foot_l`` <-> ``foot_r``; centre names unchanged."""
    head, dot, tail = name.partition(".")
    for a, b in (("_l", "_r"), ("_r", "_l")):
        if head.endswith(a):
            return head[: -len(a)] + b + dot + tail
    return name


@pytest.mark.parametrize(
    "name, expect",
    [
        ("hip_l.rx", "hip_r.rx"),
        ("elbow_r.rx", "elbow_l.rx"),
        ("foot_l", "foot_r"),
        ("wrist_r", "wrist_l"),
        ("root.ry", "root.ry"),
        ("pelvis", "pelvis"),
    ],
)
def test_swap_side_helper(name, expect):
    assert swap_side(name) == expect


@pytest.fixture(scope="module")
def body():
    return build_default_body()


@pytest.fixture(scope="module")
def rest(body):
    T, P = forward_kinematics(body, body.rest_state())
    return T, P, rasterise_body(body, V).posed(T)


def P_of(body, changes: dict) -> dict:
    q = body.rest_state()
    for k, v in changes.items():
        q[body.dof(k)] = math.radians(v)
    _, P = forward_kinematics(body, q)
    return dict(zip(body.point_names, P))


# ----------------------------------------------------------------------------- structure


def test_sizes(body):
    assert body.n_dofs == 39
    assert body.n_segments == 18
    assert body.n_points == 15
    assert body.name == "human39"


def test_eval_points_in_design_order(body):
    assert list(body.point_names) == DESIGN_ORDER
    assert list(EVAL_JOINTS) == DESIGN_ORDER


def test_dof_names_and_order(body):
    assert list(body.dof_names) == DOF_NAMES
    assert len(set(body.dof_names)) == 39
    # the state layout of DESIGN.md: root translation, root rotation, then the joints in segment order
    assert body.dof_axis[:6].tolist() == [0, 1, 2, 3, 4, 5]
    assert np.all(body.dof_segment[:6] == 0) and np.all(body.dof_segment[6:] > 0)
    assert np.all(np.diff(body.dof_segment) >= 0)


def test_segment_tree(body):
    parent = {s.name: s.parent for s in body.segments}
    assert parent["pelvis"] is None
    assert parent["abdomen"] == "pelvis" and parent["thorax"] == "abdomen" and parent["head"] == "thorax"
    for s in "lr":
        assert parent[f"clavicle_{s}"] == "thorax"
        assert parent[f"upperarm_{s}"] == f"clavicle_{s}"
        assert parent[f"forearm_{s}"] == f"upperarm_{s}"
        assert parent[f"hand_{s}"] == f"forearm_{s}"
        assert parent[f"thigh_{s}"] == "pelvis"
        assert parent[f"shank_{s}"] == f"thigh_{s}"
        assert parent[f"foot_{s}"] == f"shank_{s}"
    assert all(0 <= body.parents[i] < i for i in range(1, 18))


def test_file_model_equals_generated(body):
    loaded = default_body()
    assert DEFAULT_MODEL_PATH.is_file() and DEFAULT_MODEL_PATH.name == "human39.xml"
    assert loaded == body
    assert loaded.dof_names == body.dof_names and loaded.point_names == body.point_names
    np.testing.assert_array_equal(loaded.lower, body.lower)
    np.testing.assert_array_equal(loaded.upper, body.upper)
    assert default_body() is loaded  # loaded once


def test_file_model_poses_like_generated(body):
    loaded = default_body()
    Q = body.random_states(np.random.default_rng(0), 20, translation_spread=0.5)
    T1, P1 = forward_kinematics_batch(body, Q)
    T2, P2 = forward_kinematics_batch(loaded, Q)
    np.testing.assert_allclose(T1, T2, atol=1e-12)
    np.testing.assert_allclose(P1, P2, atol=1e-12)


def test_exactly_two_circular_dofs(body):
    assert [body.dof_names[i] for i in np.flatnonzero(body.circular)] == ["root.rx", "root.rz"]


def test_rest_state_is_zero_and_within_limits(body):
    np.testing.assert_array_equal(body.rest_state(), np.zeros(39))
    assert np.all(body.lower < 0) and np.all(body.upper > 0)


# ----------------------------------------------------------------------------- limits


def test_every_dof_matches_the_table(body):
    for i, name in enumerate(body.dof_names):
        lo, hi = table_limits(name)
        assert body.lower[i] == pytest.approx(lo, abs=1e-12), name
        assert body.upper[i] == pytest.approx(hi, abs=1e-12), name


@pytest.mark.parametrize(
    "name, lo, hi",
    [
        ("hip_r.rx", -20, 125),
        ("hip_r.ry", -45, 25),
        ("hip_r.rz", -40, 45),
        ("hip_l.rx", -20, 125),
        ("hip_l.ry", -25, 45),
        ("hip_l.rz", -45, 40),
        ("knee_r.rx", -125, 5),
        ("knee_l.rx", -125, 5),
        ("shoulder_r.rx", -45, 110),
        ("shoulder_r.ry", -110, 20),
        ("shoulder_r.rz", -45, 45),
        ("shoulder_l.rx", -45, 110),
        ("shoulder_l.ry", -20, 110),
        ("shoulder_l.rz", -45, 45),
        ("elbow_r.rx", -5, 155),
        ("elbow_l.rx", -5, 155),
    ],
)
def test_spot_check_limits_in_degrees(body, name, lo, hi):
    i = body.dof(name)
    assert math.degrees(body.lower[i]) == pytest.approx(lo)
    assert math.degrees(body.upper[i]) == pytest.approx(hi)


@pytest.mark.parametrize("name, total", sorted(TOTALS.items()))
def test_total_ranges_of_thesis_table(body, name, total):
    for n in (name, swap_side(name)):
        i = body.dof(n)
        assert math.degrees(body.upper[i] - body.lower[i]) == pytest.approx(total)


def test_left_limits_mirror_right(body):
    pairs = [(n, swap_side(n)) for n in body.dof_names if "_l." in n]
    assert len(pairs) == 14
    for left, right in pairs:
        i, j = body.dof(left), body.dof(right)
        if left.endswith(".rx"):
            assert (body.lower[i], body.upper[i]) == (body.lower[j], body.upper[j]), left
        else:
            assert (body.lower[i], body.upper[i]) == (-body.upper[j], -body.lower[j]), left
        assert body.circular[i] == body.circular[j]


# ----------------------------------------------------------------------------- geometry at rest


def test_standing_height(rest):
    _, _, W = rest
    assert W[:, 2].max() - W[:, 2].min() == pytest.approx(1.75, abs=0.02)
    # the voxels' outer faces span the full height
    assert W[:, 2].max() - W[:, 2].min() + V == pytest.approx(1.75, abs=0.005)


def test_feet_on_the_floor(body, rest):
    _, _, W = rest
    r = rasterise_body(body, V)
    assert W[:, 2].min() == pytest.approx(0.0, abs=0.01)
    assert W[:, 2].min() >= 0.0
    lowest = r.segment[np.argmin(W[:, 2])]
    assert body.segment_names[lowest] in ("foot_l", "foot_r")
    for s in ("foot_l", "foot_r"):
        k = body.segment_index(s)
        assert W[r.offsets[k] : r.offsets[k + 1], 2].min() == pytest.approx(0.0, abs=0.01)


def test_plausible_joint_heights(rest):
    _, P, _ = rest
    z = dict(zip(DESIGN_ORDER, P[:, 2]))
    for s in "lr":
        assert 0.0 < z[f"ankle_{s}"] < z[f"knee_{s}"] < z[f"hip_{s}"] < z["thorax"] < z["head"] < 1.75
        assert z[f"wrist_{s}"] < z[f"elbow_{s}"] < z[f"shoulder_{s}"] < z["head"]
    assert z["hip_r"] == pytest.approx(z["pelvis"])
    assert z["pelvis"] == pytest.approx(0.92)


def test_subjects_right_is_plus_x(rest):
    _, P, _ = rest
    x = dict(zip(DESIGN_ORDER, P[:, 0]))
    for j in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
        assert x[f"{j}_r"] > 0.05 and x[f"{j}_l"] < -0.05
    for j in ("pelvis", "thorax", "head"):
        assert x[j] == pytest.approx(0.0, abs=1e-12)


def test_rest_points_mirror(body, rest):
    _, P, _ = rest
    for j, name in enumerate(body.point_names):
        m = body.point(swap_side(name))
        np.testing.assert_allclose(P[j], MIRROR @ P[m], atol=1e-12, err_msg=name)


def test_rest_voxels_mirror(body, rest):
    _, _, W = rest
    r = rasterise_body(body, V)

    def key(a):
        return np.round(a / 1e-9).astype(np.int64)

    for s, name in enumerate(body.segment_names):
        m = body.segment_index(swap_side(name))
        mine = key(W[r.offsets[s] : r.offsets[s + 1]])
        theirs = key(W[r.offsets[m] : r.offsets[m + 1]] @ MIRROR)
        assert len(mine) == len(theirs), name
        np.testing.assert_array_equal(np.unique(mine, axis=0), np.unique(theirs, axis=0), err_msg=name)


def mirror_state(body, q):
    """The mirror image of state(s) ``q`` in the plane x = 0: sides swapped, tx/ry/rz negated."""
    out = np.empty_like(q)
    for i, name in enumerate(body.dof_names):
        sign = -1.0 if name.split(".")[1] in ("tx", "ry", "rz") else 1.0
        out[..., body.dof(swap_side(name))] = sign * q[..., i]
    return out


@pytest.mark.parametrize("seed", range(3))
def test_mirrored_states_give_mirrored_poses(body, seed):
    Q = body.random_states(np.random.default_rng(seed), 25, translation_spread=1.0)
    M = mirror_state(body, Q)
    assert np.all(body.within_limits(M))  # mirrored limits: a mirrored valid pose is valid
    T, P = forward_kinematics_batch(body, Q)
    Tm, Pm = forward_kinematics_batch(body, M)
    for j, name in enumerate(body.point_names):
        m = body.point(swap_side(name))
        np.testing.assert_allclose(Pm[:, m], P[:, j] @ MIRROR, atol=1e-12, err_msg=name)
    for s, name in enumerate(body.segment_names):
        m = body.segment_index(swap_side(name))
        np.testing.assert_allclose(Tm[:, m, :3, :3], MIRROR @ T[:, s, :3, :3] @ MIRROR, atol=1e-12, err_msg=name)


# ----------------------------------------------------------------------------- facing +y, signs of the axes


def test_faces_plus_y(body, rest):
    _, _, W = rest
    r = rasterise_body(body, V)
    for s in ("foot_l", "foot_r"):
        k = body.segment_index(s)
        y = W[r.offsets[k] : r.offsets[k + 1], 1]
        assert y.max() > 0.15 and y.max() > 2 * -y.min()  # toes forward, heel just behind the ankle
    k = body.segment_index("head")
    assert W[r.offsets[k] : r.offsets[k + 1], 1].mean() > 0.0  # the nose side


@pytest.mark.parametrize("side", "lr")
def test_hip_flexion_moves_knee_forward(body, side):
    P = P_of(body, {f"hip_{side}.rx": 60})
    assert P[f"knee_{side}"][1] == pytest.approx(0.42 * math.sin(math.radians(60)), abs=1e-9)
    assert P[f"knee_{side}"][1] > 0.3
    P = P_of(body, {f"hip_{side}.rx": -15})
    assert P[f"knee_{side}"][1] < 0


@pytest.mark.parametrize("side", "lr")
def test_knee_flexion_moves_ankle_back(body, side):
    P = P_of(body, {f"knee_{side}.rx": -90})
    assert P[f"ankle_{side}"][1] < -0.4
    assert P[f"ankle_{side}"][2] == pytest.approx(P[f"knee_{side}"][2], abs=1e-9)  # shank horizontal
    # hip at 90 and knee at -90: sitting, the shank hangs straight down again in front of the hip
    P = P_of(body, {f"hip_{side}.rx": 90, f"knee_{side}.rx": -90})
    assert P[f"ankle_{side}"][1] == pytest.approx(P[f"knee_{side}"][1], abs=1e-9) and P[f"knee_{side}"][1] > 0.4
    assert P[f"ankle_{side}"][2] < P[f"knee_{side}"][2]


@pytest.mark.parametrize("side", "lr")
def test_shoulder_and_elbow_flexion_forward(body, side):
    P = P_of(body, {f"shoulder_{side}.rx": 90})
    assert P[f"elbow_{side}"][1] == pytest.approx(0.30, abs=1e-9)
    P = P_of(body, {f"elbow_{side}.rx": 90})
    assert P[f"wrist_{side}"][1] == pytest.approx(0.26, abs=1e-9)
    assert P[f"wrist_{side}"][2] == pytest.approx(P[f"elbow_{side}"][2], abs=1e-9)


@pytest.mark.parametrize("joint, point", [("hip", "knee"), ("shoulder", "elbow")])
@pytest.mark.parametrize("side", "lr")
def test_abduction_is_outwards_with_mirrored_sign(body, joint, point, side):
    """Abduction is negative ry on the right and positive ry on the left (the limits mirror)."""
    sign = -1.0 if side == "r" else 1.0
    outward = 1.0 if side == "r" else -1.0
    P0 = P_of(body, {})
    P = P_of(body, {f"{joint}_{side}.ry": sign * 30})
    assert outward * (P[f"{point}_{side}"][0] - P0[f"{point}_{side}"][0]) > 0.1


def test_trunk_and_neck_extension_backwards(body):
    P0 = P_of(body, {})
    assert P_of(body, {"lumbar.rx": 20})["head"][1] < P0["head"][1] - 0.1
    assert P_of(body, {"lumbar.rx": -20})["head"][1] > P0["head"][1] + 0.1
    assert P_of(body, {"neck.rx": 30})["head"][1] < -0.05


@pytest.mark.parametrize("side", "lr")
def test_ankle_dorsiflexion_lifts_toes(body, side):
    r = rasterise_body(body, V)
    k = body.segment_index(f"foot_{side}")
    q = body.rest_state()
    toes0 = r.posed(forward_kinematics(body, q)[0])[r.offsets[k] : r.offsets[k + 1]]
    q[body.dof(f"ankle_{side}.rx")] = math.radians(20)
    toes1 = r.posed(forward_kinematics(body, q)[0])[r.offsets[k] : r.offsets[k + 1]]
    front = toes0[:, 1] > 0.15
    assert np.all(toes1[front, 2] > toes0[front, 2] + 0.02)


def test_root_yaw_turns_the_subject(body):
    P = P_of(body, {"root.rz": 90})
    # turned 90 deg to the left (counter-clockwise seen from above): the right hip now points +y
    assert P["hip_r"][1] == pytest.approx(0.085, abs=1e-9) and P["hip_r"][0] == pytest.approx(0.0, abs=1e-9)
