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

/// [`ranks`] doubled: twice each rank, a whole number (ties' average ranks are halves), held in
/// 4 bytes instead of 8 (a study keeps every input's ranks for all its outputs); exact for
/// fewer than 2³¹ values.
pub fn doubled_ranks(values: &[f64]) -> Vec<u32> {
    assert!(
        values.len() < 1 << 31,
        "doubled ranks of 2³¹ values or more"
    );
    ranks(values)
        .into_iter()
        .map(|r| (2.0 * r) as u32)
        .collect()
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

/// Mean and sample standard deviation of input `j` over the `n` rows of `x` (`x(j, i)`), or
/// None when it is constant (no z-scores).
fn mean_and_std(n: usize, column: impl Fn(usize) -> f64) -> Option<(f64, f64)> {
    // A constant column has no z-scores. Its computed mean need not equal its value (the sum
    // rounds), so the deviations' spread would be rounding noise rather than zero: say so first.
    let first = column(0);
    if (0..n).all(|i| column(i) == first) {
        return None;
    }
    let nf = n as f64;
    let m = (0..n).map(&column).sum::<f64>() / nf;
    let s = ((0..n).map(|i| (column(i) - m).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt();
    (s > 0.0 && s.is_finite()).then_some((m, s))
}

/// Standardised regression coefficients of y on the columns of `inputs` (each a column of n
/// values) and R². Least squares on z-scores ([`src_with_se`]); a constant input gets NaN.
/// None if y is constant or n ≤ inputs + 1.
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

/// [`src`] with each coefficient's HC3 standard error (module notes).
pub fn src_with_se(inputs: &[Vec<f64>], y: &[f64]) -> Option<SrcFit> {
    fit(inputs.len(), y, |j, i| inputs[j][i])
}

/// [`src_with_se`] over the rows `rows` of `inputs` (`y[i]` belongs to row `rows[i]`), without
/// copying the columns.
pub fn src_with_se_rows(inputs: &[Vec<f64>], rows: &[usize], y: &[f64]) -> Option<SrcFit> {
    debug_assert_eq!(rows.len(), y.len());
    fit(inputs.len(), y, |j, i| inputs[j][rows[i]])
}

/// The regression of [`src_with_se`] with input j's value at row i given by `x(j, i)`, in two
/// passes over the rows and memory independent of their number (beside y's z-scores):
///
/// 1. The triangular factor R of the design matrix of z-scores X = QR and c = Qᵀz_y, by one
///    Givens rotation per row and column (sequential least squares: W. M. Gentleman, "Least
///    squares computations by Givens transformations without square roots", *J. Inst. Maths
///    Applics* 12, 329–336, 1973). X is never formed: a 10⁶-run study's would be 8 bytes a
///    run and input, and the SVD's U as much again.
/// 2. From the SVD R = U_R Σ Vᵀ (p × p), X = (Q U_R) Σ Vᵀ is X's SVD: the solution
///    β = V Σ⁻¹ U_Rᵀ c over the singular values above 1e-12 (the others' directions are
///    dropped, as a truncated SVD solve drops them), and row i's row of X's U is
///    uᵢ = xᵢ V Σ⁻¹. The second pass takes each row's residual eᵢ = z_y,i − xᵢβ, its leverage
///    hᵢᵢ = |uᵢ|² and the HC3 meat Σᵢ uᵢᵀuᵢ eᵢ²/(1 − hᵢᵢ)²; the covariance is
///    V Σ⁻¹ (meat) Σ⁻¹ Vᵀ.
fn fit(inputs: usize, y: &[f64], x: impl Fn(usize, usize) -> f64) -> Option<SrcFit> {
    let n = y.len();
    if n == 0 {
        return None;
    }
    let (my, sy) = mean_and_std(n, |i| y[i])?;
    let zy: Vec<f64> = y.iter().map(|v| (v - my) / sy).collect();
    // The inputs that vary (a constant one has no z-scores and gets NaN), with their mean and
    // standard deviation.
    let used: Vec<(usize, f64, f64)> = (0..inputs)
        .filter_map(|j| mean_and_std(n, |i| x(j, i)).map(|(m, s)| (j, m, s)))
        .collect();
    if n <= used.len() + 1 {
        return None;
    }
    let p = used.len();
    let row_z = |i: usize, z: &mut [f64]| {
        for (zk, &(j, m, s)) in z.iter_mut().zip(&used) {
            *zk = (x(j, i) - m) / s;
        }
    };
    let ss_tot = zy.iter().map(|v| v * v).sum::<f64>();
    let mut coef = vec![f64::NAN; inputs];
    let mut se = vec![f64::NAN; inputs];
    let mut z = vec![0.0; p];
    if p == 0 {
        // Nothing to fit: the residuals are z_y, R² = 1 − ss_tot/ss_tot.
        return Some(SrcFit { coef, se, r2: 0.0 });
    }
    // Pass 1: R (row-major, upper triangle) and c = Qᵀ z_y.
    let mut r = vec![0.0; p * p];
    let mut c = vec![0.0; p];
    for (i, &zy_i) in zy.iter().enumerate() {
        row_z(i, &mut z);
        let mut t = zy_i;
        for k in 0..p {
            let a = z[k];
            if a == 0.0 {
                continue;
            }
            let d = r[k * p + k];
            // Both are z-scores or sums of their squares' roots (≤ √n): no overflow.
            let h = (d * d + a * a).sqrt();
            let (cs, sn) = (d / h, a / h);
            r[k * p + k] = h;
            for l in k + 1..p {
                let (rl, zl) = (r[k * p + l], z[l]);
                r[k * p + l] = cs * rl + sn * zl;
                z[l] = cs * zl - sn * rl;
            }
            let ck = c[k];
            c[k] = cs * ck + sn * t;
            t = cs * t - sn * ck;
        }
    }
    let svd = DMatrix::from_row_slice(p, p, &r).svd(true, true);
    let (u_r, vt) = (svd.u.as_ref()?, svd.v_t.as_ref()?);
    let sv = &svd.singular_values;
    // The directions the solve drops (σ ≤ 1e-12) leave their coefficients undetermined.
    let kept: Vec<usize> = (0..p).filter(|&a| sv[a] > 1e-12).collect();
    let c = DVector::from_vec(c);
    let mut beta = vec![0.0; p];
    for &a in &kept {
        let w = u_r.column(a).dot(&c) / sv[a];
        for (k, b) in beta.iter_mut().enumerate() {
            *b += vt[(a, k)] * w;
        }
    }
    // V Σ⁻¹ over the kept directions, row-major (k, a): uᵢ = xᵢ · this.
    let q = kept.len();
    let v_over_s: Vec<f64> = (0..p)
        .flat_map(|k| kept.iter().map(move |&a| (k, a)))
        .map(|(k, a)| vt[(a, k)] / sv[a])
        .collect();
    // Pass 2: residuals, leverages and the HC3 meat (its upper triangle, then mirrored).
    let mut meat = vec![0.0; q * q];
    let mut u = vec![0.0; q];
    let mut ss_res = 0.0;
    for (i, &zy_i) in zy.iter().enumerate() {
        row_z(i, &mut z);
        let fitted: f64 = z.iter().zip(&beta).map(|(a, b)| a * b).sum();
        let e = zy_i - fitted;
        ss_res += e * e;
        u.iter_mut().for_each(|v| *v = 0.0);
        for (k, zk) in z.iter().enumerate() {
            for (ua, va) in u.iter_mut().zip(&v_over_s[k * q..(k + 1) * q]) {
                *ua += zk * va;
            }
        }
        let h: f64 = u.iter().map(|v| v * v).sum();
        let w = (e / (1.0 - h).max(1e-12)).powi(2);
        for a in 0..q {
            let ua = u[a] * w;
            for b in a..q {
                meat[a * q + b] += ua * u[b];
            }
        }
    }
    for a in 0..q {
        for b in 0..a {
            meat[a * q + b] = meat[b * q + a];
        }
    }
    for (k, &(j, _, _)) in used.iter().enumerate() {
        coef[j] = beta[k];
        // Coefficient k = Σ_a V[k, a] (U_Rᵀc)_a / σ_a: its variance the quadratic form of
        // g_a = V[k, a]/σ_a with the meat.
        let g = &v_over_s[k * q..(k + 1) * q];
        let mut var = 0.0;
        for a in 0..q {
            for b in 0..q {
                var += g[a] * meat[a * q + b] * g[b];
            }
        }
        let dropped = (0..p)
            .filter(|a| !kept.contains(a))
            .any(|a| vt[(a, k)].abs() > 1e-9);
        se[j] = if dropped {
            f64::INFINITY
        } else {
            var.max(0.0).sqrt()
        };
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
    let input_ranks: Vec<Vec<u32>> = inputs.iter().map(|x| doubled_ranks(x)).collect();
    analyse_ranked(names, inputs, &input_ranks, y)
}

/// [`analyse`] given each input's [`doubled_ranks`] (a study ranks its inputs once for all
/// outputs that every run gave).
pub fn analyse_ranked(
    names: &[String],
    inputs: &[Vec<f64>],
    input_doubled_ranks: &[Vec<u32>],
    y: &[f64],
) -> (Vec<Sensitivity>, f64) {
    let y_ranks = ranks(y);
    // Each input's ranks again in f64, one input at a time (halving is exact).
    let mut x_ranks = Vec::with_capacity(y.len());
    let rhos = input_doubled_ranks
        .iter()
        .map(|d| {
            x_ranks.clear();
            x_ranks.extend(d.iter().map(|&d| 0.5 * f64::from(d)));
            pearson(&x_ranks, &y_ranks)
        })
        .collect();
    tornado(names, src_with_se(inputs, y), rhos, y.len())
}

/// [`analyse`] over the rows `rows` of `inputs` (`y[i]` belongs to row `rows[i]`: an output
/// some runs did not give), reading the inputs in place; each input is ranked over those rows
/// in turn, so memory is two columns of them, not a copy of every input and its ranks.
pub fn analyse_rows(
    names: &[String],
    inputs: &[Vec<f64>],
    rows: &[usize],
    y: &[f64],
) -> (Vec<Sensitivity>, f64) {
    let y_ranks = ranks(y);
    let rhos = inputs
        .iter()
        .map(|x| {
            let column: Vec<f64> = rows.iter().map(|&i| x[i]).collect();
            pearson(&ranks(&column), &y_ranks)
        })
        .collect();
    tornado(names, src_with_se_rows(inputs, rows, y), rhos, y.len())
}

/// The rows of [`analyse`] from the regression and each input's Spearman ρ over `n` runs.
fn tornado(
    names: &[String],
    fit: Option<SrcFit>,
    rhos: Vec<f64>,
    n: usize,
) -> (Vec<Sensitivity>, f64) {
    let fit = fit.unwrap_or(SrcFit {
        coef: vec![f64::NAN; names.len()],
        se: vec![f64::NAN; names.len()],
        r2: f64::NAN,
    });
    let z = two_sided_z(LEVEL);
    let mut rows: Vec<Sensitivity> = names
        .iter()
        .zip(rhos)
        .zip(fit.coef.iter().zip(&fit.se))
        .map(|((name, rho), (c, se))| Sensitivity {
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
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The regression as textbook dense algebra: the n × p design matrix of z-scores, its
    /// SVD with U, the truncated solve, residuals, leverages and the HC3 sandwich formed
    /// whole. The oracle the streaming two-pass fit must reproduce.
    fn dense_fit(inputs: &[Vec<f64>], y: &[f64]) -> SrcFit {
        let n = y.len();
        let z = |v: &[f64]| {
            let (m, s) = mean_and_std(v.len(), |i| v[i])?;
            Some(v.iter().map(|x| (x - m) / s).collect::<Vec<f64>>())
        };
        let zy = DVector::from_vec(z(y).unwrap());
        let used: Vec<usize> = (0..inputs.len())
            .filter(|&j| z(&inputs[j]).is_some())
            .collect();
        let p = used.len();
        let mut x = DMatrix::<f64>::zeros(n, p);
        for (k, &j) in used.iter().enumerate() {
            x.column_mut(k).copy_from_slice(&z(&inputs[j]).unwrap());
        }
        let svd = x.clone().svd(true, true);
        let beta = svd.solve(&zy, 1e-12).unwrap();
        let e = &zy - &x * &beta;
        let (u, vt, sv) = (svd.u.unwrap(), svd.v_t.unwrap(), svd.singular_values);
        let kept: Vec<usize> = (0..p).filter(|&a| sv[a] > 1e-12).collect();
        let uk = DMatrix::from_fn(n, kept.len(), |i, a| u[(i, kept[a])]);
        let w = DVector::from_fn(n, |i, _| {
            let h = uk.row(i).norm_squared();
            (e[i] / (1.0 - h)).powi(2)
        });
        let meat = uk.transpose() * DMatrix::from_diagonal(&w) * &uk;
        let g = DMatrix::from_fn(p, kept.len(), |k, a| vt[(kept[a], k)] / sv[kept[a]]);
        let cov = &g * meat * g.transpose();
        let mut coef = vec![f64::NAN; inputs.len()];
        let mut se = vec![f64::NAN; inputs.len()];
        for (k, &j) in used.iter().enumerate() {
            coef[j] = beta[k];
            let dropped = (0..p)
                .filter(|a| !kept.contains(a))
                .any(|a| vt[(a, k)].abs() > 1e-9);
            se[j] = if dropped {
                f64::INFINITY
            } else {
                cov[(k, k)].sqrt()
            };
        }
        SrcFit {
            coef,
            se,
            r2: 1.0 - e.norm_squared() / zy.norm_squared(),
        }
    }

    /// A sample of `n` runs: three independent inputs, one constant, one the sum of the first
    /// two (collinear), and an output linear in them with noise whose spread grows with x₀
    /// (heteroskedastic, where HC3 differs from the textbook covariance).
    fn sample(n: usize, collinear: bool) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut inputs = vec![Vec::new(); if collinear { 5 } else { 4 }];
        let mut y = Vec::new();
        for _ in 0..n {
            let x: [f64; 3] = [
                rng.random(),
                rng.random::<f64>() * 3.0,
                rng.random::<f64>() - 0.5,
            ];
            inputs[0].push(x[0]);
            inputs[1].push(x[1]);
            inputs[2].push(x[2]);
            inputs[3].push(2.5);
            if collinear {
                inputs[4].push(x[0] + x[1]);
            }
            let noise: f64 = rng.random::<f64>() - 0.5;
            y.push(2.0 * x[0] - 0.7 * x[1] + 0.1 * x[2] + (0.2 + x[0]) * noise);
        }
        (inputs, y)
    }

    fn assert_close(a: &SrcFit, b: &SrcFit, rel: f64) {
        let close = |x: f64, y: f64| {
            (x.is_nan() && y.is_nan()) || x == y || (x - y).abs() <= rel * x.abs().max(y.abs())
        };
        for (x, y) in a.coef.iter().zip(&b.coef).chain(a.se.iter().zip(&b.se)) {
            assert!(close(*x, *y), "{a:?}\n{b:?}");
        }
        assert!(close(a.r2, b.r2), "{a:?}\n{b:?}");
    }

    #[test]
    fn two_pass_givens_fit_equals_the_dense_svd_and_hc3_sandwich() {
        let (inputs, y) = sample(3000, false);
        let (streamed, dense) = (src_with_se(&inputs, &y).unwrap(), dense_fit(&inputs, &y));
        assert_close(&streamed, &dense, 1e-10);
        // The constant input has no coefficient; the others are determined.
        assert!(streamed.coef[3].is_nan() && streamed.se[3].is_nan());
        assert!(streamed.se[..3].iter().all(|s| s.is_finite() && *s > 0.0));
    }

    #[test]
    fn two_pass_givens_fit_drops_a_collinear_direction_as_the_dense_svd_does() {
        let (inputs, y) = sample(2000, true);
        let (streamed, dense) = (src_with_se(&inputs, &y).unwrap(), dense_fit(&inputs, &y));
        assert_close(&streamed, &dense, 1e-8);
        // x₀, x₁ and x₀ + x₁ span two directions: their coefficients are not determined.
        for j in [0, 1, 4] {
            assert_eq!(streamed.se[j], f64::INFINITY, "{streamed:?}");
        }
        assert!(streamed.se[2].is_finite());
    }

    #[test]
    fn analyse_over_rows_equals_analyse_of_the_copied_rows() {
        let (inputs, y_all) = sample(500, false);
        let names: Vec<String> = (0..inputs.len()).map(|j| format!("x{j}")).collect();
        let rows: Vec<usize> = (0..500).filter(|i| i % 7 != 3).collect();
        let y: Vec<f64> = rows.iter().map(|&i| y_all[i]).collect();
        let copied: Vec<Vec<f64>> = inputs
            .iter()
            .map(|x| rows.iter().map(|&i| x[i]).collect())
            .collect();
        // Compared as text: the constant input's NaNs are equal there, and `{:?}` of an f64
        // is the shortest text that reads back to its bits.
        assert_eq!(
            format!("{:?}", analyse_rows(&names, &inputs, &rows, &y)),
            format!("{:?}", analyse(&names, &copied, &y))
        );
    }

    #[test]
    fn ties_get_average_ranks() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(doubled_ranks(&[3.0, 1.0, 3.0, 2.0]), vec![7, 2, 7, 4]);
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
