"""The ``wombat`` command: model check, model default, bench, demo."""

import json

import pytest

from core.cli import main
from core.model.default import DEFAULT_MODEL_PATH, build_default_body
from core.model.xml import load_body


def test_model_check_json(capsys):
    assert main(["model", "check", str(DEFAULT_MODEL_PATH), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["valid"] is True
    assert out["dofs"] == 39
    assert len(out["dof_names"]) == 39 and out["dof_names"][0] == "root.tx"
    assert out["eval_points"][:3] == ["pelvis", "thorax", "head"]
    assert len(out["segments"]) == 18


def test_model_check_text(capsys):
    assert main(["model", "check", str(DEFAULT_MODEL_PATH)]) == 0
    out = capsys.readouterr().out
    assert "39 DOFs" in out and "knee_l" in out


def test_model_check_invalid(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text("<body name='x' format='wombat-body' version='1'><segment name='a'>")
    assert main(["model", "check", str(bad)]) == 1
    err = capsys.readouterr().err
    assert str(bad) in err and "line" in err
    assert main(["model", "check", str(bad), "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["valid"] is False and str(bad) in out["error"]


def test_model_check_missing_file(tmp_path, capsys):
    assert main(["model", "check", str(tmp_path / "nope.xml")]) == 1
    assert "nope.xml" in capsys.readouterr().err


def test_model_default_writes_loadable_file(tmp_path):
    out = tmp_path / "m.xml"
    assert main(["model", "default", "--height", "1.80", "--out", str(out)]) == 0
    from core.model.adapt import body_height

    assert body_height(load_body(out)) == pytest.approx(1.80)


def test_resource_file_is_generated_from_builder():
    """resources/models/human39.xml is exactly what `wombat model default` writes."""
    from core.model.xml import dumps_body

    assert DEFAULT_MODEL_PATH.read_bytes() == dumps_body(build_default_body())


def _base(speedup_key: str) -> str:
    """The run a speed-up key divides by."""
    return {"full": "wombat_full", "every_part": "wombat_every_part"}.get(speedup_key.rsplit("_over_", 1)[-1], "track")


def test_bench_json(capsys, monkeypatch):
    import core.cli.bench as bench

    result = bench.run_bench(n_poses=500, repeats=1, frames=3)
    assert result["fk_poses_per_s"] > 0 and result["dofs"] == 39
    from core.tracking.params import preset

    coarse = preset("wombat").annealing.coarse_layers or bench.BENCH_COARSE_LAYERS
    assert result["track_frames"] == 3 and result["wombat_coarse_layers"] == coarse
    assert result["track_fast_coarse_layers"] == 19
    for run in ("track", "track_fast", "wombat", "wombat_full", "wombat_every_part"):
        for what in ("fps", "cpu_s_per_frame", "evals_per_frame"):
            assert result[f"{run}_{what}"] > 0, (run, what)
        assert 0 < result[f"{run}_error_cm"] < 10, run
    assert result["wombat_every_part_error_cm"] == result["wombat_full_error_cm"], "the same result, walked two ways"
    for key in ("wombat_speedup_over_full", "wombat_speedup_over_every_part", "track_fast_speedup"):
        assert result[key] == round(result[key.split("_speedup")[0] + "_fps"] / result[_base(key) + "_fps"], 2)
        assert result[key + "_cpu"] > 0
    assert json.loads(json.dumps(result)) == result


def test_bench_gui_is_the_wombat_commands(capsys):
    """core.cli only points to it: the GUI bench lives in wombat_gui (tests/gui/test_gui_bench.py)."""
    assert main(["bench", "--gui"]) == 2
    assert "scripts/run bench --gui" in capsys.readouterr().err


def test_version(capsys, monkeypatch):
    """`wombat --version`: the distribution's version (else pyproject.toml's), then Python, numpy, numba."""
    import tomllib
    from importlib import metadata
    from pathlib import Path

    version = tomllib.loads((Path(__file__).parents[3] / "pyproject.toml").read_text())["project"]["version"]
    assert version == "0.1.0"
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    first, second = capsys.readouterr().out.splitlines()
    assert first == "wombat 0.1.0"
    assert second.startswith("Python ") and ", numpy " in second and ", numba " in second

    real = metadata.version

    def not_installed(name):
        if name == "wombat":
            raise metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(metadata, "version", not_installed)
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.splitlines()[0] == "wombat 0.1.0"


def test_help_lists_every_command_and_the_window_s(capsys):
    import core.cli as cli

    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for command in ("gui", "model-editor", "demo", "model", "scene", "track", "eval", "export", "bench"):
        assert f"\n    {command} " in out, command
    assert cli.FRONT_END_COMMANDS == ("gui", "model-editor", "bench --gui")


def test_the_window_s_commands_are_parsed_here_and_run_by_the_front_end(capsys, monkeypatch):
    """Core's parser takes the options of `gui`, `model-editor` and `bench --gui` and hands them, parsed, to the
    front end's functions; without a front end each says the `wombat` command runs it."""
    seen = []
    front_end = {
        name: (lambda args, name=name: seen.append((name, args)) or 7)
        for name in ("gui", "model-editor", "bench --gui")
    }
    assert (
        main(
            ["gui", "p.wombat.json", "--frame", "3", "--screenshot", "s.png", "--settings", "s.ini"],
            front_end=front_end,
        )
        == 7
    )
    name, args = seen.pop()
    assert name == "gui" and (args.project, args.frame, args.screenshot, args.settings) == (
        "p.wombat.json",
        3,
        "s.png",
        "s.ini",
    )
    assert main([], front_end=front_end) == 7  # `wombat` alone: the window
    name, args = seen.pop()
    assert name == "gui" and args.project is None and args.frame is None
    assert main(["model-editor", "m.xml", "--screenshot", "e.png"], front_end=front_end) == 7
    name, args = seen.pop()
    assert name == "model-editor" and (args.model, args.screenshot) == ("m.xml", "e.png")
    assert main(["bench", "--gui", "--json", "--sections", "pose", "--project", "p"], front_end=front_end) == 7
    name, args = seen.pop()
    assert name == "bench --gui" and args.json and (args.sections, args.project) == ("pose", "p")
    assert main(["model", "check", str(DEFAULT_MODEL_PATH)], front_end=front_end) == 0 and not seen
    capsys.readouterr()

    for argv, does in ((["gui"], "opens the workbench window"), (["model-editor"], "opens the body model editor")):
        assert main(argv) == 2
        assert capsys.readouterr().err.strip() == (
            f"wombat {argv[0]} {does}: run it as the `wombat` command (scripts/run {argv[0]})"
        )
    monkeypatch.setattr("core.cli._cmd_demo", lambda args: 5)
    assert main([]) == 5  # core alone: the demo


def test_bench_gui_options_go_with_gui(capsys):
    assert main(["bench", "--sections", "pose"]) == 2
    assert "go with --gui" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["bench", "--gui", "--scene", "x"])
    assert exit_.value.code == 2


def test_demo_runs(capsys):
    assert main(["demo", "--frames", "6"]) == 0
    out = capsys.readouterr().out
    assert "39 DOFs" in out and "inverse kinematics" in out


#: The bundled demo is compared with one made here with tolerances, not bit for bit: another CPU or
#: other numpy/OpenCV versions place the cameras an ulp or two apart (their rotations come from
#: trigonometry and linear algebra), and that flips a few voxels on the silhouettes' edges. Seen: the
#: demo first committed (older installs) and one made under the lock differ in 76 of the 60 frames'
#: 55 million voxels, at most 14 of 917,280 in a frame (of about 10,000 occupied), with the cameras
#: 2e-16 apart in R and 9e-16 m in t; carving with the old cameras gives the old voxels exactly.
#: A frame may differ in 0.01 % of its voxels (91, about 1 % of the occupied ones, six times the
#: most seen); more than that is a change in what make-project builds, not rounding.
DEMO_VOXEL_FRACTION = 1e-4
#: the truth and the cameras are computed, not carved: they agree to rounding (metres; pixels for K)
DEMO_ATOL = 1e-9


def test_bundled_demo_project_loads_and_is_reproducible(tmp_path):
    """projects/demo is what `wombat demo make-project` builds from the project's own walk (to within the
    tolerances above; on the machine and installs of the lock it is the same bit for bit)."""
    import numpy as np

    from core.cli import make_demo_project
    from core.mocap import load_truth_npz
    from core.project.file import load_project
    from core.volume.cameras import load_rig
    from core.volume.scene import SCENE_FILES, open_volumes

    bundled = load_project(DEFAULT_MODEL_PATH.parents[2] / "projects" / "demo" / "demo.wombat.json")
    assert bundled.check() == []
    made = load_project(make_demo_project(tmp_path / "demo", frames=60))
    with open_volumes(bundled.resolve(bundled.volumes)) as a, open_volumes(made.resolve(made.volumes)) as b:
        assert len(a) == len(b) == 60 and a.spec == b.spec
        allowed = int(DEMO_VOXEL_FRACTION * np.prod(a.spec.shape))
        assert allowed == 91
        for k in range(len(a)):
            x, y = a.frame(k).occupancy, b.frame(k).occupancy
            assert x.sum() > 5000, f"frame {k}: the walker is missing"
            differ = int(np.count_nonzero(x != y))
            assert differ <= allowed, f"frame {k}: {differ} of {x.size} voxels differ (at most {allowed})"
    np.testing.assert_allclose(
        load_truth_npz(bundled.resolve(bundled.truth)).positions,
        load_truth_npz(made.resolve(made.truth)).positions,
        rtol=0,
        atol=DEMO_ATOL,
    )
    rig_a = load_rig(bundled.resolve(bundled.volumes) / SCENE_FILES["rig"])
    rig_b = load_rig(made.resolve(made.volumes) / SCENE_FILES["rig"])
    np.testing.assert_array_equal(rig_a.size, rig_b.size)
    for name in ("K", "R", "t"):
        np.testing.assert_allclose(getattr(rig_a, name), getattr(rig_b, name), rtol=0, atol=DEMO_ATOL, err_msg=name)


def test_system_errors_and_interrupts_are_one_line(tmp_path, capsys, monkeypatch):
    import core.cli as cli

    def refused(args):
        raise PermissionError(13, "Permission denied", str(tmp_path / "r.npz"))

    def interrupted(args):
        raise KeyboardInterrupt

    parser = cli.build_parser()
    for fn, rc, text in (
        (refused, 1, f"wombat: {tmp_path / 'r.npz'}: Permission denied"),
        (interrupted, 130, "wombat: interrupted"),
    ):
        monkeypatch.setattr(cli, "build_parser", lambda fn=fn: _with_func(parser, fn))
        assert main(["bench"]) == rc
        assert capsys.readouterr().err.strip() == text


def _with_func(parser, fn):
    class P:
        def parse_args(self, argv):
            args = parser.parse_args(argv)
            args.func = fn
            return args

    return P()
