# pre-commit install   (then every commit runs ruff's linter and formatter on the staged files)
# settings: [tool.ruff] in pyproject.toml; keep rev at the ruff version the test extras install
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff-check
      - id: ruff-format
