//! Confidence intervals for a pass probability: k passes in n runs.

/// ln C(n, k) + k ln p + (n − k) ln(1 − p), the log binomial pmf.
fn ln_pmf(n: u64, k: u64, p: f64, ln_fact: &[f64]) -> f64 {
    let ln_c = ln_fact[n as usize] - ln_fact[k as usize] - ln_fact[(n - k) as usize];
    let a = if k == 0 { 0.0 } else { k as f64 * p.ln() };
    let b = if k == n {
        0.0
    } else {
        (n - k) as f64 * (1.0 - p).ln()
    };
    ln_c + a + b
}

/// P(X ≤ k) for X ~ Binomial(n, p).
fn cdf(n: u64, k: u64, p: f64, ln_fact: &[f64]) -> f64 {
    (0..=k)
        .map(|j| ln_pmf(n, j, p, ln_fact).exp())
        .sum::<f64>()
        .min(1.0)
}

/// Log factorials 0!…n!.
pub(super) fn ln_factorials(n: u64) -> Vec<f64> {
    let mut v = Vec::with_capacity(n as usize + 1);
    let mut acc = 0.0;
    v.push(0.0);
    for i in 1..=n {
        acc += (i as f64).ln();
        v.push(acc);
    }
    v
}

/// The p in [0, 1] where the decreasing function `f` crosses `target`, by bisection.
fn bisect(target: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Clopper–Pearson ("exact") two-sided interval at confidence `level` (e.g. 0.95): the
/// lower bound solves P(X ≥ k | p) = (1 − level)/2, the upper P(X ≤ k | p) = (1 − level)/2.
pub fn clopper_pearson(k: u64, n: u64, level: f64) -> (f64, f64) {
    assert!(k <= n && n > 0, "need 0 ≤ k ≤ n, n > 0");
    let tail = 0.5 * (1.0 - level);
    let lf = ln_factorials(n);
    let lower = if k == 0 {
        0.0
    } else {
        bisect(1.0 - tail, |p| cdf(n, k - 1, p, &lf))
    };
    let upper = if k == n {
        1.0
    } else {
        bisect(tail, |p| cdf(n, k, p, &lf))
    };
    (lower, upper)
}

/// Wilson score interval with normal quantile z (1.959964 for 95 %). Its bound at 0 passes
/// (lower) or n passes (upper) is exactly 0 or 1; computed, it rounds off by an ulp.
pub fn wilson(k: u64, n: u64, z: f64) -> (f64, f64) {
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / nf;
    let centre = (p + z * z / (2.0 * nf)) / denom;
    let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_matches_known_binomial_cases() {
        // 0 of 59: the one-sided 95 % bound is 1 − 0.05^(1/59); the two-sided 95 % upper bound
        // is 1 − 0.025^(1/59) = 0.0606.
        let (lo, hi) = clopper_pearson(0, 59, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025_f64.powf(1.0 / 59.0))).abs() < 1e-9);
        // 5 of 10: (0.187086, 0.812914) (R: binom.test(5, 10)).
        let (lo, hi) = clopper_pearson(5, 10, 0.95);
        assert!(
            (lo - 0.187_086).abs() < 1e-5 && (hi - 0.812_914).abs() < 1e-5,
            "{lo} {hi}"
        );
        // 95 of 100: (0.887165, 0.983568) (R: binom.test(95, 100)).
        let (lo, hi) = clopper_pearson(95, 100, 0.95);
        assert!(
            (lo - 0.887_165).abs() < 1e-5 && (hi - 0.983_568).abs() < 1e-5,
            "{lo} {hi}"
        );
    }

    #[test]
    fn wilson_matches_its_closed_form_case() {
        // 5 of 10 at z = 1.96: centre 0.5, half-width 0.2659 (0.2366, 0.7634).
        let (lo, hi) = wilson(5, 10, 1.959_964);
        assert!(
            (lo - 0.236_6).abs() < 1e-4 && (hi - 0.763_4).abs() < 1e-4,
            "{lo} {hi}"
        );
    }
}
