//! The per-study tables from a study's runs ([`StudyData`]): `summary.parquet` (every per-run quantity's
//! statistics with intervals, pass probabilities, final-time position statistics),
//! `convergence.parquet` (key statistics over the first N runs) and `sensitivity.parquet`.

use super::{per_run_column, per_run_ids, StudyData, StudyView, TimeSlices};
use crate::record::{MetricId, Role, Unit};
use crate::sampling::dist::Dist;
use crate::stats::estimate::{Estimate, Sample, Statistic};
use crate::stats::position::{self, PositionStats};
use crate::stats::sensitivity;
use rayon::prelude::*;

/// Position statistics by name, as `summary.parquet` and the checks call them.
pub const POSITION_STATISTICS: [&str; 13] = [
    "cep",
    "cep_normal",
    "r95",
    "r95_normal",
    "drms",
    "drms_normal",
    "two_drms",
    "two_drms_normal",
    "ellipse_major_1sigma",
    "ellipse_minor_1sigma",
    "ellipse_orientation_deg",
    "mean_north",
    "mean_east",
];

pub fn position_value(s: &PositionStats, name: &str) -> Option<Estimate> {
    let n = s.n;
    let point = |value| Estimate {
        n,
        value,
        lo: f64::NAN,
        hi: f64::NAN,
    };
    let iv = |i: position::Interval, k: f64| Estimate {
        n,
        value: k * i.value,
        lo: k * i.lo,
        hi: k * i.hi,
    };
    Some(match name {
        "cep" => iv(s.cep, 1.0),
        "r95" => iv(s.r95, 1.0),
        "drms" => iv(s.drms, 1.0),
        "two_drms" => iv(s.drms, 2.0),
        "cep_normal" => point(s.cep_normal),
        "r95_normal" => point(s.r95_normal),
        "drms_normal" => point(s.drms_normal),
        "two_drms_normal" => point(2.0 * s.drms_normal),
        "ellipse_major_1sigma" => point(s.ellipse.major_1sigma),
        "ellipse_minor_1sigma" => point(s.ellipse.minor_1sigma),
        "ellipse_orientation_deg" => point(s.ellipse.orientation_deg),
        "mean_north" => point(s.fit.mean_north),
        "mean_east" => point(s.fit.mean_east),
        _ => return None,
    })
}

/// One row of `summary.parquet` / `convergence.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    pub quantity: String,
    /// Output time for statistics of a per-time metric; None for per-run quantities.
    pub t_s: Option<f64>,
    pub statistic: String,
    pub estimate: Estimate,
}

/// Statistics `summary.parquet` gives a per-run quantity.
pub fn summary_statistics(id: &MetricId) -> Vec<String> {
    if id.role == Role::PassFlag {
        return vec!["pass_probability".into()];
    }
    let mut s: Vec<String> = [
        "mean", "mean_se", "std", "rms", "min", "max", "p05", "p50", "p95", "p99", "tol95_95",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if id.role == Role::AngleError && id.unit.rad_per_unit().is_some() {
        s.extend(
            [
                "circular_mean",
                "circular_std",
                "abs_p50",
                "abs_p95",
                "abs_p99",
                "abs_tol95_95",
            ]
            .map(String::from),
        );
        if id.unit == Unit::Deg {
            s.extend(["circular_std_arcmin", "abs_p95_arcmin"].map(String::from));
        }
    }
    s
}

fn sample_of(id: &MetricId, values: &[f64]) -> Sample {
    Sample::new(values.iter().copied(), id.angle_error_rad_per_unit())
}

/// The per-study summary: every per-run quantity's statistics (pass columns as probabilities
/// with Clopper–Pearson intervals), then the position statistics at the final time (from
/// `slices`, which must hold the final time).
pub fn study_summary(view: &StudyView, data: &StudyData, slices: &TimeSlices) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for (j, id) in per_run_ids(view).into_iter().enumerate() {
        let sample = sample_of(&id, &per_run_column(data, j));
        for stat in summary_statistics(&id) {
            let parsed = Statistic::parse(&stat).expect("summary statistics parse");
            if let Some(estimate) = sample.estimate(&parsed) {
                rows.push(SummaryRow {
                    quantity: id.name.clone(),
                    t_s: None,
                    statistic: stat,
                    estimate,
                });
            }
        }
    }
    if let Some(k) = view.times_s.len().checked_sub(1) {
        for pair in view.position_pairs() {
            if let Some(s) = slices.position_at(&pair, k) {
                for stat in POSITION_STATISTICS {
                    rows.push(SummaryRow {
                        quantity: pair.label.clone(),
                        t_s: Some(view.times_s[k]),
                        statistic: stat.to_string(),
                        estimate: position_value(&s, stat).expect("known statistic"),
                    });
                }
            }
        }
    }
    rows
}

/// Run counts of the convergence table: 100, 200, 500, 1000, … below `n`, then `n`.
pub fn convergence_counts(n: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut decade = 100;
    'outer: loop {
        for m in [1, 2, 5] {
            let c = m * decade;
            if c >= n {
                break 'outer;
            }
            out.push(c);
        }
        decade *= 10;
    }
    if n > 0 {
        out.push(n);
    }
    out
}

/// Key statistics over the first N good runs (run order is random order) for growing N: the
/// mean and p95 of every per-run quantity, pass probabilities, and final-time CEP and R95
/// (from `slices`, which must hold the final time).
pub fn convergence(view: &StudyView, data: &StudyData, slices: &TimeSlices) -> Vec<SummaryRow> {
    let ok_idx = data.ok_rows();
    let counts = convergence_counts(ok_idx.len());
    // Each per-run quantity's rows at every count, one column held at a time; the table lists
    // them count by count.
    let mut per_count: Vec<Vec<SummaryRow>> = vec![Vec::new(); counts.len()];
    for (j, id) in per_run_ids(view).iter().enumerate() {
        let values = per_run_column(data, j);
        for (rows, &n) in per_count.iter_mut().zip(&counts) {
            let v: Vec<f64> = ok_idx[..n].iter().map(|&i| values[i]).collect();
            let sample = sample_of(id, &v);
            let stats: &[&str] = if id.role == Role::PassFlag {
                &["pass_probability"]
            } else {
                &["mean", "p95"]
            };
            for stat in stats {
                let estimate = sample.estimate(&Statistic::parse(stat).unwrap()).unwrap();
                rows.push(SummaryRow {
                    quantity: id.name.clone(),
                    t_s: None,
                    statistic: stat.to_string(),
                    estimate,
                });
            }
        }
    }
    let mut rows = Vec::new();
    let last = view.times_s.len().checked_sub(1);
    let pairs = view.position_pairs();
    for (quantities, &n) in per_count.into_iter().zip(&counts) {
        rows.extend(quantities);
        if let Some(k) = last {
            for pair in &pairs {
                // The slices hold the good runs in run order: the first n are `take`'s.
                let (Some(north), Some(east)) = (slices.at(pair.north, k), slices.at(pair.east, k))
                else {
                    continue;
                };
                let r: Vec<f64> = north[..n]
                    .iter()
                    .zip(&east[..n])
                    .map(|(a, b)| a.hypot(*b))
                    .collect();
                let sample = Sample::new(r.into_iter(), None);
                for (stat, p) in [("cep", "p50"), ("r95", "p95")] {
                    let mut estimate = sample.estimate(&Statistic::parse(p).unwrap()).unwrap();
                    estimate.n = n;
                    rows.push(SummaryRow {
                        quantity: pair.label.clone(),
                        t_s: Some(view.times_s[k]),
                        statistic: stat.to_string(),
                        estimate,
                    });
                }
            }
        }
    }
    rows
}

/// One (output, input) row of `sensitivity.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityRow {
    pub output: String,
    /// The regressor: the parameter's path, or `sin(path)` / `cos(path)` for a periodic one.
    pub input: String,
    /// The sampled parameter the regressor comes from.
    pub parameter: String,
    /// `None` for a linear input, `Some("sin")` / `Some("cos")` for a periodic one.
    pub transform: Option<&'static str>,
    pub n: usize,
    pub spearman: f64,
    /// 95 % interval of ρ (Fisher z).
    pub spearman_lo: f64,
    pub spearman_hi: f64,
    pub src: f64,
    /// 95 % interval of SRC (± 1.96 HC3 standard errors).
    pub src_lo: f64,
    pub src_hi: f64,
    pub r2: f64,
    pub rank: usize,
    /// Both intervals cover 0: not distinguishable from noise at this number of runs.
    pub noise: bool,
}

/// Span (in the parameter's unit) from which a degree-valued input counts as periodic.
pub const PERIODIC_SPAN_DEG: f64 = 90.0;

/// Whether a sampled input is an angle on a large part of the circle, to enter sensitivity
/// as its sine and cosine rather than linearly. The rule: the parameter's unit is degrees
/// (its path ends in `_deg`, the unit suffix every config key carries) and its distribution
/// spans at least [`PERIODIC_SPAN_DEG`]: high − low for a uniform or truncated normal
/// (truncated normal: at most 6σ), 6σ (±3σ) for a normal. `current.set_deg` uniform on
/// 0–360° is periodic; a switch-on azimuth `alpha0_deg` normal with σ = 10° (span 60°) is not.
pub fn is_periodic_input(path: &str, dist: &Dist) -> bool {
    if !path.ends_with("_deg") {
        return false;
    }
    let span = match *dist {
        Dist::Uniform { low, high } => high - low,
        Dist::TruncatedNormal { std, low, high, .. } => (high - low).min(6.0 * std),
        Dist::Normal { std, .. } => 6.0 * std,
        Dist::Fixed { .. } | Dist::Lognormal { .. } => 0.0,
    };
    span >= PERIODIC_SPAN_DEG
}

/// Spearman ρ, SRC and R² of every per-run quantity (pass verdicts and constant outputs
/// excepted: nothing varies to rank) on every sampled input, over the good runs where the
/// output is finite; rows in tornado order per output, each measure with its 95 % interval.
/// Inputs whose path is in `periodic` (see [`is_periodic_input`]) enter the regression as two
/// regressors, sin and cos of the angle in degrees: a linear term in an angle that wraps at
/// 360° would rank a harmless full-circle input by the artefact of where the circle is cut.
pub fn sensitivity_table(
    view: &StudyView,
    data: &StudyData,
    periodic: &[String],
) -> Vec<SensitivityRow> {
    let mut rows = Vec::new();
    if view.inputs.is_empty() {
        return rows;
    }
    // (regressor name, parameter, transform, drawn index).
    type Regressor<'a> = (String, &'a str, Option<&'static str>, usize);
    let mut regressors: Vec<Regressor> = Vec::new();
    for (path, id) in &view.inputs {
        if periodic.contains(path) {
            for t in ["sin", "cos"] {
                regressors.push((format!("{t}({path})"), path, Some(t), *id));
            }
        } else {
            regressors.push((path.clone(), path, None, *id));
        }
    }
    let names: Vec<String> = regressors.iter().map(|r| r.0.clone()).collect();
    let value = |r: &Regressor, x: f64| match r.2 {
        Some("sin") => x.to_radians().sin(),
        Some(_) => x.to_radians().cos(),
        None => x,
    };
    let rows_ = &data.rows;
    // The runs whose sampled inputs are all finite, the regressors over them and their ranks,
    // for the outputs all of them gave (the usual case): ranked once rather than per output.
    let all_finite: Vec<usize> = (0..rows_.len())
        .filter(|&i| {
            view.inputs
                .iter()
                .all(|(_, id)| rows_[i].drawn.get(*id).is_some_and(|x| x.is_finite()))
        })
        .collect();
    let x_all: Vec<Vec<f64>> = regressors
        .iter()
        .map(|r| {
            all_finite
                .iter()
                .map(|&i| value(r, rows_[i].drawn[r.3]))
                .collect()
        })
        .collect();
    let x_all_ranks: Vec<Vec<u32>> = x_all
        .iter()
        .map(|x| sensitivity::doubled_ranks(x))
        .collect();
    // Each output's regression is independent of the others': on the thread pool, rows
    // gathered in output order, as many outputs at a time as their working sets allow.
    // Pass verdicts have nothing to rank.
    let outputs: Vec<(usize, MetricId)> = per_run_ids(view)
        .into_iter()
        .enumerate()
        .filter(|(_, id)| id.role != Role::PassFlag)
        .collect();
    let at_once = sensitivity_outputs_at_once(all_finite.len());
    let mut per_output: Vec<Vec<SensitivityRow>> = Vec::with_capacity(outputs.len());
    for group in outputs.chunks(at_once) {
        per_output.extend(
            group
                .par_iter()
                .map(|(j, output)| {
                    let values = per_run_column(data, *j);
                    let mut rows = Vec::new();
                    // The runs whose inputs and this output are all finite, as rows of
                    // `x_all` (positions in `all_finite`).
                    let keep: Vec<usize> = (0..all_finite.len())
                        .filter(|&k| values[all_finite[k]].is_finite())
                        .collect();
                    if keep.len() < 3 {
                        return rows;
                    }
                    let y: Vec<f64> = keep.iter().map(|&k| values[all_finite[k]]).collect();
                    drop(values);
                    if y.iter().all(|v| *v == y[0]) {
                        return rows;
                    }
                    let (sens, r2) = if keep.len() == all_finite.len() {
                        sensitivity::analyse_ranked(&names, &x_all, &x_all_ranks, &y)
                    } else {
                        sensitivity::analyse_rows(&names, &x_all, &keep, &y)
                    };
                    for s in sens {
                        let r = regressors
                            .iter()
                            .find(|r| r.0 == s.input)
                            .expect("a regressor");
                        rows.push(SensitivityRow {
                            noise: s.is_noise(),
                            output: output.name.clone(),
                            parameter: r.1.to_string(),
                            transform: r.2,
                            input: s.input,
                            n: keep.len(),
                            spearman: s.spearman,
                            spearman_lo: s.spearman_ci.0,
                            spearman_hi: s.spearman_ci.1,
                            src: s.src,
                            src_lo: s.src_ci.0,
                            src_hi: s.src_ci.1,
                            r2,
                            rank: s.rank,
                        });
                    }
                    rows
                })
                .collect::<Vec<_>>(),
        );
    }
    rows.extend(per_output.into_iter().flatten());
    rows
}

/// An output's regression's working set per run ([`sensitivity_outputs_at_once`]).
pub const SENSITIVITY_BYTES_PER_RUN_AND_OUTPUT: f64 = 80.0;

/// Bytes the outputs' regressions computed at once may hold (beyond the inputs and their
/// ranks, which they share).
const SENSITIVITY_WORKING_BYTES: f64 = 256e6;

/// How many outputs' regressions run at once over `runs` runs: one
/// per thread while their working sets fit in `SENSITIVITY_WORKING_BYTES` (256 MB), fewer beyond
/// (at least one). An output's working set is about `10 · 8` bytes a run whatever the number
/// of regressors (`stats::sensitivity::src_with_se` never forms the design matrix): the
/// output's column, its z-scores, the rows kept, and its ranks with their sort (an input's
/// column and ranks as well where some runs did not give the output). The rows do not
/// depend on it.
pub fn sensitivity_outputs_at_once(runs: usize) -> usize {
    let per_output = runs as f64 * SENSITIVITY_BYTES_PER_RUN_AND_OUTPUT;
    let fit = (SENSITIVITY_WORKING_BYTES / per_output.max(1.0)).floor() as usize;
    fit.clamp(1, rayon::current_num_threads().max(1))
}

/// One (output, input) row of `sobol_indices.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolRow {
    pub output: String,
    pub input: String,
    /// Base points used (those whose A, B and A_B⁽ⁱ⁾ runs all gave a finite output).
    pub n: usize,
    pub first_order: f64,
    pub total: f64,
}

/// First-order and total Sobol indices of every per-run quantity (pass verdicts excepted) on
/// every sampled input, from a Saltelli design of base `n` over the view's `d` inputs (runs in
/// blocks A, B, A_B⁽¹⁾ … A_B⁽ᵈ⁾). Estimators: `stats::sobol::sobol_from_outputs`.
pub fn sobol_table(view: &StudyView, data: &StudyData, n: usize) -> Vec<SobolRow> {
    let d = view.inputs.len();
    let mut rows = Vec::new();
    if d == 0 || n == 0 || data.runs() != n * (d + 2) {
        return rows;
    }
    for (j, output) in per_run_ids(view).into_iter().enumerate() {
        if output.role == Role::PassFlag {
            continue;
        }
        let values = per_run_column(data, j);
        let block = |b: usize| &values[b * n..(b + 1) * n];
        let keep: Vec<usize> = (0..n)
            .filter(|&j| (0..d + 2).all(|b| block(b)[j].is_finite()))
            .collect();
        if keep.len() < 4 {
            continue;
        }
        let pick = |b: usize| keep.iter().map(|&j| block(b)[j]).collect::<Vec<f64>>();
        let fab: Vec<Vec<f64>> = (0..d).map(|i| pick(2 + i)).collect();
        let s = crate::stats::sobol::sobol_from_outputs(&pick(0), &pick(1), &fab);
        for (i, (path, _)) in view.inputs.iter().enumerate() {
            rows.push(SobolRow {
                output: output.name.clone(),
                input: path.clone(),
                n: keep.len(),
                first_order: s.first_order[i],
                total: s.total[i],
            });
        }
    }
    rows
}
