//! Wrap-aware statistics of angles (heading and azimuth errors). A heading error of +179° and
//! one of −179° are 2° apart, not 358°: means and spreads are taken on the unit circle.
//!
//! With C̄ = mean cos θ, S̄ = mean sin θ and R̄ = √(C̄² + S̄²) (mean resultant length):
//! circular mean θ̄ = atan2(S̄, C̄); circular standard deviation √(−2 ln R̄) (Mardia & Jupp
//! 2000, eq. 2.3.11; it tends to the ordinary σ for concentrated data); standard error of θ̄
//! √(δ̂/n) with circular dispersion δ̂ = (1 − mean cos 2(θ − θ̄))/(2 R̄²) (Fisher 1993, §4.3),
//! taken as mean sin²(θ − θ̄)/R̄² (the same quantity, as 1 − cos 2x = 2 sin² x); R̄ as
//! mean cos(θ − θ̄), its distance from 1 summed term by term (see [`circular_stats`]).

use super::{sum_by, sum_by_pairs};
use crate::simd::poly_trig::sin_cos_each;
use std::f64::consts::PI;

/// Wraps an angle in radians to (−π, π].
pub fn wrap_pi(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * PI);
    if y > PI {
        y - 2.0 * PI
    } else {
        y
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircularStats {
    pub n: usize,
    /// Radians, in (−π, π].
    pub mean_rad: f64,
    /// √(−2 ln R̄), radians.
    pub std_rad: f64,
    /// Standard error of the circular mean, radians.
    pub mean_se_rad: f64,
    pub resultant_length: f64,
}

/// Circular statistics of angles in radians (NaN fields when empty).
pub fn circular_stats(angles_rad: &[f64]) -> CircularStats {
    let n = angles_rad.len();
    if n == 0 {
        return CircularStats {
            n,
            mean_rad: f64::NAN,
            std_rad: f64::NAN,
            mean_se_rad: f64::NAN,
            resultant_length: f64::NAN,
        };
    }
    let nf = n as f64;
    let (mut sin, mut cos) = (vec![0.0; n], vec![0.0; n]);
    sin_cos_each(angles_rad, &mut sin, &mut cos);
    let s = sum_by(&sin, |x| x) / nf;
    let c = sum_by(&cos, |x| x) / nf;
    let mean = s.atan2(c);
    // Each angle's deviation δ = θ − θ̄ by its sine and cosine, from the sines and cosines
    // already taken. R̄ = mean cos δ, and 1 − R̄ = mean (1 − cos δ) with 1 − cos δ as
    // sin²δ/(1 + cos δ): for a concentrated sample (R̄ within 10⁻⁶ of 1) this keeps the
    // digits that 1 − √(S̄² + C̄²) cancels, on which the circular σ = √(−2 ln R̄) rests.
    // Likewise 1 − mean cos 2δ = 2 · mean sin²δ for the dispersion.
    let (sm, cm) = mean.sin_cos();
    let one_minus_r = sum_by_pairs(&sin, &cos, |sa, ca| {
        let (sd, cd) = (sa * cm - ca * sm, ca * cm + sa * sm);
        if cd >= 0.0 {
            sd * sd / (1.0 + cd)
        } else {
            1.0 - cd
        }
    }) / nf;
    let r = (1.0 - one_minus_r).clamp(0.0, 1.0);
    let spread = sum_by_pairs(&sin, &cos, |sa, ca| (sa * cm - ca * sm).powi(2)) / nf;
    let delta = spread / (r * r);
    CircularStats {
        n,
        mean_rad: mean,
        std_rad: if r > 0.0 {
            (-2.0 * (-one_minus_r).ln_1p()).max(0.0).sqrt()
        } else {
            f64::INFINITY
        },
        mean_se_rad: if n > 1 {
            (delta.max(0.0) / nf).sqrt()
        } else {
            f64::NAN
        },
        resultant_length: r,
    }
}

/// |wrapped angle| of each value, radians, sorted ascending: the sample whose percentiles
/// answer "95 % of compasses are within X of true".
pub fn sorted_abs_wrapped(angles_rad: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = angles_rad.iter().map(|a| wrap_pi(*a).abs()).collect();
    crate::stats::sort_total(&mut v);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_aware_mean_of_angles_either_side_of_180() {
        let a: Vec<f64> = [179.0_f64, -179.0, 178.0, -178.0]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let s = circular_stats(&a);
        assert!((wrap_pi(s.mean_rad - PI)).abs() < 1e-12, "{}", s.mean_rad);
        // Spread about 180°: offsets ±1°, ±2° → std close to √2.5 ° ≈ 1.58°.
        assert!((s.std_rad.to_degrees() - 2.5_f64.sqrt()).abs() < 0.01);
        let abs = sorted_abs_wrapped(&a);
        assert!((abs[0].to_degrees() - 178.0).abs() < 1e-9);
    }
}
