//! Integrators: each computes one pass, i.e. one estimate per pixel.
//! - `path`: unidirectional path tracing, the ground truth the other is tested against;
//! - `ppgi`: the paper's progressive point-light-based renderer (the integrator users call "dial");
//! - `choice`: `auto`, the default, which takes one of the two for the scene.
mod camera_path;
pub mod choice;
pub mod emission;
pub mod path;
pub mod ppgi;

pub(crate) use camera_path::CameraPath;

use crate::error::{DialError, Result};
use crate::film::PassImage;
use crate::math::rng::Sampling;
use crate::scene::Scene;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Unbiased path tracing with next-event estimation and MIS: the ground truth.
    Path,
    /// The paper's progressive renderer: VPLs, specular gathering, caustic histograms.
    Dial,
    /// The default: `Dial` or `Path`, chosen for the scene when the render starts (`choice`).
    #[default]
    Auto,
}

impl IntegratorKind {
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Path => "path",
            IntegratorKind::Dial => "dial",
            IntegratorKind::Auto => "auto",
        }
    }

    pub fn parse(name: &str) -> Result<IntegratorKind> {
        match name {
            "path" => Ok(IntegratorKind::Path),
            "dial" => Ok(IntegratorKind::Dial),
            "auto" => Ok(IntegratorKind::Auto),
            other => Err(DialError::InvalidSettings(format!("unknown integrator '{other}' (known: auto, dial, path)"))),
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
    /// How the pass's random streams are drawn (`math::rng`).
    pub sampling: Sampling,
}

/// Rays a pass cast, by what they were for (the benchmark's rays per second by kind).
#[derive(Clone, Copy, Debug, Default)]
pub struct RayCounts {
    /// Eye paths: camera rays, specular bounces, glossy next-event rays (all of `path`'s rays).
    pub eye: u64,
    /// VPL random walks and the culling probes' visibility rays.
    pub light_paths: u64,
    /// Visibility between eye vertices and VPLs while gathering.
    pub visibility: u64,
    /// Caustic photons.
    pub photon: u64,
    /// Bias compensation's gathering rays and their visibility rays.
    pub compensation: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.eye + self.light_paths + self.visibility + self.photon + self.compensation
    }

    fn add(&mut self, other: &RayCounts) {
        self.eye += other.eye;
        self.light_paths += other.light_paths;
        self.visibility += other.visibility;
        self.photon += other.photon;
        self.compensation += other.compensation;
    }
}

/// What a pass did: its rays, and for the paper's renderer which techniques ran and their time.
#[derive(Clone, Copy, Debug, Default)]
pub struct PassStats {
    pub rays: RayCounts,
    pub ppgi: ppgi::TechniqueStats,
}

impl PassStats {
    /// Sums `pass` into these totals.
    pub fn accumulate(&mut self, pass: &PassStats) {
        self.rays.add(&pass.rays);
        self.ppgi.accumulate(&pass.ppgi);
    }
}

/// Renders one pass into `out` (top row first); `dial` holds the paper's renderer's settings.
/// `out`'s parts, if any, are the paper's techniques (`ppgi::Technique::ALL`). `Auto` is the
/// session's to resolve (`choice::choose`) before the first pass; given here, it renders as `Dial`.
pub fn render_pass(kind: IntegratorKind, scene: &Scene, ctx: &PassContext, dial: &ppgi::DialSettings, out: &mut PassImage) -> PassStats {
    out.clear();
    match kind {
        IntegratorKind::Path => {
            // The reference does not split path space: its technique parts stay zero.
            let rays = path::render_pass(scene, ctx, &mut out.combined, out.alpha.as_deref_mut());
            PassStats { rays: RayCounts { eye: rays, ..RayCounts::default() }, ..PassStats::default() }
        }
        IntegratorKind::Dial | IntegratorKind::Auto => ppgi::render_pass(scene, ctx, dial, out),
    }
}
