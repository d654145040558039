//! A number that counts its own floating-point operations: the marine kernel is written once
//! over [`Real`], so stepping one run on [`Counted`] instead of `f64` counts the arithmetic the
//! kernel's source does per run-step (the RK4 stages, the anchors and their rotations, the
//! expansions, the state check, the records), with the same values as `f64` (each operation
//! is the `f64` one). The count is at the source level: a counted operation is never dropped,
//! so it includes what the compiled kernel does not do (results nothing reads, operations on
//! loop-invariant values). What the kernel reads as plain `f64`
//! (the voyage's and the seaway's motion, the sensors' draws) is not counted. The benchmark
//! turns the count into a rate and a fraction of the machine's FP64 peak.

use super::lanes::Real;
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Operations counted on this thread since the last [`take_counts`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FlopCounts {
    pub add_sub: u64,
    pub mul: u64,
    pub fma: u64,
    pub div: u64,
    pub sqrt: u64,
    /// sin/cos (or other libm functions) taken lane by lane through `Real::map`/`map_pair`.
    pub libm_calls: u64,
}

impl FlopCounts {
    /// Floating-point operations, a fused multiply-add counted as 2 (a multiply and an add),
    /// a division and a square root as 1 each; sign flips, |x| and comparisons are not
    /// counted, nor libm calls (listed apart).
    pub fn flops(&self) -> u64 {
        self.add_sub + self.mul + 2 * self.fma + self.div + self.sqrt
    }

    /// Each count divided by `n` (per run-step).
    pub fn per(&self, n: f64) -> FlopRates {
        FlopRates {
            add_sub: self.add_sub as f64 / n,
            mul: self.mul as f64 / n,
            fma: self.fma as f64 / n,
            div: self.div as f64 / n,
            sqrt: self.sqrt as f64 / n,
            libm_calls: self.libm_calls as f64 / n,
            flops: self.flops() as f64 / n,
        }
    }
}

/// [`FlopCounts`] per run-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlopRates {
    pub add_sub: f64,
    pub mul: f64,
    pub fma: f64,
    pub div: f64,
    pub sqrt: f64,
    pub libm_calls: f64,
    pub flops: f64,
}

thread_local! {
    static COUNTS: Cell<FlopCounts> = const {
        Cell::new(FlopCounts { add_sub: 0, mul: 0, fma: 0, div: 0, sqrt: 0, libm_calls: 0 })
    };
}

/// The counts since the last call on this thread, and zero them.
pub fn take_counts() -> FlopCounts {
    COUNTS.with(|c| c.replace(FlopCounts::default()))
}

/// One more of the operation whose counter `field` picks.
#[inline]
fn count(field: fn(&mut FlopCounts) -> &mut u64) {
    COUNTS.with(|c| {
        let mut v = c.get();
        *field(&mut v) += 1;
        c.set(v);
    });
}

/// One run's number, counting each operation done on it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Counted(pub f64);

macro_rules! counted_op {
    ($tr:ident, $f:ident, $op:tt, $field:ident) => {
        impl $tr for Counted {
            type Output = Counted;
            #[inline]
            fn $f(self, o: Counted) -> Counted {
                count(|c| &mut c.$field);
                Counted(self.0 $op o.0)
            }
        }
        impl $tr<f64> for Counted {
            type Output = Counted;
            #[inline]
            fn $f(self, o: f64) -> Counted {
                count(|c| &mut c.$field);
                Counted(self.0 $op o)
            }
        }
    };
}
counted_op!(Add, add, +, add_sub);
counted_op!(Sub, sub, -, add_sub);
counted_op!(Mul, mul, *, mul);
counted_op!(Div, div, /, div);

impl Neg for Counted {
    type Output = Counted;
    #[inline]
    fn neg(self) -> Counted {
        Counted(-self.0)
    }
}

impl crate::integrate::StageSum for Counted {
    #[inline]
    fn times_plus(self, c: f64, x: Self) -> Self {
        self.mul_add(Counted(c), x)
    }
}

impl Real for Counted {
    const N: usize = 1;
    fn splat(v: f64) -> Self {
        Counted(v)
    }
    fn lane(&self, _: usize) -> f64 {
        self.0
    }
    fn set_lane(&mut self, _: usize, v: f64) {
        self.0 = v;
    }
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        Counted(f(0))
    }
    fn sqrt(self) -> Self {
        count(|c| &mut c.sqrt);
        Counted(self.0.sqrt())
    }
    fn abs(self) -> Self {
        Counted(self.0.abs())
    }
    fn max(self, other: Self) -> Self {
        Counted(self.0.max(other.0))
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        count(|c| &mut c.fma);
        Counted(self.0.mul_add(a.0, b.0))
    }
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        count(|c| &mut c.libm_calls);
        Counted(f(self.0))
    }
    fn map_pair(self, f: impl Fn(f64) -> (f64, f64)) -> (Self, Self) {
        count(|c| &mut c.libm_calls);
        let (a, b) = f(self.0);
        (Counted(a), Counted(b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_operation_once_and_computes_what_f64_does() {
        take_counts();
        let (a, b, c) = (Counted(1.5), Counted(-2.25), Counted(0.1));
        let r = (a + b) * c - a / b + a.mul_add(b, c).sqrt().abs() * 2.0;
        let x = 1.5f64;
        let expected = (x + -2.25) * 0.1 - x / -2.25 + x.mul_add(-2.25, 0.1).sqrt().abs() * 2.0;
        assert_eq!(r.0.to_bits(), expected.to_bits());
        let n = take_counts();
        assert_eq!(
            n,
            FlopCounts {
                add_sub: 3,
                mul: 2,
                fma: 1,
                div: 1,
                sqrt: 1,
                libm_calls: 0
            }
        );
        assert_eq!(n.flops(), 3 + 2 + 2 + 1 + 1);
        let _ = (-a).map_pair(f64::sin_cos);
        assert_eq!(take_counts().libm_calls, 1);
        assert_eq!(take_counts(), FlopCounts::default());
    }
}
