//! The camera's own ray through a scene: what it sees for the pixel's alpha, holdouts and
//! surfaces invisible to the camera (Cycles' camera ray visibility). Shared by both integrators.
use crate::accel::Hit;
use crate::ray::offset_origin;
use crate::ray::Ray;
use crate::scene::{Scene, SurfacePoint};
use glam::Vec3;

/// What the camera ray sees along one eye path, for the pixel's alpha. The path is the camera's
/// while it has only crossed surfaces straight through (Transparent BSDF: a delta transmission
/// that keeps the direction). Along it, as in Cycles: surfaces invisible to the camera are
/// passed, holdouts take their share of the pixel (alpha 0, nothing shown), and with a
/// transparent background leaving the scene shows no world and leaves that share transparent.
/// Every other ray sees the scene as it is.
pub struct CameraPath {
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
