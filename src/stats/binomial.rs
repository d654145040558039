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

/// The one-sided lower Clopper–Pearson bound at tail probability `tail`: the p at which
/// P(X ≥ k | p) = `tail` for X ~ Binomial(n, p) (0 for k = 0) — [`clopper_pearson`]'s lower
/// bound at `level = 1 − 2 tail`. Summed over the upper tail k…n in log space, it costs
/// O(n − k) per evaluation instead of O(k): for a pass probability near 1 at tens of
/// thousands of runs (a sequential search) a small part of the full sum.
pub fn clopper_pearson_lower(k: u64, n: u64, tail: f64) -> f64 {
    assert!(k <= n && n > 0, "need 0 ≤ k ≤ n, n > 0");
    if k == 0 {
        return 0.0;
    }
    // ln pmf(j − 1) − ln pmf(j) = ln(j / (n − j + 1)) + ln((1 − p)/p): the first part does not
    // depend on p, computed once for j = n … k + 1.
    let steps: Vec<f64> = (k + 1..=n)
        .rev()
        .map(|j| (j as f64).ln() - ((n - j + 1) as f64).ln())
        .collect();
    // P(X ≥ k | p) = Σ_{j=k}^{n} pmf(j), from pmf(n) = pⁿ down, as a log-sum-exp.
    let upper_tail = |p: f64| -> f64 {
        let odds = (1.0 - p).ln() - p.ln();
        let mut term = n as f64 * p.ln();
        let (mut top, mut sum) = (term, 1.0_f64);
        for s in &steps {
            term += s + odds;
            if term > top {
                sum = sum * (top - term).exp() + 1.0;
                top = term;
            } else {
                sum += (term - top).exp();
            }
        }
        (top + sum.ln()).exp().min(1.0)
    };
    // P(X ≥ k | p) increases with p.
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if upper_tail(mid) < tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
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
    fn clopper_pearson_lower_equals_the_two_sided_intervals_lower_end_at_twice_the_tail() {
        // Oracle: the full-sum interval's lower end at level 1 − 2·tail solves the same
        // equation P(X ≥ k | p) = tail; the tail sum must agree to 1e-9.
        for (k, n) in [
            (1, 1),
            (1, 10),
            (5, 10),
            (95, 100),
            (970, 1000),
            (1000, 1000),
            (3800, 4000),
        ] {
            for tail in [0.025, 0.05] {
                let full = clopper_pearson(k, n, 1.0 - 2.0 * tail).0;
                let fast = clopper_pearson_lower(k, n, tail);
                assert!(
                    (full - fast).abs() < 1e-9,
                    "k {k} n {n} tail {tail}: {full} vs {fast}"
                );
            }
        }
        assert_eq!(clopper_pearson_lower(0, 50, 0.05), 0.0);
        // n of n: the bound is tail^(1/n) exactly.
        let b = clopper_pearson_lower(200, 200, 0.05);
        assert!((b - 0.05_f64.powf(1.0 / 200.0)).abs() < 1e-12, "{b}");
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
