"""The VTK scene of the 3-D view: one small pipeline per layer of :data:`core.app.document.LAYERS`.

No Qt here: :class:`Scene3D` owns a ``vtkRenderer`` and updates its actors from a
:class:`core.app.document.Document` (frame, pose, layer flags). The Qt widget
(:mod:`wombat_gui.view3d`) puts the renderer in a window and forwards the events.

Voxels: for the "cubes" style the faces of occupied voxels that touch an empty
one are built in numpy (:func:`exposed_faces`) straight into the points, normals
and cells of one ``vtkPolyData`` (a VTK threshold and surface filter over the
whole grid took most of a frame change); for the "surface" style
``vtkFlyingEdges3D`` contours the occupancy as point data at 0.5. Only the
shown style is updated, and only while the voxels are shown. Changing frames
swaps arrays: no actor is rebuilt. The model's parts are unit sources
(cylinder, sphere, cube), each placed by a user matrix ``T_segment · placement ·
shape scaling``; the evaluation points and truth joints are spheres glyphed on
the CPU (a handful of points: cheaper to draw than an instancing mapper).

The legend (:meth:`Scene3D.legend_entries`, drawn by a ``vtkLegendBoxActor`` in
the top-left corner) explains the colours in use: the parts or the fit, the
points, the truth joints, the voxels and the cameras, for the layers shown.
"""

from __future__ import annotations

import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import vtkPoints, vtkUnsignedCharArray
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkImageData, vtkPolyData
from vtkmodules.vtkCommonMath import vtkMatrix4x4
from vtkmodules.vtkFiltersCore import vtkFlyingEdges3D, vtkGlyph3D
from vtkmodules.vtkFiltersSources import vtkCubeSource, vtkCylinderSource, vtkPlaneSource, vtkSphereSource
from vtkmodules.vtkRenderingAnnotation import vtkLegendBoxActor
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper, vtkRenderer

import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL back end)

#: Colours (RGB in [0, 1]).
BACKGROUND = (0.11, 0.12, 0.14)
VOXEL_COLOUR = (0.6, 0.72, 0.95)
POINT_COLOUR = (1.0, 0.95, 0.2)
TRUTH_COLOUR = (0.1, 0.9, 0.3)
CAMERA_COLOUR = (0.9, 0.55, 0.15)
FLOOR_COLOUR = (0.45, 0.45, 0.48)
NOTE_COLOUR = (0.7, 0.7, 0.72)
#: sphere radii (m) of the evaluation points and the truth joints
POINT_RADIUS = 0.018
TRUTH_RADIUS = 0.028
#: the part rows the legend overlay lists at most; more parts are summed up by side
LEGEND_PART_ROWS = 8
#: the legend's row height and (average) character width, pixels
LEGEND_ROW_PX = 15
LEGEND_CHAR_PX = 5.6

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


def fit_colour(f: float) -> tuple[float, float, float]:
    """The colour of a part whose fit (share of its points on voxels) is ``f``: red at 0 to green at 1."""
    f = float(np.clip(f, 0.0, 1.0))
    return (0.85 * (1 - f) + 0.2 * f, 0.2 * (1 - f) + 0.8 * f, 0.2 * (1 - f) + 0.3 * f)


#: the four corners of a face, in the two axes across it, counter-clockwise seen from outside on the + side
_QUAD = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])


def exposed_faces(occupancy, origin, voxel_size: float):
    """The faces of the occupied voxels that touch an empty voxel (or the grid's border).

    Returns ``points (4F, 3) float32`` (four corners a face, in metres; voxel
    centres are ``origin + i * voxel_size``) and ``normals (4F, 3) float32``
    (outward, the same at a face's four corners).
    """
    occ = np.asarray(occupancy, dtype=bool)
    xz = occ.any(axis=1)
    xs, zs = np.flatnonzero(xz.any(axis=1)), np.flatnonzero(xz.any(axis=0))
    if not len(xs):
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32)
    ys = np.flatnonzero(occ[xs[0] : xs[-1] + 1].any(axis=(0, 2)))
    lo = np.array([xs[0], ys[0], zs[0]])
    box = occ[xs[0] : xs[-1] + 1, ys[0] : ys[-1] + 1, zs[0] : zs[-1] + 1]  # the occupied voxels' bounding box
    padded = np.pad(box, 1)
    flat = padded.ravel()
    at = np.flatnonzero(flat)  # the occupied voxels; their neighbours looked up by flat offsets
    shape = np.array(padded.shape)
    stride = (shape[1] * shape[2], shape[2], 1)
    origin = np.asarray(origin, np.float32) + (lo - 1).astype(np.float32) * np.float32(voxel_size)
    pts, nrm = [], []
    for axis in range(3):
        b, c = [a for a in range(3) if a != axis]
        for sign in (1, -1):
            open_ = at[~flat[at + sign * stride[axis]]]
            if not len(open_):
                continue
            idx = np.stack(np.unravel_index(open_, padded.shape), axis=1).astype(np.float32)
            # counter-clockwise seen from outside: e_b x e_c is +e_axis except for the y axis (x, z)
            quad = _QUAD if (sign > 0) != (axis == 1) else _QUAD[::-1]
            corner = np.zeros((4, 3), np.float32)
            corner[:, axis] = 0.5 * sign
            corner[:, b], corner[:, c] = quad[:, 0], quad[:, 1]
            pts.append((idx[:, None, :] + corner[None]).reshape(-1, 3))
            n = np.zeros(3, np.float32)
            n[axis] = sign
            nrm.append(np.broadcast_to(n, (4 * len(idx), 3)))
    if not pts:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32)
    P = np.concatenate(pts) * np.float32(voxel_size) + origin
    return np.ascontiguousarray(P, np.float32), np.ascontiguousarray(np.concatenate(nrm), np.float32)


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


def _disc(rgb) -> vtkPolyData:
    """A filled disc coloured ``rgb`` (cell scalars), a legend row's symbol."""
    from vtkmodules.vtkFiltersSources import vtkRegularPolygonSource

    src = vtkRegularPolygonSource()
    src.SetNumberOfSides(16)
    src.SetRadius(1.0)
    src.Update()
    disc = vtkPolyData()
    disc.DeepCopy(src.GetOutput())
    colours = vtkUnsignedCharArray()
    colours.SetNumberOfComponents(3)
    for _ in range(disc.GetNumberOfCells()):
        colours.InsertNextTuple3(*(round(255 * float(c)) for c in rgb))
    disc.GetCellData().SetScalars(colours)
    return disc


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
        self._voxels_shown = None
        self._drawn_voxels = 0
        self.legend = vtkLegendBoxActor()
        self.legend.SetBorder(False)
        self.legend.SetPadding(3)
        self.legend.UseBackgroundOn()
        self.legend.SetBackgroundColor(*BACKGROUND)
        self.legend.SetBackgroundOpacity(0.75)
        self.legend.GetEntryTextProperty().SetFontSize(12)
        self.legend.GetEntryTextProperty().SetColor(0.9, 0.9, 0.9)
        self.legend.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
        self.legend.GetPosition2Coordinate().SetCoordinateSystemToNormalizedViewport()
        self.legend.SetPickable(False)
        self.legend_visible = True
        self.view_size = (640, 400)
        self.rebuild()

    # -- building -------------------------------------------------------------
    def rebuild(self) -> None:
        """Build every layer anew (a project was opened or closed)."""
        self.renderer.RemoveAllViewProps()
        for name in self.actors:
            self.actors[name] = []
        self._part_actors = []
        self._voxel_cubes = self._voxel_surface = self._voxels_shown = None
        self._points_poly = self._truth_poly = None
        self.renderer.AddViewProp(self.legend)
        doc = self.doc
        if doc.project is None or doc.grid is None:
            self._update_legend()
            return
        self._build_voxels()
        self._build_model()
        self._points_poly, actor = self._build_spheres(POINT_RADIUS, POINT_COLOUR)
        self.actors["points"] = [actor]
        self._truth_poly, actor = self._build_spheres(TRUTH_RADIUS, TRUTH_COLOUR)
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
        faces = vtkPolyData()
        faces.SetPoints(vtkPoints())
        faces.SetPolys(vtkCellArray())
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(faces)
        cubes = _actor(None, VOXEL_COLOUR, mapper)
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
        self._voxel_cubes = (faces, cubes)
        self._voxel_surface = (pts, surface, np.zeros((X + 2, Y + 2, Z + 2), np.uint8))
        self._voxels_shown = None  # (grid, style) last put into the pipeline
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
        glyph = vtkGlyph3D()
        glyph.SetInputData(poly)
        glyph.SetSourceConnection(sphere.GetOutputPort())
        glyph.ScalingOff()
        glyph.OrientOff()
        return poly, _actor(glyph.GetOutputPort(), colour)

    def _build_cameras(self) -> None:
        rig = self.doc.rig
        if rig is None:
            return
        depth = 0.35
        pts, lines = vtkPoints(), vtkCellArray()
        for c in range(rig.n_cameras):
            w, h = (float(x) for x in rig.sizes[c])  # cameras may differ in image size
            corners = np.array([[0, 0, 1], [w, 0, 1], [w, h, 1], [0, h, 1]], float)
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
    def update_frame(self, pose: bool = True) -> None:
        """The current frame's voxels and truth joints, and with ``pose`` the shown pose (the view leaves
        that to the pose event, which a frame change emits too)."""
        if self.doc.grid is None or self._voxel_cubes is None:
            return
        self._update_voxels()
        self._set_points(self._truth_poly, self.doc.truth_joints(), "truth")
        if pose:
            self.update_pose()

    def _update_voxels(self, force: bool = False) -> None:
        """Put the current grid into the shown style's pipeline (nothing while the voxels are hidden)."""
        doc = self.doc
        if not doc.layer("voxels").visible:
            return
        g = doc.grid
        last = self._voxels_shown
        if not force and last is not None and last[0] is g and last[1] == doc.voxel_style:
            return
        self._voxels_shown = (g, doc.voxel_style)
        if doc.voxel_style == "cubes":
            faces, _ = self._voxel_cubes
            P, N = exposed_faces(g.occupancy, g.origin, g.voxel_size)
            points = vtkPoints()
            points.SetData(numpy_support.numpy_to_vtk(P, deep=1))
            normals = numpy_support.numpy_to_vtk(N, deep=1)
            normals.SetName("Normals")
            cells = vtkCellArray()
            n = len(P) // 4
            cells.SetData(
                numpy_support.numpy_to_vtkIdTypeArray(np.arange(0, 4 * n + 1, 4, dtype=np.int64), deep=1),
                numpy_support.numpy_to_vtkIdTypeArray(np.arange(4 * n, dtype=np.int64), deep=1),
            )
            faces.SetPoints(points)
            faces.GetPointData().SetNormals(normals)
            faces.SetPolys(cells)
            faces.Modified()
            self._drawn_voxels = int(g.count)
        else:
            pts, _, padded = self._voxel_surface
            padded[1:-1, 1:-1, 1:-1] = g.occupancy
            arr = numpy_support.numpy_to_vtk(
                padded.ravel(order="F"), deep=1, array_type=vtkUnsignedCharArray().GetDataType()
            )
            arr.SetName("occupancy")
            pts.GetPointData().SetScalars(arr)
            pts.Modified()
            self._drawn_voxels = int(g.count)

    @property
    def drawn_voxels(self) -> int:
        """The occupied voxels of the grid last put into the voxel pipeline (what the next render draws;
        0 before any)."""
        return self._drawn_voxels if self._voxels_shown is not None else 0

    def update_pose(self) -> None:
        """The shown pose: the parts' matrices and colours and the evaluation points."""
        doc = self.doc
        if doc.transforms is None or not self._part_actors:
            return
        if doc.layer("model").visible:
            T = doc.transforms
            for s, M, actor in self._part_actors:
                m = actor.GetUserMatrix()
                if m is None:
                    actor.SetUserMatrix(_vtk_matrix(T[s] @ M))
                else:
                    m.DeepCopy((T[s] @ M).ravel().tolist())
                    actor.Modified()
            self._apply_model_colours()
        self._set_points(self._points_poly, doc.points, "points")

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
                colour = fit_colour(scores[s])
            actor.GetProperty().SetColor(*colour)

    def _set_points(self, poly, P, layer: str) -> None:
        """Glyph the points ``P`` (rows with NaN left out) while ``layer`` is shown."""
        if poly is None or not self.doc.layer(layer).visible:
            return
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
            self.update_frame()  # the layers shown again catch up with the frame and the pose
        self._update_legend()

    # -- legend ---------------------------------------------------------------
    def legend_entries(self, shown_only: bool = True) -> list[tuple[str, tuple[float, float, float]]]:
        """The legend's rows ``(label, rgb)``: the model's colouring in use (its parts, or the fit from
        red to green), then the evaluation points, truth joints, voxels and cameras; with
        ``shown_only`` only for the layers shown (all of them otherwise)."""
        doc = self.doc
        rows: list[tuple[str, tuple[float, float, float]]] = []
        if doc.body is None:
            return rows

        def shown(layer: str) -> bool:
            return not shown_only or doc.layer(layer).visible

        if shown("model"):
            if doc.model_colouring == "fit":
                rows += [
                    ("fit 0: no point of the part on voxels", fit_colour(0.0)),
                    ("fit 0.5: half of its points on voxels", fit_colour(0.5)),
                    ("fit 1: all of its points on voxels", fit_colour(1.0)),
                ]
            else:
                rows += [(seg.name, tuple(part_colour(seg.name, s))) for s, seg in enumerate(doc.body.segments)]
        if shown("points"):
            rows.append((f"evaluation points of the model (spheres of {POINT_RADIUS * 100:g} cm)", POINT_COLOUR))
        if shown("truth") and doc.truth is not None:
            rows.append((f"truth joints (spheres of {TRUTH_RADIUS * 100:g} cm)", TRUTH_COLOUR))
        if shown("voxels"):
            rows.append((f"voxels ({doc.voxel_style})", VOXEL_COLOUR))
        if shown("cameras") and doc.rig is not None:
            rows.append(("cameras", CAMERA_COLOUR))
        return rows

    def legend_overlay_entries(self) -> list[tuple[str, tuple[float, float, float]]]:
        """The rows the overlay draws: :meth:`legend_entries`, with more than :data:`LEGEND_PART_ROWS`
        parts summed up as trunk / left side / right side and a note."""
        rows = self.legend_entries()
        doc = self.doc
        if doc.body is None or doc.model_colouring == "fit" or not doc.layer("model").visible:
            return rows
        n = doc.body.n_segments
        if n <= LEGEND_PART_ROWS:
            return rows
        names = [seg.name for seg in doc.body.segments]
        summary = [
            ("parts: trunk and head (yellows)", part_colour("thorax", 0)),
            ("parts: subject's left (reds)", _LEFT[0]),
            ("parts: subject's right (blues)", _RIGHT[0]),
        ]
        others = [nm for nm in names if nm not in _PART_COLOURS and not nm.endswith(("_l", "_r"))]
        if others:
            summary.append((f"{len(others)} other parts (hues)", part_colour(others[0], names.index(others[0]))))
        summary.append((f"({n} parts: Help > Legend lists each)", NOTE_COLOUR))
        return summary + rows[n:]

    def set_legend_visible(self, visible: bool) -> None:
        self.legend_visible = bool(visible)
        self._update_legend()

    def _update_legend(self) -> None:
        rows = self.legend_overlay_entries() if self.legend_visible else []
        legend = self.legend
        legend.SetNumberOfEntries(len(rows))
        for i, (label, rgb) in enumerate(rows):
            # text and symbol in the row's colour (a negative colour draws the text near black under OSMesa)
            legend.SetEntry(i, _disc(rgb), "  " + label, tuple(float(c) for c in rgb))
        legend.SetVisibility(bool(rows))
        # the box's size in pixels (the text is scaled to fill it), as a share of the view
        W, H = (max(1, int(v)) for v in self.view_size)
        height = min(0.9, (LEGEND_ROW_PX * len(rows) + 8) / H)
        width = min(0.6, (LEGEND_CHAR_PX * max((len(r[0]) + 1 for r in rows), default=0) + 28) / W)
        legend.GetPositionCoordinate().SetValue(0.005, 0.995 - height)
        legend.GetPosition2Coordinate().SetValue(width, height)

    def set_view_size(self, width: int, height: int) -> None:
        """The view's size in pixels: the legend keeps its size in pixels."""
        if (int(width), int(height)) != tuple(self.view_size):
            self.view_size = (int(width), int(height))
            self._update_legend()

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
