"""The model editor opens a run's model: the model a run tracked with (adapted to its subject)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from core.model.xml import load_body, loads_body  # noqa: E402
from wombat_gui.model_editor import EditorDialogs, ModelEditorWindow  # noqa: E402
from wombat_gui.model_editor.dialogs import OPEN_FILTER  # noqa: E402


class ScriptedDialogs(EditorDialogs):
    def __init__(self):
        self.open_paths, self.save_paths, self.errors = [], [], []

    def ask_unsaved(self, parent, title):
        return "discard"

    def open_model(self, parent, folder=""):
        return self.open_paths.pop(0) if self.open_paths else None

    def save_model(self, parent, folder=""):
        return self.save_paths.pop(0) if self.save_paths else None

    def error(self, parent, message):
        self.errors.append(message)


@pytest.fixture(scope="module")
def adapted_run(make_walk_scene, tmp_path_factory):
    from core.tracking.params import FilterParams
    from core.tracking.run import track

    folder, Q, J = make_walk_scene(8, 0.04, (160, 120))
    out = tmp_path_factory.mktemp("run") / "walk run.npz"
    p = FilterParams.from_dict(
        {"partitioning": {"scheme": "hierarchical"}, "annealing": {"particles": 10, "layers": 2}}
    )
    track(folder, out, p, adapt="truth", stop=2)
    return out


@pytest.fixture
def editor(qtbot):
    w = ModelEditorWindow(dialogs=ScriptedDialogs())
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.session.undo_stack.setClean()


def test_open_offers_runs():
    assert "*.npz" in OPEN_FILTER and "*.xml" in OPEN_FILTER


def test_a_run_s_model_opens_without_a_file_and_saves_to_a_new_model_file(editor, adapted_run, tmp_path):
    from core.tracking.result import TrackResult

    w, s = editor, editor.session
    recorded = loads_body(TrackResult.load(adapted_run).meta["model_xml"].encode("utf-8"))
    w.dialogs.open_paths.append(str(adapted_run))
    assert w.open_model()
    assert s.draft.to_body() == recorded and not s.dirty
    assert s.path is None and s.origin == str(adapted_run)
    assert "walk run.npz" in w.windowTitle()
    before = adapted_run.read_bytes()
    with pytest.raises(Exception, match="never into a run"):
        s.save(adapted_run)
    out = tmp_path / "subject.xml"
    w.dialogs.save_paths.append(str(out))
    assert w.save()  # no file of its own: Save asks for one
    assert adapted_run.read_bytes() == before  # the run is never written
    assert load_body(out) == recorded and s.path == str(out) and s.origin is None
    assert "subject.xml" in w.windowTitle()


def test_a_file_that_is_no_run_with_a_model_is_reported_and_nothing_changes(editor, tmp_path):
    w, s = editor, editor.session
    assert w.new_from_default()
    before = s.draft
    bad = tmp_path / "other.npz"
    np.savez(bad, x=np.zeros(2))
    assert not w.open_model(str(bad))
    assert len(w.dialogs.errors) == 1 and str(bad) in w.dialogs.errors[0] and "not a run" in w.dialogs.errors[0]
    assert s.draft == before and s.origin is None
