"""The 3-D view: the voxels' faces, the axes triad and the legend (drawn into captures too)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from core.app.document import Document  # noqa: E402
from wombat_gui.scene3d import POINT_COLOUR, TRUTH_COLOUR, exposed_faces, fit_colour, part_colour  # noqa: E402
from wombat_gui.view3d import View3D  # noqa: E402


@pytest.fixture
def view(qtbot, project_file):
    doc = Document()
    assert doc.open_project(project_file)
    v = View3D(doc)
    qtbot.addWidget(v)
    v.resize(640, 420)
    v.show()
    qtbot.waitExposed(v)
    yield v
    v.close_vtk()
    doc.close_project()


def test_exposed_faces_of_voxels():
    occ = np.zeros((4, 3, 3), bool)
    occ[1, 1, 1] = True
    P, N = exposed_faces(occ, (0.0, 0.0, 0.0), 0.5)
    assert P.shape == N.shape == (24, 3)  # one voxel: six faces of four corners
    centres = P.reshape(6, 4, 3).mean(axis=1)
    normals = N.reshape(6, 4, 3)[:, 0]
    np.testing.assert_allclose(centres, 0.5 * (np.array([1, 1, 1]) + 0.5 * normals))  # each on its side
    quads = P.reshape(6, 4, 3)
    np.testing.assert_allclose(np.cross(quads[:, 1] - quads[:, 0], quads[:, 2] - quads[:, 1]) * 4, normals)
    occ[2, 1, 1] = True  # a neighbour: the two faces between them are hidden
    assert len(exposed_faces(occ, (0, 0, 0), 0.5)[0]) == 4 * 10
    occ[:] = True  # the grid's border closes the block
    assert len(exposed_faces(occ, (0, 0, 0), 0.5)[0]) == 4 * 2 * (4 * 3 + 4 * 3 + 3 * 3)
    assert exposed_faces(np.zeros((2, 2, 2), bool), (0, 0, 0), 1.0)[0].shape == (0, 3)


def _corner(img, triad: bool):
    h, w, _ = img.shape
    return img[int(h * 0.78) :, : int(w * 0.13)] if triad else img[: int(h * 0.3), : int(w * 0.3)]


def _axis_pixels(region) -> int:
    r, g, b = (region[..., i].astype(int) for i in range(3))
    red = (r > 170) & (g < 90) & (b < 90)
    blue = (b > 170) & (r < 90) & (g < 90)
    return int(red.sum()), int(blue.sum())


def test_triad_drawn_in_the_capture_and_toggled(view):
    assert view.triad_visible and view.legend_visible  # both on by default
    img = view.capture()
    assert img.shape[2] == 3 and img.std() > 5  # the capture still works
    red, blue = _axis_pixels(_corner(img, triad=True))
    assert red > 10 and blue > 10  # the x (red) and z (blue) axes in the bottom-left corner
    view.set_triad_visible(False)
    assert not view.triad_visible
    assert _axis_pixels(_corner(view.capture(), triad=True)) == (0, 0)
    view.set_triad_visible(True)
    assert _axis_pixels(_corner(view.capture(), triad=True))[0] > 10


def test_legend_drawn_and_toggled(view):
    on = _corner(view.capture(), triad=False).astype(int)
    view.set_legend_visible(False)
    assert not view.legend_visible
    off = _corner(view.capture(), triad=False).astype(int)
    assert np.abs(on - off).sum(axis=2).astype(bool).sum() > 200  # the legend's rows are gone
    view.set_legend_visible(True)
    again = _corner(view.capture(), triad=False).astype(int)
    np.testing.assert_array_equal(again, on)


def test_legend_entries_follow_the_colouring_and_layers(view):
    doc = view.doc
    rows = dict(view.legend_entries())
    for s, seg in enumerate(doc.body.segments):  # parts: every name with its colour
        assert rows[seg.name] == part_colour(seg.name, s)
    points = [label for label in rows if label.startswith("evaluation points")]
    truth = [label for label in rows if label.startswith("truth joints")]
    assert rows[points[0]] == POINT_COLOUR and rows[truth[0]] == TRUTH_COLOUR
    assert "1.8 cm" in points[0] and "2.8 cm" in truth[0]  # their sizes as drawn
    overlay = view.scene.legend_overlay_entries()
    assert len(overlay) < len(rows) and any("Help > Legend" in label for label, _ in overlay)  # too many parts
    doc.set_model_colouring("fit")
    fit = view.legend_entries()
    assert [rgb for _, rgb in fit[:3]] == [fit_colour(0.0), fit_colour(1 / 2), fit_colour(1.0)]
    assert "no point" in fit[0][0] and "all" in fit[2][0]
    assert fit[0][1][0] > 0.8 and fit[2][1][1] > 0.7  # red to green
    assert not any(label == "pelvis" for label, _ in fit)
    doc.set_visible("truth", False)
    assert not any(label.startswith("truth joints") for label, _ in view.legend_entries())
    assert any(label.startswith("truth joints") for label, _ in view.legend_entries(shown_only=False))


def test_frame_change_redraws_voxels_and_pose(qtbot, view):
    doc = view.doc
    before = view.capture()
    doc.set_frame(3)
    qtbot.waitUntil(lambda: not view.render_pending)
    after = view.capture()
    assert np.abs(before.astype(int) - after.astype(int)).sum() > 1000  # the walker moved
    faces = view.scene._voxel_cubes[0]
    g = doc.grid
    assert faces.GetNumberOfPoints() == len(exposed_faces(g.occupancy, g.origin, g.voxel_size)[0])
    assert view.scene.drawn_voxels == g.count > 0
    doc.set_visible("voxels", False)  # hidden: not updated ...
    doc.set_frame(4)
    assert faces.GetNumberOfPoints() == len(exposed_faces(g.occupancy, g.origin, g.voxel_size)[0])
    assert view.scene.drawn_voxels == g.count != doc.grid.count
    doc.set_visible("voxels", True)  # ... until shown again
    g = doc.grid
    assert faces.GetNumberOfPoints() == len(exposed_faces(g.occupancy, g.origin, g.voxel_size)[0])
    assert view.scene.drawn_voxels == g.count
