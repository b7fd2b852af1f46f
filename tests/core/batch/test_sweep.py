"""Sweeps on a Dask LocalCluster (loopback): runs finish, a dead worker's run is retried,
a re-run skips what was done, a failing run does not stop the others."""

import csv

import numpy as np
import pytest

from core.cli import make_demo_project
from core.batch.sweep import SweepSpecError, load_spec, run_sweep


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    return make_demo_project(tmp_path_factory.mktemp("demo") / "demo", frames=8)


def _spec(tmp_path, demo, extra=""):
    path = tmp_path / "spec.toml"
    path.write_text(f'''name = "t"
scenes = ["{demo}"]
frames = "0:4"
seeds = [0, 1]
[base]
annealing = {{particles = 20, layers = 3}}
[grid]
"annealing.survival" = [0.3, 0.6]
{extra}''')
    return path


def test_sweep_runs_retries_and_resumes(tmp_path, demo):
    sweep = load_spec(_spec(tmp_path, demo))
    assert len(sweep.tasks) == 4 and len({t["id"] for t in sweep.tasks}) == 4
    marker = tmp_path / "killed-once"
    sweep.tasks[1]["fault"] = f"exit-once:{marker}"
    rows = run_sweep(sweep, workers=2)
    assert marker.exists()  # a worker really died ...
    assert [r["error"] for r in rows] == [""] * 4  # ... and its run was retried
    assert all(r["frames"] == 4 and r["mean_cm"] is not None for r in rows)
    with open(sweep.out / "summary.csv") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 4 and {"annealing.survival", "mean_cm", "p95_cm", "lost_frames"} <= set(table[0])
    assert {"corrected_cm", "aligned_cm", "lost_s"} <= set(table[0])  # the evaluation protocol's errors too
    assert all(float(r["aligned_cm"]) >= 0 and float(r["lost_s"]) >= 0 for r in table)
    assert (sweep.out / "errors_annealing_survival.png").is_file()
    # a second run repeats nothing: the result files stay as they were
    files = sorted((sweep.out / "runs").glob("*.npz"))
    stamps = [f.stat().st_mtime_ns for f in files]
    again = run_sweep(load_spec(_spec(tmp_path, demo)), workers=2)
    assert [f.stat().st_mtime_ns for f in files] == stamps
    assert [r["mean_cm"] for r in again] == [r["mean_cm"] for r in rows]


def test_failed_run_is_reported_and_others_finish(tmp_path, demo):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'''scenes = ["{demo}", "{tmp_path / "missing-scene"}"]
frames = "0:2"
[base]
annealing = {{particles = 10, layers = 2}}
''')
    rows = run_sweep(load_spec(spec), workers=1)
    assert len(rows) == 2
    assert rows[0]["error"] == "" and "missing-scene" in rows[1]["error"]


def test_same_seed_same_result(tmp_path, demo):
    """Runs are reproducible: the same task on one or two workers gives the same errors."""
    a = run_sweep(load_spec(_spec(tmp_path, demo), overrides={"out": str(tmp_path / "a")}), workers=1)
    b = run_sweep(load_spec(_spec(tmp_path, demo), overrides={"out": str(tmp_path / "b")}), workers=2)
    np.testing.assert_array_equal([r["mean_cm"] for r in a], [r["mean_cm"] for r in b])


def test_presets_and_bad_specs(tmp_path, demo):
    s = load_spec(preset="thesis-layers", overrides={"scenes": [str(demo)], "out": str(tmp_path / "p")})
    budgets = {p["annealing"]["particles"] * p["annealing"]["layers"] for _, p in s.sets}
    assert budgets == {10000}
    s = load_spec(preset="thesis-survival", overrides={"scenes": [str(demo)]})
    assert [label["annealing.survival"] for label, _ in s.sets] == [0.1, 0.2, 0.3, 0.5, 0.7, 0.9]
    bad = tmp_path / "bad.toml"
    bad.write_text('scenes = ["x"]\n[grid]\n"annealing.survival" = [1.5]\n')
    with pytest.raises(SweepSpecError, match="survival"):
        load_spec(bad)
    bad.write_text('scenes = ["x"]\ncolour = 3\n')
    with pytest.raises(SweepSpecError, match="unknown key"):
        load_spec(bad)
    bad.write_text("scenes = [")
    with pytest.raises(SweepSpecError, match="bad.toml: not valid TOML"):
        load_spec(bad)
    with pytest.raises(SweepSpecError, match="unknown preset"):
        load_spec(preset="nope", overrides={"scenes": ["x"]})
    y = tmp_path / "s.yaml"
    y.write_text(f"scenes: ['{demo}']\nseeds: [3]\nsets:\n  - annealing: {{particles: 10, layers: 2}}\n")
    s = load_spec(y)
    assert s.seeds == [3] and s.sets[0][1]["annealing"]["particles"] == 10


def test_sweep_on_a_running_cluster_by_address(tmp_path, demo):
    """--scheduler ADDRESS: the runs go to an existing cluster, which is left running."""
    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        rows = run_sweep(load_spec(_spec(tmp_path, demo)), scheduler=cluster.scheduler_address)
        assert [r["error"] for r in rows] == [""] * 4
        assert cluster.status.name == "running"


def test_component_study_presets(demo):
    for name, param, values in (
        ("thesis-diffusion", "annealing.diffusion", ["constant", "variance", "covariance"]),
        ("thesis-overlap", "weighting.overlap_detection", [False, True]),
        ("thesis-elites", "annealing.elites", [0, 5]),
        ("thesis-partitions", "partitioning.scheme", ["global", "thesis", "hierarchical", "hierarchical"]),
    ):
        s = load_spec(preset=name, overrides={"scenes": [str(demo)]})
        assert [label[param] for label, _ in s.sets] == values
