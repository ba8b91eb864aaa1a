#!/usr/bin/env bash
# Fuzzes the core's scene builder and one small render pass (rust/fuzz, target `scene_build`:
# arbitrary bytes -> SceneDesc -> Scene::build -> one pass of each integrator, every pixel
# finite and non-negative). The binding's Python entry points have their own hypothesis
# tests, tests/test_fuzz_api.py (run by scripts/test.sh; DIAL_FUZZ_EXAMPLES=N for longer).
#
#   bash scripts/fuzz.sh --ci            # CI: the stable driver for 60 s (no nightly, no cargo-fuzz)
#   bash scripts/fuzz.sh [SECONDS]       # by hand: libFuzzer through cargo-fuzz (default 600 s),
#                                        # or the stable driver when cargo-fuzz is not installed
#   bash scripts/fuzz.sh --stable [SECONDS]
#   bash scripts/fuzz.sh --replay FILE...  # run saved inputs (crashes, regressions) once
#
# cargo-fuzz needs nightly -Z flags; RUSTC_BOOTSTRAP=1 enables them on stable rustc.
# Install it with `cargo install cargo-fuzz --locked` (about a minute). libFuzzer keeps its
# corpus in rust/fuzz/corpus/scene_build and writes crashes to rust/fuzz/artifacts/scene_build.
# Inputs that once found a bug are in rust/fuzz/regressions (every run replays them first);
# rust/fuzz/known holds inputs of known debug-only obvhs self-check failures (README.md there).
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ=rust/fuzz
SEEDS=("$FUZZ/regressions" "$FUZZ/known")

stable() {
    local seconds=$1; shift
    cargo build --quiet --release --no-default-features --manifest-path "$FUZZ/Cargo.toml" --target-dir "$FUZZ/target" --bin fuzz-stable
    local corpus=()
    [ -d "$FUZZ/corpus/scene_build" ] && corpus=("$FUZZ/corpus/scene_build")
    "$FUZZ/target/release/fuzz-stable" --seconds "$seconds" --timeout 20 --artifacts "$FUZZ/artifacts/scene_build" \
        "${SEEDS[@]}" "${corpus[@]}" "$@"
}

case "${1:-}" in
    --ci)
        # The bugs found so far, as explicit scenes (rust/fuzz/tests/found.rs), then 60 s of inputs.
        cargo test --quiet --release --no-default-features --manifest-path "$FUZZ/Cargo.toml" --target-dir "$FUZZ/target"
        stable "${FUZZ_SECONDS:-60}" --seed "${FUZZ_SEED:-0}"
        ;;
    --stable)
        stable "${2:-600}" --seed "${FUZZ_SEED:-$RANDOM}"
        ;;
    --replay)
        shift
        cargo build --quiet --release --no-default-features --manifest-path "$FUZZ/Cargo.toml" --target-dir "$FUZZ/target" --bin fuzz-stable
        "$FUZZ/target/release/fuzz-stable" --runs 0 "$@"
        ;;
    ""|[0-9]*)
        seconds=${1:-600}
        if cargo fuzz --version >/dev/null 2>&1; then
            mkdir -p "$FUZZ/corpus/scene_build"
            RUSTC_BOOTSTRAP=1 cargo fuzz run --fuzz-dir "$FUZZ" scene_build "$FUZZ/corpus/scene_build" "${SEEDS[@]}" -- \
                -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -print_final_stats=1
        else
            echo "fuzz.sh: cargo-fuzz is not installed (cargo install cargo-fuzz --locked); running the stable driver" >&2
            stable "$seconds" --seed "${FUZZ_SEED:-$RANDOM}"
        fi
        ;;
    *)
        sed -n '2,19p' "$0" >&2
        exit 2
        ;;
esac
