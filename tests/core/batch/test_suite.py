"""The robustness suite: its motions and variations, its plan, its table, and a quick run end to end."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from core.batch import suite as S
from core.cli import main


@pytest.fixture
def data(mocap, monkeypatch):
    monkeypatch.setenv(S.DATA_ENV, str(mocap.parent))
    return mocap.parent


def test_every_motion_of_the_shared_mocap_is_in_the_suite(data):
    names = [m.name for m in S.motions()]
    assert len(names) == len(set(names))
    # the Bandai set, the three CMU 131 takes, the CMU ASF/AMC set and the HDM05 take
    assert sum(n.startswith("bandai/") for n in names) == len(list((data / "mocap" / "bandai_namco").glob("*.bvh")))
    assert {"cmu131/131_01", "cmu131/131_02", "cmu131/131_03"} <= set(names)
    assert {"cmu/backflip", "cmu/pirouette", "cmu/charleston1", "cmu/lambada", "cmu/zombie"} <= set(names)
    assert "hdm05/dg_06-03_03" in names
    assert all(m.path.is_file() for m in S.motions())


def test_every_variation_names_scene_options_that_exist():
    """Each variation's scene options are fields of SceneOptions, with values it accepts."""
    from core.volume.scene import SceneOptions

    fields = {f.name for f in dataclasses.fields(SceneOptions)}
    for v in S.VARIATIONS:
        assert set(v.scene) <= fields, v.name
        SceneOptions(**v.scene)  # valid values
        assert v.fps in (15.0, 30.0, 60.0)
    groups = {v.group for v in S.VARIATIONS}
    assert groups == {"default", "subject", "rig", "silhouettes", "calibration", "heading", "fps"}
    assert S.variation("default").scene == {}
    assert S.variation("cameras-4").target_cm == S.TARGET_MEAN_CM_FEW_CAMERAS


def test_list_json_prints_the_motions_and_variations(data, capsys):
    assert main(["benchmark", "suite", "--list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert set(listing) == {"motions", "variations"}
    assert [m["name"] for m in listing["motions"]] == [m.name for m in S.motions()]
    assert [v["name"] for v in listing["variations"]] == [v.name for v in S.VARIATIONS]


def test_plan_picks_by_glob_and_refuses_what_is_not_there(data, tmp_path):
    plan = S.plan_suite(tmp_path, "cmu131/*", "default,cameras-*", frames=10, seeds=[0, 1])
    assert [m.name for m in plan.motions] == ["cmu131/131_01", "cmu131/131_02", "cmu131/131_03"]
    assert [v.name for v in plan.variations] == ["default", "cameras-4", "cameras-6", "cameras-12"]
    assert len(plan.cells) == 12 and len(plan.tasks) == 24
    assert len({t["out"] for t in plan.tasks}) == 24  # every run its own file
    with pytest.raises(S.SuiteError, match="no variation matches 'nope'"):
        S.plan_suite(tmp_path, None, "nope")
    with pytest.raises(S.SuiteError, match="no motion matches"):
        S.plan_suite(tmp_path, "bandai/none*", None)
    with pytest.raises(S.SuiteError, match="frames"):
        S.plan_suite(tmp_path, frames=0)
    with pytest.raises(S.SuiteError, match="seeds"):
        S.plan_suite(tmp_path, seeds=[])


def test_no_data_folder_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv(S.DATA_ENV, str(tmp_path))
    with pytest.raises(S.SuiteError, match=f"set {S.DATA_ENV}"):
        S.motions()


def _row(cell, seed, mean, lost_s=0.0, secs=(0.2, 0.3), conf=(), bad=()):
    return {
        "id": f"{cell}-{seed}",
        "cell": cell,
        "seed": seed,
        "frames": len(secs),
        "mean_cm": mean,
        "p95_cm": 2 * mean,
        "corrected_cm": mean - 0.5,
        "lost_frames": 3 if lost_s else 0,
        "lost_s": lost_s,
        "frame_seconds": list(secs),
        "recovered_frames": 1,
        "evaluations_per_frame": 4000.0,
        "_confidence": list(conf),
        "_bad": list(bad),
        "error": "",
    }


def test_summary_means_over_seeds_targets_speed_and_pooled_confidence(data, tmp_path):
    plan = S.plan_suite(tmp_path, "cmu/backflip,cmu131/131_01", "default,cameras-4", frames=5, seeds=[0, 1])
    names = {(c["motion"], c["variation"]): c["name"] for c in plan.cells}
    walk, walk4 = names["cmu131/131_01", "default"], names["cmu131/131_01", "cameras-4"]
    flip = names["cmu/backflip", "default"]
    rows = [
        _row(walk, 0, 4.0, conf=(0.9, 0.8), bad=(False, False)),
        _row(walk, 1, 5.0, conf=(0.2,), bad=(True,)),
        _row(walk4, 0, 5.5, secs=(0.1, 2.5)),
        _row(walk4, 1, 5.5, lost_s=0.5),
        _row(flip, 0, 20.0, lost_s=3.0),
        {"id": "x", "cell": flip, "seed": 1, "error": "RuntimeError: boom"},
    ]
    scenes = [{"cell": c["name"], "error": ""} for c in plan.cells]
    scenes[[c["name"] for c in plan.cells].index(names["cmu/backflip", "cameras-4"])]["error"] = "ValueError: no scene"
    s = S.summarise(plan, scenes, rows)
    cells = {(c["motion"], c["variation"]): c for c in s["cells"]}
    c = cells["cmu131/131_01", "default"]
    assert c["runs"] == 2 and c["mean_cm"] == 4.5 and c["meets_target"]  # 4.5 <= 4.5, nothing lost
    c4 = cells["cmu131/131_01", "cameras-4"]
    assert c4["mean_cm"] == 5.5 and c4["lost_s"] == 0.25 and not c4["meets_target"]  # 6 cm allowed, but lost
    assert cells["cmu/backflip", "default"]["reported_only"]
    assert "boom" in cells["cmu/backflip", "default"]["error"]
    assert "no scene" in cells["cmu/backflip", "cameras-4"]["error"]
    assert s["per_variation"]["default"]["mean_cm"] == 4.5  # the backflip is reported, not averaged in
    assert s["targets"]["cells_held"] == 2 and s["targets"]["cells_meeting_target"] == 1
    assert s["speed"]["frames"] == 10 and s["speed"]["max_s"] == 2.5 and not s["targets"]["max_s_ok"]
    assert s["confidence"]["joint_frames"] == 3 and s["confidence"]["auc"] == 1.0  # the bad one is least sure
    assert not any(k.startswith("_") or k == "frame_seconds" for r in s["runs"] for k in r)
    md = S.suite_markdown(s)
    assert "| cmu131/131_01 | cameras-4 | 2 | 5.5 |" in md and "**over**" in md and "error: " in md
    paths = S.write_outputs(s, tmp_path)
    assert json.loads(paths[0].read_text())["targets"] == s["targets"]
    assert paths[2].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_quick_suite_runs_end_to_end_and_resumes(data, tmp_path, capsys):
    """``--quick``: scenes made, every run tracked and scored; run again, nothing is made twice."""
    out = tmp_path / "suite"
    args = ["benchmark", "suite", "--quick", "--out", str(out), "--particles", "10", "--layers", "3"]
    assert main(args) == 0
    summary = json.loads((out / "suite.json").read_text())
    assert len(summary["cells"]) == len(S.QUICK["motions"]) * len(S.QUICK["variations"])
    assert summary["failed"] == []
    for c in summary["cells"]:
        assert c["runs"] == 1 and c["frames"] == S.QUICK["frames"]
        assert np.isfinite(c["mean_cm"]) and c["s_per_frame"] > 0
    assert (out / "suite.md").read_text().startswith("# Robustness suite")
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("runs/*.npz")} | {
        p: p.stat().st_mtime_ns for p in out.glob("scenes/*/volumes.h5")
    }
    assert len(stamps) == 2 * len(summary["cells"])
    assert main(args) == 0  # resumes: the scenes and the finished runs are reused
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    again = json.loads((out / "suite.json").read_text())
    assert [c["mean_cm"] for c in again["cells"]] == [c["mean_cm"] for c in summary["cells"]]


def test_plan_with_random_starts(data, tmp_path):
    """``starts``: runs per cell and seed from frames drawn from the cell and seed, the same every time."""
    plan = S.plan_suite(tmp_path, "cmu131/131_01", "default,turned-*", frames=20, seeds=[0, 1], starts=3)
    assert [v.name for v in plan.variations] == ["default", "turned-90", "turned-180", "turned-270"]
    assert len(plan.tasks) == 4 * 2 * 3 and len({t["out"] for t in plan.tasks}) == 24
    assert all(c["spec"]["frames"] == 300 for c in plan.cells)  # the scene: long enough to start anywhere
    draws = [t["start_draw"] for t in plan.tasks]
    assert all(0 <= u < 1 for u in draws) and len(set(draws)) == len(draws)
    again = S.plan_suite(tmp_path, "cmu131/131_01", "default,turned-*", frames=20, seeds=[0, 1], starts=3)
    assert [t["id"] for t in again.tasks] == [t["id"] for t in plan.tasks]
    assert S.start_frame(0.0, 300, 20) == 0 and S.start_frame(0.999999, 300, 20) == 280
    assert S.start_frame(0.5, 10, 20) == 0  # a scene shorter than a run: from its first frame
    # without starts the plan is the one it always was: the same run ids
    old = S.plan_suite(tmp_path, "cmu131/131_01", "default", frames=20, seeds=[0])
    assert "start_draw" not in old.tasks[0] and old.cells[0]["spec"]["frames"] == 20
    with pytest.raises(S.SuiteError, match="unknown start mode 'nope'"):
        S.plan_suite(tmp_path, "cmu131/131_01", "default", init="nope")
    with pytest.raises(S.SuiteError, match="scene frames"):
        S.plan_suite(tmp_path, "cmu131/131_01", "default", frames=50, starts=2, scene_frames=20)


def test_start_figures_see_the_start_error_and_left_right_swaps():
    names = ("pelvis", "hip_l", "hip_r", "knee_l", "knee_r")
    rng = np.random.default_rng(0)
    Q = rng.normal(size=(30, 5, 3))
    Q[:, 2] = Q[:, 1] + [0.3, 0.0, 0.0]
    Q[:, 4] = Q[:, 3] + [0.3, 0.0, 0.0]
    truth = type("T", (), {"positions": Q, "names": names})()
    P = Q + [0.02, 0.0, 0.0]  # a constant definition offset of 2 cm
    P[0] += [0.0, 0.1, 0.0]  # and a start 10 cm off
    P[20:] = Q[20:][:, S.mirrored_names(names)]  # left and right exchanged from frame 20 on
    result = type("R", (), {"points": P, "frames": np.arange(30)})()
    f = S.start_figures(result, truth)
    assert f["swapped_frames"] == 10
    assert S.mirrored_names(names) == [0, 2, 1, 4, 3]
    P[20:] = Q[20:] + [0.02, 0.0, 0.0]
    f = S.start_figures(result, truth)
    assert f["swapped_frames"] == 0
    assert f["start_cm"] == pytest.approx(np.hypot(2.0, 10.0), abs=1e-3)
    assert f["start_corrected_cm"] == pytest.approx(10.0, abs=1e-3)  # the offset taken out


def test_suite_from_random_starts_end_to_end(data, tmp_path):
    out = tmp_path / "starts"
    args = ["benchmark", "suite", "--out", str(out), "--motions", "cmu131/131_01", "--variations", "turned-90"]
    args += ["--frames", "4", "--scene-frames", "9", "--starts", "2", "--seeds", "1"]
    args += ["--particles", "10", "--layers", "2"]
    assert main(args) == 0
    summary = json.loads((out / "suite.json").read_text())
    assert summary["failed"] == [] and summary["starts"] == 2
    runs = summary["runs"]
    assert len(runs) == 2 and all(r["frames"] == 4 for r in runs)
    assert all(np.isfinite(r["start_cm"]) and r["swapped_frames"] >= 0 for r in runs)
    assert "## Starts" in (out / "suite.md").read_text()
