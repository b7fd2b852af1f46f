"""The README's Python example runs as written.

The one ``python`` block of README.md is taken out of the file and executed
from the repository root, so the example a newcomer copies is the one the suite
checks. A traceback names README.md and the block's own line numbers there.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", flags=re.DOTALL | re.MULTILINE)


def readme_python_blocks() -> list[tuple[int, str]]:
    """``(line of the block's first code line, code)`` for each ``python`` block of the README."""
    text = README.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start(1)) + 1, m.group(1)) for m in BLOCK.finditer(text)]


def test_readme_has_one_python_example():
    assert len(readme_python_blocks()) == 1


def test_readme_python_example_runs(monkeypatch, capsys):
    ((line, code),) = readme_python_blocks()
    monkeypatch.chdir(ROOT)
    source = "\n" * (line - 1) + code  # line numbers as in README.md
    exec(compile(source, str(README), "exec"), {"__name__": "readme_example"})
    out = capsys.readouterr().out
    assert re.search(r"^5 frames, mean joint error \d+\.\d cm", out, flags=re.MULTILINE), out


def test_readme_is_short():
    assert len(README.read_text(encoding="utf-8").splitlines()) <= 250
