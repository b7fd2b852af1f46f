"""Stand-ins for the workbench's dialogs: scripted answers, errors recorded, no dialog opens.

Shared by the GUI tests (``from scripted_dialogs import ScriptedDialogs``) and their conftest.
"""

from __future__ import annotations

from wombat_gui.dialogs import Dialogs


def new_choice(volumes, folder, name="study", **more) -> dict:
    """What the New dialog answers for a project ``FOLDER/NAME.wombat.json`` over ``volumes`` (``None``:
    a scene made from motion capture, given as ``mocap=...``)."""
    return {
        "name": name,
        "folder": str(folder),
        "preset": "wombat",
        "volumes": None if volumes is None else str(volumes),
        "truth": None,
        "model": None,
        "mocap": None,
        **more,
    }


class ScriptedDialogs(Dialogs):
    """Answers the window's questions from lists and records the errors shown (no dialog opens).

    ``ask_unsaved`` takes the next scripted answer; with none scripted it is ``default_unsaved``
    (``None``: a question nobody expected fails the test).
    """

    default_unsaved = None

    def __init__(self, unsaved=(), open_paths=(), save_paths=(), volumes=(), answers=()):
        self.unsaved, self.open_paths = list(unsaved), list(open_paths)
        self.save_paths, self.volume_paths = list(save_paths), list(volumes)
        self.answers = list(answers)  # for ask(), in order; a question with none scripted fails the test
        self.asked, self.errors, self.questions, self.pages = [], [], [], []

    def ask_unsaved(self, parent, title):
        self.asked.append(title)
        if not self.unsaved and self.default_unsaved is not None:
            return self.default_unsaved
        return self.unsaved.pop(0)

    def open_project(self, parent, folder=""):
        return self.open_paths.pop(0) if self.open_paths else None

    def save_project(self, parent, folder=""):
        return self.save_paths.pop(0) if self.save_paths else None

    def new_project(self, parent, folder=""):
        return self.volume_paths.pop(0) if self.volume_paths else None

    def screenshot(self, parent, folder=""):
        return None

    def error(self, parent, message):
        self.errors.append(message)

    def ask(self, parent, title, text, choices, default):
        self.questions.append((title, text))
        if not self.answers:
            raise AssertionError(f"an unexpected question: {title}: {text}")
        answer = self.answers.pop(0)
        assert answer is None or answer in choices, f"{answer!r} is not one of {choices}"
        return answer

    def show_text(self, parent, title, text):
        self.pages.append((title, text))


class QuietDialogs(ScriptedDialogs):
    """Every unsaved-changes question answered with *discard* (also a question offering to discard, e.g.
    pose edits); errors recorded."""

    default_unsaved = "discard"

    def ask(self, parent, title, text, choices, default):
        if self.answers:
            return super().ask(parent, title, text, choices, default)
        self.questions.append((title, text))
        return next((c for c in choices if c.startswith("Discard")), None)
