"""The README's Python example runs as written.

The one ``python`` block of README.md is taken out of the file and executed
from the repository root, so the example a newcomer copies is the one the suite
checks.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.DOTALL | re.MULTILINE)


def test_readme_has_one_python_example():
    assert len(readme_python_blocks()) == 1


def test_readme_python_example_runs(monkeypatch, capsys):
    (code,) = readme_python_blocks()
    monkeypatch.chdir(ROOT)
    exec(compile(code, str(ROOT / "README.md"), "exec"), {"__name__": "readme_example"})
    out = capsys.readouterr().out
    assert re.search(r"^5 frames, mean joint error \d+\.\d cm", out, flags=re.MULTILINE), out


def test_readme_is_short():
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= 250
