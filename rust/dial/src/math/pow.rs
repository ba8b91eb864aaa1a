//! x^n for x in [0, 1] without a library call, written so that a loop over arrays of it
//! vectorises (no branches, no table): gathering raises a whole run's Blinn-Phong half-vector
//! cosines to the lobe's exponent at once, where `f32::powf` (a libm call per element) would
//! keep the loop scalar.
//!
//! x^n = 2^(n log2 x). log2 x: the exponent bits plus ln m / ln 2 for the mantissa m in
//! [√½, √2), with ln m = 2 atanh z, z = (m − 1)/(m + 1), |z| ≤ 0.172, by its series to z⁹
//! (the next term is below 2⁻²⁸ of the sum). 2^y for y ≤ 0: 2^k from the exponent bits and
//! e^(f ln 2) for f in [−½, ½] by its Taylor series to the 8th power (the next term is below
//! 2⁻³⁰). The relative error of x^n is about 2⁻²⁴ × (1 + |n log2 x|): 2e-6 where x^n ≥ 1e-9,
//! against powf (test below).
use std::f32::consts::{LN_2, LOG2_E};

/// x^n for x in [0, 1] and n ≥ 0 (x outside is clamped into it, 0⁰ = 1); 0 where the result
/// would be below 2⁻¹²⁶ (the normal floats).
#[inline(always)]
pub fn pow_unit(x: f32, n: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    let y = n * log2_positive(x.max(f32::MIN_POSITIVE));
    let result = exp2_non_positive(y.max(-126.0));
    if (x == 0.0 && n > 0.0) || y < -126.0 {
        0.0
    } else {
        result
    }
}

/// log2 x for a positive normal x.
#[inline(always)]
fn log2_positive(x: f32) -> f32 {
    let bits = x.to_bits();
    // The mantissa scaled into [√½, √2): subtract the bits of √½ so the exponent rolls over
    // there instead of at 1.
    let shifted = bits.wrapping_sub(0x3f35_04f3);
    let exponent = (shifted as i32 >> 23) as f32;
    let m = f32::from_bits((shifted & 0x007f_ffff).wrapping_add(0x3f35_04f3));
    let z = (m - 1.0) / (m + 1.0);
    let z2 = z * z;
    let series = 1.0 + z2 * (1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (1.0 / 7.0 + z2 * (1.0 / 9.0))));
    exponent + 2.0 * z * series * LOG2_E
}

/// 2^y for y in [−126, 0].
#[inline(always)]
fn exp2_non_positive(y: f32) -> f32 {
    // floor, not round: SSE4.1 has floor as one instruction, `round` is a libm call that
    // would keep the loop scalar.
    let k = (y + 0.5).floor();
    let u = (y - k) * LN_2;
    let series = 1.0
        + u * (1.0
            + u * (1.0 / 2.0
                + u * (1.0 / 6.0 + u * (1.0 / 24.0 + u * (1.0 / 120.0 + u * (1.0 / 720.0 + u * (1.0 / 5040.0 + u * (1.0 / 40320.0))))))));
    // 2^k from its exponent bits, k + 127 read off the mantissa of k + 127 + 2²³ (exact for
    // integers k in [−126, 0]) rather than by a float-to-int cast, whose saturating form
    // kept the loop scalar.
    let biased = (k + (127.0 + 8_388_608.0)).to_bits();
    let scale = f32::from_bits((biased << 23) & 0x7f80_0000);
    series * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_unit_matches_powf_within_its_stated_error() {
        // Cosines from 0 to 1, denser next to 1 where the sharp lobes live, and the exponents
        // of kappa 0 to 1 (1 .. 1025) and the ends: the relative error against f64 must stay
        // below 2^-22 × (1 + |n log2 x|) wherever the result is a normal float.
        let exponents = [0.0, 1.0, 1.5, 2.0, 11.24, 103.4, 205.8, 512.0, 1024.0, 1025.0];
        let mut checked = 0;
        for i in 0..=20_000 {
            let t = i as f32 / 20_000.0;
            for x in [t, 1.0 - t * t * t * 1e-2, 1.0 - t * 1e-6] {
                for n in exponents {
                    let exact = (x as f64).powf(n as f64);
                    let got = pow_unit(x, n) as f64;
                    if exact < f32::MIN_POSITIVE as f64 * 2.0 {
                        assert!(got <= f32::MIN_POSITIVE as f64 * 2.0, "{x}^{n}: {got} for {exact}");
                        continue;
                    }
                    let magnitude = if n == 0.0 { 0.0 } else { (n as f64 * (x as f64).log2()).abs() };
                    let bound = 2f64.powi(-22) * (1.0 + magnitude);
                    assert!(((got - exact) / exact).abs() <= bound, "{x}^{n}: {got} for {exact}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 400_000, "{checked}");
        assert_eq!(pow_unit(0.0, 3.0), 0.0);
        assert_eq!(pow_unit(1.0, 1025.0), 1.0);
        assert_eq!(pow_unit(0.3, 0.0), 1.0);
        assert_eq!(pow_unit(1.5, 2.0), 1.0, "clamped into [0, 1]");
        assert_eq!(pow_unit(0.0, 0.0), 1.0);
        assert!(!pow_unit(f32::NAN, 2.0).is_nan(), "no NaN out of a NaN cosine");
    }
}
