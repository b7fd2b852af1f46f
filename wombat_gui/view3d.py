"""The 3-D view: a :class:`~wombat_gui.scene3d.Scene3D` in a Qt VTK widget.

Orbit / pan / zoom with the standard trackball camera (left / middle or
shift-left / wheel or right drag). VTK's own single-key commands (``q``/``e``
quit, ``w``/``s`` wireframe, ...) are switched off: the workbench's shortcuts
belong to the main window.

An axes triad (x red, y green, z blue; a ``vtkOrientationMarkerWidget`` in the
bottom-left corner, turning with the camera) and the legend of the colours in
use (top left; :meth:`View3D.legend_entries`) are drawn into the render window
itself, so that captures and screenshots show them.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QTimer, Signal
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QVBoxLayout, QWidget
from vtkmodules.qt.QVTKRenderWindowInteractor import QVTKRenderWindowInteractor
from vtkmodules.util import numpy_support
from vtkmodules.vtkInteractionStyle import vtkInteractorStyleTrackballCamera
from vtkmodules.vtkInteractionWidgets import vtkOrientationMarkerWidget
from vtkmodules.vtkRenderingAnnotation import vtkAxesActor
from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

from wombat_gui.scene3d import Scene3D
from wombat_gui.turns import TURNS

#: render windows that draw in software (OSMesa): drawn without multisampling
SOFTWARE_WINDOWS = ("vtkOSOpenGLRenderWindow",)


def capture_window(render_window) -> np.ndarray:
    """Render ``render_window`` and read it back as an ``(H, W, 3)`` uint8 array, top row first
    (``vtkWindowToImageFilter``: ``QWidget.grab()`` of a VTK widget returns garbage)."""
    render_window.Render()
    f = vtkWindowToImageFilter()
    f.SetInput(render_window)
    f.SetInputBufferTypeToRGB()
    f.ReadFrontBufferOff()
    f.Update()
    img = f.GetOutput()
    w, h, _ = img.GetDimensions()
    a = numpy_support.vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)
    return np.ascontiguousarray(a[::-1, :, :3])


def rgb_image(a: np.ndarray) -> QImage:
    """A ``QImage`` copy of an ``(H, W, 3)`` uint8 array."""
    h, w, _ = a.shape
    return QImage(a.data, w, h, 3 * w, QImage.Format.Format_RGB888).copy()


class View3D(QWidget):
    """The document's 3-D scene; redraws on the document's events.

    A click (press and release without dragging) on a part of the model emits
    ``part_clicked(segment index)``.
    """

    part_clicked = Signal(int)

    def __init__(self, document, parent=None):
        super().__init__(parent)
        self.doc = document
        self.scene = Scene3D(document)
        self._render_pending = False
        self.vtk_widget = QVTKRenderWindowInteractor(self)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.vtk_widget)
        self.render_window = self.vtk_widget.GetRenderWindow()
        if self.render_window.GetClassName() in SOFTWARE_WINDOWS:
            self.render_window.SetMultiSamples(0)  # 4x multisampling doubles a software render's time
        self.render_window.AddRenderer(self.scene.renderer)
        style = vtkInteractorStyleTrackballCamera()
        style.AddObserver("CharEvent", lambda *_: None)  # no VTK single-key commands
        style.AddObserver("LeftButtonPressEvent", self._on_press, 1.0)
        style.AddObserver("LeftButtonReleaseEvent", self._on_release, 1.0)
        self._press = None
        self.interactor = self.render_window.GetInteractor()
        self.interactor.SetInteractorStyle(style)
        self.interactor.Initialize()
        self.triad = self._make_triad()
        document.project_changed.connect(self._on_project)
        document.frame_changed.connect(self._on_frame)
        document.pose_changed.connect(self._on_pose)
        document.layer_changed.connect(self._on_layer)
        if document.project is not None:
            self._on_project()

    def _make_triad(self) -> vtkOrientationMarkerWidget:
        axes = vtkAxesActor()
        axes.SetShaftTypeToCylinder()
        axes.SetTotalLength(1.0, 1.0, 1.0)
        for caption in (axes.GetXAxisCaptionActor2D(), axes.GetYAxisCaptionActor2D(), axes.GetZAxisCaptionActor2D()):
            caption.GetCaptionTextProperty().SetFontSize(14)
            caption.GetCaptionTextProperty().ShadowOff()
        widget = vtkOrientationMarkerWidget()
        widget.SetOrientationMarker(axes)
        widget.SetInteractor(self.interactor)
        widget.SetDefaultRenderer(self.scene.renderer)
        widget.SetViewport(0.0, 0.0, 0.14, 0.24)
        widget.SetEnabled(1)
        widget.InteractiveOff()
        return widget

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self.scene.set_view_size(self.vtk_widget.width(), self.vtk_widget.height())

    # -- overlays ---------------------------------------------------------------
    @property
    def legend_visible(self) -> bool:
        return self.scene.legend_visible

    @property
    def triad_visible(self) -> bool:
        return bool(self.triad.GetEnabled())

    def set_legend_visible(self, visible: bool) -> None:
        """Show or hide the legend of the colours (top left; on by default)."""
        self.scene.set_legend_visible(visible)
        self.render()

    def set_triad_visible(self, visible: bool) -> None:
        """Show or hide the axes triad (bottom left; on by default)."""
        self.triad.SetEnabled(1 if visible else 0)
        if visible:
            self.triad.InteractiveOff()
        self.render()

    def legend_entries(self, shown_only: bool = True) -> list[tuple[str, tuple[float, float, float]]]:
        """The legend's rows ``(label, rgb)`` for the model colouring and the layers in use (every
        part by name; ``shown_only=False``: for every layer)."""
        return self.scene.legend_entries(shown_only)

    # -- picking ----------------------------------------------------------------
    def _on_press(self, style, _event) -> None:
        self._press = self.interactor.GetEventPosition()
        style.OnLeftButtonDown()

    def _on_release(self, style, _event) -> None:
        style.OnLeftButtonUp()
        pos = self.interactor.GetEventPosition()
        if self._press is not None and abs(pos[0] - self._press[0]) + abs(pos[1] - self._press[1]) <= 3:
            s = self.scene.pick_segment(*pos)
            if s is not None:
                self.part_clicked.emit(s)
        self._press = None

    # -- document events ------------------------------------------------------
    def _on_project(self) -> None:
        self.scene.rebuild()
        self.scene.reset_view()
        self.render()

    def _on_frame(self, _k: int) -> None:
        self.scene.update_frame(pose=False)  # the pose came with the pose event the frame change emitted
        self.render()

    def _on_pose(self) -> None:
        self.scene.update_pose()
        self.render()

    def _on_layer(self, _name: str) -> None:
        self.scene.update_layers()
        self.render()

    # -- actions --------------------------------------------------------------
    #: ms between a change and its redraw: 0 draws in the next event-loop turn; while a run is followed
    #: the window sets a few ms, so that input is handled between taking in a frame and drawing it
    render_delay_ms = 0

    @property
    def render_pending(self) -> bool:
        """A redraw has been asked for and not yet drawn."""
        return self._render_pending

    def render(self) -> None:
        """Ask for a redraw; the changes of one event-loop turn (frame, pose, layers) draw once."""
        if not self._render_pending:
            self._render_pending = True
            # no call once the view is gone; the render in a turn of the event loop of its own (TURNS), not in
            # the one where the plots redraw or a followed run's frame is taken in
            QTimer.singleShot(self.render_delay_ms, self, lambda: TURNS.call(self, self._render_due))

    def _render_due(self) -> None:
        if self._render_pending:  # not drawn meanwhile by render_now
            self.render_now()

    def render_now(self) -> None:
        """Draw now (a redraw asked for and not yet drawn is then dropped)."""
        self._render_pending = False
        if self.vtk_widget.isVisible():
            self.render_window.Render()

    def reset_view(self, axis: str | None = None) -> None:
        self.scene.reset_view(axis)
        self.render()

    def capture(self) -> np.ndarray:
        """The rendered view as an ``(H, W, 3)`` uint8 array, top row first."""
        return capture_window(self.render_window)

    def capture_image(self) -> QImage:
        return rgb_image(self.capture())

    def close_vtk(self) -> None:
        self.triad.SetEnabled(0)
        self.vtk_widget.close()
