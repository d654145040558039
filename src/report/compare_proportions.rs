//! `gyromc compare` for pass flags (`pass_*`, Boolean per run): compared as proportions, the
//! pass probability of each side with its Wilson interval and the difference p_B − p_A with
//! Newcombe's interval and an exact test (`stats::proportions`). A percentile or a KS test of
//! a 1/0 column says nothing: two studies that both pass every run have Δp95 = 0 with a
//! bootstrap interval [0, 0], while 200 passes in 200 runs leave p anywhere above 0.98.

use crate::stats::estimate::LEVEL;
use crate::stats::normal::two_sided_z;
use crate::stats::proportions::{
    fisher_exact, mcnemar_exact, newcombe_paired, newcombe_unpaired, Counts, PairedCounts,
};

/// One pass flag compared.
#[derive(Debug, Clone, PartialEq)]
pub struct ProportionComparison {
    pub quantity: String,
    /// Paired design (run i of A and of B drew the same inputs): McNemar and Newcombe's
    /// paired interval; otherwise Fisher and Newcombe's hybrid score interval.
    pub paired: bool,
    pub passes_a: u64,
    pub n_a: u64,
    pub passes_b: u64,
    pub n_b: u64,
    /// Paired only: pairs where B passes and A fails, and where A passes and B fails.
    pub b_only: u64,
    pub a_only: u64,
    /// Wilson 95 % intervals of p_A and p_B.
    pub ci_a: (f64, f64),
    pub ci_b: (f64, f64),
    /// p_B − p_A with its 95 % Newcombe interval.
    pub diff: (f64, f64, f64),
    /// The exact test's two-sided p-value, and Holm's adjustment of it over every quantity
    /// the comparison tests (set by the caller; the raw p until then).
    pub p_value: f64,
    pub p_adjusted: f64,
}

impl ProportionComparison {
    pub fn test_name(&self) -> &'static str {
        if self.paired {
            "McNemar exact"
        } else {
            "Fisher exact"
        }
    }

    pub fn p_a(&self) -> f64 {
        self.passes_a as f64 / self.n_a as f64
    }

    pub fn p_b(&self) -> f64 {
        self.passes_b as f64 / self.n_b as f64
    }
}

/// Independent samples of a pass flag: `a` and `b` are the runs' verdicts. None when either
/// side has no run.
pub fn compare_flags(quantity: &str, a: &[bool], b: &[bool]) -> Option<ProportionComparison> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let z = two_sided_z(LEVEL);
    let count = |v: &[bool]| Counts {
        k: v.iter().filter(|x| **x).count() as u64,
        n: v.len() as u64,
    };
    let (ca, cb) = (count(a), count(b));
    let (lo, hi) = newcombe_unpaired(ca, cb, z);
    let d = cb.k as f64 / cb.n as f64 - ca.k as f64 / ca.n as f64;
    let p = fisher_exact(ca, cb);
    Some(ProportionComparison {
        quantity: quantity.to_string(),
        paired: false,
        passes_a: ca.k,
        n_a: ca.n,
        passes_b: cb.k,
        n_b: cb.n,
        b_only: 0,
        a_only: 0,
        ci_a: crate::stats::binomial::wilson(ca.k, ca.n, z),
        ci_b: crate::stats::binomial::wilson(cb.k, cb.n, z),
        diff: (d, lo, hi),
        p_value: p,
        p_adjusted: p,
    })
}

/// Paired verdicts `(a_i, b_i)` of the runs that succeeded in both. None without a pair.
pub fn compare_flag_pairs(quantity: &str, pairs: &[(bool, bool)]) -> Option<ProportionComparison> {
    if pairs.is_empty() {
        return None;
    }
    let z = two_sided_z(LEVEL);
    let t = PairedCounts::of(pairs);
    let n = t.n();
    let (ka, kb) = (t.both + t.a_only, t.both + t.b_only);
    let (lo, hi) = newcombe_paired(t, z);
    let d = (t.b_only as f64 - t.a_only as f64) / n as f64;
    let p = mcnemar_exact(t);
    Some(ProportionComparison {
        quantity: quantity.to_string(),
        paired: true,
        passes_a: ka,
        n_a: n,
        passes_b: kb,
        n_b: n,
        b_only: t.b_only,
        a_only: t.a_only,
        ci_a: crate::stats::binomial::wilson(ka, n, z),
        ci_b: crate::stats::binomial::wilson(kb, n, z),
        diff: (d, lo, hi),
        p_value: p,
        p_adjusted: p,
    })
}
