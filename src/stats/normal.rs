//! The standard normal distribution: Φ, its complement and its inverse, for confidence
//! intervals and the fitted bivariate-normal position statistics.

/// erfc(x) by the Chebyshev-fitted exponent of Numerical Recipes' `erfcc` (Press et al., 2nd
/// ed., §6.2): fractional error below 1.2 × 10⁻⁷ everywhere, which is ample for probabilities
/// that are compared with sampling errors of 10⁻³.
pub fn erfc(x: f64) -> f64 {
    let (t, exponent) = erfc_t_exponent(x);
    let r = t * exponent.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// erfc(|x|) ≈ t · exp(exponent): the parts of [`erfc`] before its exponential.
#[inline(always)]
fn erfc_t_exponent(x: f64) -> (f64, f64) {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let exponent = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    (t, exponent)
}

/// [`erfc`] with [`exp_poly`] for its exponential: branch-free, so a loop over it vectorises.
#[inline(always)]
pub fn erfc_poly(x: f64) -> f64 {
    let (t, exponent) = erfc_t_exponent(x);
    let r = t * exp_poly(exponent);
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// [`cdf`] through [`erfc_poly`].
#[inline(always)]
pub fn cdf_poly(x: f64) -> f64 {
    0.5 * erfc_poly(-x / std::f64::consts::SQRT_2)
}

/// [`pdf`] through [`exp_poly`].
#[inline(always)]
pub fn pdf_poly(x: f64) -> f64 {
    exp_poly(-0.5 * x * x) / (2.0 * std::f64::consts::PI).sqrt()
}

/// ln 2 in two parts (fdlibm's): `LN2_HI` has 32 significant bits, so k · LN2_HI is exact for
/// the |k| ≤ 1100 of every finite result.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1.5 · 2⁵²: adding it rounds to an integer, kept in the low bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// Below this x, [`exp_poly`] returns 0 (e^x < 3 × 10⁻³⁰⁸).
pub const EXP_POLY_MIN: f64 = -708.0;
/// Above this x, [`exp_poly`] returns +∞ (libm's limit is 709.78).
pub const EXP_POLY_MAX: f64 = 709.0;

/// eˣ without a libm call or a branch, so a loop over it vectorises: x = k ln 2 + r with k the
/// nearest integer to x/ln 2 (the `ROUND_MAGIC` trick) and |r| ≤ ln 2 / 2 (Cody–Waite, ln 2
/// in two parts); eʳ by its Taylor series to r¹³ (truncation below (ln 2/2)¹⁴/14! ≈ 5e-18,
/// under a twentieth of an ulp) in Horner's form; 2ᵏ put in the exponent bits. Within 2 ulp
/// of libm's `exp` on [EXP_POLY_MIN, EXP_POLY_MAX] (the test checks 10⁶ points); 0 below,
/// +∞ above, NaN for NaN.
#[inline(always)]
pub fn exp_poly(x: f64) -> f64 {
    let xc = x.clamp(EXP_POLY_MIN, EXP_POLY_MAX);
    let shifted = xc * std::f64::consts::LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    // k as an integer: the magic constant's bits leave k in the low bits.
    let ki = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits()) as i64;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0; // 1/13!
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    let scale = f64::from_bits(((ki + 1023) as u64) << 52);
    let y = p * scale;
    if x.is_nan() {
        x
    } else if x < EXP_POLY_MIN {
        0.0
    } else if x > EXP_POLY_MAX {
        f64::INFINITY
    } else {
        y
    }
}

pub fn cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Standard normal density.
pub fn pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Φ⁻¹(p) by Acklam's rational approximation (relative error < 1.2 × 10⁻⁹), p in (0, 1).
pub fn quantile(p: f64) -> f64 {
    assert!(
        p > 0.0 && p < 1.0,
        "normal quantile needs 0 < p < 1, got {p}"
    );
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const P_LOW: f64 = 0.024_25;
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - P_LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// z of a two-sided interval at confidence `level`: Φ⁻¹((1 + level)/2); 1.959964 at 95 %.
pub fn two_sided_z(level: f64) -> f64 {
    quantile(0.5 * (1.0 + level))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_functions_match_tables() {
        assert!((cdf(1.959_964) - 0.975).abs() < 1e-7);
        assert!((cdf(-1.0) - 0.158_655_25).abs() < 1e-7);
        assert!((cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((quantile(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((quantile(0.05) + 1.644_853_627).abs() < 1e-8);
        assert!((quantile(1e-6) + 4.753_424_309).abs() < 1e-6);
        assert!((two_sided_z(0.95) - 1.959_964).abs() < 1e-6);
    }

    #[test]
    fn exp_poly_within_two_ulp_of_libm_over_a_million_points() {
        // Oracle: libm's exp. Error in units in the last place of libm's value.
        let ulps = |a: f64, b: f64| (a - b).abs() / (b * f64::EPSILON);
        let mut worst: f64 = 0.0;
        let mut seed = 0x9e37_79b9_u64;
        for i in 0..1_000_000 {
            let u = crate::test_points::lcg_unit(&mut seed);
            // Half the points where the statistics use it (−40 … 1), half over the whole range.
            let x = if i % 2 == 0 {
                -40.0 + 41.0 * u
            } else {
                EXP_POLY_MIN + (EXP_POLY_MAX - EXP_POLY_MIN) * u
            };
            worst = worst.max(ulps(exp_poly(x), x.exp()));
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        for x in [
            0.0,
            -0.0,
            1e-300,
            -1e-20,
            1.0,
            -1.0,
            EXP_POLY_MIN,
            EXP_POLY_MAX,
        ] {
            assert!(ulps(exp_poly(x), x.exp()) <= 2.0, "x = {x}");
        }
        assert_eq!(exp_poly(0.0), 1.0);
        assert_eq!(exp_poly(-800.0), 0.0);
        assert_eq!(exp_poly(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp_poly(710.0), f64::INFINITY);
        assert!(exp_poly(f64::NAN).is_nan());
        // erfc and the normal pdf and cdf through it, against the libm forms.
        for x in [-6.0, -2.5, -1.0, -0.3, 0.0, 0.3, 1.0, 2.5, 6.0, 12.0] {
            assert!(ulps(erfc_poly(x), erfc(x)) <= 4.0, "erfc({x})");
            assert!(ulps(pdf_poly(x), pdf(x)) <= 4.0, "pdf({x})");
            assert!(
                (cdf_poly(x) - cdf(x)).abs() <= 4.0 * f64::EPSILON,
                "cdf({x})"
            );
        }
    }
}
