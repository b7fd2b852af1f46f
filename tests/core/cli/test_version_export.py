"""``wombat --version``, and ``wombat export`` / ``export-gold`` to C3D, TRC and BVH (the format from OUT's
suffix or ``--format``)."""

from __future__ import annotations

import warnings
from importlib import metadata

import c3d
import numpy as np
import pytest

from core.app.results import poses_result
from core.cli import main
from core.mocap import read_bvh, read_c3d
from core.model.default import default_body
from core.model.kinematics import forward_kinematics_batch
from core.model.motion import synthetic_walk
from core.model.xml import dumps_body


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A result file of 6 poses of the default model's walk at frames 4..9, 25 fps, with its model."""
    body = default_body()
    states = synthetic_walk(body, 6, fps=25.0)
    meta = {
        "dof_names": list(body.dof_names),
        "point_names": list(body.point_names),
        "fps": 25.0,
        "model_xml": dumps_body(body).decode("utf-8"),
    }
    result = poses_result(body, np.arange(4, 10), states, np.full(6, 0.8), meta)
    path = tmp_path_factory.mktemp("run") / "walk.npz"
    result.save(path)
    return path, forward_kinematics_batch(body, states)[1]


def _fails(argv, capsys, *words):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith("wombat: ") and "Traceback" not in err
    for w in words:
        assert w in err, err


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    first, second = capsys.readouterr().out.splitlines()
    assert first == f"wombat {metadata.version('wombat')}"
    assert f"numpy {np.__version__}" in second and f"numba {metadata.version('numba')}" in second


def test_export_format_from_the_suffix(run, tmp_path, capsys):
    path, points = run
    out = tmp_path / "sub" / "walk.c3d"
    assert main(["export", str(path), str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    with open(out, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = c3d.Reader(f)
        assert reader.point_rate == 25.0 and reader.first_frame == 5 and reader.frame_count == 6
    np.testing.assert_allclose(read_c3d(out).positions, points, atol=1e-6)
    assert main(["export", str(path), str(tmp_path / "walk.TRC")]) == 0
    assert (tmp_path / "walk.TRC").read_text().startswith("PathFileType\t4\t(X/Y/Z)\twalk.TRC\n")


def test_export_bvh_with_format_and_out(run, tmp_path):
    path, points = run
    out = tmp_path / "walk.motion"
    assert main(["export", str(path), "--format", "bvh", "--out", str(out)]) == 0
    motion = read_bvh(out, unit=1.0)
    assert motion.n_frames == 6 and motion.fps == 25.0
    np.testing.assert_allclose(motion.joint("shank_l"), points[:, default_body().point("knee_l")], atol=1e-3)


def test_export_csv_time_column(run, tmp_path):
    path, _ = run
    out = tmp_path / "walk.csv"
    assert main(["export", str(path), str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("frame,time (s),weight,")
    assert [line.split(",")[:2] for line in lines[1:3]] == [["4", "0.160000"], ["5", "0.200000"]]
    assert main(["export", str(path), str(out), "--no-time"]) == 0  # the frame alone
    assert out.read_text().startswith("frame,weight,root.tx (m)")


def test_export_refuses_unclear_targets(run, tmp_path, capsys):
    path, _ = run
    _fails(["export", str(path), str(tmp_path / "walk.txt")], capsys, "walk.txt", "'.txt'", "c3d, trc, bvh")
    _fails(["export", str(path), str(tmp_path / "a.c3d"), "--out", str(tmp_path / "b.c3d")], capsys, "two files")
    _fails(["export", str(path)], capsys, "give the file to write")
    assert not list(tmp_path.iterdir())


def test_export_gold_to_c3d_trc_and_not_bvh(tmp_path, capsys):
    from core.cli import make_demo_project
    from core.mocap import load_truth_npz
    from core.model.ik import solve_ik
    from core.project.file import load_project

    proj = load_project(make_demo_project(tmp_path / "demo", frames=5))
    truth = load_truth_npz(proj.resolve(proj.truth)).positions
    body = proj.body()
    for k in (1, 3):
        proj.set_gold(k, solve_ik(body, truth[k]).state)
    assert main(["export-gold", str(proj.path), str(tmp_path / "gold.c3d")]) == 0
    back = read_c3d(tmp_path / "gold.c3d").positions  # frames 1..3, frame 2 not a gold pose: not seen
    assert back.shape == (3, 15, 3) and np.isnan(back[1]).all()
    assert abs(back[[0, 2]] - truth[[1, 3]]).max() < 0.005
    assert main(["export-gold", str(proj.path), "--format", "trc", "--out", str(tmp_path / "gold.trc")]) == 0
    rows = (tmp_path / "gold.trc").read_text().splitlines()[6:]
    assert [r.split("\t")[0] for r in rows] == ["2", "3", "4"] and rows[1].split("\t")[2] == ""
    capsys.readouterr()
    _fails(["export-gold", str(proj.path), str(tmp_path / "gold.bvh")], capsys, "frame 2 is missing", "C3D or TRC")
