//! Integrators: each computes one pass, i.e. one estimate per pixel.
pub mod caustic_histogram;
pub mod dial;
pub mod eye_paths;
pub mod gathering;
pub mod path;
pub mod projection_map;
pub mod ray_differential;
pub mod visibility_benchmark;
pub mod vpl;

use crate::accel::{Hit, Ray};
use crate::error::{DialError, Result};
use crate::scene::{offset_origin, Scene, SurfacePoint};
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
        PassOutput {
            combined: vec![Vec3::ZERO; pixels],
            techniques: with_techniques.then(|| std::array::from_fn(|_| vec![Vec3::ZERO; pixels])),
            alpha: None,
        }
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

/// What the camera ray sees along one eye path, for the pixel's alpha. The path is the camera's
/// while it has only crossed surfaces straight through (Transparent BSDF: a delta transmission
/// that keeps the direction). Along it, as in Cycles: surfaces invisible to the camera are
/// passed, holdouts take their share of the pixel (alpha 0, nothing shown), and with a
/// transparent background leaving the scene shows no world and leaves that share transparent.
/// Every other ray sees the scene as it is.
pub(crate) struct CameraPath {
    /// Still the camera's ray.
    pub camera: bool,
    transparent_background: bool,
    check_hits: bool,
    /// Expected share of the pixel taken by holdouts so far.
    holdout: f32,
    /// Surfaces passed because the camera does not see them (bounded by MAX_PASSED_SURFACES).
    passed: u32,
    /// Distance the ray travelled to surfaces it passed since `take_passed_distance`.
    passed_distance: f32,
}

/// Most invisible surfaces one camera ray passes (a guard, far above any real scene's count).
const MAX_PASSED_SURFACES: u32 = 1024;

impl CameraPath {
    pub fn new(scene: &Scene) -> CameraPath {
        // A scene with neither a transparent background nor a camera response has nothing to
        // track: the path is not "the camera's" from the start, and every check below is one branch.
        CameraPath {
            camera: scene.transparent_background || scene.has_camera_response,
            transparent_background: scene.transparent_background,
            check_hits: scene.has_camera_response,
            holdout: 0.0,
            passed: 0,
            passed_distance: 0.0,
        }
    }

    /// The first hit along `ray` that this path sees: while it is the camera's ray, surfaces
    /// invisible to the camera are passed (`ray` then starts past them, within the same clip
    /// range; each pass is counted in `rays`).
    pub fn intersect(&mut self, scene: &Scene, ray: &mut Ray, rays: &mut u64) -> Option<(Hit, SurfacePoint)> {
        loop {
            let hit = scene.intersect(ray);
            match hit {
                Some((h, sp))
                    if self.camera && self.check_hits && !scene.material(&sp).camera.visible && self.passed < MAX_PASSED_SURFACES =>
                {
                    self.passed += 1;
                    self.passed_distance += h.t * ray.dir.length();
                    *rays += 1;
                    let origin = offset_origin(sp.p, sp.ng, sp.offset, ray.dir);
                    *ray = Ray { origin, dir: ray.dir, tmin: 0.0, tmax: ray.tmax - h.t };
                }
                other => return other,
            }
        }
    }

    /// The distance travelled through passed surfaces since the last call (ray differentials
    /// spread over the whole way from the camera).
    pub fn take_passed_distance(&mut self) -> f32 {
        std::mem::take(&mut self.passed_distance)
    }

    /// The camera's ray met a surface of `material` with throughput `beta`: a holdout takes its
    /// share of the pixel. True when the surface is all holdout and the path ends there.
    pub fn holdout(&mut self, material: &crate::material::Material, beta: Vec3) -> bool {
        if !self.camera || material.camera.holdout <= 0.0 {
            return false;
        }
        self.holdout += mean(beta) * material.camera.holdout;
        material.camera.holdout >= 1.0
    }

    /// After a scattering event from direction `dir` to `wi` sampled as `bs`.
    pub fn scattered(&mut self, bs: &crate::material::BsdfSample, dir: Vec3, wi: Vec3) {
        self.camera = self.camera && bs.delta && bs.kind == crate::material::LayerKind::Transmit && wi.dot(dir.normalize()) > 1.0 - 1e-6;
    }

    /// Whether leaving the scene now hides the world: the camera's ray with a transparent background.
    pub fn hides_world(&self) -> bool {
        self.camera && self.transparent_background
    }

    /// The pixel's alpha from this path, leaving the scene with throughput `beta` (`escaped`)
    /// or ending on a surface: 1 less the holdouts' share and the share that went out
    /// through a transparent background.
    pub fn alpha(&self, escaped: Option<Vec3>) -> f32 {
        let transparency = match escaped {
            Some(beta) if self.hides_world() => mean(beta),
            _ => 0.0,
        };
        1.0 - self.holdout - transparency
    }
}

fn mean(v: Vec3) -> f32 {
    (v.x + v.y + v.z) / 3.0
}
