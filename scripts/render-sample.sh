#!/usr/bin/env bash
# Sets everything up, then renders the Cornell box sample scene to out/cornell_box.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
.venv/bin/dial render blend_scenes/cornell_box.blend --output out/cornell_box.png --passes 64
echo "rendered: $PWD/out/cornell_box.png"
