"""The project document: round trips, relative paths, moving and re-saving, gold poses, broken files."""

import json
import shutil

import numpy as np
import pytest

from core.errors import ProjectFileError
from core.model.default import default_body
from core.project.file import (
    FORMAT,
    MAX_DEPTH,
    VERSION,
    Project,
    check_run_name,
    find_project_file,
    load_project,
    new_project,
    run_status,
)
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
    assert proj.truth == "scenes/walk/truth.npz"  # found beside the volumes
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
    proj = new_project(
        folder / "p.wombat.json", folder / "scenes" / "walk", model=folder / "models" / "small.xml", truth=other_truth
    )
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
    proj.set_gold(7, q * 0)  # replacing a pose saves too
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
    proj.add_run(name, path, proj.parameters.with_annealing(seed=2))  # same name: replaced
    assert len(load_project(folder / "p.wombat.json").runs) == 1


# -- broken files -----------------------------------------------------------------------


def _good():
    return {"format": FORMAT, "version": VERSION, "volumes": "scenes/walk"}


def test_missing_file(tmp_path):
    _error(tmp_path / "nope.wombat.json", "no such project file")


def test_not_utf8(tmp_path):
    p = tmp_path / "p.wombat.json"
    p.write_bytes(b"\xff\xfe\x00garbage")
    _error(p, "cannot read")


def test_bad_json_names_line_and_column(tmp_path):
    p = _write(tmp_path / "p.wombat.json", '{\n  "format": "wombat-project",\n  "version": 1,,\n}')
    _error(p, "not valid JSON", "line 3", "column")


@pytest.mark.parametrize(
    "change, words",
    [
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
    ],
)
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


@pytest.mark.parametrize(
    "change, words",
    [
        ({"version": True}, ["version"]),
        ({"volumes": "a\u0000b"}, ["volumes", "NUL"]),
        ({"parameters": [1]}, ["parameters"]),
        ({"gold": {"-1": [0.0]}}, ["gold", "'-1'", "frame number"]),
        ({"gold": {"+1": [0.0]}}, ["gold", "'+1'"]),
        ({"gold": {" 1": [0.0]}}, ["gold"]),
        ({"gold": {"\u0663": [0.0]}}, ["gold"]),  # an Arabic-Indic digit: int() would take it
        ({"gold": {"01": [0.0], "1": [1.0]}}, ["gold", "frame 1", "twice"]),
        ({"gold": {"0": []}}, ["gold", "frame 0", "non-empty"]),
        ({"gold": {"0": [True, 1.0]}}, ["gold", "frame 0", "true"]),
        ({"gold": {"0": [1e400]}}, ["gold", "finite"]),
        ({"gold": {"0": [None]}}, ["gold", "finite"]),
        ({"runs": [{"file": 5}]}, ["runs[0]", "name"]),
        ({"runs": [5]}, ["runs[0]"]),
        ({"runs": [{"name": "x", "file": 5}]}, ["run 'x'", "file"]),
        ({"runs": [{"name": 5, "file": "r.npz"}]}, ["runs[0]", "text"]),
        ({"runs": [{"name": "../../outside/escaped", "file": "r.npz"}]}, ["runs[0]", "path separator"]),
        ({"runs": [{"name": "..", "file": "r.npz"}]}, ["runs[0]", "'..' names a folder"]),
        ({"runs": [{"name": "a\u0001", "file": "r.npz"}]}, ["runs[0]", "control"]),
        ({"runs": [{"name": "", "file": "r.npz"}]}, ["runs[0]", "empty"]),
        ({"runs": [{"name": "a", "file": "a.npz"}, {"name": "a", "file": "b.npz"}]}, ["run 'a'", "twice"]),
        ({"runs": [{"name": "a", "file": ""}]}, ["run 'a'", "file"]),
        ({"runs": [{"name": "a", "file": "a.npz", "status": "done"}]}, ["run 'a'", "status", "running"]),
        ({"runs": [{"name": "a", "file": "a.npz", "frames": [5, 2]}]}, ["run 'a'", "frames"]),
        ({"runs": [{"name": "a", "file": "a.npz", "frames": [-1, None]}]}, ["run 'a'", "frames"]),
        ({"runs": [{"name": "a", "file": "a.npz", "parameters": 3}]}, ["run 'a'", "parameters"]),
        ({"runs": [{"name": "a", "file": "a.npz", "note": 3}]}, ["run 'a'", "note"]),
        ({"parameter_sets": []}, ["parameter_sets"]),
        ({"parameter_sets": {"": {}}}, ["parameter set", "name"]),
        ({"parameter_sets": {"x": 5}}, ["parameter set 'x'"]),
    ],
)
def test_every_field_is_checked_with_its_type(tmp_path, change, words):
    d = _good()
    d.update(change)
    _error(_write(tmp_path / "p.wombat.json", d), *words)


def test_deeply_nested_json_is_refused(tmp_path):
    for depth in (MAX_DEPTH + 1, 5000, 200_000):  # past the limit, and past Python's recursion limit
        d = "[" * depth + "]" * depth
        text = json.dumps(_good())[:-1] + f', "extra": {d}}}'
        _error(_write(tmp_path / "p.wombat.json", text), "nests deeper")


def test_an_integer_too_long_to_convert_is_refused(tmp_path):
    text = json.dumps(_good())[:-1] + ', "gold": {"1": [' + "9" * 5000 + "]}}"
    _error(_write(tmp_path / "p.wombat.json", text), "not valid JSON")


def test_fifo_folder_and_device_are_refused_without_hanging(tmp_path):
    import os

    fifo = tmp_path / "p.wombat.json"
    os.mkfifo(fifo)
    _error(fifo, "FIFO")
    (tmp_path / "d.wombat.json").mkdir()
    _error(tmp_path / "d.wombat.json", "is a folder")
    with pytest.raises(ProjectFileError, match="device"):
        load_project("/dev/zero")


def test_old_runs_without_status_are_finished_and_unknown_keys_are_kept(tmp_path):
    d = _good()
    d["runs"] = [
        {"name": "run-001", "file": "runs/run-001.npz", "parameters": {}},
        {"name": ".old name ", "file": "runs/.old name .npz"},
    ]  # a name new runs may not take
    d["future"] = {"kept": [1, 2]}
    proj = load_project(_write(tmp_path / "p.wombat.json", d))
    assert run_status(proj.runs[0]) == "finished" and proj.unfinished_runs() == []
    proj.save()
    back = json.loads((tmp_path / "p.wombat.json").read_text())
    assert back["future"] == {"kept": [1, 2]} and "status" not in back["runs"][0]


def test_a_run_is_registered_as_it_starts_and_marked_when_it_ends(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    name, path = proj.new_run_path()
    proj.start_run(name, path, proj.parameters, 2, 9, init="truth", adapt="none")
    entry = load_project(proj.path).runs[0]  # on disk at once
    assert entry["status"] == "running" and entry["frames"] == [2, 9] and entry["file"] == "runs/run-001.npz"
    assert entry["init"] == "truth" and entry["adapt"] == "none" and entry["created"]
    assert FilterParams.from_dict(entry["parameters"]) == proj.parameters
    assert [r["name"] for r in load_project(proj.path).unfinished_runs()] == ["run-001"]
    assert proj.new_run_path()[0] == "run-002"  # the registered run's name is taken
    proj.end_run(name, "stopped", tracked=4)
    assert load_project(proj.path).runs[0]["status"] == "stopped"
    proj.start_run(name, path, proj.parameters, 2, 9)  # resumed: running again, created kept
    proj.end_run(name, tracked=7)
    back = load_project(proj.path).runs
    assert len(back) == 1 and back[0]["status"] == "finished" and back[0]["tracked"] == 7
    assert back[0]["created"] == entry["created"]
    with pytest.raises(ValueError, match="status"):
        proj.end_run(name, "done")
    assert proj.remove_run(name) and load_project(proj.path).runs == [] and not proj.remove_run(name)


def test_run_names_stay_plain_and_taken_names_are_refused(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    for bad in ("../../outside/escaped", "a/b", "a\\b", "..", ".hidden", "", " padded", "tab\there", "x" * 200):
        with pytest.raises(ValueError):
            proj.new_run_path(bad)
    assert not (folder.parent / "outside").exists()
    assert check_run_name("run 7 (fast)") == "run 7 (fast)"
    name, path = proj.new_run_path("mine")
    proj.add_run(name, path, proj.parameters)
    with pytest.raises(ValueError, match="'mine' exists already"):
        proj.new_run_path("mine")
    (folder / "runs" / "orphan.npz").write_bytes(b"x")
    with pytest.raises(ValueError, match="orphan.npz exists already"):
        proj.new_run_path("orphan")
    assert proj.new_run_path()[0] == "run-002"


def test_runs_outside_the_project_are_read_but_never_written(folder, tmp_path):
    import os

    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    d = json.loads(proj.path.read_text())
    d["runs"] = [
        {"name": "victim", "file": "../outside/victim.npz", "status": "running"},
        {"name": "abs", "file": str(tmp_path / "elsewhere.npz"), "status": "running"},
        {"name": "inside", "file": "runs/../runs/inside.npz", "status": "running"},
    ]
    _write(proj.path, d)
    proj = load_project(proj.path)  # loads: a project saved elsewhere reads the old runs
    for entry in proj.runs[:2]:
        with pytest.raises(ProjectFileError, match="outside the project's folder") as e:
            proj.writable_run_file(entry)
        assert entry["name"] in str(e.value)
    assert proj.writable_run_file(proj.runs[2]) == folder / "runs/../runs/inside.npz"
    # a link inside the project that leads out of it counts as outside
    (folder / "runs").mkdir()
    os.symlink(tmp_path, folder / "runs" / "out")
    with pytest.raises(ProjectFileError, match="outside"):
        proj.writable_run_file({"name": "l", "file": "runs/out/x.npz"})


def test_runs_outside_are_refused_also_for_a_project_named_by_a_relative_path(folder, monkeypatch):
    """As a user types it: ``wombat track proj/p.wombat.json`` from the folder above."""
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    d = json.loads(proj.path.read_text())
    d["runs"] = [{"name": "victim", "file": "../outside/victim.npz", "status": "running"}]
    _write(proj.path, d)
    monkeypatch.chdir(folder.parent)
    proj = load_project(f"{folder.name}/p.wombat.json")
    with pytest.raises(ProjectFileError, match="outside the project's folder"):
        proj.writable_run_file(proj.runs[0])
    with pytest.raises(ProjectFileError, match="outside the project's folder"):
        proj.start_run("victim", proj.resolve("../outside/victim.npz"), proj.parameters)
    name, path = proj.new_run_path()
    assert proj.writable_run_file({"name": name, "file": "runs/run-002.npz"}) == path.parent / "run-002.npz"


def test_a_linked_runs_folder_is_refused(folder, tmp_path):
    import os

    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    (tmp_path / "elsewhere").mkdir()
    os.symlink(tmp_path / "elsewhere", folder / "runs")
    with pytest.raises(ProjectFileError, match="outside the project's folder"):
        proj.new_run_path()
    os.unlink(folder / "runs")
    (folder / "runs").write_text("a file")
    with pytest.raises(ProjectFileError, match="not a folder"):
        proj.new_run_path()


def test_a_linked_project_file_is_written_through(folder, tmp_path):
    import os

    proj = new_project(folder / "real.wombat.json", folder / "scenes" / "walk")
    link = folder / "link.wombat.json"
    os.symlink("real.wombat.json", link)
    via = load_project(link)
    via.set_gold(3, [0.5] * 4)
    assert link.is_symlink() and os.readlink(link) == "real.wombat.json"
    assert load_project(proj.path).gold == {"3": [0.5] * 4}
    assert sorted(p.name for p in folder.iterdir()) == ["link.wombat.json", "real.wombat.json", "scenes"]


def test_save_errors_are_project_errors(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    proj.path = folder / "gone" / "p.wombat.json"
    with pytest.raises(ProjectFileError, match="cannot write the project") as e:
        proj.save()
    assert "gone" in str(e.value)
    proj.path = folder / "scenes"
    with pytest.raises(ProjectFileError, match="is a folder"):
        proj.save()


def test_gold_beyond_the_sequence_is_refused_at_use(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    proj.set_gold(500, [0.0] * 3)
    proj.set_gold(2, [0.0] * 3)
    proj.check_gold(501)
    with pytest.raises(ProjectFileError, match=r"gold pose at frame 500: the volume sequence has 60 frames"):
        proj.check_gold(60)
    with pytest.raises(ValueError):
        proj.set_gold(-1, [0.0])
    with pytest.raises(ValueError):
        proj.set_gold(1, [float("nan")])


def test_new_project_creates_its_folder_and_refuses_a_folder(folder, tmp_path):
    proj = new_project(tmp_path / "new" / "deeper" / "p.wombat.json", folder / "scenes" / "walk")
    assert (
        proj.path.is_file()
        and load_project(proj.path).resolve(proj.volumes).resolve() == (folder / "scenes" / "walk").resolve()
    )
    with pytest.raises(ProjectFileError, match="is a folder"):
        new_project(folder, folder / "scenes" / "walk")
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ProjectFileError, match="cannot create the folder"):
        new_project(tmp_path / "afile" / "p.wombat.json", folder / "scenes" / "walk")


def test_find_project_file(folder, tmp_path):
    assert find_project_file(folder / "x.wombat.json") == folder / "x.wombat.json"  # not a folder: as given
    with pytest.raises(ProjectFileError, match="without a project file"):
        find_project_file(folder)
    new_project(folder / "a.wombat.json", folder / "scenes" / "walk")
    assert find_project_file(folder) == folder / "a.wombat.json"
    new_project(folder / "b.wombat.json", folder / "scenes" / "walk")
    with pytest.raises(ProjectFileError, match="2 project files .*a.wombat.json, b.wombat.json"):
        find_project_file(folder)


def test_gold_poses_write_only_the_gold_entry_and_keep_unsaved_changes(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    d = json.loads(proj.path.read_text())
    d["future_key"] = {"kept": True}
    _write(proj.path, d)
    proj = load_project(proj.path)
    proj.parameters = proj.parameters.with_annealing(particles=7)  # an unsaved change
    proj.set_gold(4, [0.25, 0.5])
    proj.set_gold(2, [1.0, 2.0])
    on_disk = json.loads(proj.path.read_text())
    assert on_disk.pop("gold") == {"2": [1.0, 2.0], "4": [0.25, 0.5]}
    assert on_disk == d  # the rest of the file as it was: the parameters unsaved, the unknown key kept
    assert proj.parameters.annealing.particles == 7 and set(proj.gold) == {"2", "4"}
    assert proj.delete_gold(4) and not proj.delete_gold(4)
    assert json.loads(proj.path.read_text())["gold"] == {"2": [1.0, 2.0]}
    assert proj.delete_gold(2)
    assert json.loads(proj.path.read_text()) == d  # no gold left: no "gold" entry
    assert proj.gold == {}
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == [], "no temporary files left"


def test_gold_poses_refuse_a_file_that_is_no_project_and_change_nothing(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    proj.set_gold(1, [0.5])
    proj.path.write_text('{"format": "something else"}')
    with pytest.raises(ProjectFileError, match="cannot be read as a project") as e:
        proj.set_gold(3, [0.0])
    assert str(proj.path) in str(e.value)
    with pytest.raises(ProjectFileError, match="cannot delete the gold pose of frame 1"):
        proj.delete_gold(1)
    assert proj.path.read_text() == '{"format": "something else"}' and set(proj.gold) == {"1"}
    proj.path.unlink()
    with pytest.raises(ProjectFileError, match="no such project file"):
        proj.set_gold(3, [0.0])


def test_gold_poses_refuse_a_file_naming_another_model(folder):
    proj = new_project(folder / "p.wombat.json", folder / "scenes" / "walk")
    proj.model = "models/other.xml"  # changed in memory, not saved: a pose for it would not fit the file's model
    with pytest.raises(ProjectFileError, match="names model .default.*save the project first"):
        proj.set_gold(0, [0.0])
    assert proj.gold == {} and "gold" not in json.loads(proj.path.read_text())
