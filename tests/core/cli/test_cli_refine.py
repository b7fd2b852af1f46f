"""``wombat refine``: a finished run gone back over into a new file, the run itself kept."""

from __future__ import annotations

import numpy as np
import pytest

from core.cli import main
from core.tracking.result import TrackResult


@pytest.fixture(scope="module")
def run_file(make_walk_scene, tmp_path_factory):
    folder, _, _ = make_walk_scene(8, 0.04, (160, 120))
    out = tmp_path_factory.mktemp("refine") / "tracked.npz"
    args = ["track", "--volumes", str(folder), "--out", str(out), "--particles", "10", "--layers", "2"]
    assert main(args) == 0
    result = TrackResult.load(out)
    result.confidence = np.ones_like(result.confidence)
    result.confidence[2:5, 3] = 0.1  # unsure at frames 2 to 4, sure again at 5
    result.save(out.with_name("run.npz"))
    return out.with_name("run.npz")


def test_refine_writes_a_new_file_and_keeps_the_run(run_file, capsys):
    before = run_file.read_bytes()
    assert main(["refine", str(run_file)]) == 0
    assert run_file.read_bytes() == before
    refined = TrackResult.load(run_file.with_name("run.back.npz"))
    forward = TrackResult.load(run_file)
    back = refined.meta["backward"]
    assert back["spans"] == [[2, 5]] and back["evaluations"] > 0 and back["threshold"] == 0.3
    assert np.all(refined.weights >= forward.weights)  # per frame the better of the two
    assert np.all(refined.evaluations[2:5] > forward.evaluations[2:5])
    np.testing.assert_array_equal(refined.states[5:], forward.states[5:])
    assert set(back["replaced"]) == {int(f) for f in forward.frames[refined.weights > forward.weights]}
    assert "unsure spans gone back over" in capsys.readouterr().err


def test_refine_refuses_to_write_over_the_run_and_names_a_broken_file(run_file, tmp_path, capsys):
    before = run_file.read_bytes()
    assert main(["refine", str(run_file), "--out", str(run_file)]) == 1
    assert "must not be the run itself" in capsys.readouterr().err
    assert run_file.read_bytes() == before
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    assert main(["refine", str(bad)]) == 1
    err = capsys.readouterr().err
    assert str(bad) in err and "not a wombat result" in err
