//! `auto`, the default integrator: the paper's renderer where its techniques win, `path` where
//! the scene needs none of them ("model only what a scene requires"). Decided once per render
//! from the scene, before the first pass (with technique passes asked for, `dial`, whose
//! techniques they are):
//! 1. a perfect mirror or smooth glass (a delta layer; a κ a texture drives counts as one)
//!    → `dial`: light through them from a small lamp is what path tracing cannot find and the
//!    caustic histogram can;
//! 2. otherwise the share of the image's light that is indirect (reflected more than once),
//!    from a pilot of `path` at PILOT_WIDTH pixels across, direct only and whole, with the
//!    same samples: at INDIRECT_SHARE_FOR_VPLS or more → `dial` (VPLs are faster at diffuse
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
use glam::Vec3;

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
    let share = indirect_share(scene, width, height, max_bounces, seed);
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
/// black one). Direct light: what `path` finds with no bounce after the camera's hit.
pub fn indirect_share(scene: &Scene, width: u32, height: u32, max_bounces: u32, seed: u64) -> f32 {
    let pilot_width = PILOT_WIDTH.min(width).max(1);
    let pilot_height = ((height as f64 * pilot_width as f64 / width.max(1) as f64).round() as u32).clamp(1, PILOT_WIDTH * 8);
    let total = |bounces: u32| -> f64 {
        let mut image = vec![Vec3::ZERO; (pilot_width * pilot_height) as usize];
        let mut sum = 0.0f64;
        for pass in 0..PILOT_PASSES {
            let ctx =
                PassContext { width: pilot_width, height: pilot_height, seed, pass, max_bounces: bounces, sampling: Sampling::Stratified };
            path::render_pass(scene, &ctx, &mut image, None);
            sum += image.iter().map(|c| c.element_sum() as f64).filter(|v| v.is_finite()).sum::<f64>();
        }
        sum
    };
    let all = total(max_bounces);
    if all.is_nan() || all <= 0.0 || max_bounces == 0 {
        return 0.0;
    }
    (1.0 - total(0) / all).clamp(0.0, 1.0) as f32
}
