"""The import contract: ``core`` is headless.

Nothing under ``core/`` may import Qt (PySide6, PyQt*), pyqtgraph, VTK or
``wombat_gui``.  Two checks: import-linter's contract from pyproject.toml
(which also catches indirect imports through other packages), and a direct
walk over the source with :mod:`ast` that names the offending file and line
(and also sees ``importlib.import_module("...")`` with a literal name).
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"

#: Top-level module names ``core`` must never import.
FORBIDDEN = ("PySide6", "pyqtgraph", "vtk", "vtkmodules", "wombat_gui")
#: Prefixes of forbidden top-level names (PyQt5, PyQt6, ...).
FORBIDDEN_PREFIXES = ("PyQt",)


def _is_forbidden(module: str) -> bool:
    top = module.split(".", 1)[0]
    return top in FORBIDDEN or top.startswith(FORBIDDEN_PREFIXES)


def _forbidden_imports(path: Path) -> list[str]:
    """Return ``"file:line: imports X"`` for every forbidden import in *path*."""
    return _scan(path.read_text(encoding="utf-8"), str(path.relative_to(ROOT)))


def _scan(source: str, filename: str) -> list[str]:
    """Return ``"filename:line: imports X"`` for every forbidden import in *source*."""
    tree = ast.parse(source, filename=filename)
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            # Relative imports (level > 0) stay inside core by construction.
            if node.level or node.module is None:
                continue
            names = [node.module]
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, (ast.Name, ast.Attribute))
            and getattr(node.func, "id", getattr(node.func, "attr", None)) in ("import_module", "__import__")
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            # importlib.import_module("PySide6...") / __import__("vtk")
            names = [node.args[0].value]
        else:
            continue
        for name in names:
            if _is_forbidden(name):
                found.append((node.lineno, f"{filename}:{node.lineno}: imports {name}"))
    return [text for _, text in sorted(found)]


def _lint_imports_executable() -> str | None:
    """The venv's ``lint-imports`` (next to the running interpreter), else PATH."""
    bindir = Path(sys.executable).parent
    for name in ("lint-imports", "lint-imports.exe"):
        candidate = bindir / name
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    return shutil.which("lint-imports")


def test_core_sources_import_no_gui_modules() -> None:
    files = sorted(CORE.rglob("*.py"))
    assert files, f"no Python files found under {CORE}"
    violations = [v for path in files for v in _forbidden_imports(path)]
    assert not violations, "core/ must stay headless (no Qt, pyqtgraph, VTK or wombat_gui):\n  " + "\n  ".join(
        violations
    )


def test_checker_catches_forbidden_imports() -> None:
    """The ast walk itself must see every spelling of a forbidden import."""
    code = (
        "import numpy\n"
        "import PySide6.QtCore\n"
        "from pyqtgraph import PlotWidget\n"
        "from vtkmodules.vtkCommonCore import vtkObject\n"
        "def f():\n"
        "    import vtk as v\n"
        "    from PyQt5 import QtWidgets\n"
        "    import importlib; importlib.import_module('wombat_gui.app')\n"
        "from . import errors\n"
        "from scipy import optimize\n"
        "import vtkless_lookalike\n"
    )
    found = _scan(code, "core/probe.py")
    assert [line.split(": ", 1)[0] for line in found] == [f"core/probe.py:{n}" for n in (2, 3, 4, 6, 7, 8)], found


def test_import_linter_contract() -> None:
    exe = _lint_imports_executable()
    assert exe is not None, (
        f"lint-imports not found next to {sys.executable} nor on PATH; install the test extra: pip install -e '.[test]'"
    )
    env = dict(os.environ)
    # lint-imports must find `core` and `wombat_gui` even without an editable
    # install: run it from the repository root with the root on the path.
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    result = subprocess.run(
        [exe, "--config", str(ROOT / "pyproject.toml")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, f"lint-imports failed (exit {result.returncode}):\n{result.stdout}\n{result.stderr}"
