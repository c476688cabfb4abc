# pip install pre-commit && pre-commit install   (hooks run the project's own tools in .venv;
# tests/test_lint.py runs the same checks in the test suite, so CI enforces them too)
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format
        language: system
        types: [python]
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --fix
        language: system
        types: [python]
      - id: mypy
        name: mypy (the whole tree, settings in pyproject.toml)
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
