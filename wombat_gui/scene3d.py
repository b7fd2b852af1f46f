"""The VTK scene of the 3-D view: one small pipeline per layer of :data:`core.app.document.LAYERS`.

No Qt here: :class:`Scene3D` owns a ``vtkRenderer`` and updates its actors from a
:class:`core.app.document.Document` (frame, pose, layer flags). The Qt widget
(:mod:`wombat_gui.view3d`) puts the renderer in a window and forwards the events.

Voxels: the frame's occupancy goes into the cell scalars of a ``vtkImageData``
(one cell per voxel), ``vtkThreshold`` keeps the occupied cells and
``vtkDataSetSurfaceFilter`` their outer faces ("cubes"); or, for the "surface"
style, ``vtkFlyingEdges3D`` contours the occupancy as point data at 0.5. Only
the shown style's pipeline runs. Changing frames swaps one scalar array: no
actor is rebuilt. The model's parts are unit sources (cylinder, sphere, cube),
each placed by a user matrix ``T_segment · placement · shape scaling``.
"""

from __future__ import annotations

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import vtkPoints, vtkUnsignedCharArray
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkDataObject, vtkImageData, vtkPolyData
from vtkmodules.vtkCommonMath import vtkMatrix4x4
from vtkmodules.vtkFiltersCore import vtkFlyingEdges3D, vtkThreshold
from vtkmodules.vtkFiltersGeometry import vtkDataSetSurfaceFilter
from vtkmodules.vtkFiltersSources import vtkCubeSource, vtkCylinderSource, vtkPlaneSource, vtkSphereSource
from vtkmodules.vtkRenderingCore import vtkActor, vtkGlyph3DMapper, vtkPolyDataMapper, vtkRenderer

import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL back end)

#: Colours (RGB in [0, 1]).
BACKGROUND = (0.11, 0.12, 0.14)
VOXEL_COLOUR = (0.6, 0.72, 0.95)
POINT_COLOUR = (1.0, 0.95, 0.2)
TRUTH_COLOUR = (0.1, 0.9, 0.3)
CAMERA_COLOUR = (0.9, 0.55, 0.15)
FLOOR_COLOUR = (0.45, 0.45, 0.48)

# part colours: trunk warm, left limbs red, right limbs blue (the subject's left/right)
_PART_COLOURS = {
    "pelvis": (0.85, 0.65, 0.25),
    "abdomen": (0.9, 0.75, 0.3),
    "thorax": (0.95, 0.8, 0.35),
    "head": (0.95, 0.85, 0.7),
    "neck": (0.95, 0.85, 0.7),
}
_LEFT = [(0.9, 0.25, 0.25), (0.8, 0.2, 0.45), (0.95, 0.4, 0.3), (0.7, 0.15, 0.2)]
_RIGHT = [(0.25, 0.45, 0.95), (0.2, 0.65, 0.85), (0.35, 0.35, 0.85), (0.15, 0.5, 0.7)]
_LIMB_ORDER = ("clavicle", "upperarm", "forearm", "hand", "thigh", "shank", "foot")


def part_colour(name: str, index: int) -> tuple[float, float, float]:
    """The colour of segment ``name`` (number ``index`` in the body)."""
    if name in _PART_COLOURS:
        return _PART_COLOURS[name]
    base = name.rsplit("_", 1)[0]
    k = _LIMB_ORDER.index(base) if base in _LIMB_ORDER else index
    if name.endswith("_l"):
        return _LEFT[k % len(_LEFT)]
    if name.endswith("_r"):
        return _RIGHT[k % len(_RIGHT)]
    hue = (index * 0.137) % 1.0
    import colorsys

    return colorsys.hsv_to_rgb(hue, 0.6, 0.9)


def shape_matrix(shape) -> np.ndarray:
    """4x4 map from the unit VTK source of ``shape``'s kind onto the shape in its placement frame."""
    kind = shape.kind if hasattr(shape, "kind") else type(shape).__name__.lower()
    if kind in ("elliptic_cylinder", "ellipticcylinder", "cylinder") or hasattr(shape, "r1"):
        # vtkCylinderSource: axis y, y in [-0.5, 0.5], radius 1 -> x²/r1²+y²/r2² <= 1, 0 <= z <= h
        S = np.array([[shape.r1, 0, 0, 0], [0, 0, -shape.r2, 0], [0, shape.h, 0, shape.h / 2], [0, 0, 0, 1.0]])
    elif hasattr(shape, "a"):
        S = np.diag([shape.a, shape.b, shape.c, 1.0])
    elif hasattr(shape, "sx"):
        S = np.diag([shape.sx, shape.sy, shape.sz, 1.0])
    else:
        S = np.diag([shape.r, shape.r, shape.r, 1.0])
    return shape.placement.matrix() @ S


def _vtk_matrix(M: np.ndarray) -> vtkMatrix4x4:
    m = vtkMatrix4x4()
    for i in range(4):
        for j in range(4):
            m.SetElement(i, j, float(M[i, j]))
    return m


def _actor(source_or_port, colour, mapper=None) -> vtkActor:
    if mapper is None:
        mapper = vtkPolyDataMapper()
        mapper.SetInputConnection(source_or_port)
    mapper.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(*colour)
    return actor


#: public names of the two helpers above, for other scenes (the model editor's preview)
vtk_matrix = _vtk_matrix
make_actor = _actor


class Scene3D:
    """The renderer and the actors of all layers, kept in step with a document."""

    def __init__(self, document):
        self.doc = document
        self.renderer = vtkRenderer()
        self.renderer.SetBackground(*BACKGROUND)
        self.actors: dict[str, list[vtkActor]] = {
            name: [] for name in ("voxels", "model", "points", "truth", "cameras", "floor")
        }
        self._voxel_cubes = None
        self._voxel_surface = None
        self._part_actors: list[tuple[int, np.ndarray, vtkActor]] = []
        self._unit = {"cyl": vtkCylinderSource(), "sph": vtkSphereSource(), "box": vtkCubeSource()}
        self._unit["cyl"].SetResolution(20)
        self._unit["cyl"].SetRadius(1.0)
        self._unit["cyl"].SetHeight(1.0)
        self._unit["sph"].SetRadius(1.0)
        self._unit["sph"].SetThetaResolution(20)
        self._unit["sph"].SetPhiResolution(14)
        self._points_poly = None
        self._truth_poly = None
        self.rebuild()

    # -- building -------------------------------------------------------------
    def rebuild(self) -> None:
        """Build every layer anew (a project was opened or closed)."""
        self.renderer.RemoveAllViewProps()
        for name in self.actors:
            self.actors[name] = []
        self._part_actors = []
        doc = self.doc
        if doc.project is None or doc.grid is None:
            return
        self._build_voxels()
        self._build_model()
        self._points_poly, actor = self._build_spheres(0.018, POINT_COLOUR)
        self.actors["points"] = [actor]
        self._truth_poly, actor = self._build_spheres(0.028, TRUTH_COLOUR)
        self.actors["truth"] = [actor]
        self._build_cameras()
        self._build_floor()
        for actors in self.actors.values():
            for a in actors:
                self.renderer.AddActor(a)
        self.update_frame()
        self.update_layers()

    def _build_voxels(self) -> None:
        g = self.doc.grid
        X, Y, Z = g.shape
        v = g.voxel_size
        cells = vtkImageData()
        cells.SetDimensions(X + 1, Y + 1, Z + 1)
        cells.SetSpacing(v, v, v)
        cells.SetOrigin(*(np.asarray(g.origin) - v / 2))
        thr = vtkThreshold()
        thr.SetInputData(cells)
        thr.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_CELLS, "occupancy")
        thr.SetLowerThreshold(0.5)
        thr.SetUpperThreshold(255)
        thr.SetThresholdFunction(vtkThreshold.THRESHOLD_BETWEEN)
        surf = vtkDataSetSurfaceFilter()
        surf.SetInputConnection(thr.GetOutputPort())
        cubes = _actor(surf.GetOutputPort(), VOXEL_COLOUR)
        # point data, padded by one empty voxel so that the contour closes at the grid's border
        pts = vtkImageData()
        pts.SetDimensions(X + 2, Y + 2, Z + 2)
        pts.SetSpacing(v, v, v)
        pts.SetOrigin(*(np.asarray(g.origin) - v))
        fe = vtkFlyingEdges3D()
        fe.SetInputData(pts)
        fe.SetValue(0, 0.5)
        fe.ComputeNormalsOn()
        surface = _actor(fe.GetOutputPort(), VOXEL_COLOUR)
        for a in (cubes, surface):
            a.GetProperty().SetSpecular(0.0)
        self._voxel_cubes = (cells, cubes)
        self._voxel_surface = (pts, surface, np.zeros((X + 2, Y + 2, Z + 2), np.uint8))
        self.actors["voxels"] = [cubes, surface]

    def _build_model(self) -> None:
        body = self.doc.body
        actors = []
        for s, seg in enumerate(body.segments):
            colour = part_colour(seg.name, s)
            for shape in seg.shapes:
                if hasattr(shape, "r1"):
                    src = self._unit["cyl"]
                elif hasattr(shape, "sx"):
                    src = self._unit["box"]
                else:
                    src = self._unit["sph"]
                actor = _actor(src.GetOutputPort(), colour)
                actor.GetProperty().SetSpecular(0.2)
                self._part_actors.append((s, shape_matrix(shape), actor))
                actors.append(actor)
        self.actors["model"] = actors

    def _build_spheres(self, radius: float, colour):
        poly = vtkPolyData()
        poly.SetPoints(vtkPoints())
        sphere = vtkSphereSource()
        sphere.SetRadius(radius)
        sphere.SetThetaResolution(12)
        sphere.SetPhiResolution(8)
        mapper = vtkGlyph3DMapper()
        mapper.SetInputData(poly)
        mapper.SetSourceConnection(sphere.GetOutputPort())
        mapper.ScalingOff()
        return poly, _actor(None, colour, mapper)

    def _build_cameras(self) -> None:
        rig = self.doc.rig
        if rig is None:
            return
        w, h = (float(x) for x in rig.size)
        corners = np.array([[0, 0, 1], [w, 0, 1], [w, h, 1], [0, h, 1]], float)
        depth = 0.35
        pts, lines = vtkPoints(), vtkCellArray()
        for c in range(rig.n_cameras):
            centre = -rig.R[c].T @ rig.t[c]
            ray = (np.linalg.inv(rig.K[c]) @ corners.T).T * depth
            world = (rig.R[c].T @ ray.T).T + centre
            i0 = pts.GetNumberOfPoints()
            pts.InsertNextPoint(*centre)
            for p in world:
                pts.InsertNextPoint(*p)
            for a, b in ((0, 1), (0, 2), (0, 3), (0, 4), (1, 2), (2, 3), (3, 4), (4, 1)):
                lines.InsertNextCell(2)
                lines.InsertCellPoint(i0 + a)
                lines.InsertCellPoint(i0 + b)
        poly = vtkPolyData()
        poly.SetPoints(pts)
        poly.SetLines(lines)
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(poly)
        actor = _actor(None, CAMERA_COLOUR, mapper)
        actor.GetProperty().SetLineWidth(2.0)
        actor.GetProperty().LightingOff()
        self.actors["cameras"] = [actor]

    def _build_floor(self) -> None:
        lo, hi = self.doc.grid.bounds()
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        margin = 0.5
        x0, y0 = np.floor(lo[:2] - margin)
        x1, y1 = np.ceil(hi[:2] + margin)
        plane = vtkPlaneSource()
        plane.SetOrigin(x0, y0, 0.0)
        plane.SetPoint1(x1, y0, 0.0)
        plane.SetPoint2(x0, y1, 0.0)
        plane.SetResolution(int(round((x1 - x0) / 0.25)), int(round((y1 - y0) / 0.25)))
        actor = _actor(plane.GetOutputPort(), FLOOR_COLOUR)
        actor.GetProperty().SetRepresentationToWireframe()
        actor.GetProperty().LightingOff()
        self.actors["floor"] = [actor]

    # -- updating -------------------------------------------------------------
    def update_frame(self) -> None:
        """The current frame's voxels, pose and truth joints."""
        if self.doc.grid is None or self._voxel_cubes is None:
            return
        self._update_voxels()
        self.update_pose()

    def _update_voxels(self) -> None:
        occ = self.doc.grid.occupancy
        if self.doc.voxel_style == "cubes":
            cells, _ = self._voxel_cubes
            arr = numpy_support.numpy_to_vtk(
                np.ascontiguousarray(occ.ravel(order="F"), dtype=np.uint8),
                deep=1,
                array_type=vtkUnsignedCharArray().GetDataType(),
            )
            arr.SetName("occupancy")
            cells.GetCellData().SetScalars(arr)
            cells.Modified()
        else:
            pts, _, padded = self._voxel_surface
            padded[1:-1, 1:-1, 1:-1] = occ
            arr = numpy_support.numpy_to_vtk(
                padded.ravel(order="F"), deep=1, array_type=vtkUnsignedCharArray().GetDataType()
            )
            arr.SetName("occupancy")
            pts.GetPointData().SetScalars(arr)
            pts.Modified()

    def update_pose(self) -> None:
        doc = self.doc
        if doc.transforms is None or not self._part_actors:
            return
        for s, M, actor in self._part_actors:
            actor.SetUserMatrix(_vtk_matrix(doc.transforms[s] @ M))
        self._apply_model_colours()
        self._set_points(self._points_poly, doc.points)
        self._set_points(self._truth_poly, doc.truth_joints())

    def pick_segment(self, x: int, y: int):
        """The segment whose part is drawn at display position ``(x, y)`` (VTK pixels), or None.

        A ray cast against the parts only (``vtkCellPicker`` with a pick list), so
        a click goes through the voxels drawn around the model; not the hardware
        selection of ``vtkPropPicker``, which crashes under OSMesa once the window
        was read back (a screenshot).
        """
        from vtkmodules.vtkRenderingCore import vtkCellPicker

        picker = vtkCellPicker()
        picker.SetTolerance(0.0005)
        picker.PickFromListOn()
        for _s, _M, a in self._part_actors:
            picker.AddPickList(a)
        if not picker.Pick(x, y, 0, self.renderer):
            return None
        actor = picker.GetActor()
        for s, _M, a in self._part_actors:
            if a is actor:
                return s
        return None

    def _apply_model_colours(self) -> None:
        """Per-part colours, or red (no overlap) to green (all points on voxels) by each part's fit."""
        doc = self.doc
        scores = doc.part_scores if doc.model_colouring == "fit" else None
        for s, _M, actor in self._part_actors:
            if scores is None or not np.isfinite(scores[s]):
                colour = part_colour(doc.body.segments[s].name, s)
            else:
                f = float(np.clip(scores[s], 0.0, 1.0))
                colour = (0.85 * (1 - f) + 0.2 * f, 0.2 * (1 - f) + 0.8 * f, 0.2 * (1 - f) + 0.3 * f)
            actor.GetProperty().SetColor(*colour)

    @staticmethod
    def _set_points(poly, P) -> None:
        pts = vtkPoints()
        if P is not None:
            P = np.asarray(P, float)
            P = P[np.all(np.isfinite(P), axis=1)]
            pts.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(P), deep=1))
        poly.SetPoints(pts)
        poly.Modified()

    def update_layers(self) -> None:
        """Visibility and opacity of every layer, the voxel style and the model's colouring."""
        doc = self.doc
        self._apply_model_colours()
        for name, actors in self.actors.items():
            state = doc.layer(name)
            for a in actors:
                a.SetVisibility(state.visible)
                a.GetProperty().SetOpacity(state.opacity)
        if self._voxel_cubes is not None:
            shown = doc.layer("voxels").visible
            cubes, surface = self._voxel_cubes[1], self._voxel_surface[1]
            cubes.SetVisibility(shown and doc.voxel_style == "cubes")
            surface.SetVisibility(shown and doc.voxel_style == "surface")
            self._update_voxels()

    # -- camera ---------------------------------------------------------------
    def reset_view(self, axis: str | None = None) -> None:
        """Frame the scene; ``axis`` ``"x"``, ``"y"``, ``"z"`` (or ``"-x"`` ...) looks along that axis."""
        cam = self.renderer.GetActiveCamera()
        if self.doc.grid is not None:
            lo, hi = (np.asarray(b, float) for b in self.doc.grid.bounds())
            centre = (lo + hi) / 2
        else:
            centre = np.zeros(3)
        if axis is None:
            direction, up = np.array([1.0, -1.6, 0.7]), (0, 0, 1)
        else:
            sign = -1.0 if axis.startswith("-") else 1.0
            i = "xyz".index(axis[-1])
            direction = np.zeros(3)
            direction[i] = -sign  # look along +axis: the camera sits on the minus side
            up = (0, 1, 0) if i == 2 else (0, 0, 1)
        cam.SetFocalPoint(*centre)
        cam.SetPosition(*(centre + direction))
        cam.SetViewUp(*up)
        if self.doc.grid is not None:
            self.renderer.ResetCamera(*[v for pair in zip(lo, hi) for v in pair])
        else:
            self.renderer.ResetCamera()
        cam.Zoom(1.45)
        self.renderer.ResetCameraClippingRange()
