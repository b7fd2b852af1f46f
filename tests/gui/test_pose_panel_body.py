"""The Pose tab keeps its widgets when the shown model changes but its DOFs do not (a run shown with the
model it was tracked with): making them again takes a few hundred ms, a stall while a run is followed."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6")


def test_a_run_shown_with_a_model_of_the_same_dofs_keeps_the_widgets(window, project_with_run):
    from core.model.xml import dumps_body

    path, name = project_with_run
    assert window.open_project(path)
    doc, panel = window.doc, window.pose_panel
    doc.set_run(None)
    spins = list(panel.spins)
    run = doc.runs[name]
    run.meta["model_xml"] = dumps_body(doc.project_body).decode("utf-8")  # tracked with a model of its own
    doc._run_bodies.clear()
    doc.set_run(name)
    assert doc.body is not doc.project_body and doc.body.dof_names == doc.project_body.dof_names
    assert panel.spins == spins  # the same widgets, showing the run's pose
    i = 0
    assert panel.spins[i].value() == pytest.approx(doc.state[i] * panel._scale(i))
    assert np.isclose(doc.state[0], run.states[0][0])


def test_a_model_with_other_limits_makes_the_widgets_again(window, project_file, tmp_path):
    from core.model.edit import Draft
    from core.model.xml import save_body

    assert window.open_project(project_file)
    panel = window.pose_panel
    spins = list(panel.spins)
    body = window.doc.project_body
    draft = Draft.from_body(body)
    i = body.dof_names.index("knee_r.rx")
    name = draft.names[int(body.dof_segment[i])]
    stiff = draft.update_axis(name, "rx", lower=-1.0)
    save_body(stiff.to_body(), tmp_path / "stiff.xml")
    assert window.doc.set_model(tmp_path / "stiff.xml")
    assert panel.spins[0] is not spins[0]  # made again: the limits differ
    assert panel.spins[i].lower == pytest.approx(-1.0 * 180 / np.pi)
