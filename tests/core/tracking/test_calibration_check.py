"""scripts/calibration_check.py: the lengths it compares (a limb's left and right averaged, a width whole) and
its table's CPU column."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "calibration_check.py"


@pytest.fixture(scope="module")
def check():
    spec = importlib.util.spec_from_file_location("calibration_check", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["calibration_check"] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("calibration_check", None)


def test_widths_are_measured_whole_and_limbs_left_and_right_averaged(check):
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics

    body = default_body()
    _, P = forward_kinematics(body, body.rest_state())
    i = {n: k for k, n in enumerate(body.point_names)}
    got = check.model_lengths(body)
    assert got["shoulders"] == pytest.approx(np.linalg.norm(P[i["shoulder_l"]] - P[i["shoulder_r"]]))
    assert got["hips"] == pytest.approx(np.linalg.norm(P[i["hip_l"]] - P[i["hip_r"]]))
    thighs = [np.linalg.norm(P[i[f"hip_{s}"]] - P[i[f"knee_{s}"]]) for s in "lr"]
    assert got["thigh"] == pytest.approx(np.mean(thighs))
    # the truth's the same way, over frames: a body's own points as two frames of joints
    joints = np.stack([P, P + [0.0, 0.0, 0.1]])
    truth = check.truth_lengths(joints, list(body.point_names))
    assert truth == pytest.approx(got)


def test_the_table_has_a_cpu_column(check):
    row = {
        "scene": "walk",
        "adapt": "volume",
        "length_err_cm": {n: 0.5 for n, _, _ in check.LENGTHS},
        "radius_err_cm": {n: -0.25 for n in check.LIMBS},
        "max_length_err_cm": 0.5,
        "max_radius_err_cm": 0.25,
        "adapt_s": 30.0,
        "adapt_cpu_s": 21.6,
    }
    head, _, line = check.table([row]).splitlines()
    assert head.endswith("| adapt s | adapt cpu s |")
    assert line.endswith("| 30 | 22 |")
