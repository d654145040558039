//! Numbers that are one run (`f64`) or a block of runs side by side ([`Lanes`]): the marine
//! kernel is written once over [`Real`] and instantiated for both, so a run stepped in a block
//! does exactly the arithmetic it does alone (every operation is element-wise IEEE, nothing
//! is reordered across or within lanes) and gives the same bits. `Lanes` is a plain array
//! with element-wise loops: the compiler vectorises it (SSE2 everywhere, AVX2 in the copy of
//! the kernel compiled for it, see `systems::marine::kernel`); the AVX-512 copy uses
//! an AVX-512 register type, the same [`Real`] (see [`mod@super::dispatch`]).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Runs stepped together in a block: 8 f64 fill one AVX-512 register (two AVX2 registers).
/// A block of 16 would not fit the kernel's working set in the 32 AVX-512 registers.
pub const LANES: usize = 8;

/// One value per run of a block.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(64))]
pub struct Lanes(pub [f64; LANES]);

/// A run's number or a block of them, with element-wise IEEE arithmetic.
pub trait Real:
    crate::integrate::StageSum
    + Copy
    + std::fmt::Debug
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Runs held.
    const N: usize;
    fn splat(v: f64) -> Self;
    fn lane(&self, i: usize) -> f64;
    fn set_lane(&mut self, i: usize, v: f64);
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// The larger of the two in each lane (either when one is NaN: only used on finite values).
    fn max(self, other: Self) -> Self;
    /// self·a + b rounded once (IEEE fused multiply-add: the same bits on every unit; one
    /// instruction where the kernel is compiled with FMA, libm's `fma` elsewhere).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `f` applied to every run's value (for the rare libm calls: atan2, sin/cos off the
    /// fast path).
    #[inline]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.lane(i)))
    }
    /// `f` applied to every run's value, its two results gathered apart (sin and cos by the
    /// polynomial): lane by lane through `lane`/`set_lane`, which a register type overrides
    /// to work on arrays and move them in and out whole.
    #[inline(always)]
    fn map_pair(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        let (mut a, mut b) = (self, self);
        for i in 0..Self::N {
            let (u, v) = f(self.lane(i));
            a.set_lane(i, u);
            b.set_lane(i, v);
        }
        (a, b)
    }
    /// True when `pred` holds for every run.
    #[inline]
    fn all(self, pred: impl Fn(f64) -> bool) -> bool {
        (0..Self::N).all(|i| pred(self.lane(i)))
    }
    /// Per run: `a` where `mask` is true, else `b`.
    #[inline]
    fn select(mask: impl Fn(usize) -> bool, a: Self, b: Self) -> Self {
        Self::from_fn(|i| if mask(i) { a.lane(i) } else { b.lane(i) })
    }
}

impl Real for f64 {
    const N: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn lane(&self, _: usize) -> f64 {
        *self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
}

impl Real for Lanes {
    const N: usize = LANES;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; LANES])
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Lanes(std::array::from_fn(f))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Lanes(std::array::from_fn(|i| self.0[i].max(other.0[i])))
    }
    // Indexed like `lane_op!`'s loops, the form the autovectoriser turns into one instruction.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i].mul_add(a.0[i], b.0[i]);
        }
        Lanes(r)
    }
    /// Without short-circuiting, so the test is one vector compare (the hot loop asks this
    /// several times per evaluation).
    #[inline(always)]
    fn all(self, pred: impl Fn(f64) -> bool) -> bool {
        let mut ok = true;
        for v in self.0 {
            ok &= pred(v);
        }
        ok
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o.0[i];
                }
                Lanes(r)
            }
        }
        impl $tr<f64> for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: f64) -> Lanes {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o;
                }
                Lanes(r)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl crate::integrate::StageSum for Lanes {
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn times_plus(self, c: f64, x: Self) -> Self {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i].mul_add(c, x.0[i]);
        }
        Lanes(r)
    }
}

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        Lanes(self.0.map(|v| -v))
    }
}

/// An angle as its sine and cosine, one per run (the generic twin of `units::Dir`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Angle<T> {
    pub sin: T,
    pub cos: T,
}

impl<T: Real> Angle<T> {
    /// The angle of angle(self) − angle(other) (as `Dir::minus`).
    #[inline(always)]
    pub fn minus(self, o: Angle<T>) -> Angle<T> {
        Angle {
            sin: self.sin.mul_add(o.cos, -(self.cos * o.sin)),
            cos: self.cos.mul_add(o.cos, self.sin * o.sin),
        }
    }

    /// The direction of (x, y) = (r cos θ, r sin θ), r > 0 (as `Dir::from_xy`).
    #[inline(always)]
    pub fn from_xy(x: T, y: T) -> Angle<T> {
        let inv_r = T::splat(1.0) / x.mul_add(x, y * y).sqrt();
        Angle {
            sin: y * inv_r,
            cos: x * inv_r,
        }
    }

    /// [`Angle::from_xy`] with 1/r refined from `inv_r0`, the 1/r of a nearby direction's
    /// (x, y), by [`inverse_sqrt_near`] instead of a square root and a division: the two
    /// passes of the speed-error corrector normalise vectors whose lengths differ by a few
    /// parts in 10³, so a short series about the first's 1/r replaces them.
    #[inline(always)]
    pub fn from_xy_near(x: T, y: T, inv_r0: T) -> Angle<T> {
        let inv_r = inverse_sqrt_near(inv_r0, x.mul_add(x, y * y));
        Angle {
            sin: y * inv_r,
            cos: x * inv_r,
        }
    }

    /// sin/cos of `a` with libm, run by run.
    #[inline]
    pub fn of_libm(a: T) -> Angle<T> {
        let (sin, cos) = a.map_pair(f64::sin_cos);
        Angle { sin, cos }
    }

    /// The angle in (−π, π] (atan2, run by run).
    #[inline]
    pub fn angle_rad(self) -> T {
        T::from_fn(|i| self.sin.lane(i).atan2(self.cos.lane(i)))
    }

    /// Run `i`'s angle as a `Dir`.
    #[inline]
    pub fn dir(&self, i: usize) -> crate::units::Dir {
        crate::units::Dir {
            sin: self.sin.lane(i),
            cos: self.cos.lane(i),
        }
    }
}

/// sin d and cos d to third order: d − d³/6 and 1 − d²/2.
#[inline(always)]
fn sin_cos_small<T: Real>(d: T) -> (T, T) {
    let d2 = d * d;
    let cos_d = d2.mul_add(T::splat(-0.5), T::splat(1.0));
    let sin_d = (d2 * d).mul_add(T::splat(-1.0 / 6.0), d);
    (sin_d, cos_d)
}

/// sin and cos of x₀ + d from those of x₀ by the third-order Taylor series (angle addition
/// with sin d ≈ d − d³/6, cos d ≈ 1 − d²/2, in fused multiply-adds): error below d⁴/24 for
/// small d.
#[inline(always)]
pub fn sin_cos_near<T: Real>(a0: Angle<T>, d: T) -> Angle<T> {
    let (sin_d, cos_d) = sin_cos_small(d);
    Angle {
        sin: a0.sin.mul_add(cos_d, a0.cos * sin_d),
        cos: a0.cos.mul_add(cos_d, -(a0.sin * sin_d)),
    }
}

/// The cosine half of [`sin_cos_near`] (same operations, when only the cosine is read).
#[inline(always)]
pub fn cos_near<T: Real>(a0: Angle<T>, d: T) -> T {
    let (sin_d, cos_d) = sin_cos_small(d);
    a0.cos.mul_add(cos_d, -(a0.sin * sin_d))
}

/// sin/cos of `x` from the anchor (`anchor_rad`, its sin/cos) by [`advance_angle`]'s
/// rotation when |x − anchor| < [`ADVANCE_LIMIT_RAD`], else by libm (lane by lane).
#[inline(always)]
pub fn angle_near<T: Real>(anchor_rad: T, anchor: Angle<T>, x: T) -> Angle<T> {
    advance_angle(anchor, x - anchor_rad, || Angle::of_libm(x))
}

/// Largest step of an angle (rad) that [`advance_angle`] rotates through: the Taylor series it
/// uses is cut after d⁵, so its truncation error d⁶/720 stays below 5.7·10⁻¹⁸ (a twentieth of
/// half an ulp of 1). The compass's α moves up to ~10⁻³ rad in a 5-s step while it settles, so
/// a smaller limit sent whole blocks to the fallback.
pub const ADVANCE_LIMIT_RAD: f64 = 4e-3;

/// sin/cos of a + d from those of a (angle addition), with sin d and cos d from their Taylor
/// series to d⁵ and d⁴, exact to rounding for |d| < [`ADVANCE_LIMIT_RAD`]; a lane whose angle
/// moved further takes `exact()`'s value instead. For the step-to-step change of a slowly
/// moving angle: a rotation costs ~15 operations, a polynomial sin/cos ~60.
#[inline(always)]
pub fn advance_angle<T: Real>(a: Angle<T>, d: T, exact: impl Fn() -> Angle<T>) -> Angle<T> {
    let d2 = d * d;
    // sin d = d (1 − d²/6 + d⁴/120), cos d = 1 − d²/2 + d⁴/24.
    let one = T::splat(1.0);
    let sin_d = d * d2.mul_add(d2.mul_add(T::splat(1.0 / 120.0), T::splat(-1.0 / 6.0)), one);
    let cos_d = d2.mul_add(d2.mul_add(T::splat(1.0 / 24.0), T::splat(-0.5)), one);
    let near = Angle {
        sin: a.sin.mul_add(cos_d, a.cos * sin_d),
        cos: a.cos.mul_add(cos_d, -(a.sin * sin_d)),
    };
    if d.abs().all(|v| v < ADVANCE_LIMIT_RAD) {
        near
    } else {
        let far = exact();
        let close = |i: usize| d.lane(i).abs() < ADVANCE_LIMIT_RAD;
        Angle {
            sin: T::select(close, near.sin, far.sin),
            cos: T::select(close, near.cos, far.cos),
        }
    }
}

/// Largest |1 − q·y₀²| that [`inverse_sqrt_near`] refines: its series is cut after e⁶, so the
/// relative truncation error, (429/2048)·e⁷ ≈ 1.6·10⁻¹⁷, stays below a seventh of an ulp.
pub const INVERSE_SQRT_LIMIT: f64 = 5e-3;

/// 1/√q from y₀ ≈ 1/√q: with e = 1 − q·y₀², 1/√q = y₀ (1 − e)^(−1/2) = y₀ Σ C(2k, k) (e/4)^k
/// = y₀ (1 + e/2 + 3e²/8 + 5e³/16 + 35e⁴/128 + 63e⁵/256 + 231e⁶/1024 + …), in fused
/// multiply-adds (exact to rounding for |e| < [`INVERSE_SQRT_LIMIT`]; a lane further off takes
/// 1/√q itself). An error in y₀ is corrected, not carried.
#[inline(always)]
pub fn inverse_sqrt_near<T: Real>(y0: T, q: T) -> T {
    let e = (-(q * y0)).mul_add(y0, T::splat(1.0));
    let p = e.mul_add(T::splat(231.0 / 1024.0), T::splat(63.0 / 256.0));
    let p = e.mul_add(p, T::splat(35.0 / 128.0));
    let p = e.mul_add(p, T::splat(5.0 / 16.0));
    let p = e.mul_add(p, T::splat(3.0 / 8.0));
    let p = e.mul_add(p, T::splat(0.5));
    let near = (y0 * e).mul_add(p, y0);
    if e.abs().all(|v| v < INVERSE_SQRT_LIMIT) {
        near
    } else {
        inverse_sqrt_far(near, e, q)
    }
}

/// [`inverse_sqrt_near`]'s lanes beyond its limit computed directly, out of line (rare).
#[cold]
#[inline(never)]
fn inverse_sqrt_far<T: Real>(near: T, e: T, q: T) -> T {
    T::from_fn(|i| {
        if e.lane(i).abs() < INVERSE_SQRT_LIMIT {
            near.lane(i)
        } else {
            1.0 / q.lane(i).sqrt()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_sqrt_near_is_one_over_the_root_to_an_ulp_and_exact_beyond_its_limit() {
        let qs = [2.2e5, 5.4e4, 1.0, 0.37, 9.1e3, 4.0e5, 123.0, 7.7];
        // y₀: 1/√ of a value off by `rel` (the corrector's first pass, a few 10⁻³ away).
        let rel = [4e-3, -4.9e-3, 0.0, 1e-9, 2e-3, -1e-5, 0.02, -0.3];
        let q: [f64; LANES] = std::array::from_fn(|i| qs[i % qs.len()]);
        let y0: [f64; LANES] =
            std::array::from_fn(|i| 1.0 / (q[i] * (1.0 + rel[i % rel.len()])).sqrt());
        let r = inverse_sqrt_near(Lanes(y0), Lanes(q));
        for i in 0..LANES {
            let exact = 1.0 / q[i].sqrt();
            // The block does what one run does, bit for bit.
            assert_eq!(r.0[i], inverse_sqrt_near(y0[i], q[i]));
            if (1.0 - q[i] * y0[i] * y0[i]).abs() < INVERSE_SQRT_LIMIT {
                let rel_err = ((r.0[i] - exact) / exact).abs();
                assert!(rel_err <= 3.4e-16, "q {}: {} vs {exact}", q[i], r.0[i]);
            } else {
                assert_eq!(r.0[i], exact);
            }
        }
    }

    #[test]
    fn lanes_give_the_scalar_bits_and_the_expansions_stay_within_their_taylor_bounds_of_libm() {
        let x0s = [0.3, -1.2, 2.9, 0.0, 1.0, -3.0, 0.7, 1.5];
        let ds = [1e-6, -3e-5, 9e-4, 2e-4, -1e-7, 3.9e-3, 0.3, -5e-3];
        for k in (0..x0s.len()).step_by(LANES) {
            let x0: [f64; LANES] = std::array::from_fn(|i| x0s[(k + i) % x0s.len()]);
            let d: [f64; LANES] = std::array::from_fn(|i| ds[(k + i) % ds.len()]);
            let a0 = Angle::<Lanes>::of_libm(Lanes(x0));
            let near = sin_cos_near(a0, Lanes(d));
            let far = angle_near(Lanes(x0), a0, Lanes(x0) + Lanes(d));
            let adv = advance_angle(a0, Lanes(d), || Angle::of_libm(Lanes(x0) + Lanes(d)));
            for i in 0..LANES {
                // The block does what one run does, bit for bit.
                let a1 = Angle::<f64>::of_libm(x0[i]);
                let one = sin_cos_near(a1, d[i]);
                assert_eq!((near.sin.0[i], near.cos.0[i]), (one.sin, one.cos));
                assert_eq!(cos_near(a0, Lanes(d)).0[i], cos_near(a1, d[i]));
                let one_far = angle_near(x0[i], a1, x0[i] + d[i]);
                assert_eq!((far.sin.0[i], far.cos.0[i]), (one_far.sin, one_far.cos));
                let one_adv = advance_angle(a1, d[i], || Angle::of_libm(x0[i] + d[i]));
                assert_eq!((adv.sin.0[i], adv.cos.0[i]), (one_adv.sin, one_adv.cos));
                // Against libm at x₀ + d: the third-order series within d⁴/24 + d⁵/120 (and rounding),
                // the fifth-order rotation within rounding, libm itself beyond its limit.
                let (s, c) = (x0[i] + d[i]).sin_cos();
                let taylor = d[i].powi(4) / 24.0 + d[i].abs().powi(5) / 120.0 + 4e-16;
                assert!((one.sin - s).abs() <= taylor && (one.cos - c).abs() <= taylor);
                for r in [one_far, one_adv] {
                    if d[i].abs() < ADVANCE_LIMIT_RAD {
                        assert!((r.sin - s).abs() <= 4e-16 && (r.cos - c).abs() <= 4e-16);
                    } else {
                        assert_eq!((r.sin, r.cos), (s, c));
                    }
                }
            }
        }
    }
}
