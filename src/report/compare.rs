//! `gyromc compare A B`: per per-run quantity present in both results, the difference B − A of
//! the means and of the p95, and the two-sample Kolmogorov–Smirnov test.
//!
//! **Design.** Run i of a study draws every parameter from the stream (seed, path, i), so two
//! studies with the same seed and the same run indices share their random inputs run by run:
//! their runs are *paired*. Then the differences d_i = b_i − a_i over the runs that succeeded
//! in both carry the comparison: mean d̄ ± z s_d/√n, and the p95 difference from a percentile
//! bootstrap that resamples whole pairs. Otherwise (different seeds or run sets) the samples
//! are independent: Welch, SE = √(s_A²/n_A + s_B²/n_B), and a bootstrap that resamples each
//! side on its own. Bootstraps use 1 000 resamples from a fixed-seed ChaCha8 stream, so the
//! table is reproducible. Fewer than two values (pairs) give no interval ("—").
//!
//! **Pass flags** (`pass_*`) are compared as proportions, never by percentiles or KS
//! ([`super::compare_proportions`]): Newcombe intervals of p_B − p_A, McNemar's exact test
//! when paired, Fisher's otherwise.
//!
//! **Many quantities at once.** Each row carries a test (KS for a numeric quantity, the exact
//! test for a pass flag); with m tests, about 0.05 m of them fall below 0.05 by sampling error
//! alone, so the p-values are also given Holm-adjusted over the m tests
//! ([`crate::stats::multiplicity::holm`]), and the table says how many were tested.
//!
//! **Over time**: the p95 envelope of every metric and the CEP of every position, B − A at
//! each common output time ([`super::compare_times`]).
//!
//! Two results of different systems, or without a per-run quantity in common, are not
//! comparable: [`ReportError::Incomparable`]. Both directories must be complete (a
//! `manifest.json` and every table), as for `report`.

use super::compare_proportions::{compare_flag_pairs, compare_flags, ProportionComparison};
use super::compare_times::{time_differences, TimeDiff};
use super::doc::{interval, num, opt, to_markdown, Block};
use super::load::{f64s, strs, ReportError, Results};
use crate::record::Role;
use crate::stats::estimate::LEVEL;
use crate::stats::ks::ks_two_sample;
use crate::stats::multiplicity::{holm, tests_counted};
use crate::stats::normal::two_sided_z;
use crate::stats::percentile_sorted;
use polars::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Bootstrap resamples of the p95 difference.
pub const RESAMPLES: usize = 1000;

/// How the two samples were compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// Run i of A and run i of B drew the same random inputs: paired differences.
    Paired,
    /// Independent samples: Welch interval, per-side bootstrap.
    Unpaired,
}

impl Design {
    pub fn name(self) -> &'static str {
        match self {
            Design::Paired => "paired",
            Design::Unpaired => "unpaired",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub quantity: String,
    pub design: Design,
    pub n_a: usize,
    pub n_b: usize,
    /// Pairs used (both runs succeeded); 0 when unpaired.
    pub n_pairs: usize,
    pub mean_a: f64,
    pub mean_b: f64,
    /// B − A, with its interval (NaN bounds when there is none).
    pub diff_mean: (f64, f64, f64),
    pub p95_a: f64,
    pub p95_b: f64,
    pub diff_p95: (f64, f64, f64),
    pub ks_d: f64,
    pub ks_p: f64,
    /// `ks_p` Holm-adjusted over every test of the comparison (the raw p until
    /// [`compare_dirs`] adjusts it).
    pub ks_p_holm: f64,
}

pub struct CompareResult {
    pub a: PathBuf,
    pub b: PathBuf,
    pub design: Design,
    /// Why this design: the seeds and run sets the manifests show.
    pub design_reason: String,
    /// The numeric per-run quantities.
    pub rows: Vec<Comparison>,
    /// The pass flags, compared as proportions.
    pub proportions: Vec<ProportionComparison>,
    /// Per-time differences of the p95 envelopes and CEPs.
    pub times: Vec<TimeDiff>,
    /// Tests the Holm adjustment counted (KS and exact tests with a p-value).
    pub tests: usize,
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() < 2 {
        f64::NAN
    } else {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    };
    (m, var)
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    s
}

fn p95(sorted: &[f64]) -> f64 {
    if sorted.is_empty() {
        f64::NAN
    } else {
        percentile_sorted(sorted, 0.95)
    }
}

/// The central 95 % of a bootstrap distribution; NaN when there is none.
fn boot_interval(mut boot: Vec<f64>) -> (f64, f64) {
    if boot.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    boot.sort_unstable_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - LEVEL);
    (
        percentile_sorted(&boot, tail),
        percentile_sorted(&boot, 1.0 - tail),
    )
}

/// The KS test of two sorted samples, except when both take one and the same value (a
/// distance run of 0 on a vessel at rest): then D = 0 and no test (NaN p), which the Holm
/// adjustment does not count.
fn ks_or_nothing(sa: &[f64], sb: &[f64]) -> (f64, f64) {
    let one_value = |s: &[f64]| s.first().is_some_and(|f| Some(f) == s.last());
    if one_value(sa) && one_value(sb) && sa[0] == sb[0] {
        return (0.0, f64::NAN);
    }
    ks_two_sample(sa, sb)
}

/// Compares two independent samples of one quantity (B − A): Welch interval of the mean
/// difference, per-side bootstrap of the p95 difference. `seed` keys the bootstrap stream.
pub fn compare_samples(quantity: &str, a: &[f64], b: &[f64], seed: u64) -> Comparison {
    let (sa, sb) = (sorted(a), sorted(b));
    let z = two_sided_z(LEVEL);
    let (ma, va) = mean_var(&sa);
    let (mb, vb) = mean_var(&sb);
    let se = (va / sa.len() as f64 + vb / sb.len() as f64).sqrt();
    let d = mb - ma;
    let (pa, pb) = (p95(&sa), p95(&sb));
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
    }
    let (blo, bhi) = boot_interval(boot);
    let (ks_d, ks_p) = ks_or_nothing(&sa, &sb);
    Comparison {
        quantity: quantity.to_string(),
        design: Design::Unpaired,
        n_a: sa.len(),
        n_b: sb.len(),
        n_pairs: 0,
        mean_a: ma,
        mean_b: mb,
        diff_mean: (d, d - z * se, d + z * se),
        p95_a: pa,
        p95_b: pb,
        diff_p95: (pb - pa, blo, bhi),
        ks_d,
        ks_p,
        ks_p_holm: ks_p,
    }
}

/// Compares paired samples (B − A): `pairs[i] = (a_i, b_i)` from the same random inputs. The
/// mean difference is d̄ ± z s_d/√n over d_i = b_i − a_i; the p95 difference is bootstrapped by
/// resampling whole pairs. `seed` keys the bootstrap stream.
pub fn compare_paired(quantity: &str, pairs: &[(f64, f64)], seed: u64) -> Comparison {
    let a: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    let b: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    let d: Vec<f64> = pairs.iter().map(|p| p.1 - p.0).collect();
    let (sa, sb) = (sorted(&a), sorted(&b));
    let z = two_sided_z(LEVEL);
    let (ma, mb) = (mean_var(&sa).0, mean_var(&sb).0);
    let (md, vd) = mean_var(&d);
    let se = (vd / d.len() as f64).sqrt();
    let (pa, pb) = (p95(&sa), p95(&sb));
    let n = pairs.len();
    let mut boot = Vec::with_capacity(RESAMPLES);
    if n > 1 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut ra = vec![0.0; n];
        let mut rb = vec![0.0; n];
        for _ in 0..RESAMPLES {
            for k in 0..n {
                let j = rng.random_range(0..n);
                ra[k] = pairs[j].0;
                rb[k] = pairs[j].1;
            }
            ra.sort_unstable_by(f64::total_cmp);
            rb.sort_unstable_by(f64::total_cmp);
            boot.push(percentile_sorted(&rb, 0.95) - percentile_sorted(&ra, 0.95));
        }
    }
    let (blo, bhi) = boot_interval(boot);
    let (ks_d, ks_p) = ks_or_nothing(&sa, &sb);
    Comparison {
        quantity: quantity.to_string(),
        design: Design::Paired,
        n_a: n,
        n_b: n,
        n_pairs: n,
        mean_a: ma,
        mean_b: mb,
        diff_mean: (md, md - z * se, md + z * se),
        p95_a: pa,
        p95_b: pb,
        diff_p95: (pb - pa, blo, bhi),
        ks_d,
        ks_p,
        ks_p_holm: ks_p,
    }
}

/// A per-run quantity's values by run index: `None` for a failed run or a missing value.
fn by_run(r: &Results, name: &str) -> Vec<(u32, Option<f64>)> {
    let runs = f64s(&r.runs, "run");
    let status = strs(&r.runs, "status");
    f64s(&r.runs, name)
        .into_iter()
        .zip(runs)
        .zip(status)
        .filter_map(|((v, run), s)| {
            let run = run? as u32;
            Some((run, v.filter(|x| x.is_finite() && s == "ok")))
        })
        .collect()
}

fn system_name(r: &Results) -> String {
    r.manifest["resolved_config"]["system"]["system"]
        .as_str()
        .unwrap_or("?")
        .to_string()
}

fn run_indices(r: &Results) -> Vec<u32> {
    let mut v: Vec<u32> = f64s(&r.runs, "run")
        .into_iter()
        .flatten()
        .map(|x| x as u32)
        .collect();
    v.sort_unstable();
    v
}

/// Paired when the manifests show the same seed and the tables the same run indices.
fn design_of(ra: &Results, rb: &Results) -> (Design, String) {
    let seed = |r: &Results| r.manifest["seed"].as_u64();
    let (sa, sb) = (seed(ra), seed(rb));
    let (ia, ib) = (run_indices(ra), run_indices(rb));
    match (sa, sb) {
        (Some(x), Some(y)) if x == y && ia == ib => (
            Design::Paired,
            format!(
                "paired: both studies have seed {x} and runs 0…{}, so run i of A and run i of B drew the same random inputs for every parameter path they share; intervals are those of the differences b_i − a_i over the runs that succeeded in both",
                ia.len().saturating_sub(1)
            ),
        ),
        (Some(x), Some(y)) if x != y => (
            Design::Unpaired,
            format!("unpaired: seeds differ ({x} and {y}), so the samples are independent; Welch interval of the mean difference, per-side bootstrap of the p95 difference"),
        ),
        _ => (
            Design::Unpaired,
            format!("unpaired: the run indices differ ({} and {} runs), so runs cannot be matched; Welch interval of the mean difference, per-side bootstrap of the p95 difference", ia.len(), ib.len()),
        ),
    }
}

pub fn compare_dirs(a: &Path, b: &Path) -> Result<CompareResult, ReportError> {
    let ra = Results::load(a)?;
    let rb = Results::load(b)?;
    // A sweep's tables hold every cell's runs: pooled, they would compare a mixture.
    for (dir, r) in [(a, &ra), (b, &rb)] {
        if !r.manifest["sweep"].is_null() {
            return Err(ReportError::Incomparable(format!(
                "{} holds a sweep of {} cells; compare compares two single studies (run the cell to compare as a study of its own, or read the sweep's cell_differences.parquet)",
                dir.display(),
                r.manifest["sweep"]["cells"].as_array().map_or(0, |c| c.len())
            )));
        }
    }
    let (sys_a, sys_b) = (system_name(&ra), system_name(&rb));
    if sys_a != sys_b {
        return Err(ReportError::Incomparable(format!(
            "{} is a {sys_a} study and {} a {sys_b} study; compare needs two studies of one system",
            a.display(),
            b.display()
        )));
    }
    let names: Vec<String> = ra
        .quantities
        .per_run
        .iter()
        .filter(|q| rb.quantities.per_run.iter().any(|p| p.name == q.name))
        .filter(|q| ra.runs.column(&q.name).is_ok() && rb.runs.column(&q.name).is_ok())
        .map(|q| q.name.clone())
        .collect();
    if names.is_empty() {
        return Err(ReportError::Incomparable(format!(
            "{} and {} have no per-run quantity in common",
            a.display(),
            b.display()
        )));
    }
    let (design, design_reason) = design_of(&ra, &rb);
    let is_flag = |name: &String| {
        ra.quantities
            .per_run
            .iter()
            .any(|q| &q.name == name && q.role == Role::PassFlag)
    };
    let (flags, names): (Vec<String>, Vec<String>) = names.into_iter().partition(is_flag);
    let mut proportions: Vec<ProportionComparison> = flags
        .iter()
        .filter_map(|name| {
            let (va, vb) = (by_run(&ra, name), by_run(&rb, name));
            let pass = |x: f64| x != 0.0;
            match design {
                Design::Paired => {
                    let pairs: Vec<(bool, bool)> = va
                        .iter()
                        .filter_map(|(run, x)| {
                            let y = vb.iter().find(|(r, _)| r == run)?.1?;
                            Some((pass((*x)?), pass(y)))
                        })
                        .collect();
                    compare_flag_pairs(name, &pairs)
                }
                Design::Unpaired => {
                    let f = |v: &[(u32, Option<f64>)]| {
                        v.iter().filter_map(|p| p.1.map(pass)).collect::<Vec<_>>()
                    };
                    compare_flags(name, &f(&va), &f(&vb))
                }
            }
        })
        .collect();
    let mut rows: Vec<Comparison> = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let (va, vb) = (by_run(&ra, name), by_run(&rb, name));
            match design {
                Design::Paired => {
                    let pairs: Vec<(f64, f64)> = va
                        .iter()
                        .filter_map(|(run, x)| {
                            let y = vb.iter().find(|(r, _)| r == run)?.1?;
                            Some(((*x)?, y))
                        })
                        .collect();
                    compare_paired(name, &pairs, i as u64)
                }
                Design::Unpaired => {
                    let f =
                        |v: &[(u32, Option<f64>)]| v.iter().filter_map(|p| p.1).collect::<Vec<_>>();
                    compare_samples(name, &f(&va), &f(&vb), i as u64)
                }
            }
        })
        .collect();
    // Holm over every test of the comparison: the KS tests of the numeric quantities and the
    // exact tests of the pass flags.
    let raw: Vec<f64> = rows
        .iter()
        .map(|c| c.ks_p)
        .chain(proportions.iter().map(|c| c.p_value))
        .collect();
    let adjusted = holm(&raw);
    for (c, p) in rows.iter_mut().zip(&adjusted) {
        c.ks_p_holm = *p;
    }
    for (c, p) in proportions.iter_mut().zip(&adjusted[rows.len()..]) {
        c.p_adjusted = *p;
    }
    Ok(CompareResult {
        a: a.to_path_buf(),
        b: b.to_path_buf(),
        design,
        design_reason,
        rows,
        proportions,
        times: time_differences(&ra, &rb),
        tests: tests_counted(&raw),
    })
}

/// An interval's bounds for a table cell: "—" when there is none.
fn finite(x: f64) -> Option<f64> {
    Some(x).filter(|v| v.is_finite())
}

impl CompareResult {
    pub fn blocks(&self) -> Vec<Block> {
        let n_label = match self.design {
            Design::Paired => "pairs",
            Design::Unpaired => "n A / n B",
        };
        let header = [
            "quantity",
            n_label,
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
            "KS p (Holm)",
        ];
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|c| {
                vec![
                    format!("`{}`", c.quantity),
                    match c.design {
                        Design::Paired => c.n_pairs.to_string(),
                        Design::Unpaired => format!("{} / {}", c.n_a, c.n_b),
                    },
                    num(c.mean_a),
                    num(c.mean_b),
                    num(c.diff_mean.0),
                    interval(finite(c.diff_mean.1), finite(c.diff_mean.2)),
                    num(c.p95_a),
                    num(c.p95_b),
                    num(c.diff_p95.0),
                    interval(finite(c.diff_p95.1), finite(c.diff_p95.2)),
                    num(c.ks_d),
                    opt(finite(c.ks_p)),
                    opt(finite(c.ks_p_holm)),
                ]
            })
            .collect();
        let mut blocks = vec![
            Block::Heading(1, "gyromc compare".into()),
            Block::Paragraph(format!("A = `{}`, B = `{}`. Differences are B − A over the runs that succeeded; an interval excluding 0, or an adjusted p below 0.05, marks a difference larger than sampling error. \"—\": too few runs for an interval, or (KS p) a quantity that takes one and the same value in both studies, so nothing to test.", self.a.display(), self.b.display())),
            Block::Paragraph(format!("Design: {}.", self.design_reason)),
        ];
        if self.tests > 1 {
            blocks.push(Block::Paragraph(format!(
                "**{} quantities tested at once** ({} KS tests, {} tests of pass probabilities): with no difference at all, each still falls below p = 0.05 one time in twenty, so the p-values are also shown adjusted by Holm's step-down method (Holm 1979), which keeps the chance of flagging any unchanged quantity at 5 %. Read the adjusted p.",
                self.tests,
                self.rows.iter().filter(|c| c.ks_p.is_finite()).count(),
                self.proportions.len(),
            )));
        }
        if !rows.is_empty() {
            blocks.push(Block::Table {
                header: header.iter().map(|s| s.to_string()).collect(),
                rows,
            });
        }
        blocks.extend(self.proportion_blocks());
        blocks.extend(super::compare_times::blocks(&self.times));
        blocks
    }

    /// The pass flags' table: proportions with Wilson intervals, the Newcombe interval of the
    /// difference and the exact test.
    fn proportion_blocks(&self) -> Vec<Block> {
        if self.proportions.is_empty() {
            return Vec::new();
        }
        let paired = self.design == Design::Paired;
        let method = if paired {
            "Newcombe's interval for paired proportions (method 10 of Newcombe 1998, \"Improved confidence intervals for the difference between binomial proportions based on paired data\") and McNemar's exact test on the discordant pairs (runs that pass in one study and fail in the other)"
        } else {
            "Newcombe's hybrid score interval (method 10 of Newcombe 1998, \"Interval estimation for the difference between independent proportions\") and Fisher's exact test"
        };
        let header: Vec<String> = [
            "quantity",
            if paired { "pairs" } else { "n A / n B" },
            "P(pass) A [95 % Wilson]",
            "P(pass) B [95 % Wilson]",
            "Δ (B − A)",
            "95 % CI (Newcombe)",
            if paired {
                "test (B only / A only)"
            } else {
                "test"
            },
            "p",
            "p (Holm)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let rows = self
            .proportions
            .iter()
            .map(|c| {
                vec![
                    format!("`{}`", c.quantity),
                    if c.paired {
                        c.n_a.to_string()
                    } else {
                        format!("{} / {}", c.n_a, c.n_b)
                    },
                    format!(
                        "{} {}",
                        num(c.p_a()),
                        interval(Some(c.ci_a.0), Some(c.ci_a.1))
                    ),
                    format!(
                        "{} {}",
                        num(c.p_b()),
                        interval(Some(c.ci_b.0), Some(c.ci_b.1))
                    ),
                    num(c.diff.0),
                    interval(Some(c.diff.1), Some(c.diff.2)),
                    if c.paired {
                        format!("{} ({} / {})", c.test_name(), c.b_only, c.a_only)
                    } else {
                        c.test_name().to_string()
                    },
                    num(c.p_value),
                    num(c.p_adjusted),
                ]
            })
            .collect();
        vec![
            Block::Heading(2, "Pass probabilities".into()),
            Block::Paragraph(format!("Pass flags compared as proportions (a percentile or a KS test of a pass/fail column says nothing): the fraction of runs that pass, with its Wilson interval, and the difference with {method}.")),
            Block::Table { header, rows },
        ]
    }

    pub fn markdown(&self) -> String {
        to_markdown(&self.blocks())
    }

    /// compare.parquet: one row per quantity, the numeric quantities (`kind` "numeric", test
    /// KS) then the pass flags (`kind` "proportion": means are pass probabilities, `diff_mean`
    /// the difference with its Newcombe interval, no p95 or KS).
    pub fn frame(&self) -> PolarsResult<DataFrame> {
        let (nr, np) = (self.rows.len(), self.proportions.len());
        let both = |g: &dyn Fn(&Comparison) -> f64, h: &dyn Fn(&ProportionComparison) -> f64| {
            self.rows
                .iter()
                .map(|c| finite(g(c)))
                .chain(self.proportions.iter().map(|c| finite(h(c))))
                .collect::<Vec<Option<f64>>>()
        };
        let numeric = |g: &dyn Fn(&Comparison) -> f64| both(g, &|_| f64::NAN);
        let count = |g: &dyn Fn(&Comparison) -> usize, h: &dyn Fn(&ProportionComparison) -> u64| {
            self.rows
                .iter()
                .map(|c| g(c) as u32)
                .chain(self.proportions.iter().map(|c| h(c) as u32))
                .collect::<Vec<u32>>()
        };
        let text = |g: &dyn Fn(&Comparison) -> String,
                    h: &dyn Fn(&ProportionComparison) -> String| {
            self.rows
                .iter()
                .map(g)
                .chain(self.proportions.iter().map(h))
                .collect::<Vec<String>>()
        };
        let passes = |h: &dyn Fn(&ProportionComparison) -> u64| {
            std::iter::repeat_n(None, nr)
                .chain(self.proportions.iter().map(|c| Some(h(c) as u32)))
                .collect::<Vec<Option<u32>>>()
        };
        let pairs = |c: &ProportionComparison| if c.paired { c.n_a } else { 0 };
        DataFrame::new(
            nr + np,
            vec![
                Column::new(
                    "quantity".into(),
                    text(&|c| c.quantity.clone(), &|c| c.quantity.clone()),
                ),
                Column::new(
                    "kind".into(),
                    text(&|_| "numeric".into(), &|_| "proportion".into()),
                ),
                Column::new(
                    "design".into(),
                    text(&|c| c.design.name().into(), &|_| self.design.name().into()),
                ),
                Column::new("n_a".into(), count(&|c| c.n_a, &|c| c.n_a)),
                Column::new("n_b".into(), count(&|c| c.n_b, &|c| c.n_b)),
                Column::new("n_pairs".into(), count(&|c| c.n_pairs, &pairs)),
                Column::new("passes_a".into(), passes(&|c| c.passes_a)),
                Column::new("passes_b".into(), passes(&|c| c.passes_b)),
                Column::new("mean_a".into(), both(&|c| c.mean_a, &|c| c.p_a())),
                Column::new("mean_a_lo".into(), both(&|_| f64::NAN, &|c| c.ci_a.0)),
                Column::new("mean_a_hi".into(), both(&|_| f64::NAN, &|c| c.ci_a.1)),
                Column::new("mean_b".into(), both(&|c| c.mean_b, &|c| c.p_b())),
                Column::new("mean_b_lo".into(), both(&|_| f64::NAN, &|c| c.ci_b.0)),
                Column::new("mean_b_hi".into(), both(&|_| f64::NAN, &|c| c.ci_b.1)),
                Column::new("diff_mean".into(), both(&|c| c.diff_mean.0, &|c| c.diff.0)),
                Column::new(
                    "diff_mean_lo".into(),
                    both(&|c| c.diff_mean.1, &|c| c.diff.1),
                ),
                Column::new(
                    "diff_mean_hi".into(),
                    both(&|c| c.diff_mean.2, &|c| c.diff.2),
                ),
                Column::new("p95_a".into(), numeric(&|c| c.p95_a)),
                Column::new("p95_b".into(), numeric(&|c| c.p95_b)),
                Column::new("diff_p95".into(), numeric(&|c| c.diff_p95.0)),
                Column::new("diff_p95_lo".into(), numeric(&|c| c.diff_p95.1)),
                Column::new("diff_p95_hi".into(), numeric(&|c| c.diff_p95.2)),
                Column::new("ks_d".into(), numeric(&|c| c.ks_d)),
                Column::new("ks_p".into(), numeric(&|c| c.ks_p)),
                Column::new(
                    "test".into(),
                    text(&|_| "KS".into(), &|c| c.test_name().into()),
                ),
                Column::new("p_value".into(), both(&|c| c.ks_p, &|c| c.p_value)),
                Column::new("p_holm".into(), both(&|c| c.ks_p_holm, &|c| c.p_adjusted)),
            ],
        )
    }

    /// compare.md, compare.parquet and compare_times.parquet into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), ReportError> {
        // Like a run's --out: a new or empty directory or a gyromc one, never another
        // program's files.
        crate::output::owned::classify(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| ReportError::Bad {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        crate::output::owned::claim(
            dir,
            ["compare.parquet", "compare_times.parquet", "compare.md"],
        )?;
        let path = dir.join("compare.parquet");
        let mut df = self.frame().map_err(|e| ReportError::Bad {
            path: path.clone(),
            message: e.to_string(),
        })?;
        crate::output::write::write_parquet(&path, &mut df, Vec::new())?;
        let path = dir.join("compare_times.parquet");
        let mut df = super::compare_times::frame(&self.times).map_err(|e| ReportError::Bad {
            path: path.clone(),
            message: e.to_string(),
        })?;
        crate::output::write::write_parquet(&path, &mut df, Vec::new())?;
        crate::output::write::write_text(&dir.join("compare.md"), &self.markdown())?;
        Ok(())
    }
}
