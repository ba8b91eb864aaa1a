#!/usr/bin/env bash
# The tree's habits, checked (CI runs this): rustfmt (rustfmt.toml), clippy with warnings as
# errors (the few allowed lints are allowed where they occur, each with its reason), and ruff
# format and lint for addon/, tests/ and bench/ (pyproject.toml). Needs scripts/setup.sh first
# (ruff is installed into .venv) and the toolchain's rustfmt and clippy components.
#   bash scripts/lint.sh          # check
#   bash scripts/lint.sh --fix    # rewrite: cargo fmt, ruff format, ruff check --fix
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in fmt clippy; do
    if ! cargo "$tool" --version >/dev/null 2>&1; then
        echo "lint: cargo $tool is missing: rustup component add $([ $tool = fmt ] && echo rustfmt || echo clippy)" >&2
        exit 1
    fi
done
RUFF=.venv/bin/ruff
PY_DIRS=(addon tests bench)
if [ "${1:-}" = "--fix" ]; then
    cargo fmt --all
    (cd rust/fuzz && cargo fmt)
    "$RUFF" format "${PY_DIRS[@]}"
    "$RUFF" check --fix "${PY_DIRS[@]}"
    exit 0
fi
cargo fmt --all --check
(cd rust/fuzz && cargo fmt --check)
cargo clippy --quiet --workspace --all-targets --release -- -D warnings
# The binding as the development build has it (test hooks, benchmarks), whose code is cfg-gated.
cargo clippy --quiet --workspace --all-targets --release --features dial-py/testing,dial-py/bench -- -D warnings
"$RUFF" format --check "${PY_DIRS[@]}"
"$RUFF" check "${PY_DIRS[@]}"
echo "lint: rustfmt, clippy and ruff are clean"
