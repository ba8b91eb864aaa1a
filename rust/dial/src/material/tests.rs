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
    }
}

fn glass(reflect_kappa: f32, transmit_kappa: f32, ior: f32) -> Material {
    material(
        "glass",
        vec![(1.0, vec![coat(reflect_kappa, ior, 1.0), base(LayerKind::Transmit, transmit_kappa, Vec3::ONE, ior, 1.0)])],
    )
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
            vec![
                (1.0, vec![base(LayerKind::Reflect, 0.2, Vec3::ONE, 1.5, 1.0)]),
                (1.0, vec![layer(LayerKind::Transmit, 0.6, 1.5)]),
            ],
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
                cases.push(Chi2Case {
                    name,
                    target: Target::Material(m.clone(), LayerFilter::All),
                    wo,
                    binning: Binning::sharp(axis),
                });
            }
        }
    }
    // The filtered samplers, which the integrator uses to split path space.
    let principled = materials().into_iter().find(|m| m.name == "principled").unwrap();
    for filter in [LayerFilter::Diffuse, LayerFilter::Specular] {
        for theta in [30.0, 140.0] {
            let wo = direction(theta, 10.0);
            let name = format!("principled {filter:?} θo={theta}");
            cases.push(Chi2Case {
                name,
                target: Target::Material(principled.clone(), filter),
                wo,
                binning: Binning::sharp(mirror(wo)),
            });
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
                assert!(s.weight == l.albedo(), "{l:?}: a layer sample's weight is its colour");
                if s.delta {
                    assert_eq!(l.pdf(wo, s.wi), 0.0);
                    continue;
                }
                let (f, pdf) = l.eval_pdf(wo, s.wi);
                assert!(close(s.pdf, pdf, 1e-3), "{l:?} wo={wo}: sample pdf {} vs pdf {pdf}", s.pdf);
                let w = f * s.wi.z.abs() / pdf;
                assert!(
                    (w - s.weight).abs().max_element() <= 1e-3 * s.weight.max_element(),
                    "{l:?} wo={wo}: {w} vs {}",
                    s.weight
                );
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
    // one-sided false alarm rate of 3e-5 per estimate; plus float slack.
    let within = |mean: Vec3, error: Vec3| (mean - 4.0 * error).max_element() <= 1.0 + 1e-5;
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
        vec![
            (0.3, vec![base(LayerKind::Reflect, 0.0, Vec3::ONE, 1.5, 0.25), layer(LayerKind::Transmit, 0.0, 1.5)]),
            (0.2, vec![]),
        ],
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
    let lambert_translucent = material("lt", vec![(1.0, vec![base(LayerKind::Reflect, 0.0, Vec3::splat(0.6), 1.5, 0.5), base(LayerKind::Transmit, 0.0, Vec3::splat(0.3), 1.5, 1.0)])]);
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
                assert!((expected - got).abs().max_element() <= 1e-6 * (1.0 + expected.max_element()), "{}: {expected} vs {got} at {wo} {wi}", m.name);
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
