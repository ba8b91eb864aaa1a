//! Integrators: each computes one pass, i.e. one estimate per pixel.
pub mod dial;
pub mod caustic_histogram;
pub mod eye_paths;
pub mod gathering;
pub mod path;
pub mod projection_map;
pub mod ray_differential;
pub mod visibility_benchmark;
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

/// One pass's estimates: the combined image and, when asked for, each technique's part and
/// each pixel's alpha (coverage, with a transparent background).
pub struct PassOutput {
    pub combined: Vec<Vec3>,
    pub techniques: Option<[Vec<Vec3>; 4]>,
    pub alpha: Option<Vec<f32>>,
}

impl PassOutput {
    pub fn new(pixels: usize, with_techniques: bool) -> PassOutput {
        PassOutput { combined: vec![Vec3::ZERO; pixels], techniques: with_techniques.then(|| std::array::from_fn(|_| vec![Vec3::ZERO; pixels])), alpha: None }
    }

    /// The same with an alpha per pixel (for a scene whose background is transparent).
    pub fn with_alpha(mut self, with_alpha: bool) -> PassOutput {
        self.alpha = with_alpha.then(|| vec![1.0; self.combined.len()]);
        self
    }

    fn clear(&mut self) {
        self.combined.fill(Vec3::ZERO);
        if let Some(a) = &mut self.alpha {
            a.fill(1.0);
        }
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

/// What a pass did: rays, and for `dial` which techniques ran and their time.
#[derive(Clone, Copy, Debug, Default)]
pub struct PassStats {
    pub rays: RayCounts,
    /// Seconds spent on eye paths, VPLs (generation, culling, gathering), caustics, bias compensation.
    pub eye_seconds: f64,
    pub vpl_seconds: f64,
    /// The part of `vpl_seconds` spent gathering (every eye vertex against every VPL).
    pub gather_seconds: f64,
    pub caustic_seconds: f64,
    pub compensation_seconds: f64,
    pub vpls_stored: u64,
    pub vpls_kept: u64,
    pub photons_emitted: u64,
    pub photons_traced: u64,
    /// Photon deposits that landed in a caustic bin (a photon may land in several).
    pub photons_stored: u64,
    pub caustics_ran: bool,
    pub spectral_ran: bool,
    pub compensation_ran: bool,
}

impl PassStats {
    /// Sums `pass` into these totals.
    pub fn accumulate(&mut self, pass: &PassStats) {
        self.rays.add(&pass.rays);
        self.eye_seconds += pass.eye_seconds;
        self.vpl_seconds += pass.vpl_seconds;
        self.gather_seconds += pass.gather_seconds;
        self.caustic_seconds += pass.caustic_seconds;
        self.compensation_seconds += pass.compensation_seconds;
        self.vpls_stored += pass.vpls_stored;
        self.vpls_kept += pass.vpls_kept;
        self.photons_emitted += pass.photons_emitted;
        self.photons_traced += pass.photons_traced;
        self.photons_stored += pass.photons_stored;
        self.caustics_ran |= pass.caustics_ran;
        self.spectral_ran |= pass.spectral_ran;
        self.compensation_ran |= pass.compensation_ran;
    }
}

/// Renders one pass into `out` (top row first).
pub fn render_pass(kind: IntegratorKind, scene: &Scene, ctx: &PassContext, out: &mut PassOutput) -> PassStats {
    out.clear();
    match kind {
        IntegratorKind::Path => {
            // The reference does not split path space: its technique parts stay zero.
            let rays = path::render_pass(scene, ctx, &mut out.combined, out.alpha.as_deref_mut());
            PassStats { rays: RayCounts { eye: rays, ..RayCounts::default() }, ..PassStats::default() }
        }
        IntegratorKind::Dial => dial::render_pass(scene, ctx, out),
    }
}

/// Film Transparent along one camera path: whether the path has only crossed surfaces straight
/// through (Transparent BSDF, volume boundaries: a delta transmission that keeps the direction),
/// so that leaving the scene makes the pixel transparent instead of showing the world. Cycles
/// treats camera rays so: the world is hidden from them, and still lights everything else.
pub(crate) struct Transparency {
    pub straight: bool,
}

impl Transparency {
    pub fn new(scene: &Scene) -> Transparency {
        Transparency { straight: scene.transparent_background }
    }

    /// After a scattering event from direction `dir` to `wi` sampled as `bs`.
    pub fn scattered(&mut self, bs: &crate::material::BsdfSample, dir: Vec3, wi: Vec3) {
        self.straight &= bs.delta && bs.kind == crate::material::LayerKind::Transmit && wi.dot(dir.normalize()) > 1.0 - 1e-6;
    }

    /// The transparency an escaped straight path with throughput `beta` estimates: its mean.
    pub fn escaped(&self, beta: Vec3) -> f32 {
        (beta.x + beta.y + beta.z) / 3.0
    }
}
