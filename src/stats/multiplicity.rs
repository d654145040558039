//! Holm's step-down adjustment of p-values for testing many quantities at once (S. Holm, "A
//! simple sequentially rejective multiple test procedure", *Scandinavian Journal of
//! Statistics* 6, 65–70, 1979).
//!
//! Holm rather than Benjamini–Hochberg: a comparison asks whether anything changed, so the
//! error to bound is that of flagging any quantity that did not (the family-wise error), and
//! Holm bounds it under any dependence between the tests. The quantities of one study are
//! strongly dependent (computed from the same runs), which Benjamini–Hochberg's false
//! discovery rate guarantee would have to assume away (positive regression dependence) or pay
//! for (Benjamini–Yekutieli).

/// Holm-adjusted p-values, in the order given: sorted ascending p₍₁₎ ≤ … ≤ p₍ₘ₎, the adjusted
/// p̃₍ᵢ₎ = max_{j ≤ i} min(1, (m − j + 1) p₍ⱼ₎). Rejecting where p̃ ≤ α is Holm's procedure at
/// level α. NaN entries (no test) stay NaN and do not count in m.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]).then(i.cmp(&j)));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0_f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// How many tests [`holm`] counts (the non-NaN p-values).
pub fn tests_counted(p: &[f64]) -> usize {
    p.iter().filter(|x| !x.is_nan()).count()
}
