//! `gyromc compare A B`: per per-run quantity present in both results, the difference of the
//! means (Welch: SE = √(s_A²/n_A + s_B²/n_B), normal interval) and of the p95 (percentile
//! bootstrap, 1 000 resamples from a fixed-seed ChaCha8 stream, so the table is reproducible),
//! and the two-sample Kolmogorov–Smirnov test.

use super::doc::{interval, num, opt, to_markdown, Block};
use super::load::{f64s, read_parquet, strs, summary_rows, ReportError};
use crate::stats::estimate::LEVEL;
use crate::stats::ks::ks_two_sample;
use crate::stats::normal::two_sided_z;
use crate::stats::percentile_sorted;
use polars::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Bootstrap resamples of the p95 difference.
pub const RESAMPLES: usize = 1000;

#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub quantity: String,
    pub n_a: usize,
    pub n_b: usize,
    pub mean_a: f64,
    pub mean_b: f64,
    /// B − A, with its interval.
    pub diff_mean: (f64, f64, f64),
    pub p95_a: f64,
    pub p95_b: f64,
    pub diff_p95: (f64, f64, f64),
    pub ks_d: f64,
    pub ks_p: f64,
}

pub struct CompareResult {
    pub a: PathBuf,
    pub b: PathBuf,
    pub rows: Vec<Comparison>,
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0),
    )
}

/// Compares two samples of one quantity (B − A). `seed` keys the bootstrap stream.
pub fn compare_samples(quantity: &str, a: &[f64], b: &[f64], seed: u64) -> Comparison {
    let mut sa = a.to_vec();
    let mut sb = b.to_vec();
    sa.sort_unstable_by(f64::total_cmp);
    sb.sort_unstable_by(f64::total_cmp);
    let nan = f64::NAN;
    let z = two_sided_z(LEVEL);
    let (ma, va) = mean_var(&sa);
    let (mb, vb) = mean_var(&sb);
    let se = (va / sa.len() as f64 + vb / sb.len() as f64).sqrt();
    let d = mb - ma;
    let (pa, pb) = if sa.is_empty() || sb.is_empty() {
        (nan, nan)
    } else {
        (percentile_sorted(&sa, 0.95), percentile_sorted(&sb, 0.95))
    };
    let mut boot = Vec::with_capacity(RESAMPLES);
    if sa.len() > 1 && sb.len() > 1 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut ra = vec![0.0; sa.len()];
        let mut rb = vec![0.0; sb.len()];
        for _ in 0..RESAMPLES {
            for x in ra.iter_mut() {
                *x = sa[rng.random_range(0..sa.len())];
            }
            for x in rb.iter_mut() {
                *x = sb[rng.random_range(0..sb.len())];
            }
            ra.sort_unstable_by(f64::total_cmp);
            rb.sort_unstable_by(f64::total_cmp);
            boot.push(percentile_sorted(&rb, 0.95) - percentile_sorted(&ra, 0.95));
        }
        boot.sort_unstable_by(f64::total_cmp);
    }
    let tail = 0.5 * (1.0 - LEVEL);
    let (blo, bhi) = if boot.is_empty() {
        (nan, nan)
    } else {
        (
            percentile_sorted(&boot, tail),
            percentile_sorted(&boot, 1.0 - tail),
        )
    };
    let (ks_d, ks_p) = ks_two_sample(&sa, &sb);
    Comparison {
        quantity: quantity.to_string(),
        n_a: sa.len(),
        n_b: sb.len(),
        mean_a: ma,
        mean_b: mb,
        diff_mean: (d, d - z * se, d + z * se),
        p95_a: pa,
        p95_b: pb,
        diff_p95: (pb - pa, blo, bhi),
        ks_d,
        ks_p,
    }
}

/// Per-run quantities of a results directory: the quantities of its summary.parquet that
/// have no time (summaries, verdicts, derived), with their values over the runs that
/// succeeded.
fn per_run(dir: &Path) -> Result<Vec<(String, Vec<f64>)>, ReportError> {
    if !dir.is_dir() {
        return Err(ReportError::NoDir(dir.to_path_buf()));
    }
    let runs = read_parquet(&dir.join("runs.parquet"))?;
    let summary = read_parquet(&dir.join("summary.parquet"))?;
    let status = strs(&runs, "status");
    let mut names: Vec<String> = Vec::new();
    for r in summary_rows(&summary)
        .into_iter()
        .filter(|r| r.t_s.is_none())
    {
        if !names.contains(&r.quantity) {
            names.push(r.quantity);
        }
    }
    Ok(names
        .into_iter()
        .filter(|n| runs.column(n).is_ok())
        .map(|n| {
            let v = f64s(&runs, &n)
                .into_iter()
                .zip(&status)
                .filter(|(_, s)| *s == "ok")
                .filter_map(|(v, _)| v.filter(|x| x.is_finite()))
                .collect();
            (n, v)
        })
        .collect())
}

pub fn compare_dirs(a: &Path, b: &Path) -> Result<CompareResult, ReportError> {
    let qa = per_run(a)?;
    let qb = per_run(b)?;
    let rows = qa
        .iter()
        .enumerate()
        .filter_map(|(i, (name, va))| {
            let (_, vb) = qb.iter().find(|(n, _)| n == name)?;
            Some(compare_samples(name, va, vb, i as u64))
        })
        .collect();
    Ok(CompareResult {
        a: a.to_path_buf(),
        b: b.to_path_buf(),
        rows,
    })
}

impl CompareResult {
    pub fn blocks(&self) -> Vec<Block> {
        let header = [
            "quantity",
            "n A",
            "n B",
            "mean A",
            "mean B",
            "Δ mean (B − A)",
            "95 % CI",
            "p95 A",
            "p95 B",
            "Δ p95",
            "95 % CI (bootstrap)",
            "KS D",
            "KS p",
        ];
        let rows = self
            .rows
            .iter()
            .map(|c| {
                vec![
                    format!("`{}`", c.quantity),
                    c.n_a.to_string(),
                    c.n_b.to_string(),
                    num(c.mean_a),
                    num(c.mean_b),
                    num(c.diff_mean.0),
                    interval(Some(c.diff_mean.1), Some(c.diff_mean.2)),
                    num(c.p95_a),
                    num(c.p95_b),
                    num(c.diff_p95.0),
                    interval(
                        Some(c.diff_p95.1).filter(|x| x.is_finite()),
                        Some(c.diff_p95.2).filter(|x| x.is_finite()),
                    ),
                    num(c.ks_d),
                    opt(Some(c.ks_p)),
                ]
            })
            .collect();
        vec![
            Block::Heading(1, "gyromc compare".into()),
            Block::Paragraph(format!("A = `{}`, B = `{}`. Differences are B − A over the runs that succeeded; an interval excluding 0, or a KS p below 0.05, marks a difference larger than sampling error.", self.a.display(), self.b.display())),
            Block::Table { header: header.iter().map(|s| s.to_string()).collect(), rows },
        ]
    }

    pub fn markdown(&self) -> String {
        to_markdown(&self.blocks())
    }

    pub fn frame(&self) -> PolarsResult<DataFrame> {
        let f = |g: &dyn Fn(&Comparison) -> f64| -> Vec<Option<f64>> {
            self.rows
                .iter()
                .map(|c| Some(g(c)).filter(|v| v.is_finite()))
                .collect()
        };
        DataFrame::new(
            self.rows.len(),
            vec![
                Column::new(
                    "quantity".into(),
                    self.rows
                        .iter()
                        .map(|c| c.quantity.as_str())
                        .collect::<Vec<_>>(),
                ),
                Column::new(
                    "n_a".into(),
                    self.rows.iter().map(|c| c.n_a as u32).collect::<Vec<_>>(),
                ),
                Column::new(
                    "n_b".into(),
                    self.rows.iter().map(|c| c.n_b as u32).collect::<Vec<_>>(),
                ),
                Column::new("mean_a".into(), f(&|c| c.mean_a)),
                Column::new("mean_b".into(), f(&|c| c.mean_b)),
                Column::new("diff_mean".into(), f(&|c| c.diff_mean.0)),
                Column::new("diff_mean_lo".into(), f(&|c| c.diff_mean.1)),
                Column::new("diff_mean_hi".into(), f(&|c| c.diff_mean.2)),
                Column::new("p95_a".into(), f(&|c| c.p95_a)),
                Column::new("p95_b".into(), f(&|c| c.p95_b)),
                Column::new("diff_p95".into(), f(&|c| c.diff_p95.0)),
                Column::new("diff_p95_lo".into(), f(&|c| c.diff_p95.1)),
                Column::new("diff_p95_hi".into(), f(&|c| c.diff_p95.2)),
                Column::new("ks_d".into(), f(&|c| c.ks_d)),
                Column::new("ks_p".into(), f(&|c| c.ks_p)),
            ],
        )
    }

    /// compare.md and compare.parquet into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), ReportError> {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::Bad {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let path = dir.join("compare.parquet");
        let mut df = self.frame().map_err(|e| ReportError::Bad {
            path: path.clone(),
            message: e.to_string(),
        })?;
        crate::output::write::write_parquet(&path, &mut df, Vec::new())?;
        crate::output::write::write_text(&dir.join("compare.md"), &self.markdown())?;
        Ok(())
    }
}
