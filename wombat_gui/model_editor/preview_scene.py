"""The VTK scene of the model editor's preview (no Qt): parts, points, voxels, the selected joint frame.

The parts are drawn as in the workbench (:mod:`wombat_gui.scene3d`): unit
sources placed by ``T_segment · placement · shape scaling``, coloured by
:func:`~wombat_gui.scene3d.part_colour`; the selected segment's parts are drawn
in a highlight colour, with its joint frame (x red, y green, z blue). The
rasterised voxels are one cube glyph per voxel centre, coloured by segment.
"""

from __future__ import annotations

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import vtkPoints, vtkUnsignedCharArray
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkFiltersSources import vtkCubeSource, vtkCylinderSource, vtkPlaneSource, vtkSphereSource
from vtkmodules.vtkRenderingCore import vtkActor, vtkCellPicker, vtkGlyph3DMapper, vtkPolyDataMapper, vtkRenderer

from wombat_gui.scene3d import (
    BACKGROUND,
    FLOOR_COLOUR,
    POINT_COLOUR,
    VOXEL_COLOUR,
    make_actor,
    part_colour,
    shape_matrix,
    vtk_matrix,
)

HIGHLIGHT = (0.3, 1.0, 0.55)
FRAME_LENGTH = 0.12


class PreviewScene:
    """Renderer and actors of the preview; the caller hands it bodies, poses and voxels."""

    def __init__(self):
        self.renderer = vtkRenderer()
        self.renderer.SetBackground(*BACKGROUND)
        self.body = None
        self.selected: int | None = None
        self._parts: list[tuple[int, np.ndarray, vtkActor]] = []
        self._unit = {"cyl": vtkCylinderSource(), "sph": vtkSphereSource(), "box": vtkCubeSource()}
        self._unit["cyl"].SetResolution(24)
        self._unit["cyl"].SetRadius(1.0)
        self._unit["cyl"].SetHeight(1.0)
        self._unit["sph"].SetRadius(1.0)
        self._unit["sph"].SetThetaResolution(24)
        self._unit["sph"].SetPhiResolution(16)
        self._T = None
        self.show_model = True
        self.show_voxels = False
        self._build_floor()
        self._build_points()
        self._build_frame()
        self._build_voxels()

    # -- static parts -------------------------------------------------------------------
    def _build_floor(self) -> None:
        plane = vtkPlaneSource()
        plane.SetOrigin(-1.0, -1.0, 0.0)
        plane.SetPoint1(1.0, -1.0, 0.0)
        plane.SetPoint2(-1.0, 1.0, 0.0)
        plane.SetResolution(8, 8)
        self.floor = make_actor(plane.GetOutputPort(), FLOOR_COLOUR)
        self.floor.GetProperty().SetRepresentationToWireframe()
        self.floor.GetProperty().LightingOff()
        self.floor.PickableOff()
        self.renderer.AddActor(self.floor)

    def _build_points(self) -> None:
        self._points_poly = vtkPolyData()
        self._points_poly.SetPoints(vtkPoints())
        sphere = vtkSphereSource()
        sphere.SetRadius(0.015)
        sphere.SetThetaResolution(12)
        sphere.SetPhiResolution(8)
        mapper = vtkGlyph3DMapper()
        mapper.SetInputData(self._points_poly)
        mapper.SetSourceConnection(sphere.GetOutputPort())
        mapper.ScalingOff()
        self.points_actor = make_actor(None, POINT_COLOUR, mapper)
        self.points_actor.PickableOff()
        self.renderer.AddActor(self.points_actor)

    def _build_frame(self) -> None:
        pts = vtkPoints()
        lines = vtkCellArray()
        colours = vtkUnsignedCharArray()
        colours.SetNumberOfComponents(3)
        for k, rgb in enumerate(((235, 60, 60), (60, 220, 60), (80, 120, 255))):
            end = [0.0, 0.0, 0.0]
            end[k] = FRAME_LENGTH
            pts.InsertNextPoint(0.0, 0.0, 0.0)
            pts.InsertNextPoint(*end)
            lines.InsertNextCell(2)
            lines.InsertCellPoint(2 * k)
            lines.InsertCellPoint(2 * k + 1)
            colours.InsertNextTuple3(*rgb)
        poly = vtkPolyData()
        poly.SetPoints(pts)
        poly.SetLines(lines)
        poly.GetCellData().SetScalars(colours)
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(poly)
        self.frame_actor = vtkActor()
        self.frame_actor.SetMapper(mapper)
        self.frame_actor.GetProperty().SetLineWidth(3.0)
        self.frame_actor.GetProperty().LightingOff()
        self.frame_actor.PickableOff()
        self.frame_actor.VisibilityOff()
        self.renderer.AddActor(self.frame_actor)

    def _build_voxels(self) -> None:
        self._voxel_poly = vtkPolyData()
        self._voxel_poly.SetPoints(vtkPoints())
        self._voxel_cube = vtkCubeSource()
        mapper = vtkGlyph3DMapper()
        mapper.SetInputData(self._voxel_poly)
        mapper.SetSourceConnection(self._voxel_cube.GetOutputPort())
        mapper.ScalingOff()
        mapper.SetScalarModeToUsePointData()
        mapper.ScalarVisibilityOn()
        self.voxel_actor = vtkActor()
        self.voxel_actor.SetMapper(mapper)
        self.voxel_actor.GetProperty().SetColor(*VOXEL_COLOUR)
        self.voxel_actor.PickableOff()
        self.voxel_actor.VisibilityOff()
        self.renderer.AddActor(self.voxel_actor)
        self.n_voxels = 0

    # -- the body ---------------------------------------------------------------------------
    def set_body(self, body) -> None:
        """Make the part actors of ``body`` (None: nothing to draw)."""
        for _s, _M, actor in self._parts:
            self.renderer.RemoveActor(actor)
        self._parts = []
        self.body = body
        self._T = None
        if body is None:
            self._set_points(None)
            self.set_voxels(None, None, 0.02)
            self.frame_actor.VisibilityOff()
            return
        for s, seg in enumerate(body.segments):
            for shape in seg.shapes:
                src = self._unit[
                    "cyl" if shape.kind == "elliptic_cylinder" else "box" if shape.kind == "box" else "sph"
                ]
                actor = make_actor(src.GetOutputPort(), part_colour(seg.name, s))
                actor.GetProperty().SetSpecular(0.25)
                actor.SetVisibility(self.show_model)
                self._parts.append((s, shape_matrix(shape), actor))
                self.renderer.AddActor(actor)
        self._colour()

    def set_pose(self, T: np.ndarray, P: np.ndarray) -> None:
        """Segment world transforms ``T (S, 4, 4)`` and evaluation points ``P (J, 3)``."""
        self._T = T
        for s, M, actor in self._parts:
            actor.SetUserMatrix(vtk_matrix(T[s] @ M))
        self._set_points(P)
        self._place_frame()

    def set_selected(self, index: int | None) -> None:
        self.selected = index
        self._colour()
        self._place_frame()

    def set_visibility(self, model: bool, voxels: bool) -> None:
        self.show_model, self.show_voxels = model, voxels
        for _s, _M, actor in self._parts:
            actor.SetVisibility(model)
            actor.GetProperty().SetOpacity(0.45 if voxels else 1.0)
        self.points_actor.SetVisibility(model)
        self.voxel_actor.SetVisibility(voxels and self.n_voxels > 0)

    def set_voxels(self, points: np.ndarray | None, segment: np.ndarray | None, voxel_size: float) -> None:
        """Voxel centres ``(P, 3)`` in the world, each with its segment index, drawn as cubes of ``voxel_size``."""
        self._voxel_cube.SetXLength(voxel_size * 0.92)
        self._voxel_cube.SetYLength(voxel_size * 0.92)
        self._voxel_cube.SetZLength(voxel_size * 0.92)
        pts = vtkPoints()
        self.n_voxels = 0 if points is None else len(points)
        if self.n_voxels:
            pts.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(points, dtype=float), deep=1))
            self._voxel_segment = np.asarray(segment)
        else:
            self._voxel_segment = np.zeros(0, dtype=np.int64)
        self._voxel_poly.SetPoints(pts)
        self._colour_voxels()
        self._voxel_poly.Modified()
        self.voxel_actor.SetVisibility(self.show_voxels and self.n_voxels > 0)

    # -- colours and points ------------------------------------------------------------
    def _colour(self) -> None:
        if self.body is None:
            return
        for s, _M, actor in self._parts:
            actor.GetProperty().SetColor(
                *(HIGHLIGHT if s == self.selected else part_colour(self.body.segments[s].name, s))
            )
        self._colour_voxels()

    def _colour_voxels(self) -> None:
        seg = getattr(self, "_voxel_segment", np.zeros(0, dtype=np.int64))
        if self.body is None or len(seg) == 0:
            self._voxel_poly.GetPointData().SetScalars(None)
            return
        table = np.array(
            [
                HIGHLIGHT
                if s == self.selected
                else tuple(0.55 * c + 0.45 * v for c, v in zip(part_colour(n, s), VOXEL_COLOUR))
                for s, n in enumerate(self.body.segment_names)
            ]
        )
        rgb = np.ascontiguousarray((table[seg] * 255).round().astype(np.uint8))
        arr = numpy_support.numpy_to_vtk(rgb, deep=1, array_type=vtkUnsignedCharArray().GetDataType())
        arr.SetName("colour")
        self._voxel_poly.GetPointData().SetScalars(arr)
        self._voxel_poly.Modified()

    def _place_frame(self) -> None:
        if self._T is None or self.selected is None or self.selected >= len(self._T):
            self.frame_actor.VisibilityOff()
            return
        self.frame_actor.SetUserMatrix(vtk_matrix(self._T[self.selected]))
        self.frame_actor.VisibilityOn()

    def _set_points(self, P) -> None:
        pts = vtkPoints()
        if P is not None and len(P):
            pts.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(P, dtype=float), deep=1))
        self._points_poly.SetPoints(pts)
        self._points_poly.Modified()

    # -- picking and camera ---------------------------------------------------------------
    def pick_segment(self, x: int, y: int) -> int | None:
        """The segment whose part is drawn at display position ``(x, y)`` (VTK pixels), or None.

        A ray cast (``vtkCellPicker``), not the hardware selection of
        ``vtkPropPicker``: that one crashes under OSMesa once the window was read
        back with ``vtkWindowToImageFilter`` (a screenshot).
        """
        picker = vtkCellPicker()
        picker.SetTolerance(0.0005)
        if not picker.Pick(x, y, 0, self.renderer):
            return None
        actor = picker.GetActor()
        for s, _M, a in self._parts:
            if a is actor:
                return s
        return None

    def part_actors(self, segment: int) -> list[vtkActor]:
        return [a for s, _M, a in self._parts if s == segment]

    def reset_view(self) -> None:
        """A three-quarter view from the front (the model faces +y), the whole model in view."""
        cam = self.renderer.GetActiveCamera()
        bounds = None
        for _s, _M, actor in self._parts:
            b = actor.GetBounds()
            bounds = (
                list(b)
                if bounds is None
                else [min(bounds[i], b[i]) if i % 2 == 0 else max(bounds[i], b[i]) for i in range(6)]
            )
        if bounds is None:
            bounds = [-0.5, 0.5, -0.5, 0.5, 0.0, 1.8]
        centre = np.array([(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2])
        cam.SetFocalPoint(*centre)
        cam.SetPosition(*(centre + np.array([0.8, 2.0, 0.55])))
        cam.SetViewUp(0.0, 0.0, 1.0)
        self.renderer.ResetCamera(*bounds)  # fits the bounding sphere: the whole model, with a margin
        cam.Zoom(1.1)
        self.renderer.ResetCameraClippingRange()
