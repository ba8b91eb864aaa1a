#!/usr/bin/env bash
# Sets up everything Dial needs on a fresh machine, idempotently:
#   .venv/ with bpy 5.0.1 (Blender as a Python module), numpy, pytest, hypothesis, maturin, and the
#   benchmark's flip-evaluator and matplotlib;
#   the Rust binding dial_core built in release mode into .venv;
#   the add-on installed into .venv as the package `dial` (console script `dial`).
# Needs only CPython 3.11 and a Rust toolchain (cargo) on PATH.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null || PYTHON=python3
"$PYTHON" -c 'import sys; assert sys.version_info[:2] == (3, 11), "bpy 5.0.1 needs CPython 3.11, found " + sys.version' 

if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
PIP=".venv/bin/python -m pip"
if ! .venv/bin/python -c 'import bpy, numpy, pytest, maturin, flip_evaluator, matplotlib, hypothesis' 2>/dev/null \
        || [ ! -x .venv/bin/ruff ]; then
    $PIP install --quiet --upgrade pip
    # flip-evaluator and matplotlib are the benchmark's (bench/): FLIP error and its plots.
    # hypothesis: the binding's fuzz tests (tests/test_fuzz_api.py); ruff (pinned: its formatter is checked): scripts/lint.sh.
    $PIP install --quiet "bpy==5.0.1" "numpy<2" "pytest>=7" "maturin>=1.5,<2" "flip-evaluator>=1.6,<2" "matplotlib>=3.8,<4" "hypothesis>=6.100,<7" "ruff==0.17.8"
fi

# The binding, built in release mode (the renderer is far too slow unoptimised).
# The development build carries the test hooks and the benchmarks (features testing, bench);
# the extension users install (scripts/build-extension.sh) carries neither.
VIRTUAL_ENV="$PWD/.venv" .venv/bin/maturin develop --release --quiet --features testing,bench -m rust/dial-py/Cargo.toml

# The add-on as the package `dial`, editable so the working tree is what runs.
$PIP install --quiet --no-deps --no-build-isolation -e . 2>/dev/null || $PIP install --quiet --no-deps -e .
echo "setup done: $(.venv/bin/python -c 'import dial_core; print("dial_core", dial_core.__version__)')"
