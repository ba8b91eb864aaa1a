#!/usr/bin/env bash
# Builds the Blender extension zip out/dial-<version>.zip: the add-on with the Rust core's
# wheel (cp311-abi3, so one build loads in Blender 4.2 through 5.x) bundled in wheels/.
# Install it in Blender with Edit > Preferences > Get Extensions > Install from Disk.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
rm -rf addon/wheels && mkdir -p addon/wheels out
.venv/bin/maturin build --release --quiet -m rust/dial-py/Cargo.toml -o addon/wheels
wheel=$(basename addon/wheels/dial_core-*.whl)
grep -q "./wheels/$wheel" addon/blender_manifest.toml || {
    echo "addon/blender_manifest.toml does not list wheels/$wheel; update its wheels list" >&2
    exit 1
}
version=$(sed -n 's/^version = "\(.*\)"/\1/p' addon/blender_manifest.toml)
rm -f "out/dial-$version.zip"
(cd addon && ../.venv/bin/python - "$version" <<'PY'
import os, sys, zipfile
version = sys.argv[1]
with zipfile.ZipFile(f"../out/dial-{version}.zip", "w", zipfile.ZIP_DEFLATED) as z:
    for root, dirs, files in os.walk("."):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for f in files:
            if not f.endswith(".pyc"):
                z.write(os.path.join(root, f), os.path.relpath(os.path.join(root, f), "."))
PY
)
echo "extension: $PWD/out/dial-$version.zip"
