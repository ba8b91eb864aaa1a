//! Chi-square goodness-of-fit test of a direction sampler against the pdf it claims, after
//! pbrt's chi2 tests (which follow Mitsuba's): histogram many samples over cells of the
//! sphere, integrate the pdf over the same cells, pool sparse cells and compare.
//!
//! The cells are (θ', φ') cells about an `axis` chosen per test, with θ' warped as
//! a = (θ'/π)^warp so that a warp below 1 puts fine cells around a sharp lobe's axis.
//! One extra cell counts the samples that produced no density-carrying direction (lost
//! samples and delta samples); its expected count is N·(1 − ∫pdf), which checks that the
//! sampler loses exactly the mass the pdf is missing.
use glam::Vec3;
use std::f64::consts::PI;

use crate::math::rng::{Purpose, Sampler};
use crate::math::Frame;

pub struct Binning {
    pub axis: Vec3,
    pub warp: f64,
    pub theta_cells: usize,
    pub phi_cells: usize,
}

impl Binning {
    /// Uniform θ cells about `axis`, for broad lobes.
    pub fn broad(axis: Vec3) -> Binning {
        Binning { axis, warp: 1.0, theta_cells: 20, phi_cells: 40 }
    }

    /// Cells that shrink towards `axis`, for lobes concentrated around it.
    pub fn sharp(axis: Vec3) -> Binning {
        Binning { axis, warp: 0.5, theta_cells: 20, phi_cells: 40 }
    }
}

/// Runs the test with `samples` draws of `sample` (given a sampler to draw from) and
/// fails at `significance` Šidák-corrected over `test_count` tests.
pub fn chi2_test(
    mut sample: impl FnMut(&mut Sampler) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f32,
    binning: &Binning,
    samples: usize,
    seed: u64,
    significance: f64,
    test_count: usize,
) -> Result<(), String> {
    let frame = Frame::from_normal(binning.axis.normalize());
    let (nt, np) = (binning.theta_cells, binning.phi_cells);
    let cell_of = |d: Vec3| -> usize {
        let l = frame.to_local(d).as_dvec3();
        let theta = l.z.clamp(-1.0, 1.0).acos();
        let a = (theta / PI).powf(binning.warp);
        let phi = l.y.atan2(l.x).rem_euclid(2.0 * PI);
        let it = ((a * nt as f64) as usize).min(nt - 1);
        let ip = ((phi / (2.0 * PI) * np as f64) as usize).min(np - 1);
        it * np + ip
    };

    let mut observed = vec![0.0f64; nt * np + 1];
    let mut rng = Sampler::new(seed, 0, Purpose::Pixel, 0);
    for _ in 0..samples {
        match sample(&mut rng) {
            Some(d) if d.is_finite() && (d.length() - 1.0).abs() < 1e-3 => observed[cell_of(d)] += 1.0,
            Some(d) => return Err(format!("sample {d:?} is not a unit vector")),
            None => observed[nt * np] += 1.0,
        }
    }

    // Integrand over (a, φ): pdf · sin θ · dθ/da, with θ = π a^(1/warp).
    let inv_warp = 1.0 / binning.warp;
    let density = |a: f64, phi: f64| -> f64 {
        let theta = PI * a.powf(inv_warp);
        let dtheta_da = PI * inv_warp * a.powf(inv_warp - 1.0);
        let (st, ct) = theta.sin_cos();
        let local = Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, ct as f32);
        let value = pdf(frame.to_world(local)) as f64;
        value * st * dtheta_da
    };
    let mut expected = vec![0.0f64; nt * np + 1];
    let (da, dp) = (1.0 / nt as f64, 2.0 * PI / np as f64);
    let cell_integral = |cell: usize, start: usize, depth: u32| {
        let (it, ip) = ((cell / np) as f64, (cell % np) as f64);
        let rect = Rect { a0: it * da, a1: (it + 1.0) * da, p0: ip * dp, p1: (ip + 1.0) * dp };
        integrate(&density, rect, start, depth) * samples as f64
    };
    for (cell, e) in expected[..nt * np].iter_mut().enumerate() {
        *e = cell_integral(cell, 2, 6);
    }
    // A support sliver thinner than the quadrature nodes (a lobe cut by the horizon inside
    // a cell) can integrate to 0. Cells whose counts disagree get a much finer second
    // integration; that only makes the expectation more accurate, so it cannot hide a
    // real mismatch.
    for cell in 0..nt * np {
        let e = expected[cell];
        if (observed[cell] - e).powi(2) > 9.0 * e.max(1.0) {
            expected[cell] = cell_integral(cell, 16, 8);
        }
    }
    let pdf_integral = expected.iter().sum::<f64>() / samples as f64;
    if pdf_integral > 1.0 + 1e-3 {
        return Err(format!("the pdf integrates to {pdf_integral}"));
    }
    expected[nt * np] = ((1.0 - pdf_integral) * samples as f64).max(0.0);

    let (chi2, dof) = pooled_chi2(&observed, &expected, samples)?;
    let p_value = chi2_survival(chi2, dof);
    let alpha = 1.0 - (1.0 - significance).powf(1.0 / test_count as f64);
    if p_value < alpha || !p_value.is_finite() {
        return Err(format!("chi2 = {chi2:.1} with {dof} dof, p = {p_value:.3e} < {alpha:.3e}; ∫pdf = {pdf_integral:.5}"));
    }
    Ok(())
}

/// A rectangle of the (a, φ) parameter plane.
#[derive(Clone, Copy)]
struct Rect {
    a0: f64,
    a1: f64,
    p0: f64,
    p1: f64,
}

impl Rect {
    fn quadrants(self) -> [Rect; 4] {
        let (am, pm) = (0.5 * (self.a0 + self.a1), 0.5 * (self.p0 + self.p1));
        let Rect { a0, a1, p0, p1 } = self;
        [Rect { a0, a1: am, p0, p1: pm }, Rect { a0: am, a1, p0, p1: pm }, Rect { a0, a1: am, p0: pm, p1 }, Rect { a0: am, a1, p0: pm, p1 }]
    }
}

/// ∫∫ f over a cell split into start × start sub-cells, each refined adaptively.
///
/// Accuracy needed: a cell expecting E of N samples has a statistical spread of √E, so
/// a relative error of 1e-4 plus 1e-8 absolute per sub-cell keeps the quadrature error
/// far below it, also for the lost-sample cell, whose expectation is 1 − the sum.
fn integrate(f: &impl Fn(f64, f64) -> f64, cell: Rect, start: usize, depth: u32) -> f64 {
    let (ha, hp) = ((cell.a1 - cell.a0) / start as f64, (cell.p1 - cell.p0) / start as f64);
    let mut total = 0.0;
    for i in 0..start {
        for j in 0..start {
            let (a0, p0) = (cell.a0 + i as f64 * ha, cell.p0 + j as f64 * hp);
            let sub = Rect { a0, a1: a0 + ha, p0, p1: p0 + hp };
            total += refine(f, sub, gauss(f, sub), 1e-8, depth);
        }
    }
    total
}

/// Splits `rect` in four until the split changes the estimate `whole` by less than the
/// tolerance.
fn refine(f: &impl Fn(f64, f64) -> f64, rect: Rect, whole: f64, tol: f64, depth: u32) -> f64 {
    let quads = rect.quadrants();
    let parts = quads.map(|q| gauss(f, q));
    let sum: f64 = parts.iter().sum();
    if depth == 0 || (sum - whole).abs() <= tol.max(1e-4 * sum.abs()) {
        return sum;
    }
    quads.iter().zip(parts).map(|(&q, part)| refine(f, q, part, 0.5 * tol, depth - 1)).sum()
}

/// 3×3-point Gauss-Legendre rule on a rectangle.
fn gauss(f: &impl Fn(f64, f64) -> f64, r: Rect) -> f64 {
    const NODES: [f64; 3] = [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4];
    const WEIGHTS: [f64; 3] = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
    let (ca, ra) = (0.5 * (r.a0 + r.a1), 0.5 * (r.a1 - r.a0));
    let (cp, rp) = (0.5 * (r.p0 + r.p1), 0.5 * (r.p1 - r.p0));
    let mut sum = 0.0;
    for (x, wx) in NODES.iter().zip(WEIGHTS) {
        for (y, wy) in NODES.iter().zip(WEIGHTS) {
            sum += wx * wy * f(ca + ra * x, cp + rp * y);
        }
    }
    sum * ra * rp
}

/// Pearson's statistic with pbrt's pooling: cells are visited by increasing expected
/// count and pooled while the pool expects fewer than 5; a cell expecting nothing must see
/// almost nothing (pbrt allows N·1e-5; the adaptive quadrature here can miss slivers of
/// support cut by the horizon inside a cell, hence N·1e-4).
fn pooled_chi2(observed: &[f64], expected: &[f64], samples: usize) -> Result<(f64, usize), String> {
    const MIN_EXPECTED: f64 = 5.0;
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pool_obs, mut pool_exp) = (0.0, 0.0);
    let (mut chi2, mut cells) = (0.0, 0usize);
    for i in order {
        if expected[i] == 0.0 && observed[i] > samples as f64 * 1e-4 {
            return Err(format!("cell {i} expects no samples but got {}", observed[i]));
        }
        // A handful of samples in a cell that "expects none" is a support sliver too thin
        // for the quadrature; pooling still charges them to the statistic.
        if expected[i] < MIN_EXPECTED || (pool_exp > 0.0 && pool_exp < MIN_EXPECTED) {
            pool_obs += observed[i];
            pool_exp += expected[i];
        } else {
            chi2 += (observed[i] - expected[i]).powi(2) / expected[i];
            cells += 1;
        }
    }
    if pool_exp > 0.0 {
        chi2 += (pool_obs - pool_exp).powi(2) / pool_exp;
        cells += 1;
    } else if pool_obs > 0.0 {
        return Err(format!("{pool_obs} samples where the pdf expects none"));
    }
    if cells < 2 {
        // A single cell holds everything: nothing to compare, the counts match trivially.
        return Ok((0.0, 1));
    }
    Ok((chi2, cells - 1))
}

/// P(X ≥ x) for X ~ χ²(dof): the regularised upper incomplete gamma Q(dof/2, x/2).
pub fn chi2_survival(x: f64, dof: usize) -> f64 {
    gamma_q(0.5 * dof as f64, 0.5 * x)
}

/// Regularised upper incomplete gamma function (series / Lentz continued fraction, as in
/// Numerical Recipes).
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..100_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        h * log_prefactor.exp()
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9).
fn ln_gamma(x: f64) -> f64 {
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection formula.
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let series: f64 = COEFFICIENTS[0] + COEFFICIENTS[1..].iter().enumerate().map(|(i, c)| c / (x + i as f64 + 1.0)).sum::<f64>();
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

#[test]
fn chi2_survival_matches_tabulated_quantiles() {
    // Upper 5% and 1% points of χ² (standard tables).
    for (x, dof, p) in [(3.841, 1, 0.05), (18.307, 10, 0.05), (6.635, 1, 0.01), (135.807, 100, 0.01), (124.342, 100, 0.05)] {
        let q = chi2_survival(x, dof);
        assert!((q - p).abs() < 2e-4 * p.max(1.0) + 1e-4, "Q({x}, {dof}) = {q}, want {p}");
    }
}
