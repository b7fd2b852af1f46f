"""``wombat project new``, ``track``, ``eval`` and ``export`` on a small scene made on the fly."""

import json

import numpy as np
import pytest

from core.cli import main
from core.mocap import load_truth_npz
from core.project.file import load_project
from core.tracking.result import TrackResult

TINY = ["--particles", "20", "--layers", "3"]


@pytest.fixture(scope="module")
def scene(make_walk_scene):
    """Eight frames of the default model's walk as a scene folder (4 cm voxels, 4 small cameras)."""
    return make_walk_scene(8, 0.04, (160, 120))[0]


@pytest.fixture(scope="module")
def result(scene, tmp_path_factory):
    """A project-less run over frames 0:4."""
    out = tmp_path_factory.mktemp("cli-run") / "r.npz"
    assert (
        main(
            [
                "track",
                "--volumes",
                str(scene),
                "--out",
                str(out),
                "--frames",
                "0:4",
                "--adapt",
                "none",
                "--seed",
                "2",
                *TINY,
            ]
        )
        == 0
    )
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
    assert r.meta["init"]["kind"] == "truth" and r.meta["adapt"]["kind"] == "truth+sizes"
    assert proj.parameters.partitioning.scheme == "hierarchical"  # the wombat preset
    assert r.diagnostics.shape == (3, 6 + 5 * 3, 7)  # the trunk's six layers, five limbs' three

    assert proj.runs[0]["status"] == "finished" and proj.runs[0]["frames"] == [0, 3]
    assert proj.runs[0]["tracked"] == 3 and proj.runs[0]["init"] == "truth"

    # a second run gets its own file; finished runs are not resumed
    assert main(["track", str(pfile), "--frames", "0:2", "--scheme", "thesis", *TINY]) == 0
    proj = load_project(pfile)
    assert [r["name"] for r in proj.runs] == ["run-001", "run-002"]
    r2 = TrackResult.load(proj.resolve(proj.runs[1]["file"]))
    assert len(r2) == 2 and r2.diagnostics.shape == (2, 6 + 3, 7)  # the trunk factor stays: 2 x 3 + 3
    capsys.readouterr()
    before = pfile.read_bytes()
    err = _fails(
        ["track", str(pfile), "--frames", "0:4", "--scheme", "thesis", "--resume", *TINY],
        capsys,
        "no unfinished run to resume",
        "finished",
    )
    assert "leave out --resume" in err
    _fails(["track", str(pfile), "--resume", "--name", "run-002", *TINY], capsys, "run-002", "is finished")
    assert pfile.read_bytes() == before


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
    assert r.meta["params"]["partitioning"]["scheme"] == "hierarchical"  # the wombat preset


def test_eval_json(result, capsys):
    assert main(["eval", str(result), "--json"]) == 0
    tab = json.loads(capsys.readouterr().out)
    for k in (
        "mean_cm",
        "median_cm",
        "p95_cm",
        "max_cm",
        "per_joint_cm",
        "per_frame_cm",
        "lost_frames",
        "lost_joints",
        "frames",
    ):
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
    assert lines[0].startswith("frame,time (s),weight,root.tx (m)")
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
    _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--frames", "garbage", *TINY],
        capsys,
        "--frames",
        "garbage",
    )
    _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--frames", "5:2", *TINY], capsys, "5:2"
    )
    assert not (tmp_path / "r.npz").exists()


def test_bad_parameters(scene, tmp_path, capsys):
    _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--particles", "1"], capsys, "particles"
    )
    _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--survival", "1.5", *TINY],
        capsys,
        "survival",
    )


def test_track_needs_project_or_volumes(tmp_path, capsys):
    _fails(["track", *TINY], capsys, "--volumes")
    _fails(
        ["track", "--volumes", str(tmp_path / "none"), "--out", str(tmp_path / "r.npz"), *TINY],
        capsys,
        str(tmp_path / "none"),
    )


def test_project_with_missing_volumes(scene, tmp_path, capsys):
    pfile = tmp_path / "p.wombat.json"
    pfile.write_text(json.dumps({"format": "wombat-project", "version": 1, "volumes": "gone"}))
    _fails(["track", str(pfile), *TINY], capsys, str(pfile), "volumes", "does not exist")
    _fails(["project", "new", str(tmp_path / "q.wombat.json"), "--volumes", str(tmp_path / "gone")], capsys, "gone")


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
    from core.project.file import load_project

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
    from core.project.file import load_project

    proj = load_project(make_demo_project(tmp_path / "demo", frames=5))
    truth = load_truth_npz(proj.resolve(proj.truth)).positions
    body = proj.body()
    for k in (1, 3):
        proj.set_gold(k, solve_ik(body, truth[k]).state)
    out = tmp_path / "gold.npz"
    assert main(["export-gold", str(proj.path), "--format", "npz", "--out", str(out)]) == 0
    joints = load_truth_npz(out).positions
    assert joints.shape == (2, 15, 3)
    assert abs(joints - truth[[1, 3]]).max() < 0.005  # the IK poses reproduce the truth
    csv_out = tmp_path / "gold.csv"
    assert main(["export-gold", str(proj.path), "--format", "csv", "--out", str(csv_out)]) == 0
    rows = list(_csv.DictReader(open(csv_out)))
    assert [r["frame"] for r in rows] == ["1", "3"] and float(rows[0]["weight"]) > 0.7
    bare = load_project(make_demo_project(tmp_path / "bare", frames=2))
    assert main(["export-gold", str(bare.path), "--format", "csv", "--out", str(csv_out)]) == 1


# -- runs that survive interruption and misdirection -----------------------------------------------


def _project(scene, folder):
    pfile = folder / "p.wombat.json"
    assert main(["project", "new", str(pfile), "--volumes", str(scene)]) == 0
    return pfile


def _interrupting(monkeypatch, after):
    """Make `track`'s progress bar raise KeyboardInterrupt (Ctrl-C) once ``after`` frames are done."""
    import core.cli.track as ct

    class Bar:
        def __init__(self, *a, **k):
            pass

        def __call__(self, done, total):
            if done >= after:
                raise KeyboardInterrupt

        def close(self):
            pass

    monkeypatch.setattr(ct, "ProgressBar", Bar)


def test_an_interrupted_project_run_is_registered_and_resumed(scene, tmp_path, capsys, monkeypatch):
    pfile = _project(scene, tmp_path)
    assert main(["track", str(pfile), "--frames", "0:5", "--seed", "4", *TINY]) == 0  # run-001, finished
    _interrupting(monkeypatch, 3)
    capsys.readouterr()
    err = _fails(
        ["track", str(pfile), "--frames", "1:7", "--seed", "4", *TINY],
        capsys,
        "interrupted",
        "run-002 keeps 3 frames",
        "--resume --name run-002",
    )
    assert "Traceback" not in err
    monkeypatch.undo()
    runs = load_project(pfile).runs
    assert [(r["name"], r["status"]) for r in runs] == [("run-001", "finished"), ("run-002", "stopped")]
    assert runs[1]["tracked"] == 3 and runs[1]["frames"] == [1, 7] and runs[1]["note"] == "interrupted"
    # --resume: the interrupted run (not a new one, not the older finished one), with its own settings
    assert main(["track", str(pfile), "--resume"]) == 0
    out = capsys.readouterr().out
    assert "resuming run run-002" in out and "3 of 6 frames saved" in out and "tracked 6 frames" in out
    runs = load_project(pfile).runs
    assert [(r["name"], r["status"]) for r in runs] == [("run-001", "finished"), ("run-002", "finished")]
    resumed = TrackResult.load(load_project(pfile).resolve(runs[1]["file"]))
    np.testing.assert_array_equal(resumed.frames, np.arange(1, 7))
    assert main(["track", str(pfile), "--frames", "1:7", "--seed", "4", "--name", "whole", *TINY]) == 0
    whole = TrackResult.load(load_project(pfile).resolve(load_project(pfile).run_entry("whole")["file"]))
    np.testing.assert_array_equal(resumed.states, whole.states)  # bit for bit
    np.testing.assert_array_equal(resumed.weights, whole.weights)
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["run-001.npz", "run-002.npz", "whole.npz"]


def test_resume_refuses_other_settings_and_names_what_differs(scene, tmp_path, capsys, monkeypatch):
    pfile = _project(scene, tmp_path)
    _interrupting(monkeypatch, 1)
    assert main(["track", str(pfile), "--frames", "0:3", "--init", "rest", *TINY]) == 1
    monkeypatch.undo()
    capsys.readouterr()
    before = pfile.read_bytes()
    _fails(
        ["track", str(pfile), "--resume", "--particles", "30", "--layers", "3"],
        capsys,
        "cannot resume run 'run-001' with other parameters",
        "annealing.particles 30 (the run's: 20)",
    )
    _fails(["track", str(pfile), "--resume", "--frames", "0:4"], capsys, "tracks frames 0:3", "not 0:4")
    _fails(["track", str(pfile), "--resume", "--init", "truth"], capsys, "--init rest", "not truth")
    _fails(["track", str(pfile), "--resume", "--name", "nothing"], capsys, "no run named 'nothing'")
    _fails(["track", str(pfile), "--name", "run-001", *TINY], capsys, "'run-001' exists already", "resume it")
    assert pfile.read_bytes() == before
    assert main(["track", str(pfile), "--resume", "--name", "run-001", "--frames", "0:3"]) == 0
    assert load_project(pfile).runs[0]["status"] == "finished"


def test_a_run_killed_before_its_first_save_resumes_from_scratch(scene, tmp_path, capsys):
    pfile = _project(scene, tmp_path)
    proj = load_project(pfile)
    name, out = proj.new_run_path()
    proj.start_run(
        name, out, proj.parameters.with_annealing(particles=20, layers=3), 0, 2, init="truth", adapt="truth"
    )  # what a kill -9 right after the start leaves
    assert main(["track", str(pfile), "--resume"]) == 0
    assert "no frame was saved, starting it again" in capsys.readouterr().out
    (entry,) = load_project(pfile).runs
    assert entry["status"] == "finished" and len(TrackResult.load(out)) == 2


def test_a_failed_start_leaves_no_entry(scene, tmp_path, capsys):
    pfile = _project(scene, tmp_path)
    _fails(["track", str(pfile), "--init", "gold", *TINY], capsys, "gold pose at frame 0")
    assert load_project(pfile).runs == [] and list((tmp_path / "runs").iterdir()) == []


def test_run_names_and_entries_stay_inside_the_project(scene, tmp_path, capsys):
    study = tmp_path / "a" / "b"
    study.mkdir(parents=True)
    pfile = _project(scene, study)
    _fails(["track", str(pfile), "--name", "../../outside/escaped", *TINY], capsys, "path separator")
    assert not (tmp_path / "outside").exists() and load_project(pfile).runs == []
    victim = tmp_path / "a" / "outside" / "victim.npz"
    victim.parent.mkdir()
    victim.write_bytes(b"precious")
    d = json.loads(pfile.read_text())
    d["runs"] = [{"name": "r", "file": "../outside/victim.npz", "status": "running", "parameters": {}}]
    pfile.write_text(json.dumps(d))
    _fails(["track", str(pfile), "--resume", *TINY], capsys, "outside the project's folder", "victim.npz")
    assert victim.read_bytes() == b"precious"


def test_a_linked_project_keeps_its_link(scene, tmp_path):
    import os

    pfile = _project(scene, tmp_path)
    link = tmp_path / "link.wombat.json"
    os.symlink(pfile.name, link)
    assert main(["track", str(link), "--frames", "0:1", *TINY]) == 0
    assert link.is_symlink() and [r["status"] for r in load_project(pfile).runs] == ["finished"]


def test_project_options_that_would_be_ignored_are_refused(scene, tmp_path, capsys):
    pfile = _project(scene, tmp_path)
    _fails(["track", str(pfile), "--out", str(tmp_path / "r.npz"), *TINY], capsys, "--out is for runs without")
    _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--name", "x", *TINY],
        capsys,
        "--name names a run of a project",
    )


def test_output_folders_are_created_or_refused_before_tracking(scene, tmp_path, capsys):
    out = tmp_path / "missing" / "dir" / "r.npz"
    assert main(["track", "--volumes", str(scene), "--out", str(out), "--frames", "0:1", "--adapt", "none", *TINY]) == 0
    assert len(TrackResult.load(out)) == 1
    capsys.readouterr()
    (tmp_path / "file").write_text("x")
    err = _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "file" / "r.npz"), *TINY],
        capsys,
        "cannot create the folder",
        "in the way",
    )
    assert "tracked" not in err
    _fails(["track", "--volumes", str(scene), "--out", str(tmp_path / "missing"), *TINY], capsys, "is a folder")


def test_frames_past_the_end_are_refused(scene, tmp_path, capsys):
    _fails(
        ["track", "--volumes", str(scene), "--out", str(tmp_path / "r.npz"), "--frames", "5:1000", *TINY],
        capsys,
        "5:1000",
        "past the end",
        "8 frames",
    )
    pfile = _project(scene, tmp_path)
    _fails(["track", str(pfile), "--frames", "5:1000", *TINY], capsys, "past the end", "8 frames")
    assert load_project(pfile).runs == [] and not (tmp_path / "r.npz").exists()


def test_export_into_a_folder_or_a_missing_folder(result, tmp_path, capsys):
    _fails(["export", str(result), "--format", "csv", "--out", str(tmp_path)], capsys, str(tmp_path), "is a folder")
    out = tmp_path / "new" / "r.csv"
    assert main(["export", str(result), "--format", "csv", "--out", str(out)]) == 0
    assert out.read_text().startswith("frame,time (s),weight")


def test_project_new_into_a_missing_folder_and_over_a_file(scene, tmp_path, capsys):
    pfile = tmp_path / "new" / "study" / "p.wombat.json"
    assert main(["project", "new", str(pfile), "--volumes", str(scene)]) == 0
    assert load_project(pfile).resolve(load_project(pfile).volumes).resolve() == scene.resolve()
    capsys.readouterr()
    _fails(["project", "new", str(pfile), "--volumes", str(scene)], capsys, "exists already", "--force")
    assert main(["project", "new", str(pfile), "--volumes", str(scene), "--force"]) == 0
    capsys.readouterr()
    _fails(["project", "new", str(tmp_path), "--volumes", str(scene)], capsys, "is a folder")


def test_gold_poses_beyond_the_sequence_are_refused_at_use(scene, tmp_path, capsys, result):
    pfile = _project(scene, tmp_path)
    d = json.loads(pfile.read_text())
    d["gold"] = {"0": [0.0] * 39, "500": [0.0] * 39}
    pfile.write_text(json.dumps(d))
    words = [str(pfile), "gold pose at frame 500", "has 8 frames"]
    _fails(["export-gold", str(pfile), "--format", "csv", "--out", str(tmp_path / "g.csv")], capsys, *words)
    _fails(["eval", str(result), "--project", str(pfile)], capsys, *words)
    _fails(["track", str(pfile), "--init", "gold", *TINY], capsys, *words)
    assert not (tmp_path / "g.csv").exists() and load_project(pfile).runs == []
    d["gold"] = {"-1": [0.0] * 39}
    pfile.write_text(json.dumps(d))
    _fails(["eval", str(result), "--project", str(pfile)], capsys, "'-1' is not a frame number")


def test_broken_project_fields_are_one_line_errors(scene, tmp_path, capsys):
    pfile = _project(scene, tmp_path)
    d = json.loads(pfile.read_text())
    for runs, words in (([{"file": 5}], ["runs[0]"]), ([{"name": "x", "file": 5}], ["run 'x'", "file"])):
        d["runs"] = runs
        pfile.write_text(json.dumps(d))
        _fails(["track", str(pfile), *TINY], capsys, str(pfile), *words)
    pfile.write_text('{"format": "wombat-project", "version": 1, "volumes": ' + "[" * 100000 + "]" * 100000 + "}")
    _fails(["track", str(pfile), *TINY], capsys, "nests deeper")


def test_filter_options_are_made_from_the_parameters_declarations():
    """--particles, --diffusion, ...: type, choices and help as core.tracking.params.PARAMETERS declares them."""
    import argparse
    from dataclasses import replace

    from core.cli.track import FILTER_OPTIONS, _params, add_filter_options
    from core.tracking.params import PARAMETERS, preset

    parser = argparse.ArgumentParser()
    add_filter_options(parser)
    actions = {a.dest: a for a in parser._actions}
    for option in FILTER_OPTIONS:
        group, name = option.split(".")
        param, action = PARAMETERS[group][name], actions[name]
        flag = f"--{name.replace('_', '-')}"
        assert action.help == (param.summary or None)
        if param.value_type is bool:  # on and off: --coarse-limbs, --no-coarse-limbs
            assert action.option_strings == [flag, f"--no-{name.replace('_', '-')}"]
            continue
        assert action.option_strings == [flag]
        if param.choices:  # a custom partition scheme needs partitions, which no option gives
            assert action.choices == tuple(c for c in param.choices if c not in param.choice_needs)
        else:
            assert action.type is param.value_type
    assert actions["scheme"].choices == ("global", "thesis", "hierarchical")
    assert actions["diffusion"].choices == PARAMETERS["annealing"]["diffusion"].choices
    args = parser.parse_args(
        ["--particles", "30", "--elites", "3", "--scheme", "thesis", "--recovery", "0.5", "--restart", "0.7"]
    )
    p = _params(preset("wombat"), args)
    assert (p.annealing.particles, p.annealing.elites) == (30, 3)
    assert (p.partitioning.scheme, p.partitioning.recovery, p.partitioning.restart) == ("thesis", 0.5, 0.7)
    assert p.partitioning.trunk_factor == preset("wombat").partitioning.trunk_factor
    assert _params(preset("thesis"), parser.parse_args([])) == preset("thesis")
    assert _params(preset("thesis"), parser.parse_args(["--coarse-limbs"])).annealing.coarse_limbs is True
    on = replace(preset("thesis"), annealing=replace(preset("thesis").annealing, coarse_limbs=True))
    assert _params(on, parser.parse_args(["--no-coarse-limbs"])).annealing.coarse_limbs is False


def test_init_and_adapt_choices_are_the_registries(capsys):
    from core.app import ADAPTATIONS, START_MODES

    with pytest.raises(SystemExit):
        main(["track", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--init {" + ",".join(START_MODES) + "}" in out
    assert "--adapt {" + ",".join(ADAPTATIONS) + "}" in out
    assert "truth+shapes also moves the trunk's shapes" in out


def test_a_truth_that_does_not_fit_is_not_evaluated_and_no_traceback(scene, tmp_path, capsys):
    """Started from rest, the run needs no truth; the one found beside the volumes is shorter than the run."""
    import shutil

    from core.mocap.truth import save_truth_npz

    folder = tmp_path / "walk"
    shutil.copytree(scene, folder)
    t = load_truth_npz(folder / "truth.npz")
    save_truth_npz(folder / "truth.npz", t.positions[:2], t.names, t.fps)
    out = tmp_path / "r.npz"
    args = ["track", "--volumes", str(folder), "--out", str(out), "--frames", "0:4", "--init", "rest"]
    assert main([*args, "--adapt", "none", *TINY]) == 0
    printed = capsys.readouterr().out
    assert "tracked 4 frames" in printed and "mean joint error" in printed  # the frames past it unknown
    assert len(TrackResult.load(out)) == 4


def test_resuming_a_file_that_is_no_tracking_run_is_refused(scene, tmp_path, capsys):
    out = tmp_path / "r.npz"
    assert main(["track", "--volumes", str(scene), "--out", str(out), "--frames", "0:2", "--adapt", "none", *TINY]) == 0
    res = TrackResult.load(out)
    del res.meta["rng_state"]
    res.save(out)
    capsys.readouterr()
    rc = main(
        ["track", "--volumes", str(scene), "--out", str(out), "--frames", "0:4", "--adapt", "none", "--resume", *TINY]
    )
    assert rc == 1
    err = capsys.readouterr().err
    assert "is not a tracking run that can be continued (no rng_state in it)" in err and "Traceback" not in err


def test_a_start_from_the_volume_reads_no_truth_and_the_report_says_so(scene, tmp_path, capsys):
    """``--init auto --adapt none``: the run reads no truth, though a broken one lies beside the volumes (read,
    it would stop the run); the report after the run names it as not evaluated instead of failing."""
    import shutil

    folder = tmp_path / "walk"
    shutil.copytree(scene, folder)
    (folder / "truth.npz").write_bytes(b"\x00" * 64)
    out = tmp_path / "r.npz"
    args = ["track", "--volumes", str(folder), "--out", str(out), "--frames", "0:2", "--init", "auto"]
    assert main([*args, "--adapt", "none", *TINY]) == 0
    printed = capsys.readouterr().out
    assert "tracked 2 frames" in printed and "mean joint error" not in printed
    assert f"not evaluated: {folder / 'truth.npz'}" in printed
    r = TrackResult.load(out)
    assert len(r) == 2 and r.meta["init"]["kind"] == "auto" and r.meta["adapt"] == {"kind": "none"}
    assert r.restarted.tolist() == [False, False]
    # the same run from the truth stops at the broken file
    assert main([*args[:-1], "truth", "--adapt", "none", *TINY]) == 1
