"""The run specification: checked once, when it is made; the registries it checks against."""

from dataclasses import FrozenInstanceError
from pathlib import Path

import numpy as np
import pytest

from core.app import (
    ADAPTATIONS,
    DEFAULT_ADAPTATION,
    DEFAULT_START,
    START_MODES,
    RunSpec,
    best_available_start,
)
from core.tracking.params import FilterParams


def test_defaults_and_normalised_values():
    s = RunSpec("scene", "out/r.npz", start=np.int64(2), stop=5.0)
    assert s.volumes == Path("scene") and s.out == Path("out/r.npz") and s.truth is None
    assert (s.start, s.stop) == (2, 5) and type(s.start) is int and type(s.stop) is int
    assert (s.init, s.adapt) == (DEFAULT_START, DEFAULT_ADAPTATION) == ("truth", "truth+sizes")
    assert s.params == FilterParams() and s.save_every == 10 and s.clamp and not s.resume
    assert s.needs_truth and s.start_mode is START_MODES["truth"] and s.adaptation is ADAPTATIONS["truth+sizes"]
    assert not RunSpec("scene", init="rest", adapt="none").needs_truth
    with pytest.raises(FrozenInstanceError):
        s.start = 3


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"init": "guess"}, ValueError, "init must be one of truth, gold, rest, auto, got 'guess'"),
        (
            {"adapt": "maybe"},
            ValueError,
            "adapt must be one of truth, truth+shapes, truth+sizes, volume, none, got 'maybe'",
        ),
        ({"params": {"annealing": {}}}, TypeError, "params must be FilterParams, got dict"),
        ({"body": "default"}, TypeError, "body must be a Body"),
        ({"save_every": 0}, ValueError, "save_every must be a whole number of frames >= 1"),
        ({"save_every": True}, ValueError, "save_every"),
        ({"resume": True, "out": None}, ValueError, "resume needs the result file"),
        ({"init": "gold"}, ValueError, "init from gold needs a gold pose at frame 0"),
        ({"init": "gold", "gold": {3: np.zeros(3)}, "start": 2}, ValueError, "gold pose at frame 2"),
    ],
)
def test_bad_specs_are_refused_when_made(kwargs, error, words):
    kwargs = {"out": "r.npz", **kwargs}
    with pytest.raises(error, match=words.replace("(", r"\(").replace("+", r"\+")):
        RunSpec("scene", **kwargs)


def test_a_spec_changed_with_replace_is_checked_again():
    from dataclasses import replace

    s = RunSpec("scene", "r.npz", init="gold", gold={0: np.zeros(3)})
    assert s.gold is not None and 0 in s.gold
    with pytest.raises(ValueError, match="gold pose at frame 1"):
        replace(s, start=1)


def test_best_available_start_prefers_gold_then_truth_then_rest(scene6):
    from core.mocap import load_truth_npz

    folder, Q, J = scene6
    truth = load_truth_npz(folder / "truth.npz")
    assert best_available_start(2, truth, {2: Q[2]}) == "gold"
    assert best_available_start(2, truth, {1: Q[1]}) == "truth"
    assert best_available_start(6, truth, None) == "rest"  # past the truth's end
    assert best_available_start(0, None, {}) == "rest"  # never the start from the volume: "auto" is its own choice


def test_the_start_from_the_volume_and_the_volume_adaptation_need_no_truth():
    assert not START_MODES["auto"].needs_truth and not ADAPTATIONS["volume"].needs_truth
    assert not RunSpec("scene", init="auto", adapt="volume").needs_truth
    assert not RunSpec("scene", init="auto", adapt="none").needs_truth
    assert RunSpec("scene", init="auto").needs_truth  # the default adaptation reads the truth
