"""The timeline's strip marks the frames where the shown run is unsure of a joint and the frames with
unsaved hand edits, with tooltips saying what they mean."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6")


def test_the_strip_marks_unsure_run_frames_and_unsaved_edits(window, project_with_run):
    path, name = project_with_run
    assert window.open_project(path)
    doc, marks = window.doc, window.timeline.marks
    run = doc.runs[name]
    conf = np.full((len(run), 15), 0.95)
    conf[1, 7] = 0.2
    run.confidence = conf  # as a run whose tracker gave a confidence
    doc.set_run(name)
    assert marks.unsure.tolist() == [int(run.frames[1])]
    assert "unsure" in marks.toolTip()
    panel = window.pose_panel
    doc.set_frame(4)  # not a frame of the run: an edit is kept
    panel.set_dof(panel.dof_index("knee_r.rx"), -30.0)
    assert marks.edited == [4] and "unsaved hand edits" in marks.toolTip()
    window.grab()  # paints with every kind of mark
    doc.discard_changes()
    assert marks.edited == []


def test_proposed_poses_have_marks_of_their_own_until_touched(window, project_file):
    assert window.open_project(project_file)
    doc, marks, panel = window.doc, window.timeline.marks, window.pose_panel
    doc.set_frame(1)
    panel.set_dof(panel.dof_index("knee_r.rx"), -30.0)  # a hand edit
    doc.propose({k: doc.body.rest_state() for k in (2, 3)})
    assert marks.proposed == [2, 3] and marks.edited == [1]
    assert "Violet ticks: proposed poses" in marks.toolTip() and "frames 2, 3" in marks.toolTip()
    doc.set_frame(3)
    panel.set_dof(panel.dof_index("knee_r.rx"), -20.0)  # corrected: a hand edit now
    assert marks.proposed == [2] and marks.edited == [1, 3]
    window.grab()  # paints the violet ticks too
    doc.accept()
    assert marks.proposed == [] and marks.gold == [2]
