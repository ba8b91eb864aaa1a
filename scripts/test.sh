#!/usr/bin/env bash
# Sets everything up, then runs every test: the Rust core's (cargo test) and the add-on's
# (pytest, headless bpy, including the cross-checks against Cycles).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo test --workspace --release
.venv/bin/python -m pytest tests -q "$@"
