//! Distribution-free inference from order statistics: confidence intervals for percentiles,
//! Wilks-type one-sided tolerance bounds, and the run counts an interval width needs.
//!
//! Both rest on one fact: for a continuous distribution F and its p-quantile ξ_p, the number
//! of the n sample values below ξ_p is Binomial(n, p), whatever F is. So the k-th order
//! statistic X₍ₖ₎ (1-based) lies above ξ_p with probability P(Bin(n, p) < k) = B(k − 1; n, p).

use super::normal::two_sided_z;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// `cdf[k] = P(X ≤ k)` for X ~ Binomial(n, p), k = 0…n, through the log pmf
/// (ln C(n, k) + k ln p + (n − k) ln(1 − p)) so that n in the millions does not underflow.
pub fn binomial_cdf_table(n: usize, p: f64) -> Vec<f64> {
    if p <= 0.0 {
        return vec![1.0; n + 1];
    }
    if p >= 1.0 {
        let mut v = vec![0.0; n + 1];
        v[n] = 1.0;
        return v;
    }
    let (lp, lq) = (p.ln(), (1.0 - p).ln());
    let mut ln_c = 0.0; // ln C(n, k), updated by C(n, k+1) = C(n, k) (n − k)/(k + 1)
    let mut acc = 0.0;
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        if k > 0 {
            ln_c += ((n - k + 1) as f64).ln() - (k as f64).ln();
        }
        acc += (ln_c + k as f64 * lp + (n - k) as f64 * lq).exp();
        out.push(acc.min(1.0));
    }
    out
}

/// 1-based ranks (l, u) of the order statistics bracketing the p-quantile with confidence at
/// least `level`: l is the largest rank with P(Bin(n, p) ≤ l − 1) ≤ α/2, u the smallest with
/// P(Bin(n, p) ≤ u − 1) ≥ 1 − α/2 (each tail ≤ α/2, so coverage ≥ level for any continuous
/// F). `None` when n is too small for that side: the interval is open there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankInterval {
    pub lower: Option<usize>,
    pub upper: Option<usize>,
    /// Exact coverage P(X₍ₗ₎ ≤ ξ_p ≤ X₍ᵤ₎) = B(u − 1) − B(l − 1) (open sides count as ±∞).
    pub coverage: f64,
}

/// Memo of rank computations keyed by (n, p, level): a study asks for the same few at every
/// output time, and each costs O(n) logarithms.
type RankMemo = Mutex<HashMap<(usize, u64, u64, bool), (Option<usize>, Option<usize>, f64)>>;
static MEMO: OnceLock<RankMemo> = OnceLock::new();

fn memo(
    key: (usize, u64, u64, bool),
    f: impl FnOnce() -> (Option<usize>, Option<usize>, f64),
) -> (Option<usize>, Option<usize>, f64) {
    let m = MEMO.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(v) = m.lock().expect("memo").get(&key) {
        return *v;
    }
    let v = f();
    m.lock().expect("memo").insert(key, v);
    v
}

pub fn percentile_ranks(n: usize, p: f64, level: f64) -> RankInterval {
    let (lower, upper, coverage) = memo((n, p.to_bits(), level.to_bits(), false), || {
        let r = percentile_ranks_uncached(n, p, level);
        (r.lower, r.upper, r.coverage)
    });
    RankInterval {
        lower,
        upper,
        coverage,
    }
}

fn percentile_ranks_uncached(n: usize, p: f64, level: f64) -> RankInterval {
    if n == 0 {
        return RankInterval {
            lower: None,
            upper: None,
            coverage: 1.0,
        };
    }
    let tail = 0.5 * (1.0 - level);
    let cdf = binomial_cdf_table(n, p);
    // cdf[l − 1] ≤ tail: ranks l = 1…n; the table is increasing.
    let lower = (1..=n).rev().find(|&l| cdf[l - 1] <= tail);
    let upper = (1..=n).find(|&u| cdf[u - 1] >= 1.0 - tail);
    let below = lower.map_or(0.0, |l| cdf[l - 1]);
    let above = upper.map_or(1.0, |u| cdf[u - 1]);
    RankInterval {
        lower,
        upper,
        coverage: above - below,
    }
}

/// The percentile interval's values from sorted data (NaN on an open side).
pub fn percentile_ci_sorted(sorted: &[f64], p: f64, level: f64) -> (f64, f64) {
    let r = percentile_ranks(sorted.len(), p, level);
    interval_values(sorted, r)
}

pub fn interval_values(sorted: &[f64], r: RankInterval) -> (f64, f64) {
    (
        r.lower.map_or(f64::NAN, |l| sorted[l - 1]),
        r.upper.map_or(f64::NAN, |u| sorted[u - 1]),
    )
}

/// Rank k of the Wilks one-sided upper tolerance bound: X₍ₖ₎ exceeds the γ-quantile (so at
/// least a fraction γ of the population lies below it) with confidence ≥ β. F(X₍ₖ₎) is
/// Beta(k, n − k + 1), so P(F(X₍ₖ₎) ≥ γ) = P(Bin(n, γ) ≤ k − 1); k is the smallest rank with
/// that ≥ β. `None`: n is below [`wilks_min_runs`].
pub fn upper_tolerance_rank(n: usize, gamma: f64, beta: f64) -> Option<usize> {
    memo((n, gamma.to_bits(), beta.to_bits(), true), || {
        let cdf = binomial_cdf_table(n, gamma);
        ((1..=n).find(|&k| cdf[k - 1] >= beta), None, 0.0)
    })
    .0
}

/// The Wilks upper tolerance bound from sorted data (NaN when n is too small).
pub fn upper_tolerance_bound_sorted(sorted: &[f64], gamma: f64, beta: f64) -> f64 {
    upper_tolerance_rank(sorted.len(), gamma, beta).map_or(f64::NAN, |k| sorted[k - 1])
}

/// Fewest runs for which the `order`-th largest value is a (γ, β) upper tolerance bound
/// (Wilks 1941): order 1 needs 1 − γⁿ ≥ β, n ≥ ln(1 − β)/ln γ; 59 runs for 95 %/95 %.
pub fn wilks_min_runs(gamma: f64, beta: f64, order: usize) -> usize {
    assert!(order >= 1);
    let mut n = order;
    loop {
        // The `order`-th largest is rank n − order + 1.
        let cdf = binomial_cdf_table(n, gamma);
        if cdf[n - order] >= beta {
            return n;
        }
        n += 1;
    }
}

/// Mean with its standard error s/√n and the normal-theory interval mean ± z·SE (the central
/// limit theorem; for the n ≥ 50 of a Monte Carlo study the t correction is < 2 %).
pub fn mean_ci(values: &[f64], level: f64) -> (f64, f64, f64, f64) {
    let n = values.len();
    if n < 2 {
        let m = values.first().copied().unwrap_or(f64::NAN);
        return (m, f64::NAN, f64::NAN, f64::NAN);
    }
    let nf = n as f64;
    let mean = values.iter().sum::<f64>() / nf;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0);
    let se = (var / nf).sqrt();
    let z = two_sided_z(level);
    (mean, se, mean - z * se, mean + z * se)
}

/// Fewest runs for which the 95 % interval of the p-quantile would have a half-width of at
/// most `rel` · |ξ̂_p|, from the estimator's variance: the sample quantile is asymptotically
/// normal with variance p(1 − p)/(n f(ξ_p)²) (Bahadur's representation), so the half-width is
/// z √(p(1 − p)/n) s with s = 1/f(ξ_p) the sparsity. s is estimated from the sorted sample by
/// the difference quotient (X₍⌈n(p+h)⌉₎ − X₍⌈n(p−h)⌉₎)/(2h) with the Hall–Sheather bandwidth
/// h = n^(−1/3) z^(2/3) [1.5 φ(Φ⁻¹(p))²/(2 Φ⁻¹(p)² + 1)]^(1/3) (P. Hall and S. J. Sheather, "On
/// the distribution of a studentized quantile", *Journal of the Royal Statistical Society B*
/// 50, 381–391, 1988), one-sided at the sample's ends. The answer is at least the fewest runs
/// for which the distribution-free interval of [`percentile_ranks`] is closed on both sides
/// (72 for the p95 at 95 %): below that no run count gives the interval the report prints.
/// None for fewer than 10 values, a zero quantile or a non-finite value.
pub fn runs_for_quantile_precision(sorted: &[f64], p: f64, rel: f64, level: f64) -> Option<usize> {
    let n = sorted.len();
    if n < 10
        || rel.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        || sorted.iter().any(|x| !x.is_finite())
    {
        return None;
    }
    let q = crate::stats::percentile_sorted(sorted, p);
    if q == 0.0 {
        return None;
    }
    let z = two_sided_z(level);
    let zp = super::normal::quantile(p);
    let h = (n as f64).powf(-1.0 / 3.0)
        * z.powf(2.0 / 3.0)
        * (1.5 * super::normal::pdf(zp).powi(2) / (2.0 * zp * zp + 1.0)).powf(1.0 / 3.0);
    let rank = |f: f64| ((n as f64 * f).ceil() as usize).clamp(1, n);
    let (lo, hi) = (rank(p - h), rank(p + h));
    let (plo, phi) = ((lo as f64) / n as f64, (hi as f64) / n as f64);
    let sparsity = (sorted[hi - 1] - sorted[lo - 1]) / (phi - plo).max(1.0 / n as f64);
    let needed = (z * sparsity / (rel * q.abs())).powi(2) * p * (1.0 - p);
    Some((needed.ceil() as usize).max(min_runs_for_closed_interval(p, level)))
}

/// Fewest runs whose order-statistic interval of the p-quantile ([`percentile_ranks`]) has both
/// ends.
pub fn min_runs_for_closed_interval(p: f64, level: f64) -> usize {
    (1..100_000)
        .find(|&n| {
            let r = percentile_ranks(n, p, level);
            r.lower.is_some() && r.upper.is_some()
        })
        .unwrap_or(100_000)
}

/// Runs for a confidence interval of half-width `target`, given `half_width` now from `n` runs:
/// every interval here (mean, percentile, proportion) narrows as 1/√n, so
/// N = n (half_width/target)², rounded up.
pub fn runs_for_half_width(n: usize, half_width: f64, target: f64) -> Option<usize> {
    if !(half_width.is_finite() && target > 0.0) || n == 0 {
        return None;
    }
    Some((n as f64 * (half_width / target).powi(2)).ceil() as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_table_sums_to_one() {
        let t = binomial_cdf_table(10, 0.3);
        assert!((t[10] - 1.0).abs() < 1e-12);
        // P(X ≤ 3) for Bin(10, 0.3) = 0.6496107.
        assert!((t[3] - 0.649_610_7).abs() < 1e-7);
    }

    #[test]
    fn median_ranks_of_small_samples_match_tables() {
        // n = 20, median: ranks 6 and 15 (coverage 0.9586).
        let r = percentile_ranks(20, 0.5, 0.95);
        assert_eq!((r.lower, r.upper), (Some(6), Some(15)));
        assert!((r.coverage - 0.958_6).abs() < 1e-4);
    }

    #[test]
    fn wilks_first_order_95_95_needs_59_runs() {
        assert_eq!(wilks_min_runs(0.95, 0.95, 1), 59);
        assert_eq!(wilks_min_runs(0.95, 0.95, 2), 93);
        assert_eq!(upper_tolerance_rank(58, 0.95, 0.95), None);
        assert_eq!(upper_tolerance_rank(59, 0.95, 0.95), Some(59));
    }
}
