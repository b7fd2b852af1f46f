"""The Filter dock's layout at a laptop's size: the tree takes the height and scrolls by itself, the most
used parameters in view, the Run box always in view, and the set the parameters are shown."""

from __future__ import annotations

import pytest

pytest.importorskip("pytestqt")

from PySide6.QtWidgets import QScrollArea  # noqa: E402

from core.app.document import Document  # noqa: E402
from core.tracking.params import preset  # noqa: E402
from wombat_gui.filter_panel import FilterPanel  # noqa: E402


@pytest.fixture
def panel(qtbot, project_file):
    """The Filter panel alone over the walk project (which has the wombat preset), as a 340 x 600 dock."""
    doc = Document()
    assert doc.open_project(project_file)
    w = FilterPanel(doc)
    qtbot.addWidget(w)
    w.resize(340, 600)
    w.show()
    qtbot.waitExposed(w)
    return w


def _item(param):
    """The tree row of a pyqtgraph parameter."""
    return next(iter(param.items))


def _in_view(panel, param) -> bool:
    """The row of ``param`` lies wholly inside the tree's viewport, with no scrolling."""
    rect = panel.tree.visualItemRect(_item(param))
    return not rect.isEmpty() and panel.tree.viewport().rect().contains(rect)


def test_the_annealing_rows_are_in_view_without_scrolling(panel, qtbot):
    tree = panel.tree
    assert tree.verticalScrollBar().value() == 0
    annealing = panel.params.child("annealing")
    assert [c.name() for c in annealing.children()][:2] == ["particles", "layers"]
    for row in annealing.children():
        assert _in_view(panel, row), row.name()
    # the groups used less are folded, their headers in view; a click opens one
    for key in ("rasterisation", "weighting", "partitioning", "transition"):
        group = panel.params.child(key)
        assert not _item(group).isExpanded() and _in_view(panel, group), key
    assert panel.params.child("rasterisation").opts["title"] == "Rasterisation (2 cm voxels)"  # read folded
    # no scroll area around the panel: the tree is the only thing that scrolls, and Run is in view
    assert panel.findChildren(QScrollArea) == []
    for w in (panel.run_button, panel.cancel_button, panel.set_combo, panel.save_set_button):
        top_left = w.mapTo(panel, w.rect().topLeft())
        bottom_right = w.mapTo(panel, w.rect().bottomRight())
        assert panel.rect().contains(top_left) and panel.rect().contains(bottom_right), w
    assert tree.height() > panel.height() // 2  # the tree gets the height left over


def test_a_smaller_dock_still_shows_particles_and_layers(panel, qtbot):
    panel.resize(340, 420)
    qtbot.waitUntil(lambda: panel.height() == 420)
    annealing = panel.params.child("annealing")
    assert _in_view(panel, annealing.child("particles")) and _in_view(panel, annealing.child("layers"))
    assert panel.tree.verticalScrollBar().maximum() > 0  # the rest is a scroll of the tree away


def test_a_group_opened_by_the_user_stays_open_when_a_value_changes(panel, qtbot):
    weighting = _item(panel.params.child("weighting"))
    weighting.setExpanded(True)  # as a click on it does
    assert panel.set_parameter("annealing", "layers", 5)
    assert _item(panel.params.child("weighting")).isExpanded()
    assert not _item(panel.params.child("transition")).isExpanded()
    assert panel.parameter("annealing", "layers").value() == 5


def test_the_label_says_which_set_the_parameters_are(panel, qtbot):
    doc = panel.doc
    assert doc.project.parameters == preset("wombat")
    assert panel.active_label.text() == "Current: <b>wombat (preset)</b>"
    assert panel.set_parameter("annealing", "particles", 30)
    assert panel.active_label.text() == "Current: <b>modified from wombat (preset)</b>"
    assert "with changes" in panel.active_label.toolTip()
    panel.set_combo.setEditText("thirty particles")
    panel.save_set_button.click()
    assert panel.active_label.text() == "Current: <b>thirty particles</b>"
    panel.set_combo.setCurrentText("thesis (preset)")
    panel.load_set_button.click()
    assert panel.active_label.text() == "Current: <b>thesis (preset)</b>"
    assert "thesis (preset)" in panel.set_combo.toolTip()  # the name whole, however narrow the box
    panel.set_parameter("annealing", "particles", 30)
    panel.set_parameter("partitioning", "scheme", "hierarchical")
    assert panel.active_label.text() == "Current: <b>modified from thesis (preset)</b>"
    panel.set_combo.setCurrentText("thirty particles")
    panel.load_set_button.click()
    assert panel.active_label.text() == "Current: <b>thirty particles</b>"
    # the combo box never widens the dock: a long name is cut, not the panel widened
    panel.set_combo.setEditText("a parameter set with a very long name indeed, longer than the dock")
    assert panel.set_combo.sizeHint().width() < panel.width()
    assert panel.minimumSizeHint().width() <= 340
