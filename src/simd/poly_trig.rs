//! sin and cos by a branch-free polynomial, which the compiler can put in vector registers:
//! the engine's blocks of runs ([`crate::simd::fast_trig`]) and the statistics' sums over
//! thousands of angles use it instead of one libm call per value.
//!
//! Method (Cody & Waite reduction, Taylor kernels): k = nearest integer to x·2/π, found with
//! the 1.5·2⁵² rounding trick so it needs no rounding instruction (and k's low bits are then
//! the quadrant); r = x − k·π/2 in three parts, P1 (π/2 to 33 bits: k·P1 is exact for
//! |k| < 2²⁰), P2 (the next 20 bits, exact in k·P2) and P3 = π/2 − fl(π/2); then on
//! |r| ≤ π/4 the Taylor series of sin to r¹⁷ and of cos to r¹⁸, whose truncation errors,
//! (π/4)¹⁹/19! ≈ 8e-20 and (π/4)²⁰/20! ≈ 3e-21, are far below half an ulp; the quadrant swaps
//! and negates. Error: rounding in the reduction and Horner's rule only, within 2⁻⁵² (absolute) of
//! libm's value for |x| < [`FAST_LIMIT_RAD`] (the test checks 10⁶ points); callers use libm
//! beyond it and for non-finite input.

/// Largest |x| (rad) taken by the polynomial path: k stays below 2²⁰ (k·P1 exact).
pub const FAST_LIMIT_RAD: f64 = 1.0e5;

const ROUND_MAGIC: f64 = 6755399441055744.0; // 1.5 · 2⁵²
const P1: f64 = f64::from_bits(std::f64::consts::FRAC_PI_2.to_bits() & !0xF_FFFF);
const P2: f64 = std::f64::consts::FRAC_PI_2 - P1;
/// π/2 − fl(π/2).
const P3: f64 = 6.123233995736766e-17;

// 1/n! for the Taylor kernels (sign included).
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362880.0;
const S11: f64 = -1.0 / 39916800.0;
const S13: f64 = 1.0 / 6227020800.0;
const S15: f64 = -1.0 / 1307674368000.0;
const S17: f64 = 1.0 / 355687428096000.0;
const C2: f64 = -0.5;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40320.0;
const C10: f64 = -1.0 / 3628800.0;
const C12: f64 = 1.0 / 479001600.0;
const C14: f64 = -1.0 / 87178291200.0;
const C16: f64 = 1.0 / 20922789888000.0;
const C18: f64 = -1.0 / 6402373705728000.0;

/// sin and cos of one value, |x| < [`FAST_LIMIT_RAD`] (the caller checks).
#[inline(always)]
pub fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let q = shifted.to_bits();
    let r = ((x - k * P1) - k * P2) - k * P3;
    let r2 = r * r;
    let s = r + r
        * r2
        * (S3
            + r2 * (S5 + r2 * (S7 + r2 * (S9 + r2 * (S11 + r2 * (S13 + r2 * (S15 + r2 * S17)))))));
    let c = 1.0
        + r2 * (C2
            + r2 * (C4
                + r2 * (C6
                    + r2 * (C8 + r2 * (C10 + r2 * (C12 + r2 * (C14 + r2 * (C16 + r2 * C18))))))));
    // Quadrant q: odd swaps sin and cos; sin is negative in quadrants 2, 3, cos in 1, 2.
    let swap = 0u64.wrapping_sub(q & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (cb & swap) | (sb & !swap);
    let cos = (sb & swap) | (cb & !swap);
    let sin_sign = (q & 2) << 62;
    let cos_sign = (q.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(sin ^ sin_sign),
        f64::from_bits(cos ^ cos_sign),
    )
}

/// sin and cos of each value of `x` into `sin` and `cos` (of `x`'s length): the polynomial,
/// which the compiler vectorises over the slice (compiled per kernel path, the same bits on
/// each), when every |x| < [`FAST_LIMIT_RAD`], else libm for each value. For the statistics'
/// circular means over thousands of angles.
pub fn sin_cos_each(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    assert!(sin.len() == x.len() && cos.len() == x.len());
    super::dispatch(SinCosEach { x, sin, cos });
}

/// [`sin_cos_each`]'s loop, compiled per kernel path (it works on `f64` slices whatever the
/// path's block type).
struct SinCosEach<'a> {
    x: &'a [f64],
    sin: &'a mut [f64],
    cos: &'a mut [f64],
}

impl super::PerPath for SinCosEach<'_> {
    type Output = ();
    #[inline(always)]
    fn run<T: super::Real>(self) {
        let Self { x, sin, cos } = self;
        if x.iter().all(|v| v.abs() < FAST_LIMIT_RAD) {
            for ((v, s), c) in x.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
                (*s, *c) = sin_cos_reduced(*v);
            }
        } else {
            for ((v, s), c) in x.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
                (*s, *c) = v.sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_one_unit_of_2_pow_minus_52_of_libm_over_a_million_points() {
        // Absolute error in units of ε = 2⁻⁵² (an ulp of 1): what matters in the engine's sums.
        let mut worst: f64 = 0.0;
        let mut seed = 0x1234_5678_u64;
        for i in 0..1_000_000 {
            let u = crate::test_points::lcg_unit(&mut seed);
            // Half the points where the engine's angles live (|x| < 4), half out to 1e4.
            let span = if i % 2 == 0 { 4.0 } else { 1e4 };
            let x = (2.0 * u - 1.0) * span;
            let (s, c) = sin_cos_reduced(x);
            let (ls, lc) = x.sin_cos();
            worst = worst.max((s - ls).abs().max((c - lc).abs()) / f64::EPSILON);
        }
        assert!(worst <= 1.0, "worst {worst} ε");
        for x in [
            0.0,
            1e-300,
            1e-8,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
        ] {
            let (s, c) = sin_cos_reduced(x);
            assert!((s - x.sin()).abs() <= f64::EPSILON && (c - x.cos()).abs() <= f64::EPSILON);
        }
        assert_eq!(sin_cos_reduced(1e-300).0, 1e-300);
    }
}
