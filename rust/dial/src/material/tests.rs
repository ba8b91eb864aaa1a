//! Tests of the material model: chi-square fits of every sampler against its pdf,
//! sample/eval/pdf consistency, energy conservation, Fresnel, layer selection and
//! degenerate inputs.
use glam::{Vec2, Vec3};

use super::chi2::{chi2_test, Binning};
use super::*;
use crate::math::rng::{Purpose, Sampler};

/// Per-test significance before the Šidák correction over all chi-square tests.
const SIGNIFICANCE: f64 = 0.01;
const CHI2_SAMPLES: usize = 200_000;

const IORS: [f32; 3] = [1.33, 1.5, 2.4];
const KAPPAS: [f32; 4] = [0.0, 0.1, 0.5, 0.9];
/// Polar angles of `wo` (degrees from +z) for the chi-square tests: near-normal, oblique,
/// near-grazing, and from the back (120° is beyond the critical angle of every tested ior
/// from inside, 150° beyond it only for 2.4).
const WO_THETAS: [f32; 6] = [5.0, 45.0, 80.0, 89.0, 120.0, 150.0];
const MATERIAL_THETAS: [f32; 5] = [20.0, 70.0, 88.0, 110.0, 160.0];

fn direction(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (st, ct) = theta_deg.to_radians().sin_cos();
    let (sp, cp) = phi_deg.to_radians().sin_cos();
    Vec3::new(st * cp, st * sp, ct)
}

fn layer(kind: LayerKind, kappa: f32, ior: f32) -> Layer {
    Layer { kind, kappa, color: Vec3::ONE, ior, weight: 1.0, fresnel: false }
}

fn coat(kappa: f32, ior: f32, weight: f32) -> Layer {
    Layer { kind: LayerKind::Reflect, kappa, color: Vec3::ONE, ior, weight, fresnel: true }
}

fn base(kind: LayerKind, kappa: f32, color: Vec3, ior: f32, weight: f32) -> Layer {
    Layer { kind, kappa, color, ior, weight, fresnel: false }
}

fn material(name: &str, components: Vec<(f32, Vec<Layer>)>) -> Material {
    Material {
        name: name.to_string(),
        components: components.into_iter().map(|(weight, layers)| Component { weight, layers }).collect(),
        emission: Vec3::ZERO,
        dispersion: 0.0,
        specular_threshold: SPECULAR_THRESHOLD,
        camera: Default::default(),
        transparency: 0.0,
        textures: None,
    }
}

fn glass(reflect_kappa: f32, transmit_kappa: f32, ior: f32) -> Material {
    material("glass", vec![(1.0, vec![coat(reflect_kappa, ior, 1.0), base(LayerKind::Transmit, transmit_kappa, Vec3::ONE, ior, 1.0)])])
}

fn plastic_layers() -> Vec<Layer> {
    vec![coat(0.8, 1.5, 1.0), base(LayerKind::Reflect, 0.0, Vec3::new(0.8, 0.5, 0.2), 1.5, 1.0)]
}

/// The materials every whole-material test runs on.
fn materials() -> Vec<Material> {
    let orange = Vec3::new(0.9, 0.4, 0.1);
    vec![
        glass(0.5, 0.5, 1.5),
        glass(0.1, 0.1, 2.4),
        glass(1.0, 0.9, 1.33),
        glass(1.0, 1.0, 1.5),
        material("coated plastic", vec![(1.0, plastic_layers())]),
        // Principled-like: clear coat, specular, rough transmission, diffuse base.
        material(
            "principled",
            vec![(
                1.0,
                vec![
                    coat(0.9, 1.5, 0.25),
                    coat(0.5, 1.45, 1.0),
                    base(LayerKind::Transmit, 0.5, Vec3::ONE, 1.45, 0.5),
                    base(LayerKind::Reflect, 0.0, orange, 1.45, 1.0),
                ],
            )],
        ),
        // Principled-like with a mirror clear coat and translucent subsurface stand-in.
        material(
            "principled translucent",
            vec![(
                1.0,
                vec![
                    coat(1.0, 1.5, 0.5),
                    coat(0.3, 1.45, 1.0),
                    base(LayerKind::Transmit, 0.0, orange, 1.45, 0.3),
                    base(LayerKind::Reflect, 0.05, orange, 1.45, 1.0),
                ],
            )],
        ),
        material(
            "metal mix",
            vec![(0.4, vec![base(LayerKind::Reflect, 0.7, Vec3::new(1.0, 0.78, 0.34), 1.5, 1.0)]), (0.6, plastic_layers())],
        ),
        // Weights summing to 2 are normalised.
        material(
            "overweight mix",
            vec![(1.0, vec![base(LayerKind::Reflect, 0.2, Vec3::ONE, 1.5, 1.0)]), (1.0, vec![layer(LayerKind::Transmit, 0.6, 1.5)])],
        ),
    ]
}

/// The layer on its own for lobe tests: every kind, κ and ior (κ = 0 and reflection do
/// not depend on the ior, so they appear once).
fn lobe_layers(kappas: &[f32]) -> Vec<Layer> {
    let mut layers = Vec::new();
    for &kappa in kappas {
        layers.push(layer(LayerKind::Reflect, kappa, 1.5));
        if kappa == 0.0 {
            layers.push(layer(LayerKind::Transmit, kappa, 1.5));
        } else {
            layers.extend(IORS.iter().map(|&ior| layer(LayerKind::Transmit, kappa, ior)));
        }
    }
    layers
}

fn side_normal(wo: Vec3) -> Vec3 {
    Vec3::Z * wo.z.signum()
}

/// Direction of perfect refraction of `wo`, or the far-side normal under total internal
/// reflection: the axis a rough transmission lobe is centred near.
fn refraction_axis(wo: Vec3, ior: f32) -> Vec3 {
    refract(wo, side_normal(wo), relative_eta(ior, wo.z)).unwrap_or(-side_normal(wo))
}

enum Target {
    Layer(Layer),
    Material(Material, LayerFilter),
}

struct Chi2Case {
    name: String,
    target: Target,
    wo: Vec3,
    binning: Binning,
}

fn lobe_chi2_cases(kappas: &[f32]) -> Vec<Chi2Case> {
    let mut cases = Vec::new();
    for l in lobe_layers(kappas) {
        for theta in WO_THETAS {
            let wo = direction(theta, 30.0);
            let binning = match (l.kind, l.kappa == 0.0) {
                (LayerKind::Reflect, true) => Binning::broad(side_normal(wo)),
                (LayerKind::Transmit, true) => Binning::broad(-side_normal(wo)),
                (LayerKind::Reflect, false) => Binning::sharp(mirror(wo)),
                (LayerKind::Transmit, false) => Binning::sharp(refraction_axis(wo, l.ior)),
            };
            let name = format!("{:?} κ={} ior={} θo={theta}", l.kind, l.kappa, l.ior);
            cases.push(Chi2Case { name, target: Target::Layer(l.clone()), wo, binning });
        }
    }
    cases
}

fn material_chi2_cases() -> Vec<Chi2Case> {
    let mut cases = Vec::new();
    // All-delta materials have no density to test (`delta_lobes_are_exact` covers them).
    for m in materials().into_iter().filter(|m| m.layers().any(|l| !l.is_delta())) {
        let transmit_ior = m.layers().find(|l| l.kind == LayerKind::Transmit).map(|l| l.ior);
        for theta in MATERIAL_THETAS {
            let wo = direction(theta, -70.0);
            let mut axes = vec![("mirror axis", mirror(wo))];
            if let Some(ior) = transmit_ior {
                axes.push(("refraction axis", refraction_axis(wo, ior)));
            }
            for (axis_name, axis) in axes {
                let name = format!("{} θo={theta} {axis_name}", m.name);
                cases.push(Chi2Case { name, target: Target::Material(m.clone(), LayerFilter::All), wo, binning: Binning::sharp(axis) });
            }
        }
    }
    // The filtered samplers, which the integrator uses to split path space.
    let principled = materials().into_iter().find(|m| m.name == "principled").unwrap();
    for filter in [LayerFilter::Diffuse, LayerFilter::Specular] {
        for theta in [30.0, 140.0] {
            let wo = direction(theta, 10.0);
            let name = format!("principled {filter:?} θo={theta}");
            cases.push(Chi2Case { name, target: Target::Material(principled.clone(), filter), wo, binning: Binning::sharp(mirror(wo)) });
        }
    }
    cases
}

fn chi2_test_count() -> usize {
    lobe_chi2_cases(&KAPPAS).len() + material_chi2_cases().len()
}

fn run_chi2(cases: Vec<Chi2Case>, seed: u64) {
    let test_count = chi2_test_count();
    let mut failures = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let wo = case.wo;
        let seed = seed * 1000 + i as u64;
        let result = match &case.target {
            Target::Layer(l) => chi2_test(
                |rng| l.sample(wo, rng.next_2d()).filter(|s| !s.delta).map(|s| s.wi),
                |wi| l.pdf(wo, wi),
                &case.binning,
                CHI2_SAMPLES,
                seed,
                SIGNIFICANCE,
                test_count,
            ),
            Target::Material(m, filter) => chi2_test(
                |rng| {
                    let u_layer = rng.next_f32();
                    m.sample_filtered(wo, u_layer, rng.next_2d(), *filter).filter(|s| !s.delta).map(|s| s.wi)
                },
                |wi| m.pdf_filtered(wo, wi, *filter),
                &case.binning,
                CHI2_SAMPLES,
                seed,
                SIGNIFICANCE,
                test_count,
            ),
        };
        if let Err(message) = result {
            failures.push(format!("{}: {message}", case.name));
        }
    }
    assert!(failures.is_empty(), "{} of {} chi-square tests failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

#[test]
fn chi2_diffuse_and_broad_lobes() {
    run_chi2(lobe_chi2_cases(&[0.0, 0.1]), 1);
}

#[test]
fn chi2_sharp_lobes() {
    run_chi2(lobe_chi2_cases(&[0.5, 0.9]), 2);
}

#[test]
fn chi2_materials() {
    run_chi2(material_chi2_cases(), 3);
}

/// Directions for the non-statistical tests: both sides, normal to grazing.
fn test_directions() -> Vec<Vec3> {
    [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.5, 90.5, 95.0, 120.0, 135.0, 150.0, 170.0, 180.0]
        .iter()
        .map(|&theta| direction(theta, 40.0))
        .collect()
}

fn all_layers() -> Vec<Layer> {
    lobe_layers(&[0.0, 0.1, 0.5, 0.9, 1.0])
}

/// The largest sample weight of a white layer at `wo`: 1, but for a GGX lobe its energy
/// compensation (`ggx_energy`), which single-scattering's G2 / G1 ≤ 1 scales.
fn weight_bound(l: &Layer, wo: Vec3) -> f32 {
    let glossy = l.clamped_kappa() > 0.0 && !l.is_delta();
    let alpha = super::ggx::alpha(l.clamped_kappa());
    match l.kind {
        LayerKind::Reflect if glossy => super::ggx_energy::compensated_color(Vec3::ONE, wo.z.abs(), alpha).x,
        LayerKind::Transmit if glossy => {
            let eta = if wo.z < 0.0 { 1.0 / l.ior } else { l.ior };
            super::ggx_energy::transmission_compensation(wo.z.abs(), alpha, eta)
        }
        _ => 1.0,
    }
}

/// The largest [`weight_bound`] over a material's layers, and over its rough dielectrics
/// (`layer::Stacked`) their compensation: the balance heuristic's weight is at most the
/// largest of its layers' weights.
fn material_weight_bound(m: &Material, wo: Vec3) -> f32 {
    let dielectrics =
        m.components.iter().flat_map(|c| c.layers.windows(2)).filter(|pair| pair[0].is_dielectric_over(&pair[1])).map(|pair| {
            let eta = if wo.z < 0.0 { 1.0 / pair[1].ior } else { pair[1].ior };
            super::ggx_energy::dielectric_compensation(wo.z.abs(), super::ggx::alpha(pair[1].clamped_kappa()), eta)
        });
    m.layers().map(|l| weight_bound(l, wo)).chain(dielectrics).fold(1.0, f32::max)
}

/// A layer sample's weight is its colour for the Lambertian and delta lobes; a GGX lobe's is
/// the colour × G2 / G1 (× its compensation for reflection), between 0 and the colour ×
/// [`weight_bound`].
fn carries_its_colour(l: &Layer, wo: Vec3, s: &LayerSample) -> bool {
    let glossy = !s.delta && l.clamped_kappa() > 0.0;
    let slack = 1e-5 * l.albedo().max_element();
    if glossy {
        s.weight.min_element() >= 0.0 && (s.weight - l.albedo() * weight_bound(l, wo)).max_element() <= slack
    } else {
        (s.weight - l.albedo()).abs().max_element() <= slack
    }
}

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-12
}

#[test]
fn samples_agree_with_eval_and_pdf() {
    let mut rng = Sampler::new(7, 0, Purpose::Pixel, 0);
    for wo in test_directions() {
        for l in all_layers() {
            for _ in 0..500 {
                let Some(s) = l.sample(wo, rng.next_2d()) else { continue };
                assert!(carries_its_colour(&l, wo, &s), "{l:?} wo={wo} wi={}: weight {} for colour {}", s.wi, s.weight, l.albedo());
                if s.delta {
                    assert_eq!(l.pdf(wo, s.wi), 0.0);
                    continue;
                }
                let (f, pdf) = l.eval_pdf(wo, s.wi);
                assert!(close(s.pdf, pdf, 1e-3), "{l:?} wo={wo}: sample pdf {} vs pdf {pdf}", s.pdf);
                let w = f * s.wi.z.abs() / pdf;
                assert!((w - s.weight).abs().max_element() <= 1e-3 * s.weight.max_element(), "{l:?} wo={wo}: {w} vs {}", s.weight);
            }
        }
        for m in materials() {
            for filter in [LayerFilter::All, LayerFilter::Diffuse, LayerFilter::Specular] {
                for _ in 0..500 {
                    let u_layer = rng.next_f32();
                    let Some(s) = m.sample_filtered(wo, u_layer, rng.next_2d(), filter) else { continue };
                    if s.delta {
                        continue;
                    }
                    let (f, pdf) = m.eval_pdf_filtered(wo, s.wi, filter);
                    assert!(close(s.pdf, pdf, 1e-3), "{} wo={wo}: sample pdf {} vs pdf {pdf}", m.name, s.pdf);
                    assert!(close(pdf, m.pdf_filtered(wo, s.wi, filter), 1e-6));
                    let w = f * s.wi.z.abs() / pdf;
                    for c in 0..3 {
                        assert!(close(w[c], s.weight[c], 1e-3), "{} wo={wo}: weight {} vs {w}", m.name, s.weight);
                    }
                }
            }
        }
    }
}

/// Mean sample weight (the directional albedo estimate) at `wo`, and its standard error.
fn albedo(mut sample: impl FnMut(&mut Sampler) -> Option<Vec3>, n: usize, seed: u64) -> (Vec3, Vec3) {
    let mut rng = Sampler::new(seed, 0, Purpose::Pixel, 0);
    let (mut sum, mut sum2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
    for _ in 0..n {
        let w = sample(&mut rng).map_or(glam::DVec3::ZERO, |w| w.as_dvec3());
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    let variance = (sum2 / n as f64 - mean * mean).max(glam::DVec3::ZERO);
    (mean.as_vec3(), (variance / n as f64).sqrt().as_vec3())
}

#[test]
fn albedo_never_exceeds_one() {
    const N: usize = 10_000;
    // Margin: 4 standard errors of the mean (estimated from the sample variance), a
    // one-sided false alarm rate of 3e-5 per estimate; plus 2e-3 for the GGX energy
    // compensation's bilinear reading of its table (`ggx_energy`).
    let within = |mean: Vec3, error: Vec3| (mean - 4.0 * error).max_element() <= 1.0 + 2e-3;
    for (k, wo) in test_directions().into_iter().enumerate() {
        for (i, l) in all_layers().into_iter().enumerate() {
            let (mean, error) = albedo(|rng| l.sample(wo, rng.next_2d()).map(|s| s.weight), N, (k * 100 + i) as u64);
            assert!(within(mean, error), "{l:?} wo={wo}: albedo {mean} ± {error}");
        }
        for (i, m) in materials().into_iter().enumerate() {
            let (mean, error) = albedo(
                |rng| {
                    let u_layer = rng.next_f32();
                    m.sample(wo, u_layer, rng.next_2d()).map(|s| s.weight)
                },
                N,
                (k * 100 + 50 + i) as u64,
            );
            assert!(within(mean, error), "{} wo={wo}: albedo {mean} ± {error}", m.name);
        }
    }
}

#[test]
fn white_lambert_and_white_smooth_glass_keep_all_energy() {
    let lambert = Material::diffuse("white", Vec3::ONE);
    let glass = glass(1.0, 1.0, 1.5);
    for (k, wo) in test_directions().into_iter().enumerate() {
        for m in [&lambert, &glass] {
            let (mean, _) = albedo(
                |rng| {
                    let u_layer = rng.next_f32();
                    m.sample(wo, u_layer, rng.next_2d()).map(|s| s.weight)
                },
                20_000,
                k as u64,
            );
            // Every sample has weight 1; only a measure-zero rim sample (u exactly 0) or
            // the last ulp of the layer CDF could be lost.
            assert!((mean - Vec3::ONE).abs().max_element() < 1e-3, "{} wo={wo}: albedo {mean}", m.name);
        }
    }
}

#[test]
fn delta_lobes_are_exact() {
    let color = Vec3::new(0.9, 0.5, 0.25);
    let mirror_layer = Layer { color, ..layer(LayerKind::Reflect, 1.0, 1.5) };
    let refraction = Layer { color, ..layer(LayerKind::Transmit, 1.0, 1.5) };
    let u = Vec2::new(0.3, 0.7);
    for wo in test_directions().into_iter().filter(|w| w.z != 0.0) {
        let s = mirror_layer.sample(wo, u).unwrap();
        assert!(s.delta && s.weight == color);
        assert_eq!(s.wi, Vec3::new(-wo.x, -wo.y, wo.z));
        assert_eq!(mirror_layer.eval(wo, s.wi), Vec3::ZERO);
        assert_eq!(mirror_layer.pdf(wo, s.wi), 0.0);

        let s = refraction.sample(wo, u).unwrap();
        assert!(s.delta && s.weight == color);
        assert_eq!(refraction.pdf(wo, s.wi), 0.0);
        let eta = relative_eta(1.5, wo.z);
        let sin_o = wo.truncate().length();
        if sin_o / eta < 1.0 {
            // Snell: the tangential component shrinks by 1/η and flips, wi crosses over.
            assert!(s.wi.z * wo.z < 0.0, "wo={wo} wi={}", s.wi);
            assert!((s.wi.truncate() + wo.truncate() / eta).length() < 1e-6);
            assert!((s.wi.length() - 1.0).abs() < 1e-6);
        } else {
            assert_eq!(s.wi, mirror(wo), "total internal reflection keeps the energy in the mirror direction");
        }
    }
    // Whole glass: the reflect layer is chosen with probability F, the refraction with 1 − F.
    let glass = glass(1.0, 1.0, 1.5);
    let wo = direction(45.0, 0.0);
    let f = fresnel_dielectric(wo.z, 1.5);
    let reflected = glass.sample(wo, 0.5 * f, u).unwrap();
    assert!(reflected.delta && reflected.kind == LayerKind::Reflect && close(reflected.pdf, f, 1e-6));
    assert_eq!(reflected.weight, Vec3::ONE);
    let transmitted = glass.sample(wo, 0.5 + 0.5 * f, u).unwrap();
    assert!(transmitted.delta && transmitted.kind == LayerKind::Transmit && close(transmitted.pdf, 1.0 - f, 1e-6));
    assert!(transmitted.wi.z < 0.0 && transmitted.kappa == 1.0);
    // A lone refracting layer seen from inside beyond the critical angle reflects, and
    // says so, so the integrator does not take it for a transmission.
    let refractor = material("refractor", vec![(1.0, vec![layer(LayerKind::Transmit, 1.0, 1.5)])]);
    let wo = direction(120.0, 0.0);
    let s = refractor.sample(wo, 0.5, u).unwrap();
    assert!(s.delta && s.kind == LayerKind::Reflect && s.wi == mirror(wo) && s.weight == Vec3::ONE);
}

#[test]
fn refraction_obeys_snells_law_worked_out_by_hand() {
    // Independent of `refract`: in the plane of incidence, sin θt = sin θi · n_i / n_t, the
    // refracted direction leaves on the far side, opposite in azimuth to wo (which points
    // away from the surface), and beyond the critical angle nothing is refracted.
    for (theta, phi) in [(10.0f32, 0.0f32), (45.0, 30.0), (60.0, 200.0), (85.0, 90.0)] {
        for outside in [true, false] {
            let mut wo = direction(theta, phi);
            if !outside {
                wo.z = -wo.z;
            }
            let (n_i, n_t) = if outside { (1.0, 1.5) } else { (1.5, 1.0) };
            let sin_t = theta.to_radians().sin() * n_i / n_t;
            let got = refract(wo, side_normal(wo), relative_eta(1.5, wo.z));
            if sin_t >= 1.0 {
                assert!(got.is_none(), "θ {theta}° from inside: total internal reflection");
                continue;
            }
            let cos_t = (1.0 - sin_t * sin_t).sqrt();
            let (s, c) = phi.to_radians().sin_cos();
            let want = Vec3::new(-sin_t * c, -sin_t * s, -wo.z.signum() * cos_t);
            let got = got.unwrap_or_else(|| panic!("θ {theta}°, outside {outside}: no refraction"));
            assert!((got - want).length() < 1e-5, "θ {theta}° φ {phi}° outside {outside}: {got} vs {want}");
        }
    }
}

#[test]
fn fresnel_matches_closed_forms() {
    for ior in [1.33f32, 1.5, 2.4, 0.75] {
        let normal = ((ior - 1.0) / (ior + 1.0)).powi(2);
        assert!(close(fresnel_dielectric(1.0, ior), normal, 1e-5));
        assert!(close(fresnel_dielectric(1.0, 1.0 / ior), normal, 1e-5), "same from inside");
        assert_eq!(fresnel_dielectric(0.0, ior), 1.0, "grazing incidence reflects everything");
        // Reciprocity of Fresnel: F(θi, η) = F(θt, 1/η).
        let cos_i = 0.6f32;
        let sin_t = (1.0 - cos_i * cos_i).sqrt() / ior;
        if sin_t < 1.0 {
            let cos_t = (1.0 - sin_t * sin_t).sqrt();
            assert!(close(fresnel_dielectric(cos_i, ior), fresnel_dielectric(cos_t, 1.0 / ior), 1e-4));
        }
        // At Brewster's angle the parallel polarisation vanishes.
        let brewster = ior.atan();
        let (cb, cbt) = (brewster.cos(), brewster.sin());
        let rs = (cb - ior * cbt) / (cb + ior * cbt);
        assert!(close(fresnel_dielectric(cb, ior), 0.5 * rs * rs, 1e-3));
    }
    // Beyond the critical angle from inside: total internal reflection.
    let critical = (1.0f32 / 1.5).asin();
    assert_eq!(fresnel_dielectric((critical + 0.01).cos(), 1.0 / 1.5), 1.0);
    assert!(fresnel_dielectric((critical - 0.01).cos(), 1.0 / 1.5) < 1.0);
    for cos in [0.0, 0.3, 1.0] {
        assert_eq!(fresnel_dielectric(cos, 1.0), 0.0);
    }
    // A layer seen from the back uses 1/ior.
    let l = coat(0.5, 1.5, 1.0);
    assert_eq!(l.selection_fraction(direction(180.0 - 60.0, 0.0)), 1.0);
    assert!(close(l.selection_fraction(direction(60.0, 0.0)), fresnel_dielectric(0.5, 1.5), 1e-6));
}

#[test]
fn layer_probabilities_follow_the_sequential_mass_rule() {
    let wo = Vec3::Z;
    let f = fresnel_dielectric(1.0, 1.5); // 0.04
    let m = material(
        "worked example",
        vec![
            (
                0.6,
                vec![
                    coat(0.5, 1.5, 1.0),
                    base(LayerKind::Reflect, 0.3, Vec3::ONE, 1.5, 0.5),
                    base(LayerKind::Reflect, 0.0, Vec3::ONE, 1.5, 1.0),
                ],
            ),
            (0.8, vec![layer(LayerKind::Transmit, 0.5, 1.5)]),
        ],
    );
    let p = m.layer_probabilities(wo);
    // Weights sum to 1.4 > 1, so they are normalised: 3/7 and 4/7.
    let (a, b) = (0.6 / 1.4, 0.8 / 1.4);
    let expected = [a * f, a * (1.0 - f) * 0.5, a * (1.0 - f) * 0.5, b];
    for (got, want) in p.iter().zip(expected) {
        assert!(close(*got, want, 1e-5), "{p:?} vs {expected:?}");
    }
    assert_eq!(p.len(), 4);
    assert!(p.iter().sum::<f32>() <= 1.0 + 1e-6);
    assert!(close(m.layer_mass(wo, LayerFilter::All), p.iter().sum(), 1e-6));
    assert!(close(m.layer_mass(wo, LayerFilter::Diffuse), p[2], 1e-6));

    // Weights summing below 1 are kept, and the rest is absorbed; a transmit layer after a
    // weight-0.25 one takes the remaining 0.75 of its component.
    let m = material(
        "absorbing",
        vec![(0.3, vec![base(LayerKind::Reflect, 0.0, Vec3::ONE, 1.5, 0.25), layer(LayerKind::Transmit, 0.0, 1.5)]), (0.2, vec![])],
    );
    let p = m.layer_probabilities(wo);
    assert!(close(p[0], 0.075, 1e-6) && close(p[1], 0.225, 1e-6));
    assert_eq!(m.sample(wo, 0.31, Vec2::splat(0.5)).map(|s| s.pdf), None, "u_layer in the absorbed mass");
}

#[test]
fn filters_partition_the_material() {
    let mut rng = Sampler::new(11, 0, Purpose::Pixel, 0);
    for m in materials() {
        for wo in test_directions() {
            for _ in 0..50 {
                let wi = crate::math::sampling::uniform_sphere(rng.next_2d());
                let (f, pdf) = m.eval_pdf_filtered(wo, wi, LayerFilter::All);
                let (fd, pd) = m.eval_pdf_filtered(wo, wi, LayerFilter::Diffuse);
                let (fs, ps) = m.eval_pdf_filtered(wo, wi, LayerFilter::Specular);
                assert!((f - fd - fs).abs().max_element() <= 1e-4 * f.max_element() + 1e-7);
                assert!((pdf - pd - ps).abs() <= 1e-4 * pdf + 1e-7);
                assert_eq!(m.eval(wo, wi), f);
                assert_eq!(m.pdf(wo, wi), pdf);
            }
            for filter in [LayerFilter::Diffuse, LayerFilter::Specular] {
                for _ in 0..50 {
                    let u_layer = rng.next_f32();
                    if let Some(s) = m.sample_filtered(wo, u_layer, rng.next_2d(), filter) {
                        assert_eq!(s.kappa > SPECULAR_THRESHOLD, filter == LayerFilter::Specular);
                    }
                }
            }
        }
    }
}

#[test]
fn degenerate_inputs_stay_finite() {
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let wos = [
        Vec3::X,
        Vec3::ZERO,
        Vec3::splat(nan),
        Vec3::new(0.0, 0.0, inf),
        Vec3::new(0.0, 1.0, 1e-30),
        Vec3::new(0.0, 0.0, 2.0),
        direction(89.99, 0.0),
        -Vec3::Z,
    ];
    let wis = [
        Vec3::X,
        Vec3::splat(nan),
        Vec3::new(0.0, 0.0, -inf),
        Vec3::new(1.0, 0.0, -1e-30),
        Vec3::Z,
        -Vec3::Z,
        direction(100.0, 200.0),
        direction(30.0, 220.0),
    ];
    let us = [Vec2::ZERO, Vec2::splat(0.999_999_94), Vec2::new(0.0, 0.5), Vec2::splat(nan)];
    let u_layers = [0.0, 0.5, 0.999_999_94, 1.0, -1.0, nan];

    let check_material = |m: &Material| {
        for wo in wos {
            let p = m.layer_probabilities(wo);
            assert!(p.iter().all(|p| p.is_finite() && *p >= 0.0), "{m:?} {wo}: {p:?}");
            assert!(p.iter().sum::<f32>() <= 1.0 + 1e-5);
            for wi in wis {
                let (f, pdf) = m.eval_pdf_filtered(wo, wi, LayerFilter::All);
                assert!(f.is_finite() && f.min_element() >= 0.0 && pdf.is_finite() && pdf >= 0.0, "{m:?} {wo} {wi}: {f} {pdf}");
            }
            for u in us {
                for u_layer in u_layers {
                    if let Some(s) = m.sample(wo, u_layer, u) {
                        assert!(s.wi.is_finite() && s.weight.is_finite() && s.weight.min_element() >= 0.0, "{m:?} {wo}: {s:?}");
                        assert!(s.pdf.is_finite() && s.pdf > 0.0, "{m:?} {wo}: {s:?}");
                    }
                }
            }
        }
    };

    for kind in [LayerKind::Reflect, LayerKind::Transmit] {
        for kappa in [-1.0, 0.0, 0.5, 1.0, 2.0, nan, inf, -inf] {
            for ior in [0.0, -1.0, nan, inf, 1e6, 1e-6, 1.0, 1.0005] {
                for weight in [0.0, -1.0, nan, inf, 2.0] {
                    for color in [Vec3::splat(nan), Vec3::splat(inf), Vec3::splat(-1.0), Vec3::splat(1e30), Vec3::ONE] {
                        for fresnel in [false, true] {
                            let l = Layer { kind, kappa, color, ior, weight, fresnel };
                            check_material(&material("degenerate", vec![(1.0, vec![l])]));
                        }
                    }
                }
            }
        }
    }
    check_material(&material("empty", vec![]));
    check_material(&material("empty stack", vec![(1.0, vec![])]));
    for weight in [0.0, -1.0, nan, inf, 1e38, 3e38] {
        check_material(&material(
            "odd weights",
            vec![(weight, plastic_layers()), (weight, plastic_layers()), (0.5, vec![layer(LayerKind::Transmit, 0.5, 1.5)])],
        ));
    }
}

#[test]
fn constant_diffuse_is_the_filtered_bsdf_wherever_it_claims_to_be() {
    // Every test material: where constant_diffuse answers, it must equal eval_filtered for
    // every pair of directions (same side: first value, opposite sides: second); it must
    // answer for pure Lambertian and translucent mixtures and decline for Fresnel or glossy.
    let mut answered = 0;
    let lambert_translucent = material(
        "lt",
        vec![(
            1.0,
            vec![base(LayerKind::Reflect, 0.0, Vec3::splat(0.6), 1.5, 0.5), base(LayerKind::Transmit, 0.0, Vec3::splat(0.3), 1.5, 1.0)],
        )],
    );
    let lambert = material("lambert", vec![(0.7, vec![base(LayerKind::Reflect, 0.0, Vec3::new(0.2, 0.5, 0.8), 1.5, 1.0)])]);
    let mut all = materials();
    all.extend([lambert_translucent.clone(), lambert]);
    for m in all {
        let Some([same, other]) = m.constant_diffuse() else { continue };
        answered += 1;
        for wo in test_directions() {
            for wi in test_directions() {
                let expected = m.eval_filtered(wo, wi, LayerFilter::Diffuse);
                let got = if (wo.z > 0.0) == (wi.z > 0.0) { same } else { other };
                assert!(
                    (expected - got).abs().max_element() <= 1e-6 * (1.0 + expected.max_element()),
                    "{}: {expected} vs {got} at {wo} {wi}",
                    m.name
                );
            }
        }
    }
    assert!(answered >= 2, "the Lambertian materials must have a constant diffuse part");
    assert!(lambert_translucent.constant_diffuse().is_some());
    let coated = material("coated", vec![(1.0, vec![coat(0.9, 1.5, 1.0), base(LayerKind::Reflect, 0.0, Vec3::ONE, 1.5, 1.0)])]);
    assert!(coated.constant_diffuse().is_none(), "a Fresnel coat makes the diffuse part depend on wo");
    let glossy = material("glossy", vec![(1.0, vec![base(LayerKind::Reflect, 0.1, Vec3::ONE, 1.5, 1.0)])]);
    assert!(glossy.constant_diffuse().is_none());
}

#[test]
fn the_bsdf_at_a_fixed_wo_is_eval_filtered_to_the_bit() {
    // Every test material and filter, every pair of test directions, and the edge cosines
    // on both sides: `at_wo(wo).eval_pdf(wi)` must equal `eval_pdf_filtered(wo, wi)` exactly
    // (gathering uses it for eye vertices in place of the full evaluation).
    let mut all = materials();
    // Each edge layer over a Lambertian base, at half weight so the base takes a share.
    let lambert = base(LayerKind::Reflect, 0.0, Vec3::splat(0.5), 1.5, 1.0);
    all.extend(edge_layers().into_iter().map(|l| material("edge layer", vec![(1.0, vec![Layer { weight: 0.5, ..l }, lambert.clone()])])));
    let mut directions = test_directions();
    directions.extend(EDGE_COSINES.iter().map(|&c| at_cosine(c, 30.0)));
    let (mut compared, mut nonzero) = (0, 0);
    for m in &all {
        for filter in [LayerFilter::All, LayerFilter::Diffuse, LayerFilter::Specular] {
            for &wo in &directions {
                let Some(at) = m.at_wo(wo, filter) else {
                    assert!(
                        m.layers().filter(|l| filter.accepts(l, m.specular_threshold) && !l.is_delta()).count() > BsdfAtWo::CAPACITY,
                        "{}: at_wo declined",
                        m.name
                    );
                    continue;
                };
                for &wi in &directions {
                    let (expected, got) = (m.eval_pdf_filtered(wo, wi, filter), at.eval_pdf(wi));
                    assert!(
                        expected.0.to_array().map(f32::to_bits) == got.0.to_array().map(f32::to_bits)
                            && expected.1.to_bits() == got.1.to_bits(),
                        "{} {filter:?}: {expected:?} vs {got:?} at {wo} {wi}",
                        m.name
                    );
                    compared += 1;
                    nonzero += (expected.1 > 0.0) as u32;
                }
            }
        }
    }
    assert!(nonzero > compared / 4, "{nonzero} of {compared} pairs had a response: not a test of the values");
}

#[test]
fn a_sample_with_the_bsdf_at_its_wo_is_the_sample_without_it_to_the_bit() {
    // `path` samples each vertex with `sample_filtered_at` and the vertex's `at_wo`: the
    // direction, weight and pdf must be those of `sample_filtered`, on every test material
    // and filter, at the test directions and a grid of random numbers.
    let (mut compared, mut sampled) = (0, 0);
    for m in &materials() {
        for filter in [LayerFilter::All, LayerFilter::Diffuse, LayerFilter::Specular] {
            for &wo in &test_directions() {
                let Some(at) = m.at_wo(wo, filter) else { continue };
                for i in 0..64 {
                    let (u_layer, u) =
                        ((i as f32 + 0.5) / 64.0, Vec2::new(((i * 37) % 64) as f32 / 64.0, ((i * 11) % 64) as f32 / 64.0 + 0.007));
                    let bits = |b: Option<BsdfSample>| {
                        b.map(|b| (b.wi.to_array().map(f32::to_bits), b.weight.to_array().map(f32::to_bits), b.pdf.to_bits(), b.delta))
                    };
                    let expected = m.sample_filtered(wo, u_layer, u, filter);
                    assert_eq!(
                        bits(expected),
                        bits(m.sample_filtered_at(wo, u_layer, u, filter, Some(&at))),
                        "{} {filter:?} at {wo}, u {u_layer} {u}",
                        m.name
                    );
                    compared += 1;
                    sampled += expected.is_some_and(|b| !b.delta) as u32;
                }
            }
        }
    }
    assert!(sampled > compared / 4, "{sampled} of {compared} non-delta samples: not a test of the MIS sum");
}

// ---------------------------------------------------------------------------------------
// Extremes (issue 5): κ at the ends and on either side of the specular threshold, indices
// of refraction from matched to 3, and directions down to cos θ = 1e-7 on both sides.

/// The largest f32 below 1: the sharpest lobe that is not yet a delta.
const KAPPA_BELOW_ONE: f32 = 0.999_999_94;
const EDGE_KAPPAS: [f32; 8] = [0.0, 1e-6, 0.199, 0.2, 0.201, 0.999_999, KAPPA_BELOW_ONE, 1.0];
const EDGE_IORS: [f32; 4] = [1.0, 1.0001, 1.5, 3.0];
/// cos θo: normal, oblique, grazing to 1e-7 from the front and the back, and from inside:
/// beyond the critical angle of 1.5 and 3 (sin θ = 0.87 and 0.71 > 1/1.5), just past that of
/// 1.5 (cos θc = 0.745) and just short of it (leaving at sin θt = 0.992).
const EDGE_COSINES: [f32; 11] = [1.0, 0.707, 1e-3, 1e-7, -1e-7, -1e-3, -0.5, -0.707, -0.74, -0.75, -1.0];

fn at_cosine(cos: f32, phi_deg: f32) -> Vec3 {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let (sp, cp) = phi_deg.to_radians().sin_cos();
    Vec3::new(sin * cp, sin * sp, cos)
}

fn edge_layers() -> Vec<Layer> {
    let mut out = Vec::new();
    for kind in [LayerKind::Reflect, LayerKind::Transmit] {
        for kappa in EDGE_KAPPAS {
            for ior in EDGE_IORS {
                for fresnel in [false, true] {
                    out.push(Layer { kind, kappa, color: Vec3::ONE, ior, weight: 1.0, fresnel });
                }
            }
        }
    }
    out
}

/// Every layer at the edge values, alone: samples are unit, finite, carry the colour, and
/// `eval_pdf` gives back the sample's pdf exactly and its weight through f·|cos|/pdf.
#[test]
fn edge_kappas_iors_and_grazing_directions_give_finite_consistent_layer_samples() {
    let mut rng = Sampler::new(21, 0, Purpose::Pixel, 0);
    // The ends of the unit square: u = 0 puts the half vector on the horizon (ln 0 = -∞).
    let corners = [Vec2::ZERO, Vec2::new(0.0, 0.5), Vec2::splat(0.999_999_94), Vec2::new(0.999_999_94, 0.0)];
    let mut non_delta = 0;
    for l in edge_layers() {
        for cos in EDGE_COSINES {
            let wo = at_cosine(cos, 30.0);
            for k in 0..400 {
                let u = if k < corners.len() { corners[k] } else { rng.next_2d() };
                let Some(s) = l.sample(wo, u) else { continue };
                assert!(s.wi.is_finite() && (s.wi.length() - 1.0).abs() < 1e-4, "{l:?} cos {cos}: wi {}", s.wi);
                assert!(carries_its_colour(&l, wo, &s), "{l:?} cos {cos} wi {}: weight {} for colour {}", s.wi, s.weight, l.albedo());
                if s.delta {
                    assert_eq!(l.pdf(wo, s.wi), 0.0);
                    continue;
                }
                non_delta += 1;
                let (f, pdf) = l.eval_pdf(wo, s.wi);
                assert!(
                    s.pdf.is_finite() && s.pdf > 0.0 && f.is_finite() && f.min_element() >= 0.0,
                    "{l:?} cos {cos} wi {}: f {f} pdf {pdf} sample pdf {}",
                    s.wi,
                    s.pdf
                );
                // `Layer::sample` re-derives its pdf from (wo, wi) through the same code.
                assert_eq!(pdf, s.pdf, "{l:?} cos {cos} wi {}", s.wi);
                let w = f * s.wi.z.abs() / pdf;
                assert!((w - s.weight).abs().max_element() <= 1e-3, "{l:?} cos {cos} wi {}: f·cos/pdf {w}", s.wi);
            }
            // Directions no sampler aims at: grazing on both sides, the mirror and the axis.
            let mut wis: Vec<Vec3> = EDGE_COSINES.iter().map(|&c| at_cosine(c, 210.0)).collect();
            wis.extend([mirror(wo), -wo, Vec3::Z, -Vec3::Z, at_cosine(1e-7, 30.0), at_cosine(-1e-7, 210.0)]);
            for wi in wis {
                let (f, pdf) = l.eval_pdf(wo, wi);
                assert!(f.is_finite() && f.min_element() >= 0.0 && pdf.is_finite() && pdf >= 0.0, "{l:?} wo {wo} wi {wi}: {f} {pdf}");
            }
        }
    }
    assert!(non_delta > 100_000, "the glossy and diffuse lobes were sampled ({non_delta})");
}

/// The same edge values in materials: alone, as glass (a Fresnel reflect layer over a
/// transmit layer of the same κ and ior) and as a coat over a diffuse base. Each sample's
/// weight f·|cos θi|/pdf is finite and at most [`material_weight_bound`]; the directional
/// albedo is at most 1.
#[test]
fn edge_materials_sample_finite_weights_and_albedo_at_most_one() {
    let mut materials: Vec<Material> = edge_layers().into_iter().map(|l| material("edge layer", vec![(1.0, vec![l])])).collect();
    for kappa in EDGE_KAPPAS {
        for ior in EDGE_IORS {
            materials.push(material("edge glass", vec![(1.0, vec![coat(kappa, ior, 1.0), layer(LayerKind::Transmit, kappa, ior)])]));
            materials.push(material("edge coat", vec![(1.0, vec![coat(kappa, ior, 1.0), layer(LayerKind::Reflect, 0.0, ior)])]));
        }
    }
    const N: usize = 4000;
    let mut estimates = 0;
    for (i, m) in materials.iter().enumerate() {
        for (k, cos) in EDGE_COSINES.into_iter().enumerate() {
            let wo = at_cosine(cos, -40.0);
            let (mean, error) = albedo(
                |rng| {
                    let (u_layer, u_filter) = (rng.next_f32(), rng.next_2d());
                    // The integrators' restricted samplers: the same bounds within a filter.
                    for filter in [LayerFilter::Diffuse, LayerFilter::Specular] {
                        if let Some(t) = m.sample_filtered(wo, u_layer, u_filter, filter) {
                            assert!(t.wi.is_finite() && t.pdf.is_finite() && t.pdf > 0.0, "{m:?} {filter:?} cos {cos}: {t:?}");
                            assert!(
                                t.weight.is_finite()
                                    && t.weight.min_element() >= 0.0
                                    && t.weight.max_element() <= material_weight_bound(m, wo) + 1e-4,
                                "{m:?} {filter:?} cos {cos}: {t:?}"
                            );
                        }
                    }
                    let s = m.sample(wo, u_layer, rng.next_2d())?;
                    assert!(s.wi.is_finite() && s.pdf.is_finite() && s.pdf > 0.0, "{m:?} cos {cos}: {s:?}");
                    assert!(
                        s.weight.is_finite()
                            && s.weight.min_element() >= 0.0
                            && s.weight.max_element() <= material_weight_bound(m, wo) + 1e-4,
                        "{m:?} cos {cos}: {s:?}"
                    );
                    if !s.delta {
                        let (f, pdf) = m.eval_pdf_filtered(wo, s.wi, LayerFilter::All);
                        assert!(
                            f.is_finite() && f.min_element() >= 0.0 && close(pdf, s.pdf, 1e-5),
                            "{m:?} cos {cos}: {s:?} vs f {f} pdf {pdf}"
                        );
                        // The light paths' weight (vpl::scatter_particle): f the other way round.
                        let adjoint = m.eval(s.wi, wo) * s.wi.z.abs() / s.pdf;
                        assert!(adjoint.is_finite() && adjoint.min_element() >= 0.0, "{m:?} cos {cos}: adjoint weight {adjoint}");
                    }
                    Some(s.weight)
                },
                N,
                (i * 100 + k) as u64,
            );
            estimates += 1;
            // 5 standard errors: a one-sided false alarm of 3e-7 per estimate, 1e-3 over the
            // ~2000 of them; plus 2e-3 for the GGX compensation's table (`ggx_energy`).
            assert!((mean - 5.0 * error).max_element() <= 1.0 + 2e-3, "{m:?} cos {cos}: albedo {mean} ± {error}");
        }
    }
    assert!(estimates > 1500);
}

/// κ = 1 is the delta mirror; the largest f32 below 1 is a GGX lobe of the narrowest width,
/// `ggx::MIN_ALPHA` (1e-3). At it the lobe's peak density D = 1/(π α²) ≈ 3.2e5 stays far from
/// overflow, D falls to ~1e-5 of its peak 0.2 rad off the pole (and stays > 0: GGX has long
/// tails), and at cos θo = 1e-7 the BSDF D / (2 (a_o cos θi + a_i cos θo)) ≈ 8e14 is still
/// finite and exactly the closed form.
#[test]
fn the_sharpest_glossy_lobe_is_finite_at_normal_and_grazing_incidence() {
    let alpha = super::ggx::alpha(KAPPA_BELOW_ONE);
    assert!(alpha == super::ggx::MIN_ALPHA && super::ggx::alpha(0.99) > alpha, "{alpha}");
    let l = layer(LayerKind::Reflect, KAPPA_BELOW_ONE, 1.5);
    assert!(!l.is_delta() && layer(LayerKind::Reflect, 1.0, 1.5).is_delta());
    let peak = 1.0 / (std::f32::consts::PI * alpha * alpha);
    // Normal incidence into the mirror direction: h = z, pdf = D / (2 (a_o + 1)) = D / 4, and
    // f the same (a = 1 at normal incidence); the energy compensation is 1 for so sharp a lobe.
    assert!(close(l.pdf(Vec3::Z, Vec3::Z), peak / 4.0, 1e-4));
    assert!(close(l.eval(Vec3::Z, Vec3::Z).x, peak / 4.0, 1e-3));
    // Grazing: wo + mirror(wo) is along z exactly, so h = z.
    let wo = at_cosine(1e-7, 0.0);
    let (f, pdf) = l.eval_pdf(wo, mirror(wo));
    let a_o = super::ggx::masking_root(wo.z, alpha);
    assert!(close(pdf, peak / (2.0 * (a_o + wo.z)), 1e-4), "{pdf}");
    let compensation = super::ggx_energy::compensated_color(l.albedo(), wo.z, alpha).x;
    assert!(f.is_finite() && close(f.x, compensation * peak / (4.0 * a_o * wo.z), 1e-3), "{f}");
    // Half vectors 0.2 and 0.7 rad off the pole: small but positive.
    for theta in [0.2f32, 0.7] {
        let wi = crate::math::reflect(Vec3::Z, Vec3::new(theta.sin(), 0.0, theta.cos()));
        let (f, pdf) = l.eval_pdf(Vec3::Z, wi);
        assert!(f.is_finite() && pdf.is_finite() && f.min_element() >= 0.0 && pdf > 0.0 && pdf < 1e-4 * peak, "θh {theta}: {f} {pdf}");
    }
    // The same exponent refracted, into and out of glass of index 1.5 and 3.
    for ior in [1.5f32, 3.0] {
        let t = layer(LayerKind::Transmit, KAPPA_BELOW_ONE, ior);
        for wo in [Vec3::Z, at_cosine(1e-7, 0.0), at_cosine(-0.3, 0.0), at_cosine(-1e-7, 0.0)] {
            let axis = refraction_axis(wo, ior);
            let (f, pdf) = t.eval_pdf(wo, axis);
            assert!(f.is_finite() && pdf.is_finite() && f.min_element() >= 0.0 && pdf >= 0.0, "ior {ior} wo {wo}: {f} {pdf}");
        }
        // Straight through at normal incidence: h = z, so the density is the visible normals'
        // peak G1 D = D times the Walter Jacobian η²|wi·h| / (wo·h + η wi·h)² = η² / (1 - η)².
        let (_, pdf) = t.eval_pdf(Vec3::Z, -Vec3::Z);
        assert!(close(pdf, peak * ior * ior / (1.0 - ior).powi(2), 1e-3), "ior {ior}: {pdf}");
    }
}

/// Light arriving from a given direction ωi: a lobe reflects the fraction
/// A(ωi) = ∫ f(ωo, ωi) |cos θo| dωo of it, which light paths (VPLs, photons) carry by
/// sampling adjointly (`ppgi::particle_walk::scatter_particle`). That estimate must be
/// unbiased (checked against uniform directions where a lobe is broad enough for them), and
/// bounded: through a refracting surface by η² (from the denser side: radiance is compressed
/// by the solid-angle change, and Dial, like Cycles, does not apply the 1/η² that would undo
/// it; README, "Known differences"). A GGX reflection's energy compensation scales the lobe
/// by 1/E(μo) on the eye side alone (Cycles' Multiscatter GGX, `ggx_energy`), so light
/// arriving grazing on a rough lobe leaves with more than it brought, up to
/// E(μi) / min E(μo): 2.2 at α ≈ 1 (measured here), 1.08 at κ = 0.1; the image is still
/// the one Cycles' BSDF defines, since eye and light paths evaluate the same f.
#[test]
fn light_paths_carry_what_the_lobes_reflect() {
    for kappa in [1e-6f32, 0.1, 0.199, 0.5, 0.999_999] {
        for kind in [LayerKind::Reflect, LayerKind::Transmit] {
            let m = material("glossy", vec![(1.0, vec![layer(kind, kappa, 1.5)])]);
            for cos in [0.5f32, 0.1, 1e-3, 1e-7] {
                let w_in = at_cosine(cos, 0.0);
                let (mean, error) = albedo(
                    |rng| {
                        let u_layer = rng.next_f32();
                        let s = m.sample(w_in, u_layer, rng.next_2d())?;
                        Some(m.eval(s.wi, w_in) * s.wi.z.abs() / s.pdf)
                    },
                    20_000,
                    7,
                );
                let alpha = super::ggx::alpha(kappa);
                let bound = match kind {
                    LayerKind::Transmit => 1.5f32 * 1.5,
                    LayerKind::Reflect => {
                        (0..=100).map(|k| super::ggx_energy::albedo(k as f32 / 100.0, alpha)).fold(1.0f32, f32::min).recip()
                    }
                };
                assert!(
                    (mean - 5.0 * error).max_element() <= bound + 2e-3,
                    "{kind:?} κ {kappa} cos θi {cos}: reflects {mean} ± {error} of the light, bound {bound}"
                );
                if kappa < 0.2 {
                    let (uniform, uniform_error) = albedo(
                        |rng| {
                            let wo = crate::math::sampling::uniform_sphere(rng.next_2d());
                            Some(m.eval(wo, w_in) * wo.z.abs() * 4.0 * std::f32::consts::PI)
                        },
                        200_000,
                        8,
                    );
                    let z = (mean - uniform) / (error * error + uniform_error * uniform_error).sqrt();
                    // 5 standard errors of the difference; the grazing cases' spikes make the
                    // uniform estimate's error itself uncertain, hence the 1 % beside it.
                    assert!(
                        z.abs().max_element() < 5.0 || ((mean - uniform) / uniform).abs().max_element() < 0.01,
                        "{kind:?} κ {kappa} cos θi {cos}: adjoint {mean} ± {error}, uniform {uniform} ± {uniform_error}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_program_of_constants_is_folded_into_the_material_and_a_uv_program_is_not() {
    use super::textured::{Input, Textures};
    use crate::texture::program::{MathOp, Op, Program};
    use glam::Vec4;
    let base_material = material("m", vec![(1.0, vec![base(LayerKind::Reflect, 0.0, Vec3::splat(0.8), 1.5, 1.0)])]);
    let half = Op::Math { op: MathOp::Multiply, a: 0, b: 1, c: 0, clamp: false };
    let constant =
        Program::new(vec![Op::Constant(Vec4::splat(0.25)), Op::Constant(Vec4::splat(2.0)), half, Op::Combine { x: 2, y: 2, z: 0 }])
            .unwrap();
    let bindings = vec![(Input::LayerColor { component: 0, layer: 0 }, 3)];
    let folded = Textures { program: constant, bindings: bindings.clone() }.fold_constant(&base_material).unwrap();
    assert!(folded.textures.is_none());
    assert_eq!(folded.components[0].layers[0].color, Vec3::new(0.5, 0.5, 0.25));
    let varying =
        Program::new(vec![Op::Uv(0), Op::Combine { x: 0, y: 0, z: 0 }, Op::Constant(Vec4::ONE), Op::Constant(Vec4::ONE)]).unwrap();
    assert!(Textures { program: varying, bindings }.fold_constant(&base_material).is_none());
}

/// An independent rough dielectric: Walter et al. 2007 with the Fresnel of each microfacet,
/// GGX's D and the height-correlated Smith G2 written out here, per unit colour, for `wo` on
/// the +z side and `eta` = η_far / η_near.
fn walter_dielectric(wo: Vec3, wi: Vec3, alpha: f32, eta: f32) -> f64 {
    let (wo, wi, a2, eta) = (wo.as_dvec3(), wi.as_dvec3(), (alpha as f64).powi(2), eta as f64);
    let d = |h: glam::DVec3| a2 / (std::f64::consts::PI * (h.z * h.z * (a2 - 1.0) + 1.0).powi(2));
    let lambda = |c: f64| 0.5 * ((1.0 + a2 * (1.0 - c * c) / (c * c)).sqrt() - 1.0);
    let g2 = 1.0 / (1.0 + lambda(wo.z) + lambda(wi.z.abs()));
    let fresnel = |c: f64| {
        let g2 = eta * eta - 1.0 + c * c;
        if g2 < 0.0 {
            return 1.0;
        }
        let g = g2.sqrt();
        let (a, b) = ((g - c) / (g + c), (c * (g + c) - 1.0) / (c * (g - c) + 1.0));
        0.5 * a * a * (1.0 + b * b)
    };
    if wi.z > 0.0 {
        let h = (wo + wi).normalize();
        return d(h) * g2 * fresnel(wo.dot(h)) / (4.0 * wo.z * wi.z);
    }
    let mut h = (wo + eta * wi).normalize();
    if h.z < 0.0 {
        h = -h;
    }
    let (oh, ih) = (wo.dot(h), wi.dot(h));
    if oh <= 0.0 || ih >= 0.0 {
        return 0.0;
    }
    (1.0 - fresnel(oh)) * d(h) * g2 * eta * eta * (oh * ih).abs() / (wo.z * wi.z.abs() * (oh + eta * ih).powi(2))
}

/// Rough glass (a Fresnel glossy layer over rough refraction) is the microfacet dielectric of
/// Walter et al. scaled by 1 / E_D at `wo`, on both sides of the interface, with the
/// reflection in the reflecting layer's colour and the refraction in the refracting layer's.
#[test]
fn rough_glass_is_the_microfacet_dielectric() {
    let (tint, body) = (Vec3::new(1.0, 0.8, 0.6), Vec3::new(0.5, 0.9, 1.0));
    let mut rng = Sampler::new(41, 0, Purpose::Pixel, 0);
    let mut compared = 0;
    for roughness in [0.3f32, 0.6, 1.0] {
        let kappa = kappa_from_roughness(roughness);
        let alpha = ggx::alpha(kappa);
        let m = material(
            "glass",
            vec![(1.0, vec![Layer { color: tint, ..coat(kappa, 1.5, 1.0) }, base(LayerKind::Transmit, kappa, body, 1.5, 1.0)])],
        );
        for cos in [0.15f32, 0.5, 0.8, 1.0] {
            for side in [1.0f32, -1.0] {
                let eta = if side > 0.0 { 1.5 } else { 1.0 / 1.5 };
                let wo = at_cosine(cos, 30.0) * Vec3::new(1.0, 1.0, side);
                let scale = ggx_energy::dielectric_compensation(cos, alpha, eta) as f64;
                for _ in 0..200 {
                    let wi = crate::math::sampling::uniform_sphere(rng.next_2d());
                    let local = wi * Vec3::new(1.0, 1.0, side);
                    let expected = walter_dielectric(at_cosine(cos, 30.0), local, alpha, eta) * scale;
                    let colour = if local.z > 0.0 { tint } else { body };
                    let f = m.eval(wo, wi);
                    for c in 0..3 {
                        // Float rounding of the two evaluations.
                        let want = expected * colour[c] as f64;
                        assert!(
                            (f[c] as f64 - want).abs() <= 2e-3 * want + 1e-6,
                            "r {roughness} side {side} cos {cos} wi {wi}: {f} vs {want}"
                        );
                    }
                    compared += (expected > 0.0) as u32;
                }
            }
        }
    }
    // Of the 4 800 directions about 3 000 have light (the rest: no microfacet joins them).
    assert!(compared > 2500, "{compared}");
}
