//! Fixed-step classical Runge–Kutta (RK4) on a fixed-size state: no allocation per step.

use std::ops::{Add, Mul};

/// Advances `x` from `t` by `h` with x' = f(t, x). The state's components are numbers or
/// blocks of numbers (`simd::lanes::Lanes`, one per run): the operations are the same, so a
/// run stepped in a block gets the bits it gets alone.
#[inline(always)]
pub fn rk4_step<T, const N: usize>(
    x: &mut [T; N],
    t: f64,
    h: f64,
    f: &mut impl FnMut(f64, &[T; N]) -> [T; N],
) where
    T: Copy + Add<Output = T> + Mul<f64, Output = T>,
{
    rk4_step_to(x, t, h, t + h, false, &mut |t, _, y| f(t, y));
}

/// [`rk4_step`] for a step that ends on `t1` (= t + h up to rounding) where the right-hand side
/// may jump: `f(t, left, x)` takes the limit from below at t1 when `left` (the last stage of a
/// step ending on a breakpoint of its inputs: a turn's or speed change's start or end), the
/// value from above everywhere else. With every breakpoint a step end, RK4 keeps its fourth
/// order across piecewise-smooth inputs.
#[inline(always)]
pub fn rk4_step_to<T, const N: usize>(
    x: &mut [T; N],
    t: f64,
    h: f64,
    t1: f64,
    left: bool,
    f: &mut impl FnMut(f64, bool, &[T; N]) -> [T; N],
) where
    T: Copy + Add<Output = T> + Mul<f64, Output = T>,
{
    // x + (h/2) k etc., written state-first so a block of runs can be the left operand
    // (a product of two numbers does not depend on their order).
    let k1 = f(t, false, x);
    let mut y = *x;
    for i in 0..N {
        y[i] = x[i] + k1[i] * (0.5 * h);
    }
    let k2 = f(t + 0.5 * h, false, &y);
    for i in 0..N {
        y[i] = x[i] + k2[i] * (0.5 * h);
    }
    let k3 = f(t + 0.5 * h, false, &y);
    for i in 0..N {
        y[i] = x[i] + k3[i] * h;
    }
    let k4 = f(t1, left, &y);
    for i in 0..N {
        x[i] = x[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * (h / 6.0);
    }
}

/// A right-hand side x' = f(t, x) whose evaluation is inlined into the step (a closure's body
/// is a function of its own, compiled without the vector features of the function that
/// steps a block of runs).
pub trait Rhs<T, const N: usize> {
    fn rhs(&mut self, t: f64, x: &[T; N]) -> [T; N];

    /// The first stage's evaluation, at the state the step starts from: a right-hand side that
    /// expands about values taken there (the marine kernel's sin/cos anchors) may use them as
    /// they are instead of expanding by zero. The same numbers as [`Rhs::rhs`].
    #[inline(always)]
    fn rhs_at_step_start(&mut self, t: f64, x: &[T; N]) -> [T; N] {
        self.rhs(t, x)
    }
}

/// What RK4's stage sums need of a state component: x + k·c in one rounding (a fused
/// multiply-add; implemented for `f64` and for blocks of runs).
pub trait StageSum: Copy + Add<Output = Self> {
    /// self·c + x, rounded once.
    fn times_plus(self, c: f64, x: Self) -> Self;
}

impl StageSum for f64 {
    #[inline(always)]
    fn times_plus(self, c: f64, x: Self) -> Self {
        self.mul_add(c, x)
    }
}

/// [`rk4_step`] with the right-hand side as an [`Rhs`] and the stage sums fused (one rounding
/// each, so its last bits differ from [`rk4_step`]'s), on the components whose bit is set in
/// `ACTIVE` only: the others are left as they are, which is what RK4 gives them when their rate
/// is identically zero (x + 0 = x for every x but −0). A kernel whose switched-off laws' states
/// never move says so at compile time and skips their stage sums (and the compiler the rates).
#[inline(always)]
pub fn rk4_step_rhs<T, const N: usize, const ACTIVE: u32>(
    x: &mut [T; N],
    t: f64,
    h: f64,
    f: &mut impl Rhs<T, N>,
) where
    T: StageSum,
{
    // The stage sums in fused multiply-adds: x + (h/2)k, and x + (h/6)(k₁ + k₄ + 2(k₂ + k₃)).
    let on = |i: usize| ACTIVE & (1 << i) != 0;
    let k1 = f.rhs_at_step_start(t, x);
    let mut y = *x;
    for i in (0..N).filter(|&i| on(i)) {
        y[i] = k1[i].times_plus(0.5 * h, x[i]);
    }
    let k2 = f.rhs(t + 0.5 * h, &y);
    for i in (0..N).filter(|&i| on(i)) {
        y[i] = k2[i].times_plus(0.5 * h, x[i]);
    }
    let k3 = f.rhs(t + 0.5 * h, &y);
    for i in (0..N).filter(|&i| on(i)) {
        y[i] = k3[i].times_plus(h, x[i]);
    }
    let k4 = f.rhs(t + h, &y);
    for i in (0..N).filter(|&i| on(i)) {
        let slope = (k2[i] + k3[i]).times_plus(2.0, k1[i] + k4[i]);
        x[i] = slope.times_plus(h / 6.0, x[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = r(t) with r jumping from 0 to 1 at t = 1: stepping across the jump is first order
    /// (the error halves with the step), ending a step on it with the rate before the jump in
    /// the last stage integrates the ramp exactly (the oracle: x(2) = 1).
    #[test]
    fn a_step_ending_on_a_jump_with_the_left_limit_is_exact_where_straddling_it_is_first_order() {
        let rate = |t: f64, left: bool| {
            if t > 1.0 || (t == 1.0 && !left) {
                1.0
            } else {
                0.0
            }
        };
        let straddling = |steps: usize| {
            let h = 2.0 / steps as f64;
            let mut x = [0.0];
            for i in 0..steps {
                let t = 0.3 * h + i as f64 * h; // the jump inside a step
                rk4_step(&mut x, t, h, &mut |t, _| [rate(t, false)]);
            }
            (x[0] - (2.0 + 0.3 * 2.0 / steps as f64 - 1.0)).abs()
        };
        let ratio = straddling(10) / straddling(20);
        assert!(
            ratio > 1.5 && ratio < 2.6,
            "straddling a jump: error ratio {ratio}, expected ≈ 2"
        );
        let mut x = [0.0];
        for (t, h, t1) in [(0.0, 1.0, 1.0), (1.0, 1.0, 2.0)] {
            rk4_step_to(&mut x, t, h, t1, t1 == 1.0, &mut |t, left, _| {
                [rate(t, left)]
            });
        }
        assert!((x[0] - 1.0).abs() < 1e-15, "{}", x[0]);
        // Without the left limit the first step sees the jump in its last stage: off by h/6.
        let mut x = [0.0];
        for (t, h, t1) in [(0.0, 1.0, 1.0), (1.0, 1.0, 2.0)] {
            rk4_step_to(&mut x, t, h, t1, false, &mut |t, left, _| [rate(t, left)]);
        }
        assert!((x[0] - 1.0 - 1.0 / 6.0).abs() < 1e-15, "{}", x[0]);
    }

    #[test]
    fn harmonic_oscillator_is_fourth_order() {
        // x'' = −x over one period: the error falls 16× when the step halves.
        let err = |steps: usize| {
            let h = std::f64::consts::TAU / steps as f64;
            let mut x = [1.0, 0.0];
            for i in 0..steps {
                rk4_step(&mut x, i as f64 * h, h, &mut |_, s| [s[1], -s[0]]);
            }
            (x[0] - 1.0).abs() + x[1].abs()
        };
        let ratio = err(50) / err(100);
        assert!((ratio - 16.0).abs() < 1.0, "{ratio}");
    }
}
