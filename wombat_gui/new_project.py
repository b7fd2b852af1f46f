"""File > New: the dialog that says what a new project is, and the scene it may make from motion capture.

The dialog asks what ``wombat project new`` and ``wombat scene from-mocap`` take: the project's name and
folder, its parameter preset, and its volumes — an existing scene folder or volume file, or a scene to make
from a motion-capture file (BVH, ASF/AMC, C3D or truth ``.npz``) with the options of ``scene from-mocap``.
:meth:`NewProjectDialog.values` gives a plain dict (:func:`check_choice` checks one, as the window does
before it builds anything); :class:`SceneBuilder` makes the scene in a worker thread with progress and
cancel.
"""

from __future__ import annotations

import re
from pathlib import Path

from PySide6.QtCore import QThread, Signal
from PySide6.QtWidgets import (
    QButtonGroup,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QRadioButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

#: The presets a new project may start from, the first the default (as ``project new`` gives).
PRESETS = ("wombat", "thesis")

#: The ``scene from-mocap`` options the dialog offers, with their defaults (the command line's).
MOCAP_DEFAULTS = {"fps": 30.0, "start": 0, "frames": 0, "voxel": 0.02, "cameras": 8, "noise": 0.0, "seed": 0}

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 _.-]*$")


def project_file(folder, name) -> Path:
    """The project file ``FOLDER/NAME.wombat.json``."""
    return Path(folder) / f"{name}.wombat.json"


def check_choice(choice: dict) -> list[str]:
    """What is wrong with a New dialog's ``choice`` (empty: it can be made), each a sentence naming the field."""
    problems = []
    name, folder = str(choice.get("name", "")).strip(), str(choice.get("folder", "")).strip()
    if not name:
        problems.append("Name: give the project a name.")
    elif not _NAME.match(name) or name.endswith("."):
        problems.append(f"Name: {name!r} may hold letters, digits, spaces, '_', '-' and '.' only.")
    if not folder:
        problems.append("Folder: choose where the project is kept.")
    elif Path(folder).exists() and not Path(folder).is_dir():
        problems.append(f"Folder: {folder} is a file, not a folder.")
    elif name and not problems and project_file(folder, name).exists():
        problems.append(f"Name: {project_file(folder, name)} exists already; choose another name.")
    if choice.get("preset") not in PRESETS:
        problems.append(f"Preset: one of {', '.join(PRESETS)}.")
    if choice.get("mocap"):
        m = choice["mocap"]
        if not Path(m.get("file", "")).is_file():
            problems.append(f"Motion capture: {m.get('file') or '(none)'} is not a file.")
        scene = Path(m.get("scene", ""))
        if not str(m.get("scene", "")).strip():
            problems.append("Scene folder: say where the scene is written.")
        elif scene.exists() and (not scene.is_dir() or any(scene.iterdir())):
            problems.append(f"Scene folder: {scene} is not empty; choose a new folder (nothing is overwritten).")
    else:
        volumes = str(choice.get("volumes") or "").strip()
        if not volumes:
            problems.append("Volumes: choose a scene folder or a volume file (.h5, .npz).")
        elif not Path(volumes).exists():
            problems.append(f"Volumes: {volumes} does not exist.")
    for key in ("model", "truth"):
        value = choice.get(key)
        if value and not Path(value).is_file():
            problems.append(f"{key.capitalize()}: {value} is not a file.")
    return problems


class NewProjectDialog(QDialog):
    """Name, folder and preset of a new project, and its volumes: chosen, or made from motion capture."""

    def __init__(self, parent=None, folder: str = ""):
        super().__init__(parent)
        self.setWindowTitle("New project")
        self.folder = folder
        lay = QVBoxLayout(self)
        form = QFormLayout()
        form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
        self.name = QLineEdit("study")
        self.name.setToolTip("the project file is FOLDER/NAME.wombat.json")
        form.addRow("Name", self.name)
        self.location = self._path_row(form, "Folder", folder or str(Path.cwd()), self._pick_location)
        self.preset = QComboBox()
        self.preset.addItems(PRESETS)
        self.preset.setToolTip("the filter parameters the project starts with (wombat: the default, as project new)")
        form.addRow("Preset", self.preset)
        lay.addLayout(form)

        source = QGroupBox("Volumes")
        grid = QVBoxLayout(source)
        self.use_existing = QRadioButton("An existing scene folder or volume file")
        self.use_mocap = QRadioButton("A scene made from a motion-capture file (as scene from-mocap)")
        group = QButtonGroup(self)
        for b in (self.use_existing, self.use_mocap):
            group.addButton(b)
            grid.addWidget(b)
        self.use_existing.setChecked(True)
        existing = QFormLayout()
        self.volumes = self._path_row(
            existing,
            "Volumes",
            "",
            self._pick_volumes_folder,
            ("File…", self._pick_volume_file),
            placeholder="scene folder, .h5 or .npz",
        )
        self.truth = self._path_row(
            existing, "Truth", "", self._pick_truth, placeholder="the scene's truth.npz, if any"
        )
        self.existing_box = QWidget()
        self.existing_box.setLayout(existing)
        grid.addWidget(self.existing_box)
        mocap = QFormLayout()
        self.mocap_file = self._path_row(
            mocap, "File", "", self._pick_mocap, placeholder="BVH, AMC (its ASF beside it), C3D or truth .npz"
        )
        self.scene_folder = self._path_row(mocap, "Scene folder", "", self._pick_scene, placeholder="FOLDER/NAME-scene")
        self.mocap_fps = self._number(mocap, "Frame rate", 1.0, 10000.0, MOCAP_DEFAULTS["fps"], " fps", 1)
        self.mocap_start = self._integer(mocap, "First frame", 0, 10**7, MOCAP_DEFAULTS["start"])
        self.mocap_frames = self._integer(mocap, "Frames", 0, 10**7, MOCAP_DEFAULTS["frames"])
        self.mocap_frames.setSpecialValueText("all")
        self.mocap_voxel = self._number(mocap, "Voxel size", 0.005, 0.2, MOCAP_DEFAULTS["voxel"], " m", 3)
        self.mocap_cameras = self._integer(mocap, "Cameras", 1, 64, MOCAP_DEFAULTS["cameras"])
        self.mocap_noise = self._number(mocap, "Silhouette noise", 0.0, 1.0, MOCAP_DEFAULTS["noise"], "", 2)
        self.mocap_seed = self._integer(mocap, "Seed", 0, 2**31 - 1, MOCAP_DEFAULTS["seed"])
        self.mocap_box = QWidget()
        self.mocap_box.setLayout(mocap)
        grid.addWidget(self.mocap_box)
        lay.addWidget(source)
        model_form = QFormLayout()
        self.model = self._path_row(model_form, "Model", "", self._pick_model, placeholder="the default model")
        lay.addLayout(model_form)
        self.problems = QLabel()
        self.problems.setWordWrap(True)
        self.problems.setStyleSheet("color: #b00020;")
        lay.addWidget(self.problems)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self._accept)
        buttons.rejected.connect(self.reject)
        lay.addWidget(buttons)
        self.ok_button = buttons.button(QDialogButtonBox.StandardButton.Ok)
        self.ok_button.setText("Create")
        self.use_existing.toggled.connect(self._show_source)
        self.name.textChanged.connect(self._default_scene_folder)
        self.location.textChanged.connect(self._default_scene_folder)
        self._show_source()
        self._default_scene_folder()
        self.setMinimumWidth(560)

    # -- building ------------------------------------------------------------------------
    def _path_row(self, form, label, text, pick, *more, placeholder=""):
        edit = QLineEdit(text)
        edit.setPlaceholderText(placeholder)
        edit.setMinimumWidth(260)
        row = QWidget()
        h = QHBoxLayout(row)
        h.setContentsMargins(0, 0, 0, 0)
        h.addWidget(edit, 1)
        for button_text, slot in (("Choose…", pick), *more):
            b = QPushButton(button_text)
            b.clicked.connect(slot)
            h.addWidget(b)
        form.addRow(label, row)
        return edit

    @staticmethod
    def _number(form, label, lo, hi, value, suffix, decimals):
        spin = QDoubleSpinBox()
        spin.setRange(lo, hi)
        spin.setDecimals(decimals)
        spin.setValue(value)
        spin.setSuffix(suffix)
        form.addRow(label, spin)
        return spin

    @staticmethod
    def _integer(form, label, lo, hi, value):
        spin = QSpinBox()
        spin.setRange(lo, hi)
        spin.setValue(value)
        form.addRow(label, spin)
        return spin

    def _show_source(self) -> None:
        self.existing_box.setVisible(self.use_existing.isChecked())
        self.mocap_box.setVisible(self.use_mocap.isChecked())
        self.adjustSize()

    def _default_scene_folder(self) -> None:
        """The scene folder follows name and folder until the user types one of their own."""
        if getattr(self, "_scene_typed", False):
            return
        name, folder = self.name.text().strip(), self.location.text().strip()
        self.scene_folder.blockSignals(True)
        self.scene_folder.setText(str(Path(folder) / f"{name}-scene") if name and folder else "")
        self.scene_folder.blockSignals(False)
        if not hasattr(self, "_scene_hooked"):
            self._scene_hooked = True
            self.scene_folder.textEdited.connect(lambda _t: setattr(self, "_scene_typed", True))

    # -- pickers ---------------------------------------------------------------------------
    def _set_from(self, edit, path) -> None:
        if path:
            edit.setText(path)

    def _pick_location(self):
        self._set_from(self.location, QFileDialog.getExistingDirectory(self, "Project folder", self.location.text()))

    def _pick_volumes_folder(self):
        self._set_from(self.volumes, QFileDialog.getExistingDirectory(self, "Scene folder", self.folder))

    def _pick_volume_file(self):
        p, _ = QFileDialog.getOpenFileName(self, "Volume sequence", self.folder, "Volumes (*.h5 *.npz);;All files (*)")
        self._set_from(self.volumes, p)

    def _pick_truth(self):
        p, _ = QFileDialog.getOpenFileName(self, "Truth joints", self.folder, "Joints (*.npz);;All files (*)")
        self._set_from(self.truth, p)

    def _pick_mocap(self):
        p, _ = QFileDialog.getOpenFileName(
            self, "Motion capture", self.folder, "Motion capture (*.bvh *.amc *.c3d *.npz);;All files (*)"
        )
        self._set_from(self.mocap_file, p)

    def _pick_scene(self):
        p = QFileDialog.getExistingDirectory(self, "Scene folder (empty)", self.location.text())
        if p:
            self._scene_typed = True
            self.scene_folder.setText(p)

    def _pick_model(self):
        p, _ = QFileDialog.getOpenFileName(self, "Body model", self.folder, "Models (*.xml);;All files (*)")
        self._set_from(self.model, p)

    # -- result ------------------------------------------------------------------------------
    def _accept(self) -> None:
        problems = check_choice(self.values())
        self.problems.setText("\n".join(problems))
        if not problems:
            self.accept()

    def values(self) -> dict:
        """``{"name", "folder", "preset", "volumes", "truth", "model", "mocap"}``; ``mocap`` is ``None`` or the
        ``scene from-mocap`` options (``file``, ``scene``, ``fps``, ``start``, ``frames`` (``None``: all),
        ``voxel``, ``cameras``, ``noise``, ``seed``)."""
        mocap = None
        if self.use_mocap.isChecked():
            mocap = {
                "file": self.mocap_file.text().strip(),
                "scene": self.scene_folder.text().strip(),
                "fps": self.mocap_fps.value(),
                "start": self.mocap_start.value(),
                "frames": self.mocap_frames.value() or None,
                "voxel": self.mocap_voxel.value(),
                "cameras": self.mocap_cameras.value(),
                "noise": self.mocap_noise.value(),
                "seed": self.mocap_seed.value(),
            }
        return {
            "name": self.name.text().strip(),
            "folder": self.location.text().strip(),
            "preset": self.preset.currentText(),
            "volumes": None if mocap else (self.volumes.text().strip() or None),
            "truth": None if mocap else (self.truth.text().strip() or None),
            "model": self.model.text().strip() or None,
            "mocap": mocap,
        }


class SceneCancelled(Exception):
    """The user cancelled making a scene."""


class SceneBuilder(QThread):
    """Makes a scene from motion capture (:func:`core.volume.scene.scene_from_mocap`) in a worker thread.

    Emits ``progress(done, total)`` per frame; :meth:`cancel` stops it after the frame being carved
    (no half scene is left: the volume file is removed). After the thread ends, :attr:`error` is the
    message of a failure (``None`` when it worked or was cancelled) and :attr:`cancelled` says whether
    the user stopped it.
    """

    progress = Signal(int, int)

    def __init__(self, mocap: dict, parent=None):
        super().__init__(parent)
        self.mocap = dict(mocap)
        self.error: str | None = None
        self.cancelled = False
        self._stop = False

    def cancel(self) -> None:
        self._stop = True

    def _progress(self, done: int, total: int) -> None:
        self.progress.emit(int(done), int(total))
        if self._stop:
            raise SceneCancelled()

    def run(self) -> None:
        from core.errors import WombatError
        from core.volume.scene import SceneOptions, scene_from_mocap

        m = self.mocap
        try:
            opts = SceneOptions(voxel_size=m["voxel"], n_cameras=m["cameras"], noise=m["noise"], seed=m["seed"])
            scene_from_mocap(
                m["file"],
                m["scene"],
                fps=m["fps"],
                start=m["start"],
                frames=m["frames"],
                options=opts,
                progress=self._progress,
            )
        except SceneCancelled:
            self.cancelled = True
        except (WombatError, ValueError, OSError) as exc:
            self.error = f"Cannot make the scene from {m['file']}: {exc}"
