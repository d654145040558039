//! [`Lanes512`]: a block of [`LANES`] runs held in one AVX-512 register, the block type of the
//! AVX-512 kernel path ([`mod@super::dispatch`]). Its operations are the
//! AVX-512 instructions themselves instead of [`Lanes`]'s element-wise loops, which the
//! compiler has to find and merge into vector instructions: in a right-hand side as long as
//! the kernel's it can leave parts scalar, and which parts depends on unrelated edits
//! elsewhere. Every operation is the element-wise IEEE one (add, subtract, multiply, divide,
//! square root, fused multiply-add, sign flip), so a lane gives the bits [`Lanes`] and `f64`
//! give.
//!
//! On a CPU without AVX-512 any operation would fault. The type is private to `simd`: its
//! values are made only in the AVX-512 copy of a [`super::PerPath`] body, which
//! [`super::dispatch()`] calls only with an [`super::dispatch::Avx512`] token, made only after
//! the CPU was found to have the features.

use super::lanes::{Lanes, Real, LANES};
use core::arch::x86_64::{
    __m512d, _mm512_abs_pd, _mm512_add_pd, _mm512_div_pd, _mm512_fmadd_pd, _mm512_max_pd,
    _mm512_mul_pd, _mm512_sqrt_pd, _mm512_sub_pd, _mm512_xor_pd,
};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// One value per run of a block, in one AVX-512 register.
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(super) struct Lanes512(__m512d);

impl Lanes512 {
    // Moves between the register and an array are bit casts, not the load/store intrinsics:
    // an intrinsic is a function with AVX-512 enabled, a call wherever the compiler does not
    // inline it (in a generic function compiled outside the kernel, say), and a cast is none.
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        // SAFETY: __m512d is 8 f64 (64 bytes, any bits valid).
        unsafe { std::mem::transmute::<__m512d, [f64; LANES]>(self.0) }
    }

    #[inline(always)]
    fn of_array(a: [f64; LANES]) -> Self {
        // SAFETY: as in `to_array`.
        Lanes512(unsafe { std::mem::transmute::<[f64; LANES], __m512d>(a) })
    }
}

impl std::fmt::Debug for Lanes512 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        Lanes(self.to_array()).fmt(f)
    }
}

impl Default for Lanes512 {
    #[inline(always)]
    fn default() -> Self {
        Self::splat(0.0)
    }
}

/// `$f` of the AVX-512 instruction `$op` on two registers (SAFETY of each use: module docs).
macro_rules! lane512_op {
    ($tr:ident, $f:ident, $op:ident) => {
        impl $tr for Lanes512 {
            type Output = Lanes512;
            #[inline(always)]
            fn $f(self, o: Lanes512) -> Lanes512 {
                // SAFETY: a Lanes512 exists only where the CPU has AVX-512 (module docs).
                Lanes512(unsafe { $op(self.0, o.0) })
            }
        }
        impl $tr<f64> for Lanes512 {
            type Output = Lanes512;
            #[inline(always)]
            fn $f(self, o: f64) -> Lanes512 {
                self.$f(Lanes512::splat(o))
            }
        }
    };
}
lane512_op!(Add, add, _mm512_add_pd);
lane512_op!(Sub, sub, _mm512_sub_pd);
lane512_op!(Mul, mul, _mm512_mul_pd);
lane512_op!(Div, div, _mm512_div_pd);

impl Neg for Lanes512 {
    type Output = Lanes512;
    /// The sign bit flipped, as `-v` does (0 − v would give +0 for +0).
    #[inline(always)]
    fn neg(self) -> Lanes512 {
        // SAFETY: a Lanes512 exists only where the CPU has AVX-512 (module docs).
        Lanes512(unsafe { _mm512_xor_pd(self.0, Self::splat(-0.0).0) })
    }
}

impl crate::integrate::StageSum for Lanes512 {
    #[inline(always)]
    fn times_plus(self, c: f64, x: Self) -> Self {
        self.mul_add(Self::splat(c), x)
    }
}

impl Real for Lanes512 {
    const N: usize = LANES;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self::of_array([v; LANES])
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> f64 {
        assert!(i < LANES);
        // SAFETY: as in `set_lane`.
        unsafe { (self as *const Self as *const f64).add(i).read() }
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        assert!(i < LANES);
        // A store of the one value where the register's copy lives (a whole-register load,
        // insert and store instead stalls on store forwarding when lanes are set one by one).
        // SAFETY: `self` is 8 f64 and i < 8.
        unsafe { (self as *mut Self as *mut f64).add(i).write(v) }
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self::of_array(std::array::from_fn(f))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: a Lanes512 exists only where the CPU has AVX-512 (module docs).
        Lanes512(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: as above.
        Lanes512(unsafe { _mm512_abs_pd(self.0) })
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // SAFETY: as above.
        Lanes512(unsafe { _mm512_max_pd(self.0, other.0) })
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: as above.
        Lanes512(unsafe { _mm512_fmadd_pd(self.0, a.0, b.0) })
    }
    #[inline(always)]
    fn map_pair(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        let x = self.to_array();
        let (mut a, mut b) = ([0.0; LANES], [0.0; LANES]);
        for i in 0..LANES {
            (a[i], b[i]) = f(x[i]);
        }
        (Self::of_array(a), Self::of_array(b))
    }
    /// Without short-circuiting (one pass over the lanes).
    #[inline(always)]
    fn all(self, pred: impl Fn(f64) -> bool) -> bool {
        let mut ok = true;
        for v in self.to_array() {
            ok &= pred(v);
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation of a Lanes512 gives, lane by lane, the bits f64 gives (signed zeros,
    /// infinities, NaN, subnormals among the inputs). Skipped (it returns at once) on a CPU
    /// without AVX-512, where no Lanes512 is made.
    #[test]
    fn every_operation_gives_the_bits_of_f64_lane_by_lane() {
        if super::super::dispatch::Avx512::detect().is_none() {
            eprintln!("no AVX-512 on this CPU: Lanes512 is not used here, nothing to check");
            return;
        }
        let xs = [
            0.0,
            -0.0,
            1.5,
            -2.25,
            1e300,
            -1e-310,
            f64::INFINITY,
            f64::NAN,
            3.0,
            0.1,
            -7.5,
            f64::NEG_INFINITY,
            2.0,
            1e-300,
            -0.5,
            6.0,
        ];
        let a: [f64; LANES] = std::array::from_fn(|i| xs[i]);
        let b: [f64; LANES] = std::array::from_fn(|i| xs[LANES + i]);
        let c: [f64; LANES] = std::array::from_fn(|i| xs[(3 * i + 1) % xs.len()]);
        let (va, vb, vc) = (
            Lanes512::of_array(a),
            Lanes512::of_array(b),
            Lanes512::of_array(c),
        );
        let same = |v: Lanes512, f: &dyn Fn(usize) -> f64, what: &str| {
            for i in 0..LANES {
                assert_eq!(v.lane(i).to_bits(), f(i).to_bits(), "{what}, lane {i}");
            }
        };
        same(va + vb, &|i| a[i] + b[i], "add");
        same(va - vb, &|i| a[i] - b[i], "sub");
        same(va * vb, &|i| a[i] * b[i], "mul");
        same(va / vb, &|i| a[i] / b[i], "div");
        same(va + 0.3, &|i| a[i] + 0.3, "add f64");
        same(va * -1.7, &|i| a[i] * -1.7, "mul f64");
        same(-va, &|i| -a[i], "neg");
        same(va.abs(), &|i| a[i].abs(), "abs");
        same(va.sqrt(), &|i| a[i].sqrt(), "sqrt");
        same(va.mul_add(vb, vc), &|i| a[i].mul_add(b[i], c[i]), "mul_add");
        same(
            crate::integrate::StageSum::times_plus(va, 0.25, vb),
            &|i| a[i].mul_add(0.25, b[i]),
            "times_plus",
        );
        let (s, co) = va.map_pair(|v| (v.sin(), v.cos()));
        same(s, &|i| a[i].sin(), "map_pair sin");
        same(co, &|i| a[i].cos(), "map_pair cos");
        let mut v = va;
        v.set_lane(3, 42.0);
        same(v, &|i| if i == 3 { 42.0 } else { a[i] }, "set_lane");
        assert!(vb.all(|x| !x.is_nan()) && !va.all(|x| !x.is_nan()));
    }
}
