//! Integrators: each computes one pass, i.e. one estimate per pixel.
pub mod eye_paths;
pub mod path;
pub mod ray_differential;
pub mod vpl;

use crate::error::{DialError, Result};
use crate::scene::Scene;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Unbiased path tracing with next-event estimation and MIS: the ground truth.
    Path,
}

impl IntegratorKind {
    pub fn parse(name: &str) -> Result<IntegratorKind> {
        match name {
            "path" => Ok(IntegratorKind::Path),
            other => Err(DialError::InvalidSettings(format!("unknown integrator '{other}' (known: path)"))),
        }
    }
}

/// What one pass needs to know besides the scene.
#[derive(Clone, Copy, Debug)]
pub struct PassContext {
    pub width: u32,
    pub height: u32,
    pub seed: u64,
    pub pass: u64,
    /// Maximum scattering events after the camera hit (Cycles' "Total" bounces).
    pub max_bounces: u32,
}

/// Renders one pass into `out` (one estimate per pixel, top row first) and returns the number
/// of rays traced.
pub fn render_pass(kind: IntegratorKind, scene: &Scene, ctx: &PassContext, out: &mut [Vec3]) -> u64 {
    match kind {
        IntegratorKind::Path => path::render_pass(scene, ctx, out),
    }
}
