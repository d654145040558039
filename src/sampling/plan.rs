//! How a study's random parameters are sampled: plain Monte Carlo (each parameter from its own
//! stream), a Latin hypercube or a scrambled Sobol design over the random parameters, and
//! Gaussian-copula correlation between named parameters. Every value of run i stays a pure
//! function of (seed, parameter path, i, number of runs), so tables are the same for any thread
//! count and any sharding.
//!
//! - **Latin hypercube**: dimension d (one per random parameter) splits (0, 1) into N strata;
//!   run i takes stratum π_d(i) of a permutation drawn from the stream (seed, path, N) and a
//!   uniform position inside it from the run's own stream.
//! - **Sobol**: Owen-scrambled Sobol points (the `sobol_burley` crate: Burley's hash-based
//!   scrambling, random access by point index, so any run range is computed on its own; up to
//!   256 dimensions), dimension d for the d-th random parameter, scrambled by the study seed.
//! - **Correlation**: for a group of parameters with correlation matrix C = L Lᵀ (Cholesky,
//!   nalgebra), the run's uniforms u_k become z = Φ⁻¹(u), y = L z, u'_k = Φ(y_k), and each
//!   parameter takes its own marginal's quantile F_k⁻¹(u'_k): the marginals keep their
//!   distributions, and the normal scores have correlation C (a Gaussian copula).
//!
//! Plain Monte Carlo without correlation draws exactly as before designs existed.

use super::param::Param;
use super::streams::stream_rng;
use crate::stats::normal;
use rand::seq::SliceRandom;
use rand::Rng;
use serde::Serialize;

/// The sampling method of a study (`sampling.method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    #[default]
    MonteCarlo,
    LatinHypercube,
    Sobol,
    /// Saltelli's design for Sobol indices: N base points of matrices A and B (Sobol points of
    /// 2d dimensions) and, for each input i, A with column i from B; N (d + 2) runs in blocks
    /// A, B, A_B⁽¹⁾, …, A_B⁽ᵈ⁾ of N runs each.
    Saltelli,
}

impl Method {
    pub const NAMES: [&'static str; 4] = ["monte_carlo", "latin_hypercube", "sobol", "saltelli"];
    pub const ALL: [Method; 4] = [
        Method::MonteCarlo,
        Method::LatinHypercube,
        Method::Sobol,
        Method::Saltelli,
    ];
}

/// Parameters sampled together through a Gaussian copula.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrelationGroup {
    /// Parameter paths, in the matrix's order.
    pub parameters: Vec<String>,
    pub matrix: Vec<Vec<f64>>,
    /// Lower Cholesky factor of `matrix`, row-major.
    #[serde(skip)]
    pub cholesky: Vec<Vec<f64>>,
    #[serde(skip)]
    ids: Vec<usize>,
}

/// The sampling plan of a study, built once when it is read.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SamplingPlan {
    pub method: Method,
    pub correlations: Vec<CorrelationGroup>,
    /// Runs of the study (the design's size; for Saltelli the base N).
    #[serde(skip)]
    runs: usize,
    /// Random parameters (design dimensions d).
    #[serde(skip)]
    dimensions: usize,
    /// Design dimension of each parameter id (random parameters only).
    #[serde(skip)]
    dimension: Vec<Option<usize>>,
    /// Latin hypercube strata: `strata[d][i]` is run i's stratum in dimension d.
    #[serde(skip)]
    strata: Vec<Vec<u32>>,
    /// (group, position) of each parameter id in a correlation group.
    #[serde(skip)]
    member: Vec<Option<(usize, usize)>>,
    #[serde(skip)]
    seed: u64,
}

/// Lower Cholesky factor of a symmetric positive-definite matrix; None when it is not one.
pub fn cholesky(m: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = m.len();
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i][j]);
    let c = nalgebra::Cholesky::new(a)?;
    let l = c.l();
    Some(
        (0..n)
            .map(|i| (0..n).map(|j| l[(i, j)]).collect())
            .collect(),
    )
}

impl SamplingPlan {
    /// A plan over `params` (the study's registry) for `runs` runs. `groups` are
    /// (paths, matrix) pairs already validated (symmetric, unit diagonal, positive definite,
    /// random parameters).
    pub fn new(
        method: Method,
        groups: Vec<(Vec<String>, Vec<Vec<f64>>)>,
        params: &[Param],
        runs: usize,
        seed: u64,
    ) -> SamplingPlan {
        let mut dimension = vec![None; params.len()];
        let mut d = 0;
        for p in params.iter().filter(|p| p.is_random()) {
            dimension[p.id] = Some(d);
            d += 1;
        }
        let strata = if method == Method::LatinHypercube {
            params
                .iter()
                .filter(|p| p.is_random())
                .map(|p| {
                    let mut perm: Vec<u32> = (0..runs as u32).collect();
                    perm.shuffle(&mut stream_rng(
                        seed,
                        &format!("{}#lhs", p.path),
                        runs as u64,
                    ));
                    perm
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut member = vec![None; params.len()];
        let correlations = groups
            .into_iter()
            .enumerate()
            .map(|(g, (paths, matrix))| {
                let ids: Vec<usize> = paths
                    .iter()
                    .map(|path| {
                        params
                            .iter()
                            .find(|p| p.path == *path)
                            .expect("validated")
                            .id
                    })
                    .collect();
                for (k, id) in ids.iter().enumerate() {
                    member[*id] = Some((g, k));
                }
                CorrelationGroup {
                    cholesky: cholesky(&matrix).expect("validated"),
                    parameters: paths,
                    matrix,
                    ids,
                }
            })
            .collect();
        SamplingPlan {
            method,
            correlations,
            runs,
            dimensions: d,
            dimension,
            strata,
            member,
            seed,
        }
    }

    /// Plain Monte Carlo without correlation: parameters draw from their own distributions.
    pub fn is_plain(&self) -> bool {
        self.method == Method::MonteCarlo && self.correlations.is_empty()
    }

    /// The run's uniform variate of a random parameter, in (0, 1).
    fn uniform(&self, id: usize, path: &str, run: u64) -> f64 {
        let own = || stream_rng(self.seed, path, run).random::<f64>();
        let d = self.dimension.get(id).copied().flatten();
        let u = match (self.method, d) {
            (Method::LatinHypercube, Some(d)) if (run as usize) < self.runs => {
                (self.strata[d][run as usize] as f64 + own()) / self.runs as f64
            }
            (Method::Sobol, Some(d)) if d < sobol_burley::NUM_DIMENSIONS as usize => {
                self.sobol_point(run as u32, d as u32)
            }
            (Method::Saltelli, Some(k)) => {
                // Block b of run r: 0 = A, 1 = B, 2 + i = A with column i from B.
                let n = self.runs.max(1) as u64;
                let (b, j) = ((run / n) as usize, (run % n) as u32);
                let from_b = b == 1 || b == 2 + k;
                let column = if from_b { self.dimensions + k } else { k };
                self.sobol_point(j, column as u32)
            }
            _ => own(),
        };
        u.clamp(1e-16, 1.0 - 1e-16)
    }

    /// Coordinate `d` of scrambled Sobol point `i`, in (0, 1).
    fn sobol_point(&self, i: u32, d: u32) -> f64 {
        let s = sobol_burley::sample(i, d, (self.seed ^ (self.seed >> 32)) as u32);
        // f32 points on a 2⁻²⁴ grid: shift by half a cell so that u is never 0.
        s as f64 + 0.5f64.powi(25)
    }

    /// Saltelli's base N and dimension count d (None for other methods): the study has
    /// N (d + 2) runs.
    pub fn saltelli(&self) -> Option<(usize, usize)> {
        (self.method == Method::Saltelli).then_some((self.runs, self.dimensions))
    }

    /// The value (config units) of a random parameter in `run` under this plan.
    pub fn value(&self, p: &Param, run: u64) -> f64 {
        let u = match self.member.get(p.id).copied().flatten() {
            None => self.uniform(p.id, &p.path, run),
            Some((g, k)) => {
                let group = &self.correlations[g];
                // Normal scores of the group's uniforms (only the first k + 1 enter row k of L).
                let z: Vec<f64> = group.ids[..=k]
                    .iter()
                    .zip(&group.parameters)
                    .map(|(id, path)| normal::quantile(self.uniform(*id, path, run)))
                    .collect();
                let y: f64 = (0..=k).map(|j| group.cholesky[k][j] * z[j]).sum();
                normal::cdf(y).clamp(1e-16, 1.0 - 1e-16)
            }
        };
        p.dist.quantile(u)
    }
}
