#!/usr/bin/env bash
# Caustic histogram benchmarks (rust/dial-bench/tests/caustic.rs, #[ignore] tests; the kd-tree
# they compare the core's hash grid, rust/dial/src/integrator/ppgi/caustic_bins.rs, against is
# rust/dial-bench/src/kd_tree.rs):
#   bench_caustic_bin_search      hash grid vs kd-tree: build + query time per pass
#   bench_caustic_projection_maps maps on vs off: photon rays saved, gather time per pass
#   bench_caustic_map_build       map building and the photon loop alone, one thread
#   bench_caustic_bin_overlap_share  how much of its disc the closest-bin rule leaves a bin
# Data: the caustic sample scene rebuilt in Rust (dial::testing::caustic_scene: 5120-triangle
# smooth glass sphere on a diffuse plane, small emissive quad), its eye vertices at 256x256
# from eye_paths::trace, the 16 primary VPLs of vpl::generate, 98 304 photons per pass (the default 1.5 per pixel).
#
#   bench/caustic_bench.sh                 # all four
#   bench/caustic_bench.sh bench_caustic_bin_search
#   RAYON_NUM_THREADS=1 bench/caustic_bench.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-/tmp/target-caustic}"
cargo test -p dial-bench --release --test caustic "${1:-bench_caustic}" -- --ignored --nocapture --test-threads 1
