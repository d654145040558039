//! Two pass probabilities compared: the difference p_B − p_A with its interval and a test of
//! p_A = p_B, for independent samples and for paired ones (run i of A and of B drew the same
//! random inputs).
//!
//! - Independent: Newcombe's hybrid score interval (his method 10), the square-and-add of the
//!   two Wilson intervals (R. G. Newcombe, "Interval estimation for the difference between
//!   independent proportions: comparison of eleven methods", *Statistics in Medicine* 17,
//!   873–890, 1998), and Fisher's exact test (two-sided: the tables with the margins observed
//!   whose hypergeometric probability is at most the observed one's). Fisher's test rather
//!   than the score (χ²) test because pass probabilities near 1 leave expected counts below
//!   5, where the χ² approximation is poor.
//! - Paired: Newcombe's method 10 for paired data, the same square-and-add with the
//!   correlation φ of the pairs (R. G. Newcombe, "Improved confidence intervals for the
//!   difference between binomial proportions based on paired data", *Statistics in
//!   Medicine* 17, 2635–2650, 1998), and McNemar's exact test: under p_A = p_B the discordant
//!   pairs split Binomial(f + g, ½).

use super::binomial::{ln_factorials, wilson};

fn ln_choose(lf: &[f64], n: u64, k: u64) -> f64 {
    lf[n as usize] - lf[k as usize] - lf[(n - k) as usize]
}

/// One side of a comparison of independent samples: `k` passes in `n` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    pub k: u64,
    pub n: u64,
}

/// Newcombe's hybrid score interval (method 10, independent samples) for p_b − p_a at the
/// normal quantile `z`: with Wilson limits (lₐ, uₐ), (l_b, u_b),
/// L = d − √((p_b − l_b)² + (uₐ − pₐ)²), U = d + √((u_b − p_b)² + (pₐ − lₐ)²).
pub fn newcombe_unpaired(a: Counts, b: Counts, z: f64) -> (f64, f64) {
    let (pa, pb) = (a.k as f64 / a.n as f64, b.k as f64 / b.n as f64);
    let (la, ua) = wilson(a.k, a.n, z);
    let (lb, ub) = wilson(b.k, b.n, z);
    let d = pb - pa;
    (
        d - ((pb - lb).powi(2) + (ua - pa).powi(2)).sqrt(),
        d + ((ub - pb).powi(2) + (pa - la).powi(2)).sqrt(),
    )
}

/// Fisher's exact test of p_a = p_b, two-sided: the sum of the hypergeometric probabilities
/// (margins fixed) of the tables no more probable than the observed one (relative tolerance
/// 10⁻⁷ for ties, as R's `fisher.test`).
pub fn fisher_exact(a: Counts, b: Counts) -> f64 {
    let n = a.n + b.n;
    let passes = a.k + b.k;
    let lf = ln_factorials(n);
    // P(the a side has x passes | margins).
    let ln_p = |x: u64| {
        ln_choose(&lf, a.n, x) + ln_choose(&lf, b.n, passes - x) - ln_choose(&lf, n, passes)
    };
    let lo = passes.saturating_sub(b.n);
    let hi = passes.min(a.n);
    let observed = ln_p(a.k);
    let p: f64 = (lo..=hi)
        .map(ln_p)
        .filter(|l| *l <= observed + 1e-7)
        .map(f64::exp)
        .sum();
    p.min(1.0)
}

/// A paired 2×2 table of pass flags: run i of A and run i of B.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairedCounts {
    /// Both pass.
    pub both: u64,
    /// B passes, A fails.
    pub b_only: u64,
    /// A passes, B fails.
    pub a_only: u64,
    /// Both fail.
    pub neither: u64,
}

impl PairedCounts {
    pub fn n(&self) -> u64 {
        self.both + self.b_only + self.a_only + self.neither
    }

    /// The table of pairs (a_i, b_i) of flags.
    pub fn of(pairs: &[(bool, bool)]) -> Self {
        let mut c = PairedCounts {
            both: 0,
            b_only: 0,
            a_only: 0,
            neither: 0,
        };
        for p in pairs {
            match p {
                (true, true) => c.both += 1,
                (false, true) => c.b_only += 1,
                (true, false) => c.a_only += 1,
                (false, false) => c.neither += 1,
            }
        }
        c
    }
}

/// Newcombe's method 10 for paired data: p_b − p_a = (b_only − a_only)/n with
/// L = θ − √((p_b − l_b)² − 2φ(p_b − l_b)(uₐ − pₐ) + (uₐ − pₐ)²) and
/// U = θ + √((u_b − p_b)² − 2φ(u_b − p_b)(pₐ − lₐ) + (pₐ − lₐ)²), Wilson limits of the two
/// marginal proportions and φ the correlation of the pairs with Newcombe's continuity
/// correction on a positive numerator (AD − BC − n/2 when AD − BC > n/2, 0 when
/// 0 ≤ AD − BC ≤ n/2); φ = 0 when a margin is empty.
pub fn newcombe_paired(t: PairedCounts, z: f64) -> (f64, f64) {
    let n = t.n();
    let nf = n as f64;
    // Newcombe's notation: proportion 1 is B, (a, b, c, d) = (both, b_only, a_only, neither).
    let (a, b, c, d) = (
        t.both as f64,
        t.b_only as f64,
        t.a_only as f64,
        t.neither as f64,
    );
    let (p1, p2) = ((a + b) / nf, (a + c) / nf);
    let (l1, u1) = wilson(t.both + t.b_only, n, z);
    let (l2, u2) = wilson(t.both + t.a_only, n, z);
    let denom = (a + b) * (c + d) * (a + c) * (b + d);
    let mut num = a * d - b * c;
    if num > nf / 2.0 {
        num -= nf / 2.0;
    } else if num >= 0.0 {
        num = 0.0;
    }
    let phi = if denom > 0.0 { num / denom.sqrt() } else { 0.0 };
    let theta = p1 - p2;
    let lower = ((p1 - l1).powi(2) - 2.0 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2).powi(2))
        .max(0.0)
        .sqrt();
    let upper = ((u1 - p1).powi(2) - 2.0 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2).powi(2))
        .max(0.0)
        .sqrt();
    ((theta - lower).max(-1.0), (theta + upper).min(1.0))
}

/// McNemar's exact test of p_a = p_b on paired flags: given m = b_only + a_only discordant
/// pairs, each is B's under the null with probability ½, so
/// p = min(1, 2 P(Bin(m, ½) ≤ min(b_only, a_only))); 1 without discordant pairs.
pub fn mcnemar_exact(t: PairedCounts) -> f64 {
    let m = t.b_only + t.a_only;
    if m == 0 {
        return 1.0;
    }
    let k = t.b_only.min(t.a_only);
    let lf = ln_factorials(m);
    let half = (m as f64) * 0.5_f64.ln();
    let tail: f64 = (0..=k).map(|j| (ln_choose(&lf, m, j) + half).exp()).sum();
    (2.0 * tail).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paired_table_counts_each_kind_of_pair() {
        let t = PairedCounts::of(&[(true, true), (false, true), (true, false), (false, false)]);
        assert_eq!(
            (t.both, t.b_only, t.a_only, t.neither, t.n()),
            (1, 1, 1, 1, 4)
        );
    }
}
