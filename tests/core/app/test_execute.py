"""execute() and run(): tracking a prepared run into sinks (memory, the result file, both)."""

import numpy as np
import pytest

from core.app import MemorySink, ResultFile, RunSpec, Sink, Tee, execute, prepare, run
from core.tracking.params import FilterParams
from core.tracking.result import TrackResult
from core.tracking.run import track

PARAMS = FilterParams().with_annealing(particles=16, layers=2, elites=2, seed=7)


def _same(a: TrackResult, b: TrackResult):
    for k in ("frames", "states", "points", "weights", "evaluations", "partition_of_layer", "recovered"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    np.testing.assert_array_equal(a.diagnostics[..., :6], b.diagnostics[..., :6])  # not the seconds


class Log(Sink):
    """A sink that writes down what it is told."""

    def __init__(self):
        self.calls = []

    def open(self, spec):
        self.calls.append("open")

    def start(self, prepared):
        self.calls.append(("start", prepared.total))

    def add(self, result, frame, r):
        self.calls.append(("add", int(frame), len(result)))

    def end(self, result):
        self.calls.append(("end", result.meta["finished"]))

    def abort(self, result, exc):
        self.calls.append(("abort", type(exc).__name__))


def test_into_memory_equals_the_file_run_bit_for_bit(scene6, tmp_path):
    folder, Q, J = scene6
    spec = RunSpec(folder, None, PARAMS, stop=4)
    memory, log, seen = MemorySink({"live": True}), Log(), []
    assert memory.snapshot() is None and memory.done == 0
    with prepare(spec) as p:
        result = execute(
            p,
            Tee(memory, log),
            progress=lambda d, n: seen.append(("progress", d, n)),
            on_frame=lambda k, r: seen.append(("frame", int(k))),
        )
    assert result.meta["finished"] is True and len(result) == 4
    snap = memory.snapshot()
    _same(snap, result)
    assert snap.meta["live"] is True and snap.meta["model_xml"] == result.meta["model_xml"]
    assert memory.body is not None and memory.total == 4 and memory.done == 4
    assert log.calls == [("start", 4), *[("add", k, k + 1) for k in range(4)], ("end", True)]
    assert seen == [x for k in range(4) for x in (("progress", k + 1, 4), ("frame", k))]
    on_file = track(folder, tmp_path / "r.npz", PARAMS, stop=4)
    _same(result, on_file)
    _same(TrackResult.load(tmp_path / "r.npz"), result)
    assert not list(tmp_path.glob("*.npz"))[1:]  # only the file run wrote


def test_run_with_a_result_file_and_a_live_copy(scene6, tmp_path):
    folder, Q, J = scene6
    out = tmp_path / "sub" / "r.npz"
    spec = RunSpec(folder, out, PARAMS, start=1, stop=5, save_every=2)
    live, saves = MemorySink(), []
    sink = ResultFile(out, spec.save_every)

    def on_frame(k, r):
        saves.append(len(TrackResult.load(out)) if out.is_file() else 0)

    result = run(spec, Tee(sink, live), on_frame=on_frame)
    assert saves == [0, 2, 2, 4]  # saved every second frame
    _same(TrackResult.load(out), result)
    _same(live.snapshot(), result)
    assert sink.saved == 4


def test_a_stopped_run_is_not_finished_and_an_error_is_kept(scene6, tmp_path):
    folder, Q, J = scene6
    log = Log()
    with prepare(RunSpec(folder, None, PARAMS, stop=5)) as p:
        r = execute(p, log, should_stop=lambda: len(log.calls) >= 3)
    assert len(r) == 2 and r.meta["finished"] is False and log.calls[-1] == ("end", False)

    class Boom(Exception):
        pass

    def boom(k, r):
        if k == 1:
            raise Boom

    out = tmp_path / "r.npz"
    log = Log()
    with pytest.raises(Boom):
        run(RunSpec(folder, out, PARAMS, stop=5), Tee(ResultFile(out), log), on_frame=boom)
    assert log.calls[-1] == ("abort", "Boom")
    assert len(TrackResult.load(out)) == 2  # every frame finished was kept


def test_a_run_into_memory_only_writes_nothing(scene6, tmp_path, monkeypatch):
    folder, Q, J = scene6
    monkeypatch.chdir(tmp_path)
    r = run(RunSpec(folder, None, PARAMS, init="rest", adapt="none", stop=2))
    assert len(r) == 2 and list(tmp_path.iterdir()) == []


def test_a_new_start_mode_is_one_entry(scene6, tmp_path, monkeypatch):
    """A start mode added to the registry is checked, prepared and offered by the command line."""
    import argparse

    from core.app import START_MODES
    from core.app.modes import StartMode
    from core.cli.track import add_parsers

    folder, Q, J = scene6
    mode = StartMode(
        "standing",
        "standing still",
        needs_truth=False,
        priority=5,
        available=lambda start, truth, gold: False,
        place=lambda s: (s.body.rest_state(), {"kind": "standing", "frame": s.start}),
        help="standing: the rest pose where the model's origin is",
    )
    monkeypatch.setitem(START_MODES, "standing", mode)
    with prepare(RunSpec(folder, None, PARAMS, init="standing", adapt="none", stop=1)) as p:
        assert p.meta["init"] == {"kind": "standing", "frame": 0}
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    add_parsers(sub)
    assert parser.parse_args(["track", "--init", "standing"]).init == "standing"
    assert "standing: the rest pose where" in " ".join(sub.choices["track"].format_help().split())
