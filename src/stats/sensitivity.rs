//! Global sensitivity of an output to sampled inputs from the Monte Carlo sample itself:
//! Spearman rank correlation (monotone, distribution-free) and standardised regression
//! coefficients (SRC, linear), with the regression's R² saying how far the linear picture
//! holds. For independent inputs and a linear model y = Σ bᵢ xᵢ, SRCᵢ = bᵢ σᵢ/σ_y and
//! Σ SRCᵢ² = R² (Saltelli et al., *Global Sensitivity Analysis: The Primer*, 2008, §1.2.5).

use nalgebra::{DMatrix, DVector};

/// Ranks 1…n, ties given their average rank.
pub fn ranks(values: &[f64]) -> Vec<f64> {
    // Sorted as (total-order key, index) pairs: the comparisons read the pairs in place
    // rather than the values through the indices.
    let mut order: Vec<(i64, usize)> = values
        .iter()
        .enumerate()
        .map(|(i, x)| (super::total_key(*x), i))
        .collect();
    order.sort_unstable();
    let mut out = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1].1] == values[order[i].1] {
            j += 1;
        }
        let r = 0.5 * ((i + 1) + (j + 1)) as f64;
        for &(_, k) in &order[i..=j] {
            out[k] = r;
        }
        i = j + 1;
    }
    out
}

/// Pearson correlation (NaN if either side is constant).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return f64::NAN;
    }
    sxy / (sxx * syy).sqrt()
}

/// Spearman's ρ: the Pearson correlation of the ranks.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    pearson(&ranks(x), &ranks(y))
}

fn standardise(v: &[f64]) -> Option<Vec<f64>> {
    // A constant column has no z-scores. Its computed mean need not equal its value (the sum
    // rounds), so the deviations' spread would be rounding noise rather than zero: say so first.
    if v.iter().all(|x| *x == v[0]) {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (s > 0.0 && s.is_finite()).then(|| v.iter().map(|x| (x - m) / s).collect())
}

/// Standardised regression coefficients of y on the columns of `inputs` (each a column of n
/// values) and R². Least squares on z-scores through nalgebra's SVD (robust to nearly
/// collinear inputs); a constant input gets NaN. None if y is constant or n ≤ inputs + 1.
pub fn src(inputs: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let n = y.len();
    let zy = standardise(y)?;
    let cols: Vec<Option<Vec<f64>>> = inputs.iter().map(|c| standardise(c)).collect();
    let used: Vec<usize> = (0..cols.len()).filter(|&j| cols[j].is_some()).collect();
    if n <= used.len() + 1 {
        return None;
    }
    let x = DMatrix::from_fn(n, used.len(), |i, j| cols[used[j]].as_ref().unwrap()[i]);
    let b = DVector::from_vec(zy.clone());
    let beta = if used.is_empty() {
        DVector::zeros(0)
    } else {
        x.clone().svd(true, true).solve(&b, 1e-12).ok()?
    };
    let resid = &b - &x * &beta;
    let ss_res = resid.norm_squared();
    let ss_tot = zy.iter().map(|v| v * v).sum::<f64>();
    let mut out = vec![f64::NAN; inputs.len()];
    for (k, &j) in used.iter().enumerate() {
        out[j] = beta[k];
    }
    Some((out, 1.0 - ss_res / ss_tot))
}

/// One input's sensitivity measures for one output.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    pub input: String,
    pub spearman: f64,
    pub src: f64,
    /// 1 = largest effect (tornado order).
    pub rank: usize,
}

/// Spearman and SRC of `y` against every input, in tornado order: by |SRC| (the linear share
/// of variance is SRC²), |ρ| where SRC is undefined, then by name for a stable order.
pub fn analyse(names: &[String], inputs: &[Vec<f64>], y: &[f64]) -> (Vec<Sensitivity>, f64) {
    let input_ranks: Vec<Vec<f64>> = inputs.iter().map(|x| ranks(x)).collect();
    analyse_ranked(names, inputs, &input_ranks, y)
}

/// [`analyse`] given each input's [`ranks`] (a study ranks its inputs once for all outputs
/// that every run gave).
pub fn analyse_ranked(
    names: &[String],
    inputs: &[Vec<f64>],
    input_ranks: &[Vec<f64>],
    y: &[f64],
) -> (Vec<Sensitivity>, f64) {
    let (coef, r2) = src(inputs, y).unwrap_or((vec![f64::NAN; inputs.len()], f64::NAN));
    // The output's ranks, once for every input.
    let y_ranks = ranks(y);
    let mut rows: Vec<Sensitivity> = names
        .iter()
        .zip(input_ranks)
        .zip(coef)
        .map(|((name, x_ranks), c)| Sensitivity {
            input: name.clone(),
            spearman: pearson(x_ranks, &y_ranks),
            src: c,
            rank: 0,
        })
        .collect();
    let key = |s: &Sensitivity| {
        if s.src.is_finite() {
            s.src.abs()
        } else if s.spearman.is_finite() {
            s.spearman.abs()
        } else {
            -1.0
        }
    };
    rows.sort_by(|a, b| {
        key(b)
            .total_cmp(&key(a))
            .then_with(|| a.input.cmp(&b.input))
    });
    for (i, r) in rows.iter_mut().enumerate() {
        r.rank = i + 1;
    }
    (rows, r2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_get_average_ranks() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn a_constant_output_has_no_regression_even_when_its_mean_rounds() {
        // 24 equal values whose computed mean is not exactly the value: before the constant
        // check, the deviations' spread was ~1e-14 and the "coefficients" rounding noise.
        let v = 279.299783017281;
        let y = vec![v; 24];
        assert_ne!(
            y.iter().sum::<f64>() / 24.0,
            v,
            "the case this test is about"
        );
        let x: Vec<Vec<f64>> = vec![(0..24).map(|i| i as f64).collect()];
        assert!(src(&x, &y).is_none());
    }
}
