#!/usr/bin/env bash
# Create .venv (Python >= 3.11) and install photohair with the exact tested dependency set
# (constraints.txt; pyproject.toml keeps compatible ranges), with the test tools and the Alembic
# and Dask extras.  Idempotent: a second run only re-checks the install.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
. .venv/bin/activate
stamp=.venv/.photohair-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ constraints.txt -nt "$stamp" ]; then
  python -m pip install -q --upgrade pip
  # alembic and distributed: the optional extras, so that their tests run too
  python -m pip install -q -c constraints.txt -e ".[test,alembic,distributed]"
  touch "$stamp"
fi
