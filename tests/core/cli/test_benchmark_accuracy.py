"""``wombat benchmark accuracy`` on a scene it finds made (the default model's synthetic walk, small cameras,
few particles): ``errors.json`` as before, ``report.json`` the evaluation protocol's report, one printed
line of the raw, corrected and aligned means and the seconds lost."""

from __future__ import annotations

import json
import math

import pytest

from core.cli import main
from core.evaluate.protocol import REPORT_KEYS, evaluate_run


def _scene(out, frames: int):
    """The walk's scene where the command looks for it (``OUT/scene``): it tracks that instead of making one."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, frames))
    scene_from_joints(J, 30.0, out / "scene", SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120)))


def _accuracy(out, *extra) -> int:
    args = ["benchmark", "accuracy", "walk.bvh", "--out", str(out), "--particles", "8", "--layers", "2", "--seeds", "1"]
    return main([*args, *extra])


def test_accuracy_writes_the_protocols_report(tmp_path, capsys):
    from core.mocap import load_truth_npz
    from core.model.xml import loads_body
    from core.tracking.result import TrackResult

    out = tmp_path / "acc"
    _scene(out, 34)  # 1 s of calibration window at 30 fps and 4 frames scored after it
    assert _accuracy(out) == 0
    errors = json.loads((out / "errors.json").read_text())
    for key in ("mean_cm", "median_cm", "p95_cm", "max_cm", "per_joint_cm", "lost_frames", "frames_per_s"):
        assert key in errors
    report = json.loads((out / "report.json").read_text())
    assert tuple(report) == (*REPORT_KEYS, "runs", "spread")  # the first run's report, then every run's
    assert len(report["runs"]) == 1 and report["runs"][0]["result"] == "run-seed0.npz"
    assert report["frames"] == 34 and report["fps"] == 30.0
    assert report["calibration"]["frames"] == 30
    assert report["raw"]["overall"]["mean"] == pytest.approx(errors["mean_cm"], abs=1e-3)
    for key in ("corrected", "aligned"):
        mean = report[key]["overall"]["mean"]
        assert isinstance(mean, float) and math.isfinite(mean), (key, mean)
    assert report["angles"] is None and "angles" in report["notes"]  # not asked for
    assert math.isfinite(report["lost"]["seconds_lost"])
    # the same figures as the protocol gives on the run's own model
    result = TrackResult.load(out / "run.npz")
    truth = load_truth_npz(out / "scene" / "truth.npz")
    body = loads_body(result.meta["model_xml"].encode("utf-8"), "run model")
    again = evaluate_run(result, truth.positions, body, truth.fps, angles=False)
    assert again["corrected"]["overall"] == report["corrected"]["overall"]
    assert again["aligned"]["overall"] == report["aligned"]["overall"]
    printed = capsys.readouterr().out
    line = (
        f"mean error (cm): raw {report['raw']['overall']['mean']:.2f}, "
        f"corrected {report['corrected']['overall']['mean']:.2f}, aligned {report['aligned']['overall']['mean']:.2f}; "
        f"lost {report['lost']['seconds_lost']:.2f} s"
    )
    assert line in printed and "report.json" in printed


def test_accuracy_compares_angles_when_asked(tmp_path, capsys):
    out = tmp_path / "acc"
    _scene(out, 3)  # within the calibration window: no corrected error to give
    assert _accuracy(out, "--angles") == 0
    report = json.loads((out / "report.json").read_text())
    assert report["angles"] is not None and report["angles"]["frames"] == 3
    assert report["corrected"]["overall"]["mean"] is None and "calibration window" in report["notes"]["corrected"]
    assert "corrected -, aligned" in capsys.readouterr().out
