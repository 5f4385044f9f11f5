#!/usr/bin/env bash
# Set up (.venv with the tested dependency set, .venv-bpy with Blender's bpy, system test tools)
# and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup-bpy.sh      # Blender as a module for the real-client tests (its own venv)
bash scripts/apt-deps.sh
. .venv/bin/activate
export PYOPENGL_PLATFORM=${PYOPENGL_PLATFORM:-egl}
python -m pytest -q "$@"
