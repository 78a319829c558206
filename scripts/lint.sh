#!/usr/bin/env bash
# Ruff over all Python of the repository (configuration: pyproject.toml): the linter, and the
# formatter's check (one format for the whole tree). Run after scripts/setup.sh.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
if ! "$ROOT/.venv/bin/ruff" check --no-cache --output-format concise .; then
  echo "lint: ruff found problems (fix them, or run: .venv/bin/ruff check --fix PATH)" >&2
  exit 1
fi
if ! "$ROOT/.venv/bin/ruff" format --check --no-cache .; then
  echo "lint: files not in ruff's format (run: .venv/bin/ruff format PATH)" >&2
  exit 1
fi
