//! Global sensitivity of an output to sampled inputs from the Monte Carlo sample itself:
//! Spearman rank correlation (monotone, distribution-free) and standardised regression
//! coefficients (SRC, linear), with the regression's R² saying how far the linear picture
//! holds. For independent inputs and a linear model y = Σ bᵢ xᵢ, SRCᵢ = bᵢ σᵢ/σ_y and
//! Σ SRCᵢ² = R² (Saltelli et al., *Global Sensitivity Analysis: The Primer*, 2008, §1.2.5).
//!
//! **How sure.** Both measures come with 95 % intervals, analytic (deterministic, no
//! resampling):
//! - ρ: Fisher's z = atanh ρ is nearly normal with variance 1.06/(n − 3) for Spearman's ρ
//!   (E. C. Fieller, H. O. Hartley and E. S. Pearson, "Tests for rank correlation
//!   coefficients. I", *Biometrika* 44, 470–481, 1957), so tanh(z ± 1.96 √(1.06/(n − 3))).
//! - SRC: the coefficient ± 1.96 SE with the heteroskedasticity-consistent HC3 covariance
//!   (X'X)⁻¹ X' diag(eᵢ²/(1 − hᵢᵢ)²) X (X'X)⁻¹ (J. G. MacKinnon and H. White, "Some
//!   heteroskedasticity-consistent covariance matrix estimators with improved finite sample
//!   properties", *Journal of Econometrics* 29, 305–325, 1985). An output that is not linear
//!   in its inputs leaves residuals that depend on the inputs; the sandwich stays valid for
//!   the best linear fit, where the textbook σ²(X'X)⁻¹ does not. The spread of the sample
//!   standard deviations that standardise x and y is neglected (second order at the study
//!   sizes used here).
//!
//! An input whose intervals both cover 0 is not distinguishable from noise at this number of
//! runs ([`Sensitivity::is_noise`]).

use super::estimate::LEVEL;
use super::normal::two_sided_z;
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
    src_with_se(inputs, y).map(|f| (f.coef, f.r2))
}

/// A regression of [`src_with_se`].
#[derive(Debug, Clone, PartialEq)]
pub struct SrcFit {
    pub coef: Vec<f64>,
    /// HC3 standard error of each coefficient (NaN for a constant input, +∞ for one the
    /// others determine).
    pub se: Vec<f64>,
    pub r2: f64,
}

/// [`src`] with each coefficient's HC3 standard error (module notes). From the SVD
/// X = U Σ Vᵀ: (XᵀX)⁻¹Xᵀ = V Σ⁻¹ Uᵀ, the leverages hᵢᵢ = Σₖ Uᵢₖ², so the covariance is
/// V Σ⁻¹ (Uᵀ diag(wᵢ) U) Σ⁻¹ Vᵀ with wᵢ = eᵢ²/(1 − hᵢᵢ)².
pub fn src_with_se(inputs: &[Vec<f64>], y: &[f64]) -> Option<SrcFit> {
    let n = y.len();
    let zy = standardise(y)?;
    // The inputs that vary (a constant one has no z-scores and gets NaN).
    let used: Vec<usize> = (0..inputs.len())
        .filter(|&j| standardise(&inputs[j]).is_some())
        .collect();
    if n <= used.len() + 1 {
        return None;
    }
    let p = used.len();
    // The design matrix of z-scores, built for the SVD (which takes it) and built again for
    // the residuals, rather than kept and cloned: one n × p matrix beside the SVD's U instead
    // of three, the same values.
    let design = || {
        let mut x = DMatrix::<f64>::zeros(n, p);
        for (k, &j) in used.iter().enumerate() {
            let z = standardise(&inputs[j]).expect("a varying input");
            x.column_mut(k).copy_from_slice(&z);
        }
        x
    };
    let b = DVector::from_vec(zy.clone());
    let svd = design().svd(true, true);
    let beta = if used.is_empty() {
        DVector::zeros(0)
    } else {
        svd.solve(&b, 1e-12).ok()?
    };
    let resid = &b - &design() * &beta;
    let ss_res = resid.norm_squared();
    let ss_tot = zy.iter().map(|v| v * v).sum::<f64>();
    let mut coef = vec![f64::NAN; inputs.len()];
    let mut se = vec![f64::NAN; inputs.len()];
    for (k, &j) in used.iter().enumerate() {
        coef[j] = beta[k];
    }
    if p > 0 {
        let (u, vt) = (svd.u.as_ref()?, svd.v_t.as_ref()?);
        let sv = &svd.singular_values;
        // The directions the solve drops (σ ≤ 1e-12, its tolerance) leave their coefficients undetermined.
        let kept: Vec<usize> = (0..sv.len()).filter(|&k| sv[k] > 1e-12).collect();
        let mut meat = DMatrix::<f64>::zeros(kept.len(), kept.len());
        for i in 0..n {
            let h: f64 = kept.iter().map(|&k| u[(i, k)] * u[(i, k)]).sum();
            let w = (resid[i] / (1.0 - h).max(1e-12)).powi(2);
            for (a, &ka) in kept.iter().enumerate() {
                let ua = u[(i, ka)] * w;
                for (c, &kc) in kept.iter().enumerate() {
                    meat[(a, c)] += ua * u[(i, kc)];
                }
            }
        }
        for (k, &j) in used.iter().enumerate() {
            // Coefficient k = Σ_a V[k, a] (Uᵀb)_a / σ_a: its variance the quadratic form of
            // g_a = V[k, a]/σ_a with the meat.
            let g: Vec<f64> = kept.iter().map(|&a| vt[(a, k)] / sv[a]).collect();
            let mut var = 0.0;
            for a in 0..kept.len() {
                for c in 0..kept.len() {
                    var += g[a] * meat[(a, c)] * g[c];
                }
            }
            let dropped = (0..sv.len())
                .filter(|a| !kept.contains(a))
                .any(|a| vt[(a, k)].abs() > 1e-9);
            se[j] = if dropped {
                f64::INFINITY
            } else {
                var.max(0.0).sqrt()
            };
        }
    }
    Some(SrcFit {
        coef,
        se,
        r2: 1.0 - ss_res / ss_tot,
    })
}

/// The 95 % Fisher-z interval of Spearman's ρ from n pairs (module notes); NaN for n ≤ 3 or an
/// undefined ρ. |ρ| = 1 gives [ρ, ρ].
pub fn spearman_interval(rho: f64, n: usize) -> (f64, f64) {
    if !rho.is_finite() || n <= 3 {
        return (f64::NAN, f64::NAN);
    }
    let z = rho.clamp(-1.0, 1.0).atanh();
    let half = two_sided_z(LEVEL) * (1.06 / (n as f64 - 3.0)).sqrt();
    ((z - half).tanh(), (z + half).tanh())
}

/// One input's sensitivity measures for one output.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    pub input: String,
    pub spearman: f64,
    /// 95 % interval of ρ ([`spearman_interval`]).
    pub spearman_ci: (f64, f64),
    pub src: f64,
    /// 95 % interval of SRC: ± 1.96 HC3 standard errors.
    pub src_ci: (f64, f64),
    /// 1 = largest effect (tornado order).
    pub rank: usize,
}

/// Whether a 95 % interval holds 0 (an undefined one does not count).
pub fn covers_zero(ci: (f64, f64)) -> bool {
    ci.0 <= 0.0 && 0.0 <= ci.1
}

impl Sensitivity {
    /// Neither measure's interval excludes 0 (those that are defined): at this number of runs
    /// the input's effect is not distinguishable from noise.
    pub fn is_noise(&self) -> bool {
        is_noise(self.src_ci, self.spearman_ci)
    }
}

/// [`Sensitivity::is_noise`] from the two intervals: every defined one covers 0 (and at least
/// one is defined).
pub fn is_noise(src_ci: (f64, f64), spearman_ci: (f64, f64)) -> bool {
    let defined: Vec<(f64, f64)> = [src_ci, spearman_ci]
        .into_iter()
        .filter(|c| c.0.is_finite() || c.1.is_finite())
        .collect();
    !defined.is_empty()
        && defined.into_iter().all(|c| {
            let lo = if c.0.is_nan() { f64::NEG_INFINITY } else { c.0 };
            let hi = if c.1.is_nan() { f64::INFINITY } else { c.1 };
            covers_zero((lo, hi))
        })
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
    let fit = src_with_se(inputs, y).unwrap_or(SrcFit {
        coef: vec![f64::NAN; inputs.len()],
        se: vec![f64::NAN; inputs.len()],
        r2: f64::NAN,
    });
    let z = two_sided_z(LEVEL);
    let n = y.len();
    // The output's ranks, once for every input.
    let y_ranks = ranks(y);
    let mut rows: Vec<Sensitivity> = names
        .iter()
        .zip(input_ranks)
        .zip(fit.coef.iter().zip(&fit.se))
        .map(|((name, x_ranks), (c, se))| {
            let rho = pearson(x_ranks, &y_ranks);
            Sensitivity {
                input: name.clone(),
                spearman: rho,
                spearman_ci: spearman_interval(rho, n),
                src: *c,
                src_ci: if c.is_finite() {
                    (c - z * se, c + z * se)
                } else {
                    (f64::NAN, f64::NAN)
                },
                rank: 0,
            }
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
    (rows, fit.r2)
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
