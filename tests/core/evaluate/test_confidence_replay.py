"""scripts/confidence_replay.py: the candidates recomputed from a suite's stored runs, the default one the very
confidence the tracker stored, scored per suite and pooled; bad options are clear errors."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from core.batch import suite as S
from core.cli import main as wombat
from core.tracking.result import TrackResult

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "confidence_replay.py"


@pytest.fixture(scope="module")
def replay():
    spec = importlib.util.spec_from_file_location("confidence_replay", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def suite(mocap, tmp_path_factory):
    """A suite of one cell, five frames, tracked with the current confidence."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(S.DATA_ENV, str(mocap.parent))
        out = tmp_path_factory.mktemp("replay") / "suite"
        args = ["benchmark", "suite", "--out", str(out), "--motions", "cmu131/131_01", "--variations", "default"]
        args += ["--frames", "5", "--scene-frames", "8", "--seeds", "1", "--particles", "10", "--layers", "3"]
        assert wombat(args) == 0
    return out


def test_the_default_is_the_confidence_the_tracker_stored(replay, suite):
    row = json.loads((suite / "suite.json").read_text())["runs"][0]
    values, bad, names = replay.replay_run(row, suite)
    stored = TrackResult.load(next((suite / "runs").glob(f"*-{row['id']}.npz")))
    np.testing.assert_array_equal(values[replay.DEFAULT], stored.confidence)
    np.testing.assert_array_equal(values["stored in the runs"], stored.confidence)
    assert names == list(stored.meta["point_names"]) and bad.shape == stored.confidence.shape
    for name, v in values.items():
        assert v.shape == bad.shape and np.all((v >= 0) & (v <= 1)), name
    # the chaining: no point surer than the ones above it in the tree
    chained = values["that, chained down the tree"]
    assert np.all(chained[:, names.index("wrist_r")] <= chained[:, names.index("elbow_r")])
    assert np.all(chained <= values["unclaimed share / best so far"])


def test_scores_each_suite_and_pools_them(replay, suite, capsys):
    assert replay.main([str(suite), str(suite / "suite.json"), "--leave-out", "pelvis"]) == 0
    out = capsys.readouterr().out
    assert out.count("1 runs, 5 frames, 70 joint-frames") == 2  # 14 points each, the pelvis left out
    assert "all pooled: 2 runs, 10 frames, 140 joint-frames" in out
    assert replay.DEFAULT in out and "frames marked below 0.3" in out


def test_bad_options_are_clear_errors(replay, suite, tmp_path, capsys):
    assert replay.main([str(suite), "--leave-out", "tail"]) == 1
    assert "no evaluation point ['tail']" in capsys.readouterr().err
    assert replay.main([str(tmp_path)]) == 1
    assert "cannot read the suite's summary" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        replay.main([str(suite), "--every", "0"])
    assert "--every must be at least 1" in capsys.readouterr().err
