//! Two-sample Kolmogorov–Smirnov test: D = sup |F̂_A(x) − F̂_B(x)| and its asymptotic p-value
//! Q_KS(λ) = 2 Σ_{j≥1} (−1)^{j−1} exp(−2 j² λ²) with λ = (√nₑ + 0.12 + 0.11/√nₑ) D and
//! nₑ = n m/(n + m) (Stephens 1970; Press et al., *Numerical Recipes*, §14.3), good for
//! nₑ ≳ 4.

/// (D, p-value) of two samples; NaN when either is empty.
pub fn ks_two_sample(a: &[f64], b: &[f64]) -> (f64, f64) {
    if a.is_empty() || b.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_unstable_by(f64::total_cmp);
    b.sort_unstable_by(f64::total_cmp);
    let (n, m) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0_f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / n - j as f64 / m).abs());
    }
    let ne = n * m / (n + m);
    let lambda = (ne.sqrt() + 0.12 + 0.11 / ne.sqrt()) * d;
    (d, q_ks(lambda))
}

/// Kolmogorov's survival function Q_KS(λ).
pub fn q_ks(lambda: f64) -> f64 {
    if lambda < 0.2 {
        return 1.0;
    }
    let mut sum = 0.0;
    let mut sign = 1.0;
    for j in 1..=100 {
        let term = sign * (-2.0 * (j as f64).powi(2) * lambda * lambda).exp();
        sum += term;
        if term.abs() < 1e-12 {
            break;
        }
        sign = -sign;
    }
    (2.0 * sum).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kolmogorov_tail_matches_tables() {
        // Q_KS(1.36) ≈ 0.0494, Q_KS(1.63) ≈ 0.0098 (the 5 % and 1 % critical values).
        assert!((q_ks(1.358) - 0.05).abs() < 1e-3);
        assert!((q_ks(1.628) - 0.01).abs() < 5e-4);
        let a: Vec<f64> = (0..100).map(|i| i as f64).collect();
        assert_eq!(ks_two_sample(&a, &a).0, 0.0);
        let b: Vec<f64> = (0..100).map(|i| i as f64 + 1000.0).collect();
        assert_eq!(ks_two_sample(&a, &b).0, 1.0);
    }
}
