"""The project document: round trips, relative paths, moving and re-saving, gold poses, broken files."""

import json
import shutil

import numpy as np
import pytest

from core.errors import ProjectFileError
from core.model.default import default_body
from core.project import FORMAT, VERSION, Project, load_project, new_project
from core.tracking.params import FilterParams


@pytest.fixture
def folder(tmp_path):
    """A project folder with a (stand-in) scene folder holding a truth file."""
    root = tmp_path / "study"
    scene = root / "scenes" / "walk"
    scene.mkdir(parents=True)
    (scene / "truth.npz").write_bytes(b"stand-in")
    (scene / "volumes.h5").write_bytes(b"stand-in")
    return root


def _write(path, obj):
    path.write_text(json.dumps(obj) if not isinstance(obj, str) else obj, encoding="utf-8")
    return path


def _error(path, *words):
    with pytest.raises(ProjectFileError) as e:
        load_project(path)
    msg = str(e.value)
    assert str(path) in msg, msg
    for w in words:
        assert w in msg, msg
    return msg


def test_new_and_load_round_trip(folder):
    params = FilterParams().with_annealing(particles=33, seed=9)
    proj = new_project(folder / "walk.wombat.json", folder / "scenes" / "walk", parameters=params)
    assert proj.volumes == "scenes/walk"
    assert proj.truth == "scenes/walk/truth.npz"          # found beside the volumes
    assert proj.model is None
    d = json.loads((folder / "walk.wombat.json").read_text())
    assert d["format"] == FORMAT and d["version"] == VERSION
    assert d["volumes"] == "scenes/walk" and "model" not in d and "gold" not in d
    back = load_project(folder / "walk.wombat.json")
    assert back.volumes == proj.volumes and back.truth == proj.truth and back.model is None
    assert back.parameters == params
    assert back.gold == {} and back.runs == []
    assert back.check() == []
    assert back.resolve(back.volumes) == folder / "scenes" / "walk"
    assert back.body() == default_body()


def test_new_project_with_model_and_truth(folder, tmp_path):
    from core.model.xml import save_body
    from core.model.adapt import scale_to_height

    (folder / "models").mkdir()
    save_body(scale_to_height(default_body(), 1.6), folder / "models" / "small.xml")
    other_truth = tmp_path / "elsewhere" / "t.npz"
    other_truth.parent.mkdir()
    other_truth.write_bytes(b"x")
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk", model=folder / "models" / "small.xml",
                       truth=other_truth)
    assert proj.model == "models/small.xml"
    assert proj.truth == "../elsewhere/t.npz"
    back = load_project(folder / "p.wombat.json")
    assert back.body().n_dofs == default_body().n_dofs and back.body() != default_body()
    assert back.resolve(back.truth).resolve() == other_truth.resolve()


def test_new_project_refuses_missing_files(folder):
    with pytest.raises(ProjectFileError, match="volumes") as e:
        new_project(folder / "p.wombat.json", folder / "scenes" / "nothing")
    assert "nothing" in str(e.value)
    with pytest.raises(ProjectFileError, match="model"):
        new_project(folder / "p.wombat.json", folder / "scenes" / "walk", model=folder / "none.xml")
    assert not (folder / "p.wombat.json").exists()


def test_moved_folder_still_loads(folder, tmp_path):
    new_project(folder / "walk.wombat.json", folder / "scenes" / "walk")
    moved = tmp_path / "moved" / "study2"
    moved.parent.mkdir()
    shutil.move(str(folder), str(moved))
    proj = load_project(moved / "walk.wombat.json")
    assert proj.resolve(proj.volumes) == moved / "scenes" / "walk"
    assert proj.resolve(proj.truth) == moved / "scenes" / "walk" / "truth.npz"
    assert proj.check() == []


def test_save_elsewhere_rewrites_relative_paths(folder, tmp_path):
    proj = new_project(folder / "walk.wombat.json", folder / "scenes" / "walk")
    run = folder / "runs" / "run-001.npz"
    run.parent.mkdir()
    run.write_bytes(b"x")
    proj.add_run("run-001", run, proj.parameters)
    assert proj.runs[0]["file"] == "runs/run-001.npz"

    (folder / "sub").mkdir()
    proj.save(folder / "sub" / "copy.wombat.json")
    d = json.loads((folder / "sub" / "copy.wombat.json").read_text())
    assert d["volumes"] == "../scenes/walk" and d["truth"] == "../scenes/walk/truth.npz"
    assert d["runs"][0]["file"] == "../runs/run-001.npz"
    assert proj.path == folder / "sub" / "copy.wombat.json"

    other = tmp_path / "other"
    other.mkdir()
    proj.save(other / "c.wombat.json")
    back = load_project(other / "c.wombat.json")
    assert back.volumes == "../study/scenes/walk"
    assert back.resolve(back.volumes).resolve() == (folder / "scenes" / "walk").resolve()
    assert back.check() == []
    # the original file is untouched
    assert load_project(folder / "walk.wombat.json").volumes == "scenes/walk"


def test_absolute_paths_stay_absolute(folder, tmp_path):
    new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    d = json.loads((folder / "p.wombat.json").read_text())
    d["volumes"] = str(folder / "scenes" / "walk")
    _write(folder / "p.wombat.json", d)
    proj = load_project(folder / "p.wombat.json")
    proj.save(tmp_path / "x.wombat.json")
    assert json.loads((tmp_path / "x.wombat.json").read_text())["volumes"] == str(folder / "scenes" / "walk")
    assert proj.check() == []


def test_set_gold_saves_at_once(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    q = default_body().rest_state()
    q[0] = 0.25
    proj.set_gold(7, q)
    back = load_project(folder / "p.wombat.json")
    assert set(back.gold) == {"7"}
    states = back.gold_states()
    assert list(states) == [7]
    np.testing.assert_array_equal(states[7], q)
    proj.set_gold(7, q * 0)             # replacing a pose saves too
    np.testing.assert_array_equal(load_project(folder / "p.wombat.json").gold_states()[7], q * 0)
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == [], "no temporary files left"


def test_check_lists_missing_files(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    run = folder / "runs" / "r.npz"
    run.parent.mkdir()
    run.write_bytes(b"x")
    proj.add_run("r", run, proj.parameters)
    assert proj.check() == []
    (folder / "scenes" / "walk" / "truth.npz").unlink()
    run.unlink()
    problems = proj.check()
    assert len(problems) == 2
    assert problems[0].startswith("truth:") and "truth.npz" in problems[0]
    assert "run 'r'" in problems[1] and "r.npz" in problems[1]
    shutil.rmtree(folder / "scenes")
    assert any(p.startswith("volumes:") for p in proj.check())


def test_runs(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    name, path = proj.new_run_path()
    assert name == "run-001" and path == folder / "runs" / "run-001.npz" and path.parent.is_dir()
    path.write_bytes(b"x")
    proj.add_run(name, path, proj.parameters, note="first")
    name2, path2 = proj.new_run_path()
    assert name2 == "run-002"
    assert proj.new_run_path("mine")[0] == "mine"
    back = load_project(folder / "p.wombat.json")
    assert back.runs[0]["name"] == "run-001" and back.runs[0]["note"] == "first"
    assert FilterParams.from_dict(back.runs[0]["parameters"]) == proj.parameters
    proj.add_run(name, path, proj.parameters.with_annealing(seed=2))    # same name: replaced
    assert len(load_project(folder / "p.wombat.json").runs) == 1


# -- broken files -----------------------------------------------------------------------


def _good():
    return {"format": FORMAT, "version": VERSION, "volumes": "scenes/walk"}


def test_missing_file(tmp_path):
    _error(tmp_path / "nope.wombat.json", "cannot read")


def test_not_utf8(tmp_path):
    p = tmp_path / "p.wombat.json"
    p.write_bytes(b"\xff\xfe\x00garbage")
    _error(p, "cannot read")


def test_bad_json_names_line_and_column(tmp_path):
    p = _write(tmp_path / "p.wombat.json", '{\n  "format": "wombat-project",\n  "version": 1,,\n}')
    _error(p, "not valid JSON", "line 3", "column")


@pytest.mark.parametrize("change, words", [
    ({"format": "something"}, ["format", "wombat-project"]),
    ({"format": None}, ["format"]),
    ({"version": 2}, ["version", "2"]),
    ({"version": None}, ["version"]),
    ({"volumes": None}, ["volumes"]),
    ({"volumes": ""}, ["volumes"]),
    ({"volumes": 3}, ["volumes"]),
    ({"model": 5}, ["model"]),
    ({"truth": ["a"]}, ["truth"]),
    ({"parameters": {"annealing": {"particles": 1}}}, ["parameters", "particles"]),
    ({"parameters": {"annealing": {"survival": "half"}}}, ["parameters", "survival"]),
    ({"parameters": {"filter": {}}}, ["parameters", "filter"]),
    ({"parameters": {"annealing": {"particle": 10}}}, ["parameters", "particle"]),
    ({"gold": [1, 2]}, ["gold"]),
    ({"gold": {"0": 1.0}}, ["gold"]),
    ({"gold": {"zero": [0.0]}}, ["gold"]),
    ({"gold": {"0": ["a", 1.0]}}, ["gold"]),
    ({"runs": {"a": 1}}, ["runs"]),
    ({"runs": [{"name": "x"}]}, ["runs"]),
])
def test_broken_fields(tmp_path, change, words):
    d = _good()
    d.update(change)
    d = {k: v for k, v in d.items() if v is not None}
    _error(_write(tmp_path / "p.wombat.json", d), *words)


def test_not_an_object(tmp_path):
    _error(_write(tmp_path / "p.wombat.json", "[1, 2]"), "not a wombat project")


def test_minimal_file_loads(tmp_path):
    proj = load_project(_write(tmp_path / "p.wombat.json", _good()))
    assert isinstance(proj, Project) and proj.parameters == FilterParams()
    assert proj.check() == [f"volumes: {tmp_path / 'scenes' / 'walk'} does not exist"]
