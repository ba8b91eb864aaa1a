//! Dial's benchmarks and the comparisons behind its design choices, kept out of the shipping
//! core: the visibility benchmark (gathering against bare BVH queries and obvhs alone), and
//! the caustic histogram's bin search against a kd-tree. `bench/` runs them through the
//! binding (`dial_core.visibility_benchmark`) or `bench/caustic_bench.sh`.
pub mod kd_tree;
pub mod raw_obvhs;
pub mod visibility;
