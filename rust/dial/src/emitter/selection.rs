//! Which light a next-event sample picks at a shading point: by each light's estimated
//! irradiance there, not by its power alone. Dial's, not the paper's (whose primary VPLs pick
//! lights by power, `Emitters::sample_light`, as they leave the lights rather than a point).
//!
//! Why: picking by power spends samples on lights in proportion to what they emit into the
//! whole scene, and the world's power into the scene's bounding disc is large beside a lamp's,
//! though at a surface near the lamp the world gives a tenth of its light. One light sample
//! picks one light, so each light's estimate is 0 or its value over its probability: the
//! probability's error is noise (relative variance (1 − q)/q for a light of probability q)
//! that no point sampling on the light removes (docs/benchmarks.md, "Light selection by
//! estimated irradiance"). Cycles' light tree weighs lights at the shading point for the same
//! reason.
//!
//! The estimate: a local light's intensity I (W/sr towards a point facing it: radiance × area
//! for a surface, power/4π for a point or spot light) over the squared distance to it, the
//! distance clamped below by the light's bounding radius, so that it stays finite on and in the
//! light; a distant light's irradiance (the world's π × radiance, a sun's strength). Neither
//! orientation nor a spot's cone enters, so every light keeps a non-zero probability wherever
//! it could light a point (unbiased), and the pmf a BSDF-sampled ray is weighted with is the
//! same function of the point.
//!
//! The world's constant colour is not picked at all: a direction uniform over the sphere (its
//! sample) is never a better estimate than the BSDF's own (cosine-weighted for a diffuse
//! layer, the lobe for a glossy one), which MIS already takes; picking it only takes samples
//! from the lamps (floor_contact: `path`'s variance at equal samples 0.84× Cycles' without it,
//! 2.3× with it, docs/benchmarks.md). A textured world (`Environment`) is importance-sampled
//! and keeps its place, weighed by π × its mean radiance.
//!
//! Local lights beyond `MAX_CLUSTERS` are grouped into clusters by
//! median splits of their centres; a cluster is weighed as one light of the summed intensity
//! and bounding sphere, and its lights are picked within it by intensity. The cost is one
//! importance per cluster for each sample and for each pdf a ray's MIS weight needs.
use super::Light;
use crate::accel::TriangleVerts;
use crate::math::luminance;
use crate::math::sampling::Distribution1D;
use glam::Vec3;
use std::f32::consts::PI;

/// Which selection a light sample was drawn by, for the MIS weight of a ray that finds the
/// light: next-event estimation's at the shading point, or the primary VPLs' by power.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightChoice {
    AtPoint,
    ByPower,
}

/// The most clusters of local lights weighed at each point.
pub const MAX_CLUSTERS: usize = 32;

/// Lights weighed at a point, picked in two steps: a cluster by importance, then a light of it
/// by intensity.
#[derive(Clone, Debug, Default)]
pub struct PointSelection {
    clusters: Vec<Cluster>,
    /// Per light: its cluster, and its probability within the cluster (0 and 0 for a light that
    /// is never picked).
    cluster_of: Vec<u32>,
    within: Vec<f32>,
}

#[derive(Clone, Debug)]
struct Cluster {
    bound: Bound,
    lights: Vec<usize>,
    by_intensity: Distribution1D,
}

#[derive(Clone, Copy, Debug)]
enum Bound {
    /// Irradiance (luminance, W/m²) on a surface facing the light.
    Distant { irradiance: f32 },
    /// Intensity (luminance, W/sr), the bounding sphere's centre and squared radius (world space).
    Local { intensity: f32, center: Vec3, radius2: f32 },
}

impl Bound {
    fn importance(&self, p: Vec3) -> f32 {
        match *self {
            Bound::Distant { irradiance } => irradiance,
            Bound::Local { intensity, center, radius2 } => intensity / (p - center).length_squared().max(radius2),
        }
    }
}

/// One local light's place and weight.
struct LocalLight {
    light: usize,
    intensity: f32,
    lo: Vec3,
    hi: Vec3,
}

impl LocalLight {
    fn center(&self) -> Vec3 {
        0.5 * (self.lo + self.hi)
    }
}

impl PointSelection {
    /// `min_radius`: the smallest bounding radius a light gets (a point light of radius 0 would
    /// otherwise have an infinite importance at its centre).
    pub fn new(lights: &[Light], min_radius: f32) -> PointSelection {
        let mut distant = Vec::new();
        let mut locals = Vec::new();
        for (i, light) in lights.iter().enumerate() {
            match weigh(light) {
                Weight::Distant(irradiance) if irradiance > 0.0 => distant.push((i, irradiance)),
                Weight::Local(intensity, lo, hi) if intensity > 0.0 => locals.push(LocalLight { light: i, intensity, lo, hi }),
                _ => {}
            }
        }
        let mut clusters: Vec<Cluster> = if distant.len() <= MAX_DISTANT {
            distant.iter().map(|&(i, irradiance)| Cluster::of(vec![i], vec![irradiance], Bound::Distant { irradiance })).collect()
        } else {
            let irradiance = distant.iter().map(|d| d.1).sum();
            let (members, weights) = distant.into_iter().unzip();
            vec![Cluster::of(members, weights, Bound::Distant { irradiance })]
        };
        for group in split(locals, MAX_CLUSTERS) {
            let (lo, hi) = group.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), l| (lo.min(l.lo), hi.max(l.hi)));
            let intensity: f32 = group.iter().map(|l| l.intensity).sum();
            let radius = (0.5 * (hi - lo).length()).max(min_radius);
            let bound = Bound::Local { intensity, center: 0.5 * (lo + hi), radius2: radius * radius };
            let (members, weights) = group.iter().map(|l| (l.light, l.intensity)).unzip();
            clusters.push(Cluster::of(members, weights, bound));
        }
        let mut cluster_of = vec![0; lights.len()];
        let mut within = vec![0.0; lights.len()];
        for (c, cluster) in clusters.iter().enumerate() {
            for (k, &light) in cluster.lights.iter().enumerate() {
                cluster_of[light] = c as u32;
                within[light] = cluster.by_intensity.pmf(k);
            }
        }
        PointSelection { clusters, cluster_of, within }
    }

    pub fn is_empty(&self) -> bool {
        self.clusters.is_empty()
    }

    /// Picks a light for point `p` (world space): its index and probability.
    pub fn sample(&self, p: Vec3, u: f32) -> Option<(usize, f32)> {
        let mut importance = [0.0f32; MAX_CLUSTERS + MAX_DISTANT];
        let total = self.importances(p, &mut importance);
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let target = u * total;
        let mut acc = 0.0;
        let mut chosen = self.clusters.len() - 1;
        for (c, &w) in importance[..self.clusters.len()].iter().enumerate() {
            if target < acc + w {
                chosen = c;
                break;
            }
            acc += w;
        }
        let w = importance[chosen];
        if w <= 0.0 {
            return None;
        }
        let u_within = ((target - acc) / w).clamp(0.0, 0.99999994);
        let cluster = &self.clusters[chosen];
        let (k, pmf_within, _) = cluster.by_intensity.sample(u_within);
        Some((cluster.lights[k], w / total * pmf_within))
    }

    /// Probability that `sample` picks light `light` for point `p`.
    pub fn pmf(&self, light: usize, p: Vec3) -> f32 {
        let within = self.within.get(light).copied().unwrap_or(0.0);
        if within <= 0.0 {
            return 0.0;
        }
        let mut importance = [0.0f32; MAX_CLUSTERS + MAX_DISTANT];
        let total = self.importances(p, &mut importance);
        if !(total > 0.0 && total.is_finite()) {
            return 0.0;
        }
        importance[self.cluster_of[light] as usize] / total * within
    }

    fn importances(&self, p: Vec3, out: &mut [f32; MAX_CLUSTERS + MAX_DISTANT]) -> f32 {
        let mut total = 0.0;
        for (slot, cluster) in out.iter_mut().zip(&self.clusters) {
            *slot = cluster.bound.importance(p);
            total += *slot;
        }
        total
    }
}

/// The most distant lights (the world, suns) weighed one by one; more are weighed as one cluster.
pub const MAX_DISTANT: usize = 8;

impl Cluster {
    fn of(lights: Vec<usize>, weights: Vec<f32>, bound: Bound) -> Cluster {
        Cluster { bound, lights, by_intensity: Distribution1D::new(&weights) }
    }
}

enum Weight {
    /// Not picked by next-event estimation: its light is found by BSDF sampling alone.
    LeftToBsdf,
    Distant(f32),
    /// Intensity and the bounding box's corners.
    Local(f32, Vec3, Vec3),
}

fn weigh(light: &Light) -> Weight {
    let triangle_box = |v: &TriangleVerts| (v.p0.min(v.p1).min(v.p2), v.p0.max(v.p1).max(v.p2));
    match light {
        Light::Triangle(t) => {
            let (lo, hi) = triangle_box(&t.verts);
            Weight::Local(luminance(t.radiance) * t.area, lo, hi)
        }
        Light::Area(a) => {
            let extent = a.half_u.abs() + a.half_v.abs();
            Weight::Local(luminance(a.radiance()) * a.area, a.center - extent, a.center + extent)
        }
        Light::Point(l) => {
            Weight::Local(luminance(l.power) / (4.0 * PI), l.center - Vec3::splat(l.radius), l.center + Vec3::splat(l.radius))
        }
        Light::Sun(s) => Weight::Distant(luminance(s.irradiance)),
        Light::World { .. } => Weight::LeftToBsdf,
        Light::Environment(env) => Weight::Distant(PI * luminance(env.mean_radiance())),
    }
}

/// Splits `lights` into at most `groups` groups of nearby lights: each split halves a group by
/// the median of its centres along its bounds' longest axis, largest group first.
fn split(lights: Vec<LocalLight>, groups: usize) -> Vec<Vec<LocalLight>> {
    if lights.is_empty() {
        return Vec::new();
    }
    if lights.len() <= groups {
        return lights.into_iter().map(|l| vec![l]).collect();
    }
    let mut out = vec![lights];
    while out.len() < groups {
        let (largest, _) = out.iter().enumerate().max_by_key(|(_, g)| g.len()).unwrap();
        if out[largest].len() < 2 {
            break;
        }
        let mut group = out.swap_remove(largest);
        let (lo, hi) = group.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), l| (lo.min(l.center()), hi.max(l.center())));
        let axis = (hi - lo).max_position();
        let mid = group.len() / 2;
        group.select_nth_unstable_by(mid, |a, b| a.center()[axis].total_cmp(&b.center()[axis]));
        let upper = group.split_off(mid);
        out.push(group);
        out.push(upper);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emitter::{PointLight, SunLight, TriangleLight};
    use crate::math::rng::{Purpose, Sampler};

    fn point(center: Vec3, watts: f32) -> Light {
        Light::Point(PointLight { center, radius: 0.0, power: Vec3::splat(watts), spot: None, soft_falloff: false })
    }

    fn triangle(prim: u32, at: Vec3, radiance: f32) -> Light {
        let verts = TriangleVerts { p0: at, p1: at + Vec3::X * 0.1, p2: at + Vec3::Y * 0.1 };
        Light::Triangle(TriangleLight::new(prim, &verts, Vec3::splat(radiance), false).unwrap())
    }

    fn sun(strength: f32) -> Light {
        Light::Sun(SunLight { to_sun: Vec3::Z, cos_half_angle: 1.0, irradiance: Vec3::splat(strength) })
    }

    /// Sampling at `p` picks each light as often as `pmf` says, and reports that pmf: a
    /// chi-square test of 40 000 picks, and the probabilities summing to 1.
    fn assert_picks_follow_pmf(selection: &PointSelection, n_lights: usize, p: Vec3) {
        let pmfs: Vec<f32> = (0..n_lights).map(|i| selection.pmf(i, p)).collect();
        let sum: f32 = pmfs.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4, "pmfs at {p} sum to {sum}");
        let n = 40_000;
        let mut counts = vec![0u32; n_lights];
        let mut s = Sampler::new(3, 0, Purpose::Pixel, 0);
        for _ in 0..n {
            let (i, pmf) = selection.sample(p, s.next_f32()).unwrap();
            assert!((pmf - pmfs[i]).abs() <= 1e-5 + 1e-4 * pmfs[i], "light {i}: sample says {pmf}, pmf {}", pmfs[i]);
            counts[i] += 1;
        }
        // Lights expected fewer than 5 times are pooled, as the test requires.
        let (mut chi2, mut dof, mut pooled) = (0.0f64, 0, (0.0f64, 0.0f64));
        for (i, &c) in counts.iter().enumerate() {
            let expected = pmfs[i] as f64 * n as f64;
            if expected < 5.0 {
                pooled = (pooled.0 + expected, pooled.1 + c as f64);
            } else {
                chi2 += (c as f64 - expected).powi(2) / expected;
                dof += 1;
            }
        }
        if pooled.0 > 0.0 {
            chi2 += (pooled.1 - pooled.0).powi(2) / pooled.0.max(1.0);
            dof += 1;
        }
        // Mean dof − 1, standard deviation √(2 (dof − 1)): 6 deviations above is p < 1e-6.
        let limit = (dof as f64 - 1.0) + 6.0 * (2.0 * (dof as f64 - 1.0)).max(1.0).sqrt();
        assert!(chi2 < limit, "chi-square {chi2} over {dof} cells at {p}: counts {counts:?}, pmfs {pmfs:?}");
    }

    #[test]
    fn picks_follow_the_pmf_and_favour_the_nearer_of_equal_lights() {
        let lights =
            [point(Vec3::ZERO, 100.0), point(Vec3::new(4.0, 0.0, 0.0), 100.0), triangle(0, Vec3::new(0.0, 3.0, 0.0), 5.0), sun(2.0)];
        let selection = PointSelection::new(&lights, 1e-4);
        for p in [Vec3::new(0.5, 0.0, 0.0), Vec3::new(3.0, 1.0, 0.0), Vec3::new(0.0, 2.9, 0.1), Vec3::splat(50.0)] {
            assert_picks_follow_pmf(&selection, lights.len(), p);
        }
        let near_first = Vec3::new(0.5, 0.0, 0.0);
        assert!(selection.pmf(0, near_first) > 10.0 * selection.pmf(1, near_first));
        // Far from every local light, the sun's irradiance outweighs theirs.
        assert!(selection.pmf(3, Vec3::splat(50.0)) > 0.9);
    }

    #[test]
    fn many_lights_are_clustered_and_each_keeps_a_probability() {
        let lights: Vec<Light> =
            (0..500).map(|i| triangle(i, Vec3::new((i % 25) as f32, (i / 25) as f32, 0.0), 1.0 + (i % 7) as f32)).collect();
        let selection = PointSelection::new(&lights, 1e-4);
        assert_eq!(selection.clusters.len(), MAX_CLUSTERS);
        for p in [Vec3::new(3.0, 4.0, 0.5), Vec3::new(-20.0, 0.0, 2.0)] {
            assert!((0..lights.len()).all(|i| selection.pmf(i, p) > 0.0));
            assert_picks_follow_pmf(&selection, lights.len(), p);
        }
    }

    #[test]
    fn a_constant_world_is_left_to_bsdf_sampling_and_a_point_light_on_its_centre_stays_finite() {
        let lights = [Light::World { radiance: Vec3::ONE }, point(Vec3::ZERO, 10.0)];
        let selection = PointSelection::new(&lights, 1e-4);
        assert_eq!(selection.pmf(0, Vec3::X), 0.0);
        assert_eq!(selection.sample(Vec3::ZERO, 0.3), Some((1, 1.0)));
        assert!(PointSelection::new(&lights[..1], 1e-4).is_empty());
    }
}
