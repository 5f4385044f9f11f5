#!/usr/bin/env bash
# Create .venv (Python >= 3.11) and install photohair with its pinned dependencies.
# Idempotent: a second run only re-checks the install.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
. .venv/bin/activate
stamp=.venv/.photohair-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  python -m pip install -q --upgrade pip
  # distributed: the optional Dask extra, so that its batch tests run too
  python -m pip install -q -e ".[test,distributed]"
  touch "$stamp"
fi
