//! sin and cos of every lane of a block of runs by the polynomial of [`crate::simd::poly_trig`], so a
//! block computes them in vector registers instead of one libm call per run (for the
//! step-start anchors of four or five angles per step). Error: within 2⁻⁵² (absolute) of libm's value for |x| < [`FAST_LIMIT_RAD`];
//! beyond it, and for non-finite input, libm is used.

use super::lanes::{Angle, Real};
use crate::simd::poly_trig::sin_cos_reduced;
pub use crate::simd::poly_trig::FAST_LIMIT_RAD;

/// sin and cos of every run's `x`: the polynomial when every |x| < [`FAST_LIMIT_RAD`], else
/// libm for the runs outside it.
#[inline(always)]
pub fn sin_cos<T: Real>(x: T) -> Angle<T> {
    let (mut s, mut c) = x.map_pair(sin_cos_reduced);
    if !x.all(|v| v.abs() < FAST_LIMIT_RAD) {
        for i in 0..T::N {
            let v = x.lane(i);
            if v.abs() >= FAST_LIMIT_RAD || v.is_nan() {
                let (si, ci) = v.sin_cos();
                s.set_lane(i, si);
                c.set_lane(i, ci);
            }
        }
    }
    Angle { sin: s, cos: c }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::lanes::{Lanes, LANES};

    #[test]
    fn large_and_non_finite_angles_fall_back_to_libm() {
        let all = [0.5, 2e5, f64::NAN, -1e9, 3.0, f64::INFINITY, -0.25, 7.0];
        for chunk in all.chunks(LANES) {
            let x = Lanes(std::array::from_fn(|i| chunk[i % chunk.len()]));
            let a = sin_cos(x);
            for i in 0..LANES {
                let (s, c) = x.0[i].sin_cos();
                if x.0[i].abs() >= FAST_LIMIT_RAD {
                    assert_eq!(
                        (a.sin.0[i].to_bits(), a.cos.0[i].to_bits()),
                        (s.to_bits(), c.to_bits())
                    );
                } else if x.0[i].is_nan() {
                    assert!(a.sin.0[i].is_nan() && a.cos.0[i].is_nan());
                } else {
                    assert!((a.sin.0[i] - s).abs() < 3e-16 && (a.cos.0[i] - c).abs() < 3e-16);
                }
            }
        }
    }
}
