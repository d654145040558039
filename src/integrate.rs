//! Fixed-step classical Runge–Kutta (RK4) on a fixed-size state: no allocation per step.

/// Advances `x` from `t` by `h` with x' = f(t, x).
#[inline]
pub fn rk4_step<const N: usize>(
    x: &mut [f64; N],
    t: f64,
    h: f64,
    f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
) {
    let k1 = f(t, x);
    let mut y = *x;
    for i in 0..N {
        y[i] = x[i] + 0.5 * h * k1[i];
    }
    let k2 = f(t + 0.5 * h, &y);
    for i in 0..N {
        y[i] = x[i] + 0.5 * h * k2[i];
    }
    let k3 = f(t + 0.5 * h, &y);
    for i in 0..N {
        y[i] = x[i] + h * k3[i];
    }
    let k4 = f(t + h, &y);
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
