"""``wombat eval``'s evaluation report: the table, ``--json FILE``, ``--calibration``, ``--no-angles``, several runs."""

import json

import pytest

from core.cli import main
from core.evaluate.protocol import REPORT_KEYS
from core.mocap import load_truth_npz

TINY = ["--particles", "20", "--layers", "3"]


@pytest.fixture(scope="module")
def scene(make_walk_scene):
    return make_walk_scene(8, 0.04, (160, 120))[0]


@pytest.fixture(scope="module")
def runs(scene, tmp_path_factory):
    """Two project-less runs over frames 0:6, seeds 1 and 2."""
    folder = tmp_path_factory.mktemp("eval-runs")
    out = []
    for seed in (1, 2):
        path = folder / f"r{seed}.npz"
        args = ["track", "--volumes", str(scene), "--out", str(path), "--frames", "0:6", "--seed", str(seed)]
        assert main([*args, "--adapt", "none", *TINY]) == 0
        out.append(path)
    return out


def _fails(argv, capsys, *words):
    capsys.readouterr()
    assert main(argv) == 1
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)
    assert "Traceback" not in err
    return err


def test_the_table(runs, capsys):
    capsys.readouterr()
    assert main(["eval", str(runs[0]), "--calibration", "0.1"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split()[:5] == ["joint", "mean", "raw", "corr.", "aligned"]
    assert lines[1].split()[0] == "pelvis" and lines[16].split()[0] == "all"
    assert len(lines[16].split()) == 5  # raw, corrected, aligned, lost seconds
    assert "the first 0.1 s (3 frames)" in out and "lost: 0 of 6 frames" in out
    assert "angles over 6 frames" in out and "knee_l.rx" in out
    assert "confidence: AUC" in out  # the tracker's per-joint confidence, scored against the error


def test_json_file_calibration_and_no_angles(runs, tmp_path, capsys):
    report = tmp_path / "out" / "report.json"
    capsys.readouterr()
    assert main(["eval", str(runs[0]), "--no-angles", "--calibration", "0.05", "--json", str(report)]) == 0
    assert f"wrote {report}" in capsys.readouterr().out
    doc = json.loads(report.read_text())
    for k in REPORT_KEYS:
        assert k in doc, k
    assert doc["angles"] is None and doc["confidence"] is not None and "auc" in doc["confidence"]
    assert doc["calibration"]["frames"] == 2 and doc["corrected"]["frames"] == 4 and doc["raw"]["frames"] == 6
    assert doc["fps"] == 30.0 and doc["frames"] == 6
    assert set(doc["corrected"]["offsets_cm"]) == set(doc["raw"]["per_joint"])
    assert all(len(v) == 3 for v in doc["corrected"]["offsets_cm"].values())
    assert doc["aligned"]["overall"]["mean"] <= doc["raw"]["overall"]["mean"]
    # the old table's keys are still there, and agree with the report's raw error
    assert doc["mean_cm"] == doc["raw"]["overall"]["mean"] and doc["per_joint_cm"] == doc["raw"]["per_joint"]


def test_json_printed_has_the_report(runs, capsys):
    capsys.readouterr()
    assert main(["eval", str(runs[1]), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"raw", "corrected", "aligned", "angles", "lost", "confidence", "mean_cm", "lost_frames"} <= set(doc)
    assert doc["angles"]["frames"] == 6 and list(doc["angles"]["per_dof"])[0] == "knee_l.rx"
    assert doc["lost"]["per_joint"]["head"]["seconds"] == 0.0


def test_several_runs_and_their_spread(runs, tmp_path, capsys):
    capsys.readouterr()
    assert main(["eval", *map(str, runs), "--no-angles"]) == 0
    out = capsys.readouterr().out
    assert f"== {runs[0]}" in out and f"== {runs[1]}" in out
    assert "over runs" in out and "raw.mean_cm" in out
    report = tmp_path / "both.json"
    assert main(["eval", *map(str, runs), "--no-angles", "--json", str(report)]) == 0
    doc = json.loads(report.read_text())
    assert [r["result"] for r in doc["runs"]] == [str(p) for p in runs]
    means = [r["raw"]["overall"]["mean"] for r in doc["runs"]]
    s = doc["spread"]["raw.mean_cm"]
    assert s["runs"] == 2 and s["min"] == min(means) and s["max"] == max(means)
    assert s["mean"] == pytest.approx(sum(means) / 2, abs=1e-3)


def test_a_truth_of_another_length_is_refused(scene, runs, tmp_path, capsys):
    from core.mocap.truth import save_truth_npz

    t = load_truth_npz(scene / "truth.npz")
    short = tmp_path / "short.npz"
    save_truth_npz(short, t.positions[:3], t.names, t.fps)
    _fails(["eval", str(runs[0]), "--truth", str(short)], capsys, str(short), "has 3 frames", "reaches frame 5")
    other = tmp_path / "other.npz"
    save_truth_npz(other, t.positions[:, :14], t.names[:14], t.fps)
    _fails(["eval", str(runs[0]), "--truth", str(other)], capsys, str(other), "not the evaluation points")


def test_bad_options_are_refused(runs, capsys):
    _fails(["eval", "--json", str(runs[0]), str(runs[1])], capsys, "looks like a tracking result")
    _fails(["eval", str(runs[0]), "--calibration", "-1"], capsys, "--calibration")


def test_a_project_run_without_its_model_is_evaluated_on_the_default_model(walk_scene, project_with_run, capsys):
    """The fixture's run holds the walk's joints as points and its states shifted 10 cm in x."""
    from core.project.file import load_project

    folder, _, _ = walk_scene
    pfile, name = project_with_run
    proj = load_project(pfile)
    run = proj.resolve(proj.run_entry(name)["file"])
    capsys.readouterr()
    assert main(["eval", str(run), "--truth", str(folder / "truth.npz"), "--calibration", "0.05", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["frames"] == 3 and doc["raw"]["overall"]["max"] == pytest.approx(0.0, abs=1e-6)
    tx = doc["angles"]["per_dof"]["root.tx"]
    assert tx["unit"] == "cm" and tx["mae"] == pytest.approx(10.0, abs=0.05)
    assert doc["angles"]["per_dof"]["knee_l.rx"]["mae"] < 0.5
