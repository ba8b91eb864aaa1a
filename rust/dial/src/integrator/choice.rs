//! `auto`, the default integrator: the paper's renderer where its techniques win, `path` where
//! the scene needs none of them ("model only what a scene requires"). Decided once per render
//! from the scene, before the first pass (with technique passes asked for, `dial`, whose
//! techniques they are):
//! 1. a perfect mirror or smooth glass (a delta layer; a κ a texture drives counts as one)
//!    → `dial`: light through them from a small lamp is what path tracing cannot find and the
//!    caustic histogram can;
//! 2. otherwise the share of the image's light that is indirect (reflected more than once),
//!    from a pilot of `path` at PILOT_WIDTH pixels across (all its paths' light, and the part
//!    they bring before their first bounce; 4 to PILOT_PASSES passes, fewer where the share is
//!    clearly on one side): at INDIRECT_SHARE_FOR_VPLS or more → `dial` (VPLs are faster at diffuse
//!    inter-reflection), below → `path` (a scene lit directly, where one light sample per pixel
//!    beats the pass's shared VPLs).
//!
//! The threshold lies between the sample scenes' measured shares (bench/direct_light.py,
//! docs/benchmarks.md "Direct light per pixel, and `auto`"): `path` is faster, per pixel and on
//! 4×4-pixel boxes, on all four below 0.10 (floor_contact 0.04, depth_of_field 0.06,
//! roughness_sweep 0.06, roughness_spheres 0.09), and `dial` faster per pixel on the Cornell
//! box (0.22).
use super::{path, IntegratorKind, PassContext};
use crate::math::rng::Sampling;
use crate::scene::Scene;

/// Indirect share of the image's light from which `auto` takes the VPLs.
pub const INDIRECT_SHARE_FOR_VPLS: f32 = 0.15;
/// The pilot: image width (the height keeps the render's aspect) and passes.
const PILOT_WIDTH: u32 = 32;
const PILOT_PASSES: u64 = 16;

/// What `auto` chose for a scene and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    pub integrator: IntegratorKind,
    /// The pilot's indirect share (None: not measured, a delta layer decided).
    pub indirect_share: Option<f32>,
    /// For the stats line, e.g. "path: lit directly (indirect 4 %)".
    pub reason: String,
}

impl Choice {
    /// Technique passes are the paper's techniques: asked for, `auto` takes `dial` for them.
    pub fn for_technique_passes() -> Choice {
        Choice { integrator: IntegratorKind::Dial, indirect_share: None, reason: "dial: technique passes".into() }
    }
}

/// The integrator `auto` takes for `scene` rendered at `width` × `height`.
pub fn choose(scene: &Scene, width: u32, height: u32, max_bounces: u32, seed: u64) -> Choice {
    if scene.has_delta_layers {
        return Choice { integrator: IntegratorKind::Dial, indirect_share: None, reason: "dial: mirror or smooth glass".into() };
    }
    let share = pilot(scene, width, height, max_bounces, seed, Some(INDIRECT_SHARE_FOR_VPLS));
    let percent = (share * 100.0).round();
    if share >= INDIRECT_SHARE_FOR_VPLS {
        Choice {
            integrator: IntegratorKind::Dial,
            indirect_share: Some(share),
            reason: format!("dial: interreflection (indirect {percent} %)"),
        }
    } else {
        Choice {
            integrator: IntegratorKind::Path,
            indirect_share: Some(share),
            reason: format!("path: lit directly (indirect {percent} %)"),
        }
    }
}

/// 1 − (direct light / all light) over a small `path` render of the camera's view (0 for a
/// black one), PILOT_PASSES passes. Direct light: what `path` finds with no bounce after the
/// camera's hit, from the same paths (`path::pass_light_split`).
pub fn indirect_share(scene: &Scene, width: u32, height: u32, max_bounces: u32, seed: u64) -> f32 {
    pilot(scene, width, height, max_bounces, seed, None)
}

/// Passes after which the pilot may stop early, and how many standard errors its share must
/// lie from the threshold to stop there.
const PILOT_CHECKS: [u64; 2] = [4, 8];
const PILOT_DECIDED_Z: f64 = 4.0;

/// `indirect_share`; with a `threshold`, the pilot stops at a check of PILOT_CHECKS where the
/// share is PILOT_DECIDED_Z standard errors or more from it (the decision is then made; most
/// scenes sit far from the threshold). The standard error is the ratio's, from the spread of
/// the passes' own estimates: stratified passes are not independent, so it overstates the
/// error, and the pilot stops later rather than sooner.
fn pilot(scene: &Scene, width: u32, height: u32, max_bounces: u32, seed: u64, threshold: Option<f32>) -> f32 {
    if max_bounces == 0 {
        return 0.0;
    }
    let pilot_width = PILOT_WIDTH.min(width).max(1);
    let pilot_height = ((height as f64 * pilot_width as f64 / width.max(1) as f64).round() as u32).clamp(1, PILOT_WIDTH * 8);
    let mut sums = Vec::with_capacity(PILOT_PASSES as usize);
    for pass in 0..PILOT_PASSES {
        let ctx = PassContext { width: pilot_width, height: pilot_height, seed, pass, max_bounces, sampling: Sampling::Stratified };
        sums.push(path::pass_light_split(scene, &ctx));
        if let Some(threshold) = threshold {
            if PILOT_CHECKS.contains(&(pass + 1)) && decided(&sums, threshold as f64) {
                break;
            }
        }
    }
    share(&sums).map_or(0.0, |(share, _)| share.clamp(0.0, 1.0) as f32)
}

/// 1 − Σ direct / Σ all over the passes' (all, direct) sums, and its standard error (the
/// ratio estimator's, to first order); None for a black image.
fn share(sums: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = sums.len() as f64;
    let (all, direct) = sums.iter().fold((0.0, 0.0), |a, s| (a.0 + s.0, a.1 + s.1));
    if all.is_nan() || all <= 0.0 {
        return None;
    }
    let ratio = direct / all;
    let spread = sums.iter().map(|(a, d)| (d - ratio * a).powi(2)).sum::<f64>();
    let standard_error = if n > 1.0 { (spread / (n * (n - 1.0))).sqrt() / (all / n) } else { f64::INFINITY };
    Some((1.0 - ratio, standard_error))
}

fn decided(sums: &[(f64, f64)], threshold: f64) -> bool {
    share(sums).is_none_or(|(share, standard_error)| (share - threshold).abs() >= PILOT_DECIDED_Z * standard_error)
}
