"""``wombat benchmark accuracy`` over several seeds (``--seeds``, ``--seed-base``) and start frames
(``--starts``) on a tiny scene it finds made: a result per run, each run's report and their spread."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core.cli import main
from core.cli.benchmark import draw_starts


def _scene(out, frames: int):
    """The default model's synthetic walk as a small scene where the command looks for one (``OUT/scene``)."""
    from core.model.default import default_body
    from core.model.kinematics import forward_kinematics_batch
    from core.model.motion import synthetic_walk
    from core.volume.scene import SceneOptions, scene_from_joints

    body = default_body()
    _, J = forward_kinematics_batch(body, synthetic_walk(body, frames))
    scene_from_joints(J, 30.0, out / "scene", SceneOptions(voxel_size=0.04, n_cameras=4, image_size=(160, 120)))


def _accuracy(out, *extra) -> int:
    return main(["benchmark", "accuracy", "walk.bvh", "--out", str(out), "--particles", "8", "--layers", "2", *extra])


def test_two_seeds_give_two_results_and_their_spread(tmp_path, capsys):
    from core.tracking.result import TrackResult

    out = tmp_path / "acc"
    _scene(out, 4)
    assert _accuracy(out, "--seeds", "2", "--seed-base", "3") == 0
    a, b = TrackResult.load(out / "run-seed3.npz"), TrackResult.load(out / "run-seed4.npz")
    assert (a.meta["seed"], b.meta["seed"]) == (3, 4)
    assert not np.allclose(a.states, b.states)  # two different searches
    first = TrackResult.load(out / "run.npz")  # the first seed's, where one run's readers look
    assert first.meta["seed"] == 3 and np.array_equal(first.states, a.states)
    report = json.loads((out / "report.json").read_text())
    assert [(r["seed"], r["start"], r["result"]) for r in report["runs"]] == [
        (3, 0, "run-seed3.npz"),
        (4, 0, "run-seed4.npz"),
    ]
    assert report["raw"] == report["runs"][0]["raw"]  # the top level is the first run's, as before
    errors = json.loads((out / "errors.json").read_text())
    assert errors["params"]["annealing"]["seed"] == 3
    means = [r["raw"]["overall"]["mean"] for r in report["runs"]]
    raw = report["spread"]["raw.mean_cm"]
    assert raw["runs"] == 2 and raw["min"] <= raw["mean"] <= raw["max"]
    assert raw["min"] == pytest.approx(min(means), abs=1e-3) and raw["max"] == pytest.approx(max(means), abs=1e-3)
    printed = capsys.readouterr().out
    assert "spread over 2 runs: seeds 3..4" in printed and "raw.mean_cm" in printed


def test_starts_are_distinct_valid_and_reproducible(tmp_path):
    from core.tracking.result import TrackResult

    out = tmp_path / "acc"
    _scene(out, 10)
    assert _accuracy(out, "--seeds", "1", "--starts", "2", "--frames", "3", "--seed-base", "5") == 0
    report = json.loads((out / "report.json").read_text())
    starts = [r["start"] for r in report["runs"]]
    assert len(set(starts)) == 2 and all(0 <= s <= 10 - 3 for s in starts)
    assert starts == draw_starts(10, 2, 3, 5)  # the same draw for the same --seed-base
    assert sorted(report["per_start"]) == sorted(str(s) for s in starts)
    for s in starts:
        result = TrackResult.load(out / f"run-start{s}-seed5.npz")
        assert list(result.frames) == [s, s + 1, s + 2]  # --frames frames from its start
        assert result.meta["init"]["frame"] == s  # started from truth at that frame
    assert report["spread"]["raw.mean_cm"]["runs"] == 2


def test_the_draw_of_starts():
    assert draw_starts(50, 4, 10, 1) == draw_starts(50, 4, 10, 1)
    drawn = {tuple(draw_starts(50, 4, 10, s)) for s in range(5)}
    assert len(drawn) > 1  # another seed, another draw
    for starts in drawn:
        assert len(set(starts)) == 4 and all(0 <= f <= 40 for f in starts)
    assert draw_starts(10, 1, 10, 0) == [0]  # the only frame that leaves 10


@pytest.mark.parametrize(
    "extra, message",
    [
        (("--seeds", "0"), "--seeds must be at least 1"),
        (("--starts", "-1"), "--starts must be 0"),
        (("--starts", "1", "--frames", "9"), "the scene has 6 frames"),
        (("--starts", "5", "--frames", "3"), "ask for at most 4 starts"),
    ],
)
def test_bad_values_are_refused(tmp_path, capsys, extra, message):
    out = tmp_path / "acc"
    _scene(out, 6)
    assert _accuracy(out, *extra) != 0
    assert message in capsys.readouterr().err
    assert not list(out.glob("run*.npz"))  # refused before any tracking
