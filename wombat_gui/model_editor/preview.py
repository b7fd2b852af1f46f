"""The live 3-D preview of the draft: at rest or in a test pose, with its rasterised voxels.

The preview follows the session: a new draft is drawn at once (parts rebuilt,
posed, voxels rasterised when shown), the selected segment is highlighted,
and a click on a part selects its segment. The test pose is set with sliders
for the selected segment's free DOFs (within their limits); it is a view
setting, not part of the model (no undo step, no unsaved mark), and it is kept
per DOF name while the model changes.
"""

from __future__ import annotations

import math
import time

import numpy as np
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QImage
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QVBoxLayout,
    QWidget,
)
from vtkmodules.qt.QVTKRenderWindowInteractor import QVTKRenderWindowInteractor
from vtkmodules.vtkInteractionStyle import vtkInteractorStyleTrackballCamera

from core.model.kinematics import forward_kinematics
from core.model.shapes import rasterise_body
from wombat_gui.model_editor.preview_scene import PreviewScene
from wombat_gui.view3d import capture_window, rgb_image

SHOW_CHOICES = ("model", "voxels", "model + voxels")
SLIDER_STEPS = 10  # per degree, or per centimetre for translations


class PreviewPanel(QWidget):
    """The preview's VTK view, its display choices and the test-pose sliders."""

    def __init__(self, session, parent=None):
        super().__init__(parent)
        self.session = session
        self.scene = PreviewScene()
        self.pose: dict[str, float] = {}
        self.body = None
        self.last_update_ms = math.nan
        self._render_pending = False
        self._fresh = True
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        bar = QHBoxLayout()
        bar.addWidget(QLabel("Show"))
        self.show_box = QComboBox()
        self.show_box.addItems(SHOW_CHOICES)
        self.show_box.setToolTip("the model's shapes, its rasterised voxels (as the tracker sees it), or both")
        self.show_box.currentIndexChanged.connect(lambda _i: self.update_view())
        bar.addWidget(self.show_box)
        bar.addWidget(QLabel("voxel size"))
        self.voxel_size = QDoubleSpinBox()
        self.voxel_size.setRange(0.005, 0.2)
        self.voxel_size.setDecimals(3)
        self.voxel_size.setSingleStep(0.005)
        self.voxel_size.setSuffix(" m")
        self.voxel_size.setValue(0.02)
        self.voxel_size.setKeyboardTracking(False)
        self.voxel_size.valueChanged.connect(lambda _v: self.update_view())
        bar.addWidget(self.voxel_size)
        bar.addStretch(1)
        self.reset_button = QPushButton("Reset view")
        self.reset_button.clicked.connect(self.reset_view)
        bar.addWidget(self.reset_button)
        lay.addLayout(bar)
        self.vtk_widget = QVTKRenderWindowInteractor(self)
        self.vtk_widget.setMinimumSize(320, 320)
        lay.addWidget(self.vtk_widget, 1)
        self.render_window = self.vtk_widget.GetRenderWindow()
        self.render_window.AddRenderer(self.scene.renderer)
        style = vtkInteractorStyleTrackballCamera()
        style.AddObserver("CharEvent", lambda *_: None)  # no VTK single-key commands
        style.AddObserver("LeftButtonPressEvent", self._on_press, 1.0)
        style.AddObserver("LeftButtonReleaseEvent", self._on_release, 1.0)
        self._press = None
        self.interactor = self.render_window.GetInteractor()
        self.interactor.SetInteractorStyle(style)
        self.interactor.Initialize()
        self.info = QLabel()
        self.info.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lay.addWidget(self.info)
        self.pose_box = QGroupBox("Test pose of the selected joint")
        self.pose_layout = QGridLayout(self.pose_box)
        self.rest_button = QPushButton("Rest pose")
        self.rest_button.setToolTip("every DOF back to 0 (within its limits)")
        self.rest_button.clicked.connect(self.rest_pose)
        lay.addWidget(self.pose_box)
        self.sliders: dict[str, QSlider] = {}
        session.draft_changed.connect(self.update_view)
        session.selection_changed.connect(self._on_selection)
        self.scene.reset_view()
        self.update_view()
        self._build_sliders()

    # -- following the session -------------------------------------------------------
    def update_view(self) -> None:
        """Draw the session's draft in the test pose (rebuilds the parts when the body changed)."""
        t0 = time.perf_counter()
        body = self.session.body()
        rebuilt = body != self.body or body is None
        if rebuilt:
            self.body = body
            self.scene.set_body(body)
        show = self.show_box.currentText()
        model, voxels = show != "voxels", show != "model"
        n_vox = 0
        if body is not None:
            T, P = forward_kinematics(body, self.state())
            self.scene.set_pose(T, P)
            if voxels:
                r = rasterise_body(body, float(self.voxel_size.value()))
                self.scene.set_voxels(r.posed(T), r.segment, r.voxel_size)
                n_vox = len(r.points)
            else:
                self.scene.set_voxels(None, None, float(self.voxel_size.value()))
        self.scene.set_visibility(model, voxels)
        self.scene.set_selected(self._selected_index())
        if rebuilt:
            self._build_sliders()
        if body is not None and self._fresh:
            self._fresh = False
            self.scene.reset_view()
        self.last_update_ms = (time.perf_counter() - t0) * 1000.0
        if body is None:
            self.info.setText("empty model: add a root segment (Add root, or the Insert key)")
        else:
            vox = f" · {n_vox} voxels at {self.voxel_size.value() * 100:g} cm" if voxels else ""
            self.info.setText(
                f"{body.n_segments} segments · {body.n_dofs} DOFs · {body.n_points} points{vox}"
                f" · updated in {self.last_update_ms:.0f} ms"
            )
        self.render()

    def state(self) -> np.ndarray:
        """The test pose as a state vector of the current body (rest where no slider was moved)."""
        body = self.body
        q = body.rest_state()
        for i, name in enumerate(body.dof_names):
            if name in self.pose:
                q[i] = self.pose[name]
        return body.clip(q)

    def _selected_index(self) -> int | None:
        name = self.session.selected
        if self.body is None or name is None or name not in self.body.segment_names:
            return None
        return self.body.segment_index(name)

    def _on_selection(self, _name: str) -> None:
        self.scene.set_selected(self._selected_index())
        self._build_sliders()
        self.render()

    # -- test pose -------------------------------------------------------------------------
    def _build_sliders(self) -> None:
        while self.pose_layout.count():
            w = self.pose_layout.takeAt(0).widget()
            if w is not None and w is not self.rest_button:
                w.hide()
                w.deleteLater()
        self.sliders = {}
        body, s = self.body, self._selected_index()
        row = 0
        if body is not None and s is not None:
            q = self.state()
            for i in np.flatnonzero(body.dof_segment == s):
                name = body.dof_names[int(i)]
                rot = body.dof_axis[i] >= 3
                scale = (180.0 / math.pi if rot else 100.0) * SLIDER_STEPS
                slider = QSlider(Qt.Orientation.Horizontal)
                slider.setRange(round(body.lower[i] * scale), round(body.upper[i] * scale))
                slider.setValue(round(q[i] * scale))
                label = QLabel()
                label.setMinimumWidth(64)
                slider.valueChanged.connect(lambda v, n=name, sc=scale, lb=label, r=rot: self._slide(n, v / sc, lb, r))
                self._show_value(label, q[i], rot)
                self.pose_layout.addWidget(QLabel(name.rsplit(".", 1)[1]), row, 0)
                self.pose_layout.addWidget(slider, row, 1)
                self.pose_layout.addWidget(label, row, 2)
                self.sliders[name] = slider
                row += 1
        if not self.sliders:
            self.pose_layout.addWidget(
                QLabel("<i>the selected segment has no free DOF</i>" if s is not None else "<i>select a segment</i>"),
                row,
                0,
                1,
                3,
            )
            row += 1
        self.pose_layout.addWidget(self.rest_button, row, 0, 1, 3)

    @staticmethod
    def _show_value(label: QLabel, value: float, rotation: bool) -> None:
        label.setText(f"{math.degrees(value):.1f}°" if rotation else f"{value:.2f} m")

    def _slide(self, name: str, value: float, label: QLabel, rotation: bool) -> None:
        self.pose[name] = value
        self._show_value(label, value, rotation)
        self.update_view()

    def set_pose(self, name: str, value: float) -> None:
        """Set DOF ``name`` of the test pose (radians or metres)."""
        self.pose[name] = float(value)
        self.update_view()
        self._build_sliders()

    def rest_pose(self) -> None:
        self.pose.clear()
        self.update_view()
        self._build_sliders()

    # -- picking ---------------------------------------------------------------------------
    def _on_press(self, style, _event) -> None:
        self._press = self.interactor.GetEventPosition()
        style.OnLeftButtonDown()

    def _on_release(self, style, _event) -> None:
        style.OnLeftButtonUp()
        pos = self.interactor.GetEventPosition()
        if self._press is not None and abs(pos[0] - self._press[0]) + abs(pos[1] - self._press[1]) <= 3:
            self.click(*pos)
        self._press = None

    def click(self, x: int, y: int) -> str | None:
        """Select the segment drawn at VTK display position ``(x, y)``; its name, or None."""
        s = self.scene.pick_segment(x, y)
        if s is None or self.body is None:
            return None
        name = self.body.segment_names[s]
        self.session.select(name)
        return name

    # -- drawing ---------------------------------------------------------------------------
    def render(self) -> None:
        """Ask for a redraw; the changes of one event-loop turn draw once."""
        if not self._render_pending:
            self._render_pending = True
            QTimer.singleShot(0, self, self.render_now)  # with a context: no call once the panel is gone

    def render_now(self) -> None:
        self._render_pending = False
        if self.vtk_widget.isVisible():
            self.render_window.Render()

    def reset_view(self) -> None:
        self.scene.reset_view()
        self.render()

    def capture(self) -> np.ndarray:
        """The rendered view as an ``(H, W, 3)`` uint8 array, top row first."""
        return capture_window(self.render_window)

    def capture_image(self) -> QImage:
        return rgb_image(self.capture())

    def close_vtk(self) -> None:
        self.vtk_widget.close()
