//! Variance-based (Sobol) sensitivity indices from a Saltelli design: two independent input
//! matrices A and B (N × k) and, for each input i, A with column i taken from B (A_B⁽ⁱ⁾).
//! First order Sᵢ = mean(f(B)(f(A_B⁽ⁱ⁾) − f(A)))/V (Saltelli et al. 2010, eq. (b) of table 2),
//! total STᵢ = mean((f(A) − f(A_B⁽ⁱ⁾))²)/(2V) (Jansen 1999), V the variance of f over A and B.
//!
//! A study with `[sampling] method = "saltelli"` runs this design and writes the indices to
//! `sobol_indices.parquet` (`analysis::sobol_table`); validated on the Ishigami function
//! (`tests/suite/navstats_sensitivity.rs`) and on a linear study (`tests/suite/design_studies.rs`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Debug, Clone, PartialEq)]
pub struct SobolIndices {
    pub first_order: Vec<f64>,
    pub total: Vec<f64>,
}

/// Indices from model outputs on the design: `fa`, `fb` (N each), `fab[i]` (N each).
pub fn sobol_from_outputs(fa: &[f64], fb: &[f64], fab: &[Vec<f64>]) -> SobolIndices {
    let n = fa.len() as f64;
    let all: Vec<f64> = fa.iter().chain(fb).copied().collect();
    let m = all.iter().sum::<f64>() / all.len() as f64;
    let v = all.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (all.len() as f64 - 1.0);
    let mut first_order = Vec::with_capacity(fab.len());
    let mut total = Vec::with_capacity(fab.len());
    for f in fab {
        let s = fb
            .iter()
            .zip(f)
            .zip(fa)
            .map(|((b, ab), a)| b * (ab - a))
            .sum::<f64>()
            / n;
        let t = fa
            .iter()
            .zip(f)
            .map(|(a, ab)| (a - ab).powi(2))
            .sum::<f64>()
            / (2.0 * n);
        first_order.push(s / v);
        total.push(t / v);
    }
    SobolIndices { first_order, total }
}

/// Sobol indices of `model` over k inputs uniform on [0, 1) (the model maps them to its own
/// distributions), with N base samples from a seeded ChaCha8 stream: N (k + 2) evaluations.
pub fn sobol_indices(model: impl Fn(&[f64]) -> f64, k: usize, n: usize, seed: u64) -> SobolIndices {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = || -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| (0..k).map(|_| rng.random::<f64>()).collect())
            .collect()
    };
    let a = draw();
    let b = draw();
    let fa: Vec<f64> = a.iter().map(|x| model(x)).collect();
    let fb: Vec<f64> = b.iter().map(|x| model(x)).collect();
    let fab: Vec<Vec<f64>> = (0..k)
        .map(|i| {
            a.iter()
                .zip(&b)
                .map(|(ra, rb)| {
                    let mut x = ra.clone();
                    x[i] = rb[i];
                    model(&x)
                })
                .collect()
        })
        .collect();
    sobol_from_outputs(&fa, &fb, &fab)
}
