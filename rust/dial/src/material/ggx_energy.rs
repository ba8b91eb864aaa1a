//! Energy compensation of the GGX reflection lobe by albedo scaling, as Cycles' Multiscatter
//! GGX does it (Kulla and Conty 2017, "Revisiting Physically Based Shading at Imageworks";
//! Cycles' `microfacet_ggx_preserve_energy`).
//!
//! Single scattering (`ggx`) reflects E(μo) = ∫ f_ss cos θi dωi of white light arriving at
//! cosine μo: 1 for sharp lobes, 0.31 at α = 1 and normal incidence (half the visible normals
//! send the light below the horizon there), 0.45 at μo = 0.5. The light that would have
//! scattered more than once between microfacets is given back by scaling the lobe at μo:
//! colour c becomes c (1 + F_ms (1 − E(μo)) / E(μo)), with F_ms = F E_avg / (1 − F (1 − E_avg))
//! and E_avg = 2 ∫ E(μ) μ dμ: the colour of the light that bounced more than once between
//! microfacets of reflectance F. For a metal F is its colour (a white lobe's albedo is then
//! exactly 1 at every μo); for a Fresnel-weighted dielectric layer (a plastic's specular, a
//! coat, glass) it is the dielectric's hemispherical Fresnel average, so little comes back.
//! The scale depends on the eye side `wo` alone, so the lobe is not reciprocal; Dial evaluates
//! every BSDF eye side first (light paths weight their samples with f(out, in),
//! `ppgi::particle_walk::scatter_particle`).
//!
//! Transmission (glossy_transmission.rs) loses light the same way; its albedo E_T(μo, α, η) is
//! the light the layer passes with no Fresnel (the Fresnel-weighted layer above takes that
//! share). Entering a denser medium (η > 1) E_T is smooth, 0.75 to 1, and the lobe is scaled by
//! 1 / E_T at `wo`. Leaving it, E_T also loses the microfacets that reflect totally, and rises
//! from 0 at the critical angle over a band as narrow as α, which no table reads well (1 / E_T
//! from a 16-node one gave 1.6× the light just past the critical angle; scaling by
//! 1 / (F + (1 − F) E_T) gave 1.12× for a lone transmitting layer, docs/benchmarks.md). So the
//! light lost leaving a rough dielectric is not given back: rough glass is darker than Cycles'.
//!
//! A rough dielectric (rough_dielectric.rs: reflection and refraction by the microfacets'
//! Fresnel) loses light only to masking, and its albedo E_D(μo, α, η) is smooth on both sides
//! of the interface (microfacets beyond the critical angle reflect). The lobe is scaled by
//! 1 / E_D at `wo`, as Cycles' glass is by its table of the same albedo.
//!
//! E is tabulated on 32 × 32 nodes of (√α, μ) (`ggx_energy/table.rs`, each node the mean of
//! 256 × 256 stratified visible-normal samples; `regenerate_the_table` below writes it) and
//! read bilinearly; E_avg by the trapezoid rule over each row. E_T is tabulated on 16³ nodes of
//! (η from 1 to 3, √α, μ) (`ggx_energy/transmission_table.rs`, 64 × 64 samples each;
//! `regenerate_the_transmission_table`) and read trilinearly; E_D on 16 × 16 × 32 nodes of (η or 1/η
//! from 1 to 3, √α, μ), entering and leaving (`ggx_energy/dielectric_table.rs`, 64 × 64 samples
//! each; `regenerate_the_dielectric_table`).
#[cfg(test)]
use glam::Vec2;
use glam::Vec3;

#[cfg(test)]
use super::ggx::MIN_ALPHA;
#[cfg(test)]
use super::ggx::{masking_root, sample_visible_half};
#[cfg(test)]
use crate::math::reflect;

#[rustfmt::skip]
mod table;
#[rustfmt::skip]
mod transmission_table;
#[rustfmt::skip]
mod dielectric_table;

const NODES: usize = 32;
#[cfg(test)]
const STRATA: usize = 256;

/// E(μ) at the nodes, rows by √α (node r = r / 31), columns by μ (node m = m / 31).
fn albedo_table() -> &'static [[f32; NODES]; NODES] {
    &table::GGX_ALBEDO
}

/// E_avg = 2 ∫ E(μ) μ dμ of row r, by the trapezoid rule over the μ nodes (worked out once).
fn row_average(r: usize) -> f32 {
    static AVERAGES: std::sync::OnceLock<[f32; NODES]> = std::sync::OnceLock::new();
    AVERAGES.get_or_init(|| {
        std::array::from_fn(|r| {
            let row = &albedo_table()[r];
            let h = 1.0 / (NODES - 1) as f64;
            let ends = 0.5 * (row[0] as f64 * node_cos(0, NODES) as f64 + row[NODES - 1] as f64);
            let inner: f64 = (1..NODES - 1).map(|m| row[m] as f64 * node_cos(m, NODES) as f64).sum();
            (2.0 * h * (ends + inner)) as f32
        })
    })[r]
}

/// The α of row r of a table of `nodes` rows by √α.
#[cfg(test)]
fn node_alpha(r: usize, nodes: usize) -> f32 {
    let root = r as f32 / (nodes - 1) as f32;
    (root * root).max(MIN_ALPHA)
}

/// The μ of column m of a table of `nodes` columns; the grazing column is evaluated just
/// above the horizon, where the lobe is still defined.
fn node_cos(m: usize, nodes: usize) -> f32 {
    (m as f32 / (nodes - 1) as f32).max(1e-6)
}

/// The mean of `weight` over the midpoints of an n × n grid of the unit square.
#[cfg(test)]
fn stratified_mean(n: usize, weight: impl Fn(Vec2) -> f64) -> f64 {
    let mut sum = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            sum += weight(Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32));
        }
    }
    sum / (n * n) as f64
}

/// The unit `wo` at cosine `cos_o` to +z, in the x-z plane.
#[cfg(test)]
fn direction_at(cos_o: f32) -> Vec3 {
    Vec3::new((1.0 - cos_o * cos_o).max(0.0).sqrt(), 0.0, cos_o)
}

/// E(μ) for width α: the mean of the sample weight G2 / G1 over stratified visible normals.
#[cfg(test)]
fn single_scattering_albedo(cos_o: f32, alpha: f32) -> f64 {
    let wo = direction_at(cos_o);
    let a_o = masking_root(cos_o, alpha);
    stratified_mean(STRATA, |u| {
        let wi = reflect(wo, sample_visible_half(wo, u, alpha));
        if wi.z > 0.0 {
            let a_i = masking_root(wi.z, alpha);
            (wi.z * (a_o + cos_o) / (a_o * wi.z + a_i * cos_o)) as f64
        } else {
            0.0
        }
    })
}

/// Linear weights of `x` in [0, 1] over `nodes` nodes: (lower node, fraction towards the next).
fn locate(x: f32, nodes: usize) -> (usize, f32) {
    let t = x.clamp(0.0, 1.0) * (nodes - 1) as f32;
    let i = (t as usize).min(nodes - 2);
    (i, t - i as f32)
}

/// E(μo) of single scattering for width α, read from the table.
pub fn albedo(cos_o: f32, alpha: f32) -> f32 {
    let t = albedo_table();
    let (r, fr) = locate(alpha.max(0.0).sqrt(), NODES);
    let (m, fm) = locate(cos_o, NODES);
    let row = |r: usize| t[r][m] * (1.0 - fm) + t[r][m + 1] * fm;
    row(r) * (1.0 - fr) + row(r + 1) * fr
}

/// E_avg for width α.
pub fn average_albedo(alpha: f32) -> f32 {
    let (r, fr) = locate(alpha.max(0.0).sqrt(), NODES);
    row_average(r) * (1.0 - fr) + row_average(r + 1) * fr
}

/// The factor 1 + F_ms (1 − E(μo)) / E(μo) that gives a GGX reflection at `cos_o` (> 0) the
/// light of multiple scattering, for microfacets of reflectance `reflectance` (a metal's
/// colour; a dielectric's hemispherical Fresnel average): see the module documentation.
pub fn compensation(reflectance: Vec3, cos_o: f32, alpha: f32) -> Vec3 {
    let e = albedo(cos_o, alpha).max(1e-3);
    let e_avg = average_albedo(alpha);
    let missing = (1.0 - e) / e;
    let multiple = reflectance * e_avg / (Vec3::ONE - reflectance * (1.0 - e_avg)).max(Vec3::splat(1e-6));
    Vec3::ONE + multiple * missing
}

/// A metal-like layer of colour `color` (its microfacets reflect that colour) once
/// compensated: `color` × [`compensation`]`(color)`.
pub fn compensated_color(color: Vec3, cos_o: f32, alpha: f32) -> Vec3 {
    color * compensation(color, cos_o, alpha)
}

/// Nodes per axis of the transmission table: η from 1 to [`T_MAX_ETA`], √α, μ.
const T_NODES: usize = 16;
/// The largest index the transmission table covers; beyond it, its edge.
const T_MAX_ETA: f32 = 3.0;

/// The index of η node k. Node 0 is evaluated at 1.001, where the lobes are still rough
/// (closer to 1 a layer refracts as a delta, `layer::INDEX_MATCHED`); at 1 itself every half
/// vector of refraction is degenerate and the quadrature finds no light.
#[cfg(test)]
fn node_eta(k: usize) -> f32 {
    (1.0 + (T_MAX_ETA - 1.0) * k as f32 / (T_NODES - 1) as f32).max(1.001)
}

/// E_T(μo) of single-scattering GGX transmission into a denser medium (η ≥ 1) for width α,
/// read from the table.
pub fn transmission_albedo(cos_o: f32, alpha: f32, eta: f32) -> f32 {
    read_table(&transmission_table::GGX_TRANSMISSION_ALBEDO, eta, alpha, cos_o)
}

/// A table by [η or 1/η from 1 to `T_MAX_ETA`][√α][μ], read trilinearly at (`ratio`, α, μ).
fn read_table<const M: usize>(t: &[[[f32; M]; T_NODES]; T_NODES], ratio: f32, alpha: f32, cos_o: f32) -> f32 {
    let (e, fe) = locate((ratio - 1.0) / (T_MAX_ETA - 1.0), T_NODES);
    let (r, fr) = locate(alpha.max(0.0).sqrt(), T_NODES);
    let (m, fm) = locate(cos_o, M);
    let at = |e: usize, r: usize| t[e][r][m] * (1.0 - fm) + t[e][r][m + 1] * fm;
    let plane = |e: usize| at(e, r) * (1.0 - fr) + at(e, r + 1) * fr;
    plane(e) * (1.0 - fe) + plane(e + 1) * fe
}

/// The factor 1 / E_T that gives a GGX transmission at `cos_o` the light single scattering
/// loses, entering a denser medium (η > 1); 1 leaving it (see the module documentation).
pub fn transmission_compensation(cos_o: f32, alpha: f32, eta: f32) -> f32 {
    if eta > 1.0 {
        1.0 / transmission_albedo(cos_o, alpha, eta).max(0.5)
    } else {
        1.0
    }
}

/// Nodes of the dielectric tables along μ: twice those along η and √α, for the grazing
/// angles where sharp lobes change fastest.
#[cfg(test)]
const D_COS_NODES: usize = 32;

/// E_D(μo) of the rough dielectric lobe for width α and relative index η (< 1 leaving the
/// denser medium), read from the tables.
pub fn dielectric_albedo(cos_o: f32, alpha: f32, eta: f32) -> f32 {
    if eta >= 1.0 {
        read_table(&dielectric_table::GGX_DIELECTRIC_ALBEDO_ENTERING, eta, alpha, cos_o)
    } else {
        read_table(&dielectric_table::GGX_DIELECTRIC_ALBEDO_LEAVING, 1.0 / eta, alpha, cos_o)
    }
}

/// The factor 1 / E_D that gives the rough dielectric lobe at `cos_o` the light single
/// scattering loses. E_D is 0.4 or more at indices of 1.2 and above; the floor (a factor of
/// at most 4) only matters at grazing angles with indices near 1.
pub fn dielectric_compensation(cos_o: f32, alpha: f32, eta: f32) -> f32 {
    1.0 / dielectric_albedo(cos_o, alpha, eta).max(0.25)
}

/// E_D(μ) by 64 × 64 stratified visible normals: per normal, the reflected share F × G2 / G1
/// plus the refracted share (1 − F) × G2 / G1.
#[cfg(test)]
fn single_scattering_dielectric(cos_o: f32, alpha: f32, eta: f32) -> f64 {
    use super::fresnel::fresnel_dielectric;
    use super::{glossy_transmission, specular::refract};
    let wo = direction_at(cos_o);
    stratified_mean(64, |u| {
        let h = sample_visible_half(wo, u, alpha);
        let fresnel = fresnel_dielectric(wo.dot(h), eta) as f64;
        let weight = |(f, pdf): (f32, f32), wi: Vec3| if pdf > 0.0 { (f * wi.z.abs() / pdf) as f64 } else { 0.0 };
        let reflected = reflect(wo, h);
        let mut sum = 0.0;
        if reflected.z > 0.0 {
            sum += fresnel * weight(super::ggx::reflection_eval_pdf(wo, reflected, alpha), reflected);
        }
        if let Some(refracted) = refract(wo, h, eta).filter(|wi| wi.z < 0.0) {
            sum += (1.0 - fresnel) * weight(glossy_transmission::eval_pdf(wo, refracted, alpha, eta), refracted);
        }
        sum
    })
}

/// Node (e, r, m) of the dielectric table entering (η = node e) or leaving (1/η = node e).
#[cfg(test)]
fn dielectric_cell(leaving: bool, e: usize, r: usize, m: usize) -> f32 {
    let eta = if leaving { 1.0 / node_eta(e) } else { node_eta(e) };
    single_scattering_dielectric(node_cos(m, D_COS_NODES), node_alpha(r, T_NODES), eta) as f32
}

/// E_T(μ) by 64 × 64 stratified visible normals: the mean of the sample weight G2 / G1.
#[cfg(test)]
fn single_scattering_transmission(cos_o: f32, alpha: f32, eta: f32) -> f64 {
    use super::glossy_transmission;
    let wo = direction_at(cos_o);
    stratified_mean(64, |u| {
        let Some(wi) = glossy_transmission::sample(wo, u, alpha, eta) else { return 0.0 };
        let (f, pdf) = glossy_transmission::eval_pdf(wo, wi, alpha, eta);
        if pdf > 0.0 {
            (f * -wi.z / pdf) as f64
        } else {
            0.0
        }
    })
}

#[cfg(test)]
fn transmission_cell(e: usize, r: usize, m: usize) -> f32 {
    single_scattering_transmission(node_cos(m, T_NODES), node_alpha(r, T_NODES), node_eta(e)) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::math::rng::Purpose;
    use crate::math::sampling::uniform_sphere;
    use crate::math::Sampler;

    /// The committed table is what `single_scattering_albedo` computes at its nodes.
    #[test]
    fn the_table_is_the_quadrature_at_its_nodes() {
        for (r, m) in [(0, 5), (3, 1), (4, 0), (9, 31), (17, 2), (24, 12), (31, 0), (31, 31)] {
            let fresh = single_scattering_albedo(node_cos(m, NODES), node_alpha(r, NODES)) as f32;
            assert_eq!(albedo_table()[r][m], fresh, "node ({r}, {m})");
        }
    }

    /// An independent estimate of E: f_ss cos θi integrated by uniform directions (not the
    /// visible normals the table uses), against the table between its nodes.
    #[test]
    fn the_table_is_the_albedo_of_the_lobe() {
        let mut s = Sampler::new(3, 0, Purpose::Pixel, 0);
        for (cos, alpha) in [(0.37f32, 0.21f32), (0.9, 0.55), (0.05, 0.8), (0.6, 0.3), (0.2, 1.0), (1.0, 1.0)] {
            let wo = Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let n = 400_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let wi = uniform_sphere(s.next_2d());
                let wi = Vec3::new(wi.x, wi.y, wi.z.abs());
                let x = (super::super::ggx::reflection_eval_pdf(wo, wi, alpha).0 * wi.z * 2.0 * std::f32::consts::PI) as f64;
                (sum, sum2) = (sum + x, sum2 + x * x);
            }
            let mean = sum / n as f64;
            let error = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
            // 4 standard errors of the uniform estimate, plus 2e-3 for the bilinear reading
            // between nodes 1/31 apart.
            let table = albedo(cos, alpha) as f64;
            assert!((table - mean).abs() < 4.0 * error + 2e-3, "μ {cos} α {alpha}: table {table} vs {mean} ± {error}");
        }
        // Sharp lobes keep all the light; at α = 1 single scattering keeps 0.3 at normal
        // incidence (half the visible normals reflect below the horizon there).
        assert!(albedo(1.0, MIN_ALPHA) > 0.999 && albedo(0.5, 0.01) > 0.999);
        assert!((0.25..0.35).contains(&albedo(1.0, 1.0)), "{}", albedo(1.0, 1.0));
    }

    #[test]
    fn the_transmission_table_is_the_quadrature_at_its_nodes() {
        let t = &transmission_table::GGX_TRANSMISSION_ALBEDO;
        for (e, r, m) in [(3, 5, 15), (15, 15, 0), (3, 9, 14), (0, 2, 15), (7, 12, 6)] {
            assert_eq!(t[e][r][m], transmission_cell(e, r, m), "node ({e}, {r}, {m})");
        }
        // Sharp lobes pass all the light; rough ones entering glass lose up to a quarter at
        // grazing (0.75 at α = 1, μ = 0.4, η = 1.5, measured by the quadrature).
        assert!(transmission_albedo(1.0, 0.01, 1.5) > 0.999);
        let rough = transmission_albedo(0.4, 1.0, 1.5);
        assert!((0.7..0.8).contains(&rough), "{rough}");
        assert!(transmission_compensation(0.8, 0.5, 1.0 / 1.5) == 1.0);
    }

    /// Writes `ggx_energy/transmission_table.rs` (run with `--ignored`).
    #[test]
    #[ignore]
    fn regenerate_the_transmission_table() {
        let mut out = String::from("//! E_T(μ) of single-scattering GGX transmission into a denser medium: [η = 1 + 2k/15]\n//! [√α = r / 15][μ = m / 15, 1e-6 in column 0]. Written by\n//! `ggx_energy::tests::regenerate_the_transmission_table`.\npub(super) const GGX_TRANSMISSION_ALBEDO: [[[f32; 16]; 16]; 16] = [\n");
        for e in 0..T_NODES {
            out += "  [\n";
            for r in 0..T_NODES {
                let row: Vec<String> = (0..T_NODES).map(|m| format!("{:?}", transmission_cell(e, r, m))).collect();
                out += &format!("    [{}],\n", row.join(", "));
            }
            out += "  ],\n";
        }
        out += "];\n";
        std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/src/material/ggx_energy/transmission_table.rs"), out).unwrap();
    }

    #[test]
    fn the_dielectric_tables_are_the_quadrature_at_their_nodes() {
        let (entering, leaving) = (&dielectric_table::GGX_DIELECTRIC_ALBEDO_ENTERING, &dielectric_table::GGX_DIELECTRIC_ALBEDO_LEAVING);
        for (e, r, m) in [(3, 5, 31), (15, 15, 0), (3, 9, 14), (0, 2, 30), (7, 12, 6)] {
            assert_eq!(entering[e][r][m], dielectric_cell(false, e, r, m), "entering node ({e}, {r}, {m})");
            assert_eq!(leaving[e][r][m], dielectric_cell(true, e, r, m), "leaving node ({e}, {r}, {m})");
        }
    }

    /// An independent estimate of E_D: the uncompensated dielectric lobe's f |cos θi|
    /// integrated over uniform directions on the whole sphere (not the visible normals the
    /// table uses), against the table between its nodes, entering and leaving.
    #[test]
    fn the_dielectric_table_is_the_albedo_of_the_lobe() {
        use super::super::rough_dielectric;
        let mut s = Sampler::new(5, 0, Purpose::Pixel, 0);
        for (cos, alpha, eta) in [
            (0.37f32, 0.21f32, 1.5f32),
            (0.9, 0.55, 1.0 / 1.5),
            (0.1, 0.64, 1.0 / 1.5),
            (0.6, 0.3, 1.33),
            (0.2, 1.0, 1.0 / 1.5),
            (0.75, 0.09, 1.0 / 1.45),
        ] {
            let wo = direction_at(cos);
            let n = 400_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let wi = uniform_sphere(s.next_2d());
                let x = (rough_dielectric::eval_pdf(wo, wi, alpha, eta).0 * wi.z.abs() * 4.0 * std::f32::consts::PI) as f64;
                (sum, sum2) = (sum + x, sum2 + x * x);
            }
            let mean = sum / n as f64;
            let error = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
            // 4 standard errors of the uniform estimate, plus 5e-3 for the trilinear reading
            // between nodes 1/15 apart in √α and 2/15 in η.
            let table = dielectric_albedo(cos, alpha, eta) as f64;
            assert!((table - mean).abs() < 4.0 * error + 5e-3, "μ {cos} α {alpha} η {eta}: table {table} vs {mean} ± {error}");
        }
    }

    /// A sharp dielectric keeps all the light on both sides of the interface, through the
    /// critical angle (cos 0.745 leaving glass of index 1.5); rough ones lose some to masking
    /// and keep more than half.
    #[test]
    fn a_dielectric_loses_light_only_to_masking() {
        for cos in [0.05f32, 0.3, 0.7, 0.745, 0.8, 1.0] {
            for eta in [1.5f32, 1.0 / 1.5] {
                let e = single_scattering_dielectric(cos, 1e-3, eta);
                assert!(e > 0.995, "cos {cos} η {eta}: {e}");
            }
        }
        for (cos, alpha) in [(0.75f32, 0.09f32), (0.75, 0.64), (0.3, 0.64), (0.9, 1.0), (0.1, 1.0)] {
            for eta in [1.5f32, 1.0 / 1.5] {
                let e = dielectric_albedo(cos, alpha, eta);
                assert!((0.4..=1.0).contains(&e), "cos {cos} α {alpha} η {eta}: {e}");
            }
        }
    }

    /// Writes `ggx_energy/dielectric_table.rs` (run with `--ignored`).
    #[test]
    #[ignore]
    fn regenerate_the_dielectric_table() {
        let mut out = String::from("//! E_D(μ) of the single-scattering rough dielectric lobe, entering a denser medium [η = 1 + 2k/15]\n//! and leaving it [1/η = 1 + 2k/15], by [√α = r / 15][μ = m / 31, 1e-6 in column 0]. Written by\n//! `ggx_energy::tests::regenerate_the_dielectric_table`.\n");
        for (name, leaving) in [("ENTERING", false), ("LEAVING", true)] {
            out += &format!("pub(super) static GGX_DIELECTRIC_ALBEDO_{name}: [[[f32; 32]; 16]; 16] = [\n");
            for e in 0..T_NODES {
                out += "  [\n";
                for r in 0..T_NODES {
                    let row: Vec<String> = (0..D_COS_NODES).map(|m| format!("{:?}", dielectric_cell(leaving, e, r, m))).collect();
                    out += &format!("    [{}],\n", row.join(", "));
                }
                out += "  ],\n";
            }
            out += "];\n";
        }
        std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/src/material/ggx_energy/dielectric_table.rs"), out).unwrap();
    }

    /// Writes `ggx_energy/table.rs` (run with `--ignored` after changing the quadrature).
    #[test]
    #[ignore]
    fn regenerate_the_table() {
        let mut out = String::from("//! E(μ) of single-scattering GGX reflection: rows √α = r / 31, columns μ = m / 31\n//! (μ = 1e-6 in column 0). Written by `ggx_energy::tests::regenerate_the_table`.\npub(super) const GGX_ALBEDO: [[f32; 32]; 32] = [\n");
        for r in 0..NODES {
            let row: Vec<String> =
                (0..NODES).map(|m| format!("{:?}", single_scattering_albedo(node_cos(m, NODES), node_alpha(r, NODES)) as f32)).collect();
            out += &format!("    [{}],\n", row.join(", "));
        }
        out += "];\n";
        std::fs::write(concat!(env!("CARGO_MANIFEST_DIR"), "/src/material/ggx_energy/table.rs"), out).unwrap();
    }

    /// A white lobe keeps all the light at every μo: c (1 + (1 − E) / E) = 1 / E exactly.
    #[test]
    fn a_white_lobe_is_given_back_all_of_its_light() {
        for (cos, alpha) in [(0.8f32, 0.4f32), (0.1, 0.9), (1.0, 1.0)] {
            let c = compensated_color(Vec3::ONE, cos, alpha);
            assert!((c.x * albedo(cos, alpha) - 1.0).abs() < 1e-5, "{c}");
            let dark = compensated_color(Vec3::splat(0.0), cos, alpha);
            assert_eq!(dark, Vec3::ZERO);
            // A coloured lobe gets back less than a white one (light that bounced twice was
            // tinted twice): between c and c / E.
            let gold = compensated_color(Vec3::new(1.0, 0.7, 0.3), cos, alpha);
            assert!(gold.y > 0.7 && gold.y < 0.7 / albedo(cos, alpha) + 1e-6 && gold.z < gold.y);
        }
    }
}
