"""File > Import motion capture…: a scene made from a motion-capture file, and a project over it.

What ``wombat scene from-mocap`` and ``wombat project new`` do, in one step: the dialog
(:class:`ImportMocapDialog`, or a stand-in handed as ``ask``, so tests never open a modal
dialog) asks for the file (BVH, ASF/AMC, C3D or truth ``.npz``) and the options a file may
need — a BVH's length unit, an AMC's skeleton and frame rate — the scene folder, the frames
and the scene's frame rate. :func:`import_from_window` makes the scene in a worker thread
(:class:`MocapSceneBuilder`) with a progress dialog and Cancel, writes the project file
(``SCENE_FOLDER/../NAME.wombat.json`` unless another is given) and opens it.
:func:`import_mocap` does the same without any window.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QEventLoop, Qt, QThread, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressDialog,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

#: The length units the dialog offers for a BVH file; "guess" is the readers' own guess.
UNIT_CHOICES = ("guess", "m", "cm", "mm", "in")
#: The dialog's defaults (the command line's).
DEFAULTS = {"fps": 30.0, "start": 0, "frames": 0, "amc_fps": 120.0, "voxel": 0.02}
MOCAP_FILTER = "Motion capture (*.bvh *.amc *.c3d *.npz);;All files (*)"


def default_project(scene) -> Path:
    """The project file made for a scene folder: beside it, named like it."""
    scene = Path(scene)
    return scene.parent / f"{scene.name}.wombat.json"


def check_import(values: dict) -> list[str]:
    """What is wrong with the dialog's ``values`` (empty: it can be made), each a sentence naming the field."""
    from core.mocap.load import SUFFIXES, parse_unit

    problems = []
    path = Path(str(values.get("file") or ""))
    suffix = path.suffix.lower()
    if not path.is_file():
        problems.append(f"Motion capture: {values.get('file') or '(none)'} is not a file.")
    elif suffix not in SUFFIXES:
        problems.append(f"Motion capture: {path.name} is not one of {', '.join(SUFFIXES)}.")
    if values.get("unit") is not None:
        if suffix != ".bvh":
            problems.append("Unit: only a BVH file needs one (other formats state their own).")
        else:
            try:
                parse_unit(values["unit"])
            except ValueError as exc:
                problems.append(f"Unit: {exc}.")
    if values.get("asf") and not Path(values["asf"]).is_file():
        problems.append(f"ASF skeleton: {values['asf']} is not a file.")
    if suffix != ".amc" and (values.get("asf") or values.get("amc_fps") is not None):
        problems.append("ASF skeleton and AMC frame rate: only for an AMC file.")
    scene = str(values.get("scene") or "").strip()
    if not scene:
        problems.append("Scene folder: say where the scene is written.")
    elif Path(scene).exists() and (not Path(scene).is_dir() or any(Path(scene).iterdir())):
        problems.append(f"Scene folder: {scene} is not empty; choose a new folder (nothing is overwritten).")
    project = values.get("project") or (default_project(scene) if scene else None)
    if project is not None and Path(project).exists():
        problems.append(f"Project: {project} exists already; choose another scene folder or project file.")
    return problems


def import_mocap(values: dict, progress=None) -> Path:
    """Make the scene and the project of ``values`` (as :meth:`ImportMocapDialog.values`); the project file.

    ``progress(done, total)`` is called per frame carved (it may raise to stop). Raises what
    :func:`core.cli.scene.mocap_scene` and :func:`core.project.file.new_project` raise.
    """
    from core.cli.scene import mocap_scene, write_scene
    from core.project.file import new_project
    from core.tracking.params import preset
    from core.volume.scene import SceneOptions

    scene = Path(values["scene"])
    write_scene(
        scene,
        False,
        lambda folder: mocap_scene(
            values["file"],
            folder,
            fps=values.get("fps", DEFAULTS["fps"]),
            start=values.get("start", 0),
            frames=values.get("frames"),
            options=SceneOptions(voxel_size=values.get("voxel", DEFAULTS["voxel"])),
            progress=progress,
            unit=values.get("unit"),
            asf=values.get("asf"),
            amc_fps=values.get("amc_fps"),
        ),
    )
    project = Path(values.get("project") or default_project(scene))
    new_project(project, scene, parameters=preset("wombat"))
    return project


class ImportCancelled(Exception):
    """The user cancelled the import."""


class MocapSceneBuilder(QThread):
    """Runs :func:`import_mocap` in a worker thread; ``progress(done, total)`` per frame, :meth:`cancel`.

    After the thread ends, :attr:`project` is the project file written (``None`` when it failed or
    was cancelled), :attr:`error` the message of a failure and :attr:`cancelled` whether the user stopped it.
    """

    progress = Signal(int, int)

    def __init__(self, values: dict, parent=None):
        super().__init__(parent)
        self.values = dict(values)
        self.project: Path | None = None
        self.error: str | None = None
        self.cancelled = False
        self._stop = False

    def cancel(self) -> None:
        self._stop = True

    def _progress(self, done: int, total: int) -> None:
        self.progress.emit(int(done), int(total))
        if self._stop:
            raise ImportCancelled()

    def run(self) -> None:
        from core.errors import WombatError

        try:
            self.project = import_mocap(self.values, self._progress)
        except ImportCancelled:
            self.cancelled = True
        except (WombatError, ValueError, OSError) as exc:
            self.error = f"Cannot import {self.values['file']}: {exc}"


def _browse_row(line: QLineEdit, pick) -> QWidget:
    row = QWidget()
    lay = QHBoxLayout(row)
    lay.setContentsMargins(0, 0, 0, 0)
    button = QPushButton("Browse…")
    button.clicked.connect(pick)
    lay.addWidget(line)
    lay.addWidget(button)
    return row


class ImportMocapDialog(QDialog):
    """The motion-capture file and its reading options, the scene folder, frames and fps; :meth:`values`."""

    def __init__(self, parent=None, folder: str = ""):
        super().__init__(parent)
        self.setWindowTitle("Import motion capture")
        self.folder = folder
        lay = QVBoxLayout(self)
        form = QFormLayout()
        form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
        self.file = QLineEdit()
        self.file.setPlaceholderText("BVH, AMC, C3D or truth .npz")
        form.addRow("Motion capture", _browse_row(self.file, self._pick_file))
        self.unit = QComboBox()
        self.unit.setEditable(True)
        self.unit.addItems(list(UNIT_CHOICES))
        self.unit.setToolTip("a BVH file's length unit: m, cm, mm, in or metres per unit; guess: from its size")
        form.addRow("BVH unit", self.unit)
        self.asf = QLineEdit()
        self.asf.setPlaceholderText("the .asf beside the AMC, named like it")
        self.asf_row = _browse_row(self.asf, self._pick_asf)
        form.addRow("ASF skeleton", self.asf_row)
        self.amc_fps = QDoubleSpinBox()
        self.amc_fps.setRange(0.1, 100_000.0)
        self.amc_fps.setDecimals(2)
        self.amc_fps.setValue(DEFAULTS["amc_fps"])
        self.amc_fps.setToolTip("AMC files store no frame rate")
        form.addRow("AMC frame rate", self.amc_fps)
        self.scene = QLineEdit()
        self.scene.setPlaceholderText("a new or empty folder")
        form.addRow("Scene folder", _browse_row(self.scene, self._pick_scene))
        self.start = QSpinBox()
        self.start.setRange(0, 10_000_000)
        form.addRow("First frame", self.start)
        self.frames = QSpinBox()
        self.frames.setRange(0, 10_000_000)
        self.frames.setSpecialValueText("all")
        form.addRow("Frames", self.frames)
        self.fps = QDoubleSpinBox()
        self.fps.setRange(1.0, 1000.0)
        self.fps.setValue(DEFAULTS["fps"])
        form.addRow("Scene fps", self.fps)
        self.voxel = QDoubleSpinBox()
        self.voxel.setRange(0.005, 0.2)
        self.voxel.setDecimals(3)
        self.voxel.setSingleStep(0.005)
        self.voxel.setValue(DEFAULTS["voxel"])
        form.addRow("Voxel (m)", self.voxel)
        lay.addLayout(form)
        self.problems = QLabel()
        self.problems.setWordWrap(True)
        lay.addWidget(self.problems)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self._accept)
        self.buttons.rejected.connect(self.reject)
        lay.addWidget(self.buttons)
        self.file.textChanged.connect(self._kind_changed)
        self._kind_changed(self.file.text())

    def _kind_changed(self, text: str) -> None:
        """The unit only for a BVH file, the skeleton and frame rate only for an AMC."""
        suffix = Path(text.strip()).suffix.lower()
        self.unit.setEnabled(suffix == ".bvh")
        self.asf_row.setEnabled(suffix == ".amc")
        self.amc_fps.setEnabled(suffix == ".amc")
        if text.strip() and not self.scene.text().strip():
            p = Path(text.strip())
            self.scene.setText(str(p.parent / f"{p.stem}-scene"))

    def _pick_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Motion capture", self.folder, MOCAP_FILTER)
        if path:
            self.file.setText(path)

    def _pick_asf(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "ASF skeleton", self.folder, "ASF skeletons (*.asf)")
        if path:
            self.asf.setText(path)

    def _pick_scene(self) -> None:
        path = QFileDialog.getExistingDirectory(self, "Scene folder", self.folder)
        if path:
            self.scene.setText(path)

    def _accept(self) -> None:
        problems = check_import(self.values())
        self.problems.setText("\n".join(problems))
        if not problems:
            self.accept()

    def values(self) -> dict:
        """``{"file", "unit", "asf", "amc_fps", "scene", "project", "start", "frames", "fps", "voxel"}``:
        ``unit``, ``asf`` and ``amc_fps`` ``None`` where they do not apply or are left to the reader;
        ``frames`` ``None`` for all."""
        suffix = Path(self.file.text().strip()).suffix.lower()
        unit = self.unit.currentText().strip()
        return {
            "file": self.file.text().strip(),
            "unit": unit if suffix == ".bvh" and unit and unit != "guess" else None,
            "asf": (self.asf.text().strip() or None) if suffix == ".amc" else None,
            "amc_fps": self.amc_fps.value() if suffix == ".amc" else None,
            "scene": self.scene.text().strip(),
            "project": None,
            "start": self.start.value(),
            "frames": self.frames.value() or None,
            "fps": self.fps.value(),
            "voxel": self.voxel.value(),
        }


def ask_import(parent, folder: str = "") -> dict | None:
    """The real question: :class:`ImportMocapDialog`, modal; its values, or ``None`` when cancelled."""
    dlg = ImportMocapDialog(parent, folder)
    return dlg.values() if dlg.exec() == QDialog.DialogCode.Accepted else None


def _folder(window) -> str:
    project = getattr(window.doc, "project", None)
    return str(project.path.parent) if project is not None and project.path is not None else ""


def import_from_window(window, ask=ask_import, started=None) -> Path | None:
    """File > Import motion capture… of ``window``: ask with ``ask`` (``ask(parent, folder)`` -> values or
    ``None``), make the scene with a progress dialog and Cancel, write the project and open it.

    ``started(builder)`` is called with the :class:`MocapSceneBuilder` once it runs (tests cancel through it).
    Errors go through ``window.dialogs.error``; the project file, or ``None``.
    """
    if window.doc.run_going:
        window.dialogs.error(window, "A filter run is going: cancel it before importing motion capture.")
        return None
    if not window.maybe_save():
        return None
    values = ask(window, _folder(window))
    if values is None:
        return None
    problems = check_import(values)
    if problems:
        window.dialogs.error(window, "Cannot import the motion capture:\n" + "\n".join(problems))
        return None
    name = Path(values["file"]).name
    builder = MocapSceneBuilder(values, window)
    dialog = QProgressDialog(f"Making the scene from {name}…", "Cancel", 0, 0, window)
    dialog.setWindowTitle("Import motion capture")
    dialog.setWindowModality(Qt.WindowModality.WindowModal)
    dialog.setMinimumDuration(0)
    dialog.canceled.connect(builder.cancel)

    def step(done: int, total: int) -> None:
        if dialog.wasCanceled():
            builder.cancel()
            return
        dialog.setMaximum(total + 1)  # full only when the project is written
        dialog.setValue(done)
        dialog.setLabelText(f"Making the scene from {name}: frame {done} of {total}")

    builder.progress.connect(step)
    loop = QEventLoop()
    builder.finished.connect(loop.quit)
    dialog.show()
    builder.start()
    if started is not None:
        started(builder)
    if not builder.isFinished():
        loop.exec()
    builder.wait()
    dialog.close()
    builder.deleteLater()
    scene = Path(values["scene"])
    if builder.project is None:
        if scene.is_dir() and not any(scene.iterdir()):
            scene.rmdir()  # nothing half made is left behind
        if builder.error:
            window.dialogs.error(window, builder.error)
        else:
            window.statusBar().showMessage("Import cancelled: no scene and no project made", 10000)
        return None
    if not window.open_project_file(builder.project):
        return None
    window.statusBar().showMessage(f"Imported {name}: scene {scene}, project {builder.project}", 10000)
    return builder.project
