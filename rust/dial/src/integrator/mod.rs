//! Integrators: each computes one pass, i.e. one estimate per pixel.
pub mod dial;
pub mod caustic_histogram;
pub mod eye_paths;
pub mod path;
pub mod projection_map;
pub mod ray_differential;
pub mod vpl;

use crate::error::{DialError, Result};
use crate::scene::Scene;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Unbiased path tracing with next-event estimation and MIS: the ground truth.
    Path,
    /// The paper's progressive renderer: VPLs, specular gathering, caustic histograms.
    Dial,
}

impl IntegratorKind {
    pub fn parse(name: &str) -> Result<IntegratorKind> {
        match name {
            "path" => Ok(IntegratorKind::Path),
            "dial" => Ok(IntegratorKind::Dial),
            other => Err(DialError::InvalidSettings(format!("unknown integrator '{other}' (known: dial, path)"))),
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
    pub dial: dial::DialSettings,
}

/// The paper's techniques, each a disjoint part of path space; their sum is the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// ES*L: emitters seen directly or through specular bounces only.
    Direct = 0,
    /// EDL, EDD(S|D)*L at directly visible vertices: the VPLs.
    Vpl = 1,
    /// ES+D(S|D)*L: VPLs and caustics gathered at the end of specular eye paths.
    SpecularGathering = 2,
    /// EDS(S|D)*L at directly visible vertices: the caustic histogram.
    Caustic = 3,
}

impl Technique {
    pub const ALL: [Technique; 4] = [Technique::Direct, Technique::Vpl, Technique::SpecularGathering, Technique::Caustic];

    pub fn name(self) -> &'static str {
        match self {
            Technique::Direct => "direct",
            Technique::Vpl => "vpl",
            Technique::SpecularGathering => "specular",
            Technique::Caustic => "caustic",
        }
    }
}

/// One pass's estimates: the combined image and, when asked for, each technique's part.
pub struct PassOutput {
    pub combined: Vec<Vec3>,
    pub techniques: Option<[Vec<Vec3>; 4]>,
}

impl PassOutput {
    pub fn new(pixels: usize, with_techniques: bool) -> PassOutput {
        PassOutput { combined: vec![Vec3::ZERO; pixels], techniques: with_techniques.then(|| std::array::from_fn(|_| vec![Vec3::ZERO; pixels])) }
    }

    fn clear(&mut self) {
        self.combined.fill(Vec3::ZERO);
        if let Some(t) = &mut self.techniques {
            t.iter_mut().for_each(|b| b.fill(Vec3::ZERO));
        }
    }

    /// Adds `value` to the pixel, in the combined image and in its technique's part.
    pub fn add(&mut self, pixel: usize, technique: Technique, value: Vec3) {
        self.combined[pixel] += value;
        if let Some(t) = &mut self.techniques {
            t[technique as usize][pixel] += value;
        }
    }
}

/// What a pass did: rays, and for `dial` which techniques ran and their time.
#[derive(Clone, Copy, Debug, Default)]
pub struct PassStats {
    pub rays: u64,
    /// Seconds spent on eye paths, VPLs (generation, culling, gathering), caustics, bias compensation.
    pub eye_seconds: f64,
    pub vpl_seconds: f64,
    pub caustic_seconds: f64,
    pub compensation_seconds: f64,
    pub vpls_stored: u64,
    pub vpls_kept: u64,
    pub photons_emitted: u64,
    pub photons_traced: u64,
    pub caustics_ran: bool,
    pub spectral_ran: bool,
    pub compensation_ran: bool,
}

/// Renders one pass into `out` (top row first).
pub fn render_pass(kind: IntegratorKind, scene: &Scene, ctx: &PassContext, out: &mut PassOutput) -> PassStats {
    out.clear();
    match kind {
        IntegratorKind::Path => {
            // The reference does not split path space: its technique parts stay zero.
            let rays = path::render_pass(scene, ctx, &mut out.combined);
            PassStats { rays, ..PassStats::default() }
        }
        IntegratorKind::Dial => dial::render_pass(scene, ctx, out),
    }
}
