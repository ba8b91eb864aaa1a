//! Caustic histograms, the paper's Section 5.3: the EDS(S|D)*L paths, i.e. light that reaches
//! a directly gathered diffuse eye vertex after at least one specular bounce. (Eye vertices at
//! the end of specular eye paths are bins too, which gives specular gathering its caustics.)
//!
//! Each pass: the bins are the pass's eye vertices, a sphere of the vertex's `radius` (the
//! ray-differential footprint of half a pixel) times the pass's `radius_scale` around its
//! position, and with bias compensation one vertex of each eye vertex's compensation walk, with
//! the eye vertex's radius (`compensation::WalkBin`: light through glass that the clamp
//! removed from the VPLs there). `photons` photons leave
//! the pass's primary VPLs: photon i picks a primary uniformly and samples its emission, with
//! flux Φ_vpl / photons (so the photons' mean flux is the primary set's power estimate). The
//! first hit must continue through a specular layer (`scatter_particle` with
//! `LayerFilter::Specular`; a diffuse layer or absorption chosen ends it: those paths belong
//! to the VPLs). After that, every hit on a material with a diffuse layer deposits into every
//! bin whose sphere contains the hit, and the photon goes on through specular layers only.
//! Russian roulette on the flux relative to the start from the second specular bounce on.
//! Estimator, for vertex v with radius r:
//!
//!   L_v = Σ_{photons k inside v's sphere} f_v(w_in,k) · Φ_k / (π r²)
//!
//! with f_v = `EyeVertex::diffuse_response` (eye throughput × diffuse-layer BSDF): the mean
//! irradiance over the bin's disc, biased only by the bin's size (half a pixel's footprint,
//! shrinking with passes when `caustic_radius_alpha` < 1).
//! The paper deposits into the single closest containing bin instead, so that bins never
//! overlap; but each bin still divides by its whole disc, so where bins overlap that loses the
//! part of the disc a closer bin takes (about half the caustic on the caustic sample scene:
//! docs/benchmarks.md). Dial gives every containing bin the photon (`caustic_bins`).
//! L S+ D E from the sources in `primaries`: the primary VPLs; a caller may add
//! `PrimaryVpl::Reflected` surface VPLs for indirect caustics (the paper's Section 8), which
//! this module treats like any other source.
//!
//! Settings (`CausticSettings`, the renderer's `photons_per_pixel`, `projection_maps` and
//! `caustic_radius_alpha`, and the pass's `max_bounces`). The bins' radius is the footprint's
//! times `radius_scale`, which shrinks pass by pass when `caustic_radius_alpha` < 1 (progressive
//! photon mapping's schedule), so that the bins' blur vanishes in the limit. Photon hits per
//! path as in `vpl::generate`, so a deposit after k specular bounces is a path of k + 1
//! scattering events, Dial's total bounce count.
//!
//! Projection maps (`projection_map`): per primary VPL with a position, the directions in
//! which specular triangles can be met first; a photon sampled outside them is rejected
//! without a ray but still counts as emitted, which leaves the estimator unchanged: it could
//! only have hit diffuse geometry first and been discarded. Directional primaries (sun,
//! world) have no map and trace every photon.
//!
//! Determinism: photon i's random stream is keyed by i (Purpose::Photon); photons run in
//! fixed chunks of `CHUNK` on rayon and the chunks' deposits are added in chunk order, so a
//! pass is bit-identical whatever the thread count. Rejection draws no random number, so maps
//! on and off give bit-identical results too.
//!
//! Bins are searched with a hash grid of power-of-two radius classes (`caustic_bins`).
use super::caustic_bins::Bins;
use super::eye_paths::EyeVertex;
use super::particle_walk;
use super::projection_map::{self, Coverage, SpecularClusters};
use super::vpl::PrimaryVpl;
use super::DialSettings;
use crate::material::LayerFilter;
use crate::math::rng::{Purpose, Sampling};
use crate::math::Sampler;
use crate::scene::Scene;

use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::PI;
use std::time::Instant;

/// Photons per parallel work item; fixed so the merge order does not depend on threads.
pub const CHUNK: u32 = 4096;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CausticSettings {
    /// Photons emitted per pass (rejected ones included).
    pub photons: u32,
    pub projection_maps: bool,
    /// Photon hits per path (see the module doc).
    pub max_bounces: u32,
    /// How photons' random streams are drawn (`math::rng`).
    pub sampling: Sampling,
    /// The bins' radius over the eye vertex's footprint radius, this pass
    /// (`DialSettings::caustic_radius_scale`).
    pub radius_scale: f32,
}

impl CausticSettings {
    /// The caustic histogram's share of the renderer's settings, for pass `pass` of an image of
    /// `pixels` pixels.
    pub fn of(dial: &DialSettings, pixels: u64, max_bounces: u32, pass: u64) -> CausticSettings {
        CausticSettings {
            photons: dial.photons_per_pass(pixels),
            projection_maps: dial.projection_maps,
            max_bounces,
            sampling: Sampling::default(),
            radius_scale: dial.caustic_radius_scale(pass),
        }
    }
}

#[derive(Default, Clone, Debug)]
pub struct CausticStats {
    pub photons_emitted: u64,
    /// Photons whose first ray was shot (after projection-map rejection).
    pub photons_traced: u64,
    /// Deposits that landed in a bin.
    pub photons_deposited: u64,
    pub rays: u64,
    pub projection_map_seconds: f64,
    pub bins: u64,
}

/// Bytes per bin that `gather` holds at most while its bins are built and gathered, an upper
/// bound for `RenderSettings::memory_estimate`: the bin's vertex reference (8) and radiance
/// (12), its sphere as the builder's input and as kept (2 × 16) and level (4), and per grid
/// cell the bin overlaps
/// (at most 2 per axis, 8): its (hash, bin) pair with the collected vector's growth slack
/// (2 × 8), its entry (4) and its share of the slot starts and their copy (2 × 2 × 4).
pub const BYTES_PER_BIN: u64 = 8 + 12 + 2 * 16 + 4 + 8 * (2 * 8 + 4 + 2 * 2 * 4);

/// Whether a pass's caustic histogram has anything to do: specular layers to send photons
/// through, and photons.
pub fn runs(scene: &Scene, settings: &CausticSettings) -> bool {
    !scene.specular_prims.is_empty() && settings.photons > 0
}

/// Returns, per bin, the caustic radiance to add to its pixel: the bins are the vertices of
/// `groups` in order (a pass's eye vertices, then the compensation walk's bins:
/// `compensation::WalkBin`), and so is the result.
pub fn gather(
    scene: &Scene,
    groups: &[&[EyeVertex]],
    primaries: &[PrimaryVpl],
    settings: &CausticSettings,
    seed: u64,
    pass: u64,
) -> (Vec<Vec3>, CausticStats) {
    let vertices: Vec<&EyeVertex> = groups.iter().flat_map(|g| g.iter()).collect();
    let mut out = vec![Vec3::ZERO; vertices.len()];
    let mut stats = CausticStats::default();
    // Without specular geometry no photon can survive its first hit; with fewer than two
    // hits per path none can deposit.
    if !runs(scene, settings) || vertices.is_empty() || primaries.is_empty() || settings.max_bounces < 2 {
        return (out, stats);
    }
    // Maps and bins are independent: built side by side (the bins' counting sort is serial).
    let ((coverage, map_seconds), bins) = rayon::join(
        || {
            let start = Instant::now();
            let maps = settings.projection_maps.then(|| {
                let clusters = SpecularClusters::new(scene);
                primaries.par_iter().map(|vpl| projection_map::build(scene, &clusters, vpl)).collect::<Vec<Coverage>>()
            });
            (maps, start.elapsed().as_secs_f64())
        },
        || Bins::build(&vertices.iter().map(|v| v.sp.p.extend(v.radius * settings.radius_scale)).collect::<Vec<_>>()),
    );
    if coverage.is_some() {
        stats.projection_map_seconds = map_seconds;
    }
    let tracer = PhotonTracer { scene, primaries, coverage: coverage.as_deref(), settings, seed, pass };
    let chunks: Vec<(Vec<(u32, Vec3)>, PhotonCounts)> = (0..settings.photons.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut deposits = Vec::new();
            let mut counts = PhotonCounts::default();
            let mut deposited = 0;
            let mut containing = Vec::new();
            for i in c * CHUNK..((c + 1) * CHUNK).min(settings.photons) {
                tracer.trace(i, &mut counts, |p, w_in, flux| {
                    // Every bin that contains the photon gets it (see the module doc for why not
                    // only the closest one).
                    bins.containing(p, &mut containing);
                    deposited += !containing.is_empty() as u64;
                    for &b in &containing {
                        let v = vertices[b as usize];
                        let r = v.radius * settings.radius_scale;
                        let value = v.diffuse_response(scene, w_in) * flux / (PI * r * r);
                        if value.max_element() > 0.0 {
                            deposits.push((b, value));
                        }
                    }
                });
            }
            counts.deposited = deposited;
            (deposits, counts)
        })
        .collect();
    for (deposits, counts) in chunks {
        for (b, value) in deposits {
            out[b as usize] += value;
        }
        stats.photons_traced += counts.traced;
        stats.photons_deposited += counts.deposited;
        stats.rays += counts.rays;
    }
    stats.photons_emitted = settings.photons as u64;
    stats.bins = vertices.len() as u64;
    (out, stats)
}

/// What a run of photons did (`PhotonTracer::trace` adds to `traced` and `rays`).
#[derive(Default, Clone, Copy, Debug)]
pub struct PhotonCounts {
    /// Photons whose first ray was shot (after projection-map rejection).
    pub traced: u64,
    /// Photons that landed in at least one bin (counted by `gather`, not by `trace`).
    pub deposited: u64,
    /// Rays the photons' walks cast.
    pub rays: u64,
}

/// What every photon of a pass shares.
pub struct PhotonTracer<'a> {
    scene: &'a Scene,
    primaries: &'a [PrimaryVpl],
    coverage: Option<&'a [Coverage]>,
    settings: &'a CausticSettings,
    seed: u64,
    pass: u64,
}

impl<'a> PhotonTracer<'a> {
    /// A pass's photons; `coverage`: a projection map per primary, or `None` to trace them all.
    pub fn new(
        scene: &'a Scene,
        primaries: &'a [PrimaryVpl],
        coverage: Option<&'a [Coverage]>,
        settings: &'a CausticSettings,
        seed: u64,
        pass: u64,
    ) -> PhotonTracer<'a> {
        PhotonTracer { scene, primaries, coverage, settings, seed, pass }
    }

    /// Traces photon `i`, calling `deposit(point, w_in, flux)` at each diffuse hit after a
    /// specular bounce. Generic rather than `dyn`: it runs once per deposit.
    pub fn trace(&self, i: u32, counts: &mut PhotonCounts, mut deposit: impl FnMut(Vec3, Vec3, Vec3)) {
        let scene = self.scene;
        let mut s = Sampler::for_path(self.settings.sampling, self.seed, self.pass, Purpose::Photon, i, self.settings.photons);
        let n = self.primaries.len();
        let k = ((s.next_f32() * n as f32) as usize).min(n - 1);
        let Some((ray, flux)) = self.primaries[k].sample_emission(scene, &mut s) else { return };
        if let Some(maps) = self.coverage {
            if !maps[k].admits(ray.dir) {
                return;
            }
        }
        counts.traced += 1;
        // The first hit must continue through a specular layer; after that, every diffuse hit deposits.
        counts.rays += particle_walk::walk(
            scene,
            ray,
            flux / self.settings.photons as f32,
            LayerFilter::Specular,
            self.settings.max_bounces,
            &mut s,
            |hit| {
                if hit.depth > 1 {
                    deposit(hit.sp.p, hit.w_in, hit.flux);
                }
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emitter::EmissionPoint;
    use crate::math::sampling::uniform_sphere;
    use crate::ray::spawn_offset;
    use crate::testing::*;
    use crate::{LightDesc, LightShape};

    fn primaries(scene: &Scene, seed: u64, pass: u64, n: u32) -> Vec<PrimaryVpl> {
        (0..n).filter_map(|i| PrimaryVpl::sample(scene, &mut Sampler::new(seed, pass, Purpose::LightPath, i as u64))).collect()
    }

    fn total(values: &[Vec3]) -> f64 {
        values.iter().map(|v| v.x as f64).sum()
    }

    fn mean_var(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        (mean, x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0))
    }

    #[test]
    fn caustic_no_specular_geometry_traces_no_photon() {
        let mut b = Builder::default();
        let ground = b.material(lambert(0.8));
        let light = b.material(emitter(50.0));
        b.quad(Vec3::ZERO, Vec3::X * 5.0, Vec3::Y * 5.0, ground);
        b.aimed_quad(0.3, Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, light);
        let scene = b.build(Vec3::new(0.0, -4.0, 2.0), Vec3::ZERO);
        assert!(scene.specular_prims.is_empty());
        let vertices = floor_grid(&scene);
        let vpls = primaries(&scene, 1, 0, 16);
        let (out, stats) = gather(&scene, &[&vertices], &vpls, &CausticSettings::of(&DialSettings::default(), 65_536, 12, 0), 1, 0);
        assert_eq!(out.len(), vertices.len());
        assert!(out.iter().all(|v| *v == Vec3::ZERO));
        assert_eq!((stats.photons_emitted, stats.photons_traced, stats.rays, stats.bins, stats.projection_map_seconds), (0, 0, 0, 0, 0.0));

        // No bins or no primaries: nothing traced either, even with glass in the scene.
        let glass_scene = caustic_scene(1);
        let vpls = primaries(&glass_scene, 1, 0, 16);
        let (out, stats) = gather(&glass_scene, &[], &vpls, &CausticSettings::of(&DialSettings::default(), 65_536, 12, 0), 1, 0);
        assert!(out.is_empty() && stats.rays == 0 && stats.photons_traced == 0);
        let vertices = floor_grid(&glass_scene);
        let (out, stats) = gather(&glass_scene, &[&vertices], &[], &CausticSettings::of(&DialSettings::default(), 65_536, 12, 0), 1, 0);
        assert!(out.iter().all(|v| *v == Vec3::ZERO) && stats.rays == 0);
    }

    #[test]
    fn caustic_projection_maps_do_not_change_the_estimate() {
        let scene = caustic_scene(2);
        let vertices = floor_grid(&scene);
        let on = CausticSettings { photons: 40_000, ..CausticSettings::of(&DialSettings::default(), 65_536, 12, 0) };
        let off = CausticSettings { projection_maps: false, ..on };

        // Same seed: rejection draws no random number and only drops photons whose first hit
        // is diffuse, so the images are bit-identical.
        let vpls = primaries(&scene, 3, 0, 16);
        let (a, stats_on) = gather(&scene, &[&vertices], &vpls, &on, 3, 0);
        let (b, stats_off) = gather(&scene, &[&vertices], &vpls, &off, 3, 0);
        assert_eq!(a, b);
        assert!(total(&a) > 0.0, "the grid sees the caustic");
        assert_eq!(stats_on.photons_emitted, stats_off.photons_emitted);
        assert_eq!(stats_off.photons_traced, stats_off.photons_emitted);
        assert!(stats_on.photons_traced * 20 < stats_on.photons_emitted, "maps reject most photons: {stats_on:?}");
        assert_eq!(stats_on.photons_deposited, stats_off.photons_deposited);

        // Independent seeds (maps on: seed 10, off: seed 20), 8 passes each: the mean caustic
        // power over the grid agrees within 4 standard errors of the difference,
        // σ = sqrt(s²_on/8 + s²_off/8) from the passes' sample variances.
        let passes = 8;
        let run = |settings: &CausticSettings, seed: u64| -> Vec<f64> {
            (0..passes)
                .map(|pass| total(&gather(&scene, &[&vertices], &primaries(&scene, seed, pass, 16), settings, seed, pass).0))
                .collect()
        };
        let (m_on, v_on) = mean_var(&run(&on, 10));
        let (m_off, v_off) = mean_var(&run(&off, 20));
        let sigma = (v_on / passes as f64 + v_off / passes as f64).sqrt();
        assert!((m_on - m_off).abs() < 4.0 * sigma, "maps on {m_on} vs off {m_off}, σ {sigma}");
        assert!(sigma < 0.1 * m_on, "the comparison is tight enough to mean something: σ {sigma}, mean {m_on}");
    }

    /// Every direction from the VPL whose first hit is specular must be admitted; so must
    /// every emission ray that `sample_emission` makes (origins off the VPL position).
    fn assert_conservative(scene: &Scene, vpl: &PrimaryVpl, directions: u32) -> Coverage {
        let coverage = projection_map::build(scene, &SpecularClusters::new(scene), vpl);
        let specular: std::collections::HashSet<u32> = scene.specular_prims.iter().copied().collect();
        let hits_specular = |ray: &crate::ray::Ray| scene.intersect(ray).is_some_and(|(_, sp)| specular.contains(&sp.prim));
        let mut s = Sampler::new(7, 0, Purpose::Photon, 99);
        let mut hits = 0;
        for _ in 0..directions {
            let d = uniform_sphere(s.next_2d());
            let ray = match *vpl {
                PrimaryVpl::Emitter(EmissionPoint::Surface { p, n, two_sided, .. }) => {
                    let side = if d.dot(n) >= 0.0 {
                        n
                    } else if two_sided {
                        -n
                    } else {
                        continue;
                    };
                    crate::ray::Ray::new(crate::ray::offset_origin(p, side, spawn_offset(p), d), d)
                }
                PrimaryVpl::Emitter(EmissionPoint::Point { p, .. }) => crate::ray::Ray::new(p, d),
                PrimaryVpl::Reflected { vpl, .. } => scene.spawn_ray(&vpl.sp, d),
                PrimaryVpl::Emitter(EmissionPoint::Directional { .. }) => unreachable!("directional VPLs have no map"),
            };
            if hits_specular(&ray) {
                hits += 1;
                assert!(coverage.admits(d), "direction {d:?} from {vpl:?} hits specular geometry but its cell is unmarked");
            }
            if let Some((ray, _)) = vpl.sample_emission(scene, &mut s) {
                if hits_specular(&ray) {
                    hits += 1;
                    assert!(coverage.admits(ray.dir), "emission ray {ray:?} from {vpl:?} hits specular geometry but its cell is unmarked");
                }
            }
        }
        assert!(hits > 0, "the test shot at the specular geometry: {vpl:?}");
        coverage
    }

    fn point(p: Vec3, radius: f32) -> PrimaryVpl {
        PrimaryVpl::Emitter(EmissionPoint::Point { p, radius, soft: false, intensity: Vec3::ONE, spot: None, light: 0 })
    }

    #[test]
    fn caustic_projection_map_is_conservative() {
        // The glass sphere seen from the emitter, from close by, from inside, from a point
        // light whose sphere nearly touches it.
        let scene = caustic_scene(2);
        for vpl in primaries(&scene, 5, 0, 6) {
            let c = assert_conservative(&scene, &vpl, 200_000);
            assert!(c.solid_angle_fraction() < 0.02, "a tight map from the emitter: {}", c.solid_angle_fraction());
        }
        assert_conservative(&scene, &point(Vec3::new(0.05, 0.0, 1.1), 0.0), 100_000);
        assert_conservative(&scene, &point(Vec3::new(1.0, 0.3, 0.6), 0.05), 100_000);
        assert_conservative(&scene, &point(Vec3::new(0.0, -1.2, 0.5), 0.3), 100_000);
        assert!(matches!(assert_conservative(&scene, &point(Vec3::new(0.1, 0.2, 0.5), 0.0), 20_000), Coverage::Everything));
        assert!(matches!(assert_conservative(&scene, &point(Vec3::new(0.0, -1.2, 0.5), 0.4), 20_000), Coverage::Everything));

        // Single mirror triangles that a box of the projected vertices would miss parts of:
        // around either pole, across φ = ±π, an edge bulging towards the pole, a sliver
        // almost edge-on, a huge plane just under the VPL; and a one-sided emitter.
        let cases: [[Vec3; 3]; 7] = [
            [Vec3::new(1.0, 0.0, 1.0), Vec3::new(-0.5, 0.87, 1.0), Vec3::new(-0.5, -0.87, 1.0)],
            [Vec3::new(0.3, 0.1, -0.5), Vec3::new(-0.2, 0.3, -0.6), Vec3::new(-0.1, -0.4, -0.4)],
            [Vec3::new(-2.0, 0.5, 0.2), Vec3::new(-2.0, -0.5, 0.3), Vec3::new(-2.0, 0.0, -0.4)],
            [Vec3::new(1.0, 0.0, 0.5), Vec3::new(-0.98, 0.17, 0.5), Vec3::new(0.0, 1.2, 0.3)],
            [Vec3::new(1.0, -1.0, 1e-3), Vec3::new(1.0, 1.0, 1e-3), Vec3::new(3.0, 0.0, 2e-3)],
            [Vec3::new(-10.0, -10.0, -0.01), Vec3::new(10.0, -10.0, -0.01), Vec3::new(0.0, 10.0, -0.01)],
            [Vec3::new(0.0, -30.0, 5.0), Vec3::new(0.1, -30.0, 5.0), Vec3::new(0.0, -30.1, 5.2)],
        ];
        for tri in cases {
            let mut b = Builder::default();
            let m = b.material(mirror());
            let floor = b.material(lambert(0.5));
            b.tri(tri[0], tri[1], tri[2], m);
            b.quad(Vec3::new(0.0, 0.0, -50.0), Vec3::X * 100.0, Vec3::Y * 100.0, floor);
            let scene = b.build(Vec3::new(0.0, -5.0, 1.0), Vec3::ZERO);
            let c = assert_conservative(&scene, &point(Vec3::ZERO, 0.0), 400_000);
            assert!(!matches!(c, Coverage::Everything), "{tri:?} has a real map");
        }
        // A one-sided emitter facing +Z: triangles wholly behind it cannot be reached.
        let mut b = Builder::default();
        let m = b.material(mirror());
        b.tri(Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 1.0, -1.0), Vec3::new(0.0, -1.0, 0.05), m);
        let scene = b.build(Vec3::new(0.0, -5.0, 1.0), Vec3::ZERO);
        let area = PrimaryVpl::Emitter(EmissionPoint::Surface {
            p: Vec3::ZERO,
            n: Vec3::Z,
            radiance: Vec3::ONE,
            area_over_pdf: 1.0,
            two_sided: false,
            textured_at: None,
        });
        assert_conservative(&scene, &area, 400_000);
        let mut b = Builder::default();
        let m = b.material(mirror());
        b.tri(Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 1.0, -1.0), Vec3::new(0.0, -1.0, -0.05), m);
        let scene = b.build(Vec3::new(0.0, -5.0, 1.0), Vec3::ZERO);
        assert!(matches!(projection_map::build(&scene, &SpecularClusters::new(&scene), &area), Coverage::Nothing));
    }

    #[test]
    fn caustic_mirror_image_of_a_point_light() {
        // Floor z = 0 (albedo ρ), a perfect mirror facing down at z = h, a point light of
        // intensity I at z = z_l between them. The caustic on the floor is the light of the
        // mirror image at z = 2h - z_l: L = ρ/π · I · cos θ / d², d the distance to the image.
        let (rho, h, z_l, intensity) = (0.7f32, 2.0f32, 1.0f32, 10.0f32);
        let mut b = Builder::default();
        let floor = b.material(lambert(rho));
        let m = b.material(mirror());
        b.quad(Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, floor);
        b.quad(Vec3::new(0.0, 0.0, h), Vec3::Y * 5.0, Vec3::X * 5.0, m);
        b.lights.push(LightDesc {
            shape: LightShape::Point { radius: 0.0, soft_falloff: false },
            power: Vec3::splat(4.0 * PI * intensity),
            position: Vec3::new(0.0, 0.0, z_l),
            direction: Vec3::NEG_Z,
            axis_u: Vec3::X,
            axis_v: Vec3::Y,
        });
        let scene = b.build(Vec3::new(0.0, -6.0, 1.0), Vec3::ZERO);
        let radius = 0.4f32;
        let xs = [0.0f32, 0.9, 1.8, 2.7];
        let ys = [-0.9f32, 0.9];
        let mut vertices = Vec::new();
        for &x in &xs {
            for &y in &ys {
                vertices.push(floor_vertex(&scene, 0, Vec3::new(x, y, 0.0), radius, vertices.len() as u32));
            }
        }
        let settings = CausticSettings { photons: 250_000, ..CausticSettings::of(&DialSettings::default(), 65_536, 12, 0) };
        let passes = 4;
        let mut sum = vec![0.0f64; vertices.len()];
        for pass in 0..passes {
            let vpls = primaries(&scene, 11, pass, 4);
            assert!(matches!(vpls[0], PrimaryVpl::Emitter(EmissionPoint::Point { .. })));
            let (out, _) = gather(&scene, &[&vertices], &vpls, &settings, 11, pass);
            for (s, v) in sum.iter_mut().zip(&out) {
                *s += v.x as f64 / passes as f64;
            }
        }
        let image = Vec3::new(0.0, 0.0, 2.0 * h - z_l);
        let irradiance = |q: Vec3| {
            let d = image - q;
            intensity as f64 * (d.z / d.length()) as f64 / d.length_squared() as f64
        };
        // One deposit is worth ρ/π · (4π I / photons) / (π r²), so the counts give the noise.
        let per_deposit =
            (rho / PI) as f64 * (4.0 * PI * intensity) as f64 / settings.photons as f64 / (PI * radius * radius) as f64 / passes as f64;
        let (mut all_estimate, mut all_disc, mut all_var) = (0.0, 0.0, 0.0);
        for (v, &estimate) in vertices.iter().zip(&sum) {
            let centre = rho as f64 / std::f64::consts::PI * irradiance(v.sp.p);
            // The bin's mean over its disc (midpoint rule in polar coordinates): the bias.
            let n = 64;
            let mut disc = 0.0;
            for i in 0..n {
                for k in 0..n {
                    let r = radius * (i as f32 + 0.5) / n as f32;
                    let a = 2.0 * PI * (k as f32 + 0.5) / n as f32;
                    disc += irradiance(v.sp.p + Vec3::new(r * a.cos(), r * a.sin(), 0.0)) * r as f64;
                }
            }
            let disc = rho as f64 / std::f64::consts::PI * disc / (n as f64 * n as f64) * 2.0 / radius as f64;
            let count = estimate / per_deposit;
            let sigma = estimate / count.sqrt();
            let bias = (disc - centre).abs();
            assert!(count > 1000.0, "enough deposits: {count}");
            assert!(
                (estimate - centre).abs() < 4.0 * sigma + bias,
                "at {:?}: {estimate} vs closed form {centre} (disc mean {disc}, σ {sigma})",
                v.sp.p
            );
            assert!((estimate - disc).abs() < 4.0 * sigma, "at {:?}: {estimate} vs disc mean {disc} (σ {sigma})", v.sp.p);
            (all_estimate, all_disc, all_var) = (all_estimate + estimate, all_disc + disc, all_var + sigma * sigma);
        }
        // All bins together: about 20 000 deposits, so a 3% error in the estimator shows.
        assert!((all_estimate - all_disc).abs() < 4.0 * all_var.sqrt(), "sum {all_estimate} vs {all_disc} (σ {})", all_var.sqrt());
        assert!(4.0 * all_var.sqrt() < 0.03 * all_disc);
    }

    #[test]
    fn caustic_pass_is_the_same_on_any_thread_count() {
        let scene = caustic_scene(1);
        let vertices = floor_grid(&scene);
        let vpls = primaries(&scene, 4, 2, 16);
        let settings = CausticSettings { photons: 3 * CHUNK + 17, ..CausticSettings::of(&DialSettings::default(), 65_536, 12, 0) };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| gather(&scene, &[&vertices], &vpls, &settings, 4, 2))
        };
        let (a, sa) = run(1);
        let (b, sb) = run(3);
        assert_eq!(a, b);
        assert_eq!((sa.photons_traced, sa.photons_deposited, sa.rays), (sb.photons_traced, sb.photons_deposited, sb.rays));
        assert!(total(&a) > 0.0);
    }
}
