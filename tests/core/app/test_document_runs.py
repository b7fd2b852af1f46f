"""The document's runs: their states, renamed and deleted (the project saved at once, the file renamed,
deleted or kept), refused with a reason when they cannot be."""

from __future__ import annotations

import threading

import pytest

from core.app.document import Document
from core.project.file import load_project
from core.tracking.params import FilterParams

SMALL = FilterParams().with_annealing(particles=16, layers=3, elites=2)


@pytest.fixture
def doc(project_with_run):
    """A document on the walk project with its run ``run-001`` (frames 0-2, shown)."""
    path, name = project_with_run
    d = Document()
    assert d.open_project(path) and d.run_name == name == "run-001"
    return d


def test_a_run_is_renamed_with_its_file(doc):
    events = []
    doc.runs_changed.connect(lambda: events.append("runs"))
    old_file = doc.project.resolve(doc.project.run_entry("run-001")["file"])
    assert doc.rename_run("run-001", "walk, 16 particles")
    assert list(doc.runs) == ["walk, 16 particles"] and doc.run_name == "walk, 16 particles"
    assert doc.pose_source == "run walk, 16 particles" and events and not doc.dirty
    (entry,) = load_project(doc.project.path).runs  # saved at once
    assert entry["name"] == "walk, 16 particles" and entry["file"] == "runs/walk, 16 particles.npz"
    assert not old_file.exists() and doc.project.resolve(entry["file"]).is_file()
    again = Document()
    assert again.open_project(doc.project.path) and list(again.runs) == ["walk, 16 particles"]


@pytest.mark.parametrize(
    "new, why",
    [
        ("", "must not be empty"),
        ("a/b", "path separator"),
        ("..", "names a folder"),
        (".hidden", "must not start with a dot"),
        ("x" * 200, "at most 120"),
        ("tab\there", "control characters"),
    ],
)
def test_an_invalid_name_is_refused(doc, new, why):
    assert not doc.rename_run("run-001", new)
    assert why in doc.last_error
    assert [r["name"] for r in load_project(doc.project.path).runs] == ["run-001"]
    assert list(doc.runs) == ["run-001"]


def test_a_rename_onto_a_taken_name_or_of_no_run_is_refused(doc):
    entry = dict(doc.project.run_entry("run-001"), name="other")
    doc.project.runs.append(entry)
    doc.project.save()
    assert not doc.rename_run("run-001", "other") and "a run named 'other' already" in doc.last_error
    assert not doc.rename_run("nothing", "new") and "no run named 'nothing'" in doc.last_error
    (doc.project.folder / "runs" / "stray.npz").write_bytes(b"not ours")
    assert not doc.rename_run("run-001", "stray") and "stray.npz exists already" in doc.last_error
    assert (doc.project.folder / "runs" / "stray.npz").read_bytes() == b"not ours"
    assert doc.rename_run("run-001", "run-001")  # the same name: nothing to do


def test_a_run_is_deleted_keeping_or_deleting_its_file(doc, walk_scene):
    file = doc.project.resolve(doc.project.run_entry("run-001")["file"])
    assert doc.delete_run("run-001", delete_file=False)
    assert doc.runs == {} and doc.run_name is None and doc.pose_source != "run run-001"
    assert load_project(doc.project.path).runs == [] and file.is_file()  # kept
    assert not doc.delete_run("run-001", delete_file=True) and "no run named" in doc.last_error
    doc.project.add_run("run-001", file, FilterParams())  # back in the project
    assert doc.open_project(doc.project.path) and "run-001" in doc.runs
    assert doc.delete_run("run-001", delete_file=True)
    assert load_project(doc.project.path).runs == [] and not file.exists()
    assert not doc.dirty


def test_deleting_the_shown_run_shows_the_latest_other(doc):
    entry = doc.project.run_entry("run-001")
    doc.project.runs.append(dict(entry, name="copy", file="runs/copy.npz"))
    src = doc.project.resolve(entry["file"])
    (src.parent / "copy.npz").write_bytes(src.read_bytes())
    doc.project.save()
    assert doc.open_project(doc.project.path) and list(doc.runs) == ["run-001", "copy"]
    doc.set_run("run-001")
    assert doc.delete_run("run-001", delete_file=True)
    assert doc.run_name == "copy" and doc.pose_source == "run copy"


def test_a_run_file_outside_the_project_is_never_deleted(doc, tmp_path):
    outside = tmp_path.parent / f"{tmp_path.name}-elsewhere.npz"
    src = doc.project.resolve(doc.project.run_entry("run-001")["file"])
    outside.write_bytes(src.read_bytes())
    doc.project.run_entry("run-001")["file"] = str(outside)
    doc.project.save()
    assert not doc.delete_run("run-001", delete_file=True) and "outside the project's folder" in doc.last_error
    assert outside.is_file() and [r["name"] for r in load_project(doc.project.path).runs] == ["run-001"]
    assert doc.rename_run("run-001", "elsewhere")  # renamed in the project; the file keeps its name
    assert load_project(doc.project.path).runs[0]["file"] == str(outside) and outside.is_file()
    assert doc.delete_run("elsewhere", delete_file=False) and outside.is_file()
    outside.unlink()


def test_the_run_going_is_neither_renamed_nor_deleted_and_states_are_shown(project_file):
    doc = Document()
    assert doc.open_project(project_file)
    doc.set_parameters(SMALL)
    job = doc.start_run(0, 3)
    assert job is not None
    assert doc.run_statuses == {job.name: "running"}
    assert not doc.rename_run(job.name, "new") and "is going" in doc.last_error
    assert not doc.delete_run(job.name, delete_file=True) and "is going" in doc.last_error
    t = threading.Thread(target=job.execute, kwargs={"on_frame": lambda k: job.cancel()})
    t.start()
    t.join(120)
    assert not t.is_alive()
    doc.finish_run()
    assert doc.run_statuses == {job.name: "stopped"}  # cancelled after its first frame
    assert doc.rename_run(job.name, "cancelled one") and doc.run_statuses == {"cancelled one": "stopped"}
    entry = doc.project.run_entry("cancelled one")
    entry["note"] = "failed: frames 0-0, 1 of 3, 0.1 s"  # as FilterRun.finish notes a failed run
    assert doc.run_statuses == {"cancelled one": "failed"}
    entry["status"] = "finished"
    assert doc.run_statuses == {"cancelled one": "finished"}


def test_renaming_and_deleting_need_a_saved_project(walk_scene):
    folder, _, _ = walk_scene
    doc = Document()
    assert doc.new_project(folder)  # untitled
    assert not doc.rename_run("x", "y") and "Save As" in doc.last_error
    assert not doc.delete_run("x", delete_file=False) and "Save As" in doc.last_error
    doc.discard_changes()
