"""``wombat project new``, ``track``, ``eval`` and ``export`` on a small scene made on the fly."""

import json

import numpy as np
import pytest

from core.cli import main
from core.mocap import load_truth_npz
from core.project import load_project
from core.tracking.result import TrackResult

TINY = ["--particles", "20", "--layers", "3"]


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """Eight frames of the default model's walk as a scene folder (4 cm voxels, 4 small cameras)."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, 8))
    folder = tmp_path_factory.mktemp("cli") / "walk"
    scene_from_joints(J, 30.0, folder, SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120)))
    return folder


@pytest.fixture(scope="module")
def result(scene, tmp_path_factory):
    """A project-less run over frames 0:4."""
    out = tmp_path_factory.mktemp("cli-run") / "r.npz"
    assert main(["track", "--volumes", str(scene), "--out", str(out), "--frames", "0:4", "--adapt", "none",
                 "--seed", "2", *TINY]) == 0
    return out


def test_project_new_and_track(scene, tmp_path, capsys):
    pfile = tmp_path / "walk.wombat.json"
    assert main(["project", "new", str(pfile), "--volumes", str(scene)]) == 0
    out = capsys.readouterr().out
    assert "wrote project" in out and str(pfile) in out and "truth" in out
    proj = load_project(pfile)
    assert proj.resolve(proj.volumes).resolve() == scene.resolve()
    assert proj.resolve(proj.truth).resolve() == (scene / "truth.npz").resolve()

    assert main(["track", str(pfile), "--frames", "0:3", *TINY]) == 0
    out = capsys.readouterr().out
    assert "tracked 3 frames" in out and "mean joint error" in out
    proj = load_project(pfile)
    assert [r["name"] for r in proj.runs] == ["run-001"]
    assert proj.runs[0]["parameters"]["annealing"]["particles"] == 20
    assert proj.runs[0]["parameters"]["annealing"]["layers"] == 3
    r = TrackResult.load(proj.resolve(proj.runs[0]["file"]))
    np.testing.assert_array_equal(r.frames, [0, 1, 2])
    assert r.meta["init"]["kind"] == "truth" and r.meta["adapt"]["kind"] == "truth"
    assert proj.parameters.partitioning.scheme == "hierarchical"      # the wombat preset
    assert r.diagnostics.shape == (3, 6 + 5 * 3, 7)                    # the trunk's six layers, five limbs' three

    # a second run gets its own file; --resume continues the last one
    assert main(["track", str(pfile), "--frames", "0:2", "--scheme", "thesis", *TINY]) == 0
    proj = load_project(pfile)
    assert [r["name"] for r in proj.runs] == ["run-001", "run-002"]
    r2 = TrackResult.load(proj.resolve(proj.runs[1]["file"]))
    assert len(r2) == 2 and r2.diagnostics.shape == (2, 6 + 3, 7)       # the trunk factor stays: 2 x 3 + 3
    assert main(["track", str(pfile), "--frames", "0:4", "--scheme", "thesis", "--resume", *TINY]) == 0
    assert "tracked 4 frames" in capsys.readouterr().out
    proj = load_project(pfile)
    assert [r["name"] for r in proj.runs] == ["run-001", "run-002"]
    r2b = TrackResult.load(proj.resolve(proj.runs[1]["file"]))
    np.testing.assert_array_equal(r2b.frames, [0, 1, 2, 3])
    np.testing.assert_array_equal(r2b.states[:2], r2.states)


def test_presets(scene, tmp_path):
    from core.tracking.params import FilterParams, preset

    pfile = tmp_path / "thesis.wombat.json"
    assert main(["project", "new", str(pfile), "--volumes", str(scene), "--preset", "thesis"]) == 0
    assert load_project(pfile).parameters == FilterParams()
    assert main(["track", str(pfile), "--frames", "0:2", *TINY]) == 0
    r = TrackResult.load(load_project(pfile).resolve(load_project(pfile).runs[0]["file"]))
    assert r.diagnostics.shape == (2, 3, 7) and r.meta["params"]["partitioning"]["scheme"] == "global"
    # --preset on a project's run replaces the project's parameters
    assert main(["track", str(pfile), "--frames", "0:1", "--preset", "wombat", *TINY]) == 0
    proj = load_project(pfile)
    assert proj.runs[1]["parameters"]["partitioning"] == preset("wombat").to_dict()["partitioning"]


def test_track_without_project(scene, result):
    r = TrackResult.load(result)
    np.testing.assert_array_equal(r.frames, [0, 1, 2, 3])
    assert r.meta["seed"] == 2 and r.meta["params"]["annealing"]["particles"] == 20
    assert r.meta["adapt"] == {"kind": "none"}
    assert r.meta["finished"] is True
    assert r.meta["params"]["partitioning"]["scheme"] == "hierarchical"     # the wombat preset


def test_eval_json(result, capsys):
    assert main(["eval", str(result), "--json"]) == 0
    tab = json.loads(capsys.readouterr().out)
    for k in ("mean_cm", "median_cm", "p95_cm", "max_cm", "per_joint_cm", "per_frame_cm", "lost_frames",
              "lost_joints", "frames"):
        assert k in tab, k
    assert tab["frames"] == 4 and len(tab["per_frame_cm"]) == 4
    assert set(tab["per_joint_cm"]) == set(TrackResult.load(result).point_names)
    assert 0 < tab["mean_cm"] < 20
    assert tab["max_cm"] >= tab["p95_cm"] >= tab["median_cm"] > 0


def test_eval_text_and_explicit_truth(scene, result, capsys):
    assert main(["eval", str(result), "--truth", str(scene / "truth.npz")]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[:2] == ["joint", "mean"]
    assert "knee_l" in out and "lost: 0 of 4 frames" in out


def test_export_csv(result, tmp_path, capsys):
    f = tmp_path / "r.csv"
    assert main(["export", str(result), "--format", "csv", "--out", str(f)]) == 0
    assert str(f) in capsys.readouterr().out
    lines = f.read_text().splitlines()
    assert lines[0].startswith("frame,weight,root.tx (m)")
    assert [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2", "3"]


@pytest.mark.parametrize("fmt", ["mat", "json", "npz"])
def test_export_other_formats(result, tmp_path, fmt):
    f = tmp_path / f"r.{fmt}"
    assert main(["export", str(result), "--format", fmt, "--out", str(f)]) == 0
    assert f.stat().st_size > 0
    if fmt == "npz":
        assert load_truth_npz(f).positions.shape == (4, 15, 3)


# -- bad input -----------------------------------------------------------------------------


def _fails(argv, capsys, *words):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith("wombat: ")
    assert "Traceback" not in err
    for w in words:
        assert w in err, err
    return err


def test_missing_project_file(tmp_path, capsys):
    p = tmp_path / "nope.wombat.json"
    _fails(["track", str(p), *TINY], capsys, str(p))


def test_bad_frames(scene, tmp_path, capsys):
    _fails(["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--frames", "garbage", *TINY],
           capsys, "--frames", "garbage")
    _fails(["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--frames", "5:2", *TINY],
           capsys, "5:2")
    assert not (tmp_path / "r.npz").exists()


def test_bad_parameters(scene, tmp_path, capsys):
    _fails(["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--particles", "1"], capsys,
           "particles")
    _fails(["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--survival", "1.5", *TINY],
           capsys, "survival")


def test_track_needs_project_or_volumes(tmp_path, capsys):
    _fails(["track", *TINY], capsys, "--volumes")
    _fails(["track", "--volumes", str(tmp_path / "none"), "--out", str(tmp_path / "r.npz"), *TINY], capsys,
           str(tmp_path / "none"))


def test_project_with_missing_volumes(scene, tmp_path, capsys):
    pfile = tmp_path / "p.wombat.json"
    pfile.write_text(json.dumps({"format": "wombat-project", "version": 1, "volumes": "gone"}))
    _fails(["track", str(pfile), *TINY], capsys, str(pfile), "volumes", "does not exist")
    _fails(["project", "new", str(tmp_path / "q.wombat.json"), "--volumes", str(tmp_path / "gone")], capsys,
           "gone")


def test_eval_and_export_of_broken_results(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a result")
    _fails(["eval", str(bad)], capsys, str(bad))
    _fails(["export", str(bad), "--format", "csv", "--out", str(tmp_path / "x.csv")], capsys, str(bad))
    _fails(["eval", str(tmp_path / "missing.npz")], capsys, "missing.npz")
    assert not (tmp_path / "x.csv").exists()


def test_eval_compares_with_gold_poses(tmp_path, capsys):
    """`wombat eval R --project P` weighs the estimate against the project's gold poses (thesis fig. 5.8)."""
    import json as _json

    from core.cli import main, make_demo_project
    from core.mocap import load_truth_npz
    from core.model.ik import solve_ik
    from core.project import load_project

    proj = load_project(make_demo_project(tmp_path / "demo", frames=4))
    truth = load_truth_npz(proj.resolve(proj.truth)).positions
    body = proj.body()
    gold = solve_ik(body, truth[2]).state
    proj.set_gold(2, gold)
    assert main(["track", str(proj.path), "--particles", "20", "--layers", "3"]) == 0
    run = load_project(proj.path).resolve(load_project(proj.path).runs[-1]["file"])
    capsys.readouterr()
    assert main(["eval", str(run), "--project", str(proj.path), "--json"]) == 0
    out = _json.loads(capsys.readouterr().out)
    (row,) = out["gold"]
    assert row["frame"] == 2 and 0 < row["relative"] <= 1.5
    assert row["gold_weight"] > 0.7


def test_export_gold_poses(tmp_path):
    """Gold poses export like a run: states, evaluation points and weights per gold frame."""
    import csv as _csv

    from core.cli import main, make_demo_project
    from core.mocap import load_truth_npz
    from core.model.ik import solve_ik
    from core.project import load_project

    proj = load_project(make_demo_project(tmp_path / "demo", frames=5))
    truth = load_truth_npz(proj.resolve(proj.truth)).positions
    body = proj.body()
    for k in (1, 3):
        proj.set_gold(k, solve_ik(body, truth[k]).state)
    out = tmp_path / "gold.npz"
    assert main(["export-gold", str(proj.path), "--format", "npz", "--out", str(out)]) == 0
    joints = load_truth_npz(out).positions
    assert joints.shape == (2, 15, 3)
    assert abs(joints - truth[[1, 3]]).max() < 0.005          # the IK poses reproduce the truth
    csv_out = tmp_path / "gold.csv"
    assert main(["export-gold", str(proj.path), "--format", "csv", "--out", str(csv_out)]) == 0
    rows = list(_csv.DictReader(open(csv_out)))
    assert [r["frame"] for r in rows] == ["1", "3"] and float(rows[0]["weight"]) > 0.7
    bare = load_project(make_demo_project(tmp_path / "bare", frames=2))
    assert main(["export-gold", str(bare.path), "--format", "csv", "--out", str(csv_out)]) == 1
