# `pre-commit install` once; each commit is then checked as .ci/run checks it.
# Local hooks: they run the ruff and mypy pinned in requirements.lock (the venv's), offline.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy
        entry: mypy  # the files of [tool.mypy] in pyproject.toml, whatever changed
        language: system
        types: [python]
        pass_filenames: false
