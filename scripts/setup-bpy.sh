#!/usr/bin/env bash
# Create .venv-bpy: Blender as a Python module (bpy 5.x, which needs numpy < 2) in its own venv,
# used by the real-client tests (tests/io/test_clients.py) through a subprocess.  Idempotent.
# Never fails the caller: when bpy cannot be installed (no Python 3.11, no network), it says so
# and the Blender tests are skipped with that message.
set -uo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${PHOTOHAIR_BPY_VENV:-.venv-bpy}
stamp="$VENV/.bpy-installed"
if [ -f "$stamp" ] && [ ! scripts/bpy-constraints.txt -nt "$stamp" ]; then
  exit 0
fi
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV" || { echo "warning: could not create $VENV; Blender tests will be skipped"; exit 0; }
fi
if "$VENV/bin/python" -m pip install -q -r scripts/bpy-constraints.txt; then
  touch "$stamp"
else
  echo "warning: bpy could not be installed into $VENV; Blender tests will be skipped"
fi
exit 0
