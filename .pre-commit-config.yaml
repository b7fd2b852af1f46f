# pre-commit install   (once per clone; then these run on every commit)
# pre-commit run --all-files
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7          # keep in step with ruff in constraints.txt
    hooks:
      - id: ruff-check
      - id: ruff-format
  - repo: local
    hooks:
      - id: import-contract
        name: import contract (core imports no Qt, pyqtgraph, VTK or wombat_gui)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        files: ^(core|wombat_gui)/.*\.py$
