//! Interleaved VPL sets (Keller and Heidrich's interleaved sampling, 2001; not the paper's):
//! each pass traces `vpl_sets` independent sets of `vpl_paths` light paths, and each pixel
//! gathers from one of them, the same one in every pass, chosen by a hash of the pixel.
//!
//! A pixel's estimate is exactly what it would be with one set: the same number of VPLs, its
//! own set's light paths stratified over the passes as one sequence. What changes is how the
//! pixels' errors are shared. With one set, every pixel sees the same few VPLs, so a pass's
//! error is splotches many pixels wide (and a rare bright VPL brightens the whole image);
//! with K sets, neighbouring pixels see independent VPLs, and that error becomes per-pixel
//! noise, whose mean over a region of m pixels falls about as 1/min(m, K) in variance. The
//! gathering cost per pixel stays the same; the light paths and their culling cost K times.
//!
//! The assignment is white noise over the pixels, not a regular tile: a tile would print its
//! period on the image as a pattern until the render converged.
use super::eye_paths::EyeVertex;
use crate::integrator::PassContext;
use crate::math::rng::mix64;
use std::ops::Range;

/// Which set pixel `pixel` gathers from, in every pass of a render with `seed`.
pub fn set_of(pixel: u32, sets: u32, seed: u64) -> u32 {
    if sets <= 1 {
        return 0;
    }
    (mix64(mix64(seed ^ 0x6a09e667f3bcc909) ^ pixel as u64) % sets as u64) as u32
}

/// The context set `set`'s light paths and culling draw from: set 0 is the pass's own, so one
/// set renders exactly what a render without interleaving does.
pub fn context(ctx: &PassContext, set: u32) -> PassContext {
    if set == 0 {
        return *ctx;
    }
    PassContext { seed: mix64(ctx.seed ^ mix64(0xbb67ae8584caa73b ^ set as u64)), ..*ctx }
}

/// Orders `vertices` by set, in place and keeping their order within a set (pixel order, so
/// that gathering's runs are pixels as near each other as the set allows), and returns each
/// set's range. A counting sort: one hash per vertex, and 4 bytes a vertex besides them.
pub fn order_by_set(vertices: &mut [EyeVertex], sets: u32, seed: u64) -> Vec<Range<usize>> {
    if sets <= 1 {
        return std::iter::once(0..vertices.len()).collect();
    }
    // Each vertex's set, then, in the same array, its place in the ordered slice.
    let mut place: Vec<u32> = vertices.iter().map(|v| set_of(v.pixel, sets, seed)).collect();
    let mut starts = vec![0usize; sets as usize + 1];
    for &set in &place {
        starts[set as usize + 1] += 1;
    }
    for k in 0..sets as usize {
        starts[k + 1] += starts[k];
    }
    let mut next = starts.clone();
    for p in place.iter_mut() {
        let set = *p as usize;
        *p = next[set] as u32;
        next[set] += 1;
    }
    // Apply the permutation by following its cycles: each swap puts one vertex in its place.
    for i in 0..vertices.len() {
        while place[i] as usize != i {
            let j = place[i] as usize;
            vertices.swap(i, j);
            place.swap(i, j);
        }
    }
    starts.windows(2).map(|w| w[0]..w[1]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_set_gets_its_share_of_the_pixels_in_order_and_one_set_is_the_pass_itself() {
        let (sets, pixels) = (8u32, 64 * 64u32);
        let mut counts = vec![0u32; sets as usize];
        for p in 0..pixels {
            counts[set_of(p, sets, 5) as usize] += 1;
        }
        // Multinomial counts: mean 512, standard deviation √(512 · 7/8) ≈ 21; 6 σ.
        for c in &counts {
            assert!((*c as i64 - 512).abs() < 127, "{counts:?}");
        }
        assert!((0..pixels).all(|p| set_of(p, 1, 5) == 0));
        let mut vertices: Vec<EyeVertex> = (0..pixels).rev().map(|pixel| EyeVertex { pixel, ..EyeVertex::EMPTY }).collect();
        let ranges = order_by_set(&mut vertices, sets, 5);
        assert_eq!(ranges.len(), sets as usize);
        assert_eq!(ranges.last().unwrap().end, pixels as usize);
        for (set, range) in ranges.iter().enumerate() {
            assert_eq!(range.len(), counts[set] as usize);
            let of_set = &vertices[range.clone()];
            assert!(of_set.iter().all(|v| set_of(v.pixel, sets, 5) == set as u32), "set {set} holds only its own pixels");
            assert!(of_set.windows(2).all(|w| w[0].pixel > w[1].pixel), "set {set} keeps the vertices' order");
        }
        let ctx = PassContext { width: 64, height: 64, seed: 9, pass: 3, max_bounces: 4, sampling: Default::default() };
        assert_eq!(context(&ctx, 0).seed, 9);
        assert_ne!(context(&ctx, 1).seed, context(&ctx, 2).seed);
    }
}
