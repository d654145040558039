//! The study-level analysis behind the new tables, computed from the run records: interval
//! columns of every per-time statistic, position and heading statistics over time, the
//! per-study summary, convergence in N, and sensitivities. It sees names and numbers only
//! (a [`View`]), so tests can feed it synthetic records.

use super::circular::{circular_stats, sorted_abs_wrapped};
use super::estimate::{heading_unit, Estimate, Sample, Statistic, LEVEL};
use super::normal::two_sided_z;
use super::order::{interval_values, percentile_ranks, upper_tolerance_bound_sorted, RankInterval};
use super::percentile_sorted;
use super::position::{growth_rate, position_stats, PositionStats};
use super::sensitivity;
use crate::simulate::RunRecord;
use std::collections::HashMap;

/// What the analysis needs to know of a study.
#[derive(Debug, Clone)]
pub struct View {
    pub metric_names: Vec<String>,
    /// The system's per-run summary columns (`runs.parquet`), in order.
    pub summary_names: Vec<String>,
    pub times_s: Vec<f64>,
    pub settling_window_s: f64,
    /// Sampled inputs: (config path with unit, index into `RunRecord::drawn`).
    pub inputs: Vec<(String, usize)>,
}

impl View {
    pub fn of(study: &crate::config::Study) -> View {
        View {
            metric_names: study
                .system
                .metric_names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            summary_names: study.system.summary_names(),
            times_s: study.output_times_s(),
            settling_window_s: study.settling_window_s,
            inputs: study
                .sampled_params()
                .iter()
                .map(|p| (p.path.clone(), p.id))
                .collect(),
        }
    }
}

/// North/east metrics of one horizontal position error. `label` is the radial metric's
/// name (`position_error_nmi`, `ishlinsky_position_error_nmi`).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionPair {
    pub label: String,
    pub north: usize,
    pub east: usize,
}

/// Pairs `…north…_nmi`/`…east…_nmi` and `…latitude…_nmi`/`…longitude…_nmi` metrics.
pub fn position_pairs(metric_names: &[String]) -> Vec<PositionPair> {
    let mut out = Vec::new();
    for (i, name) in metric_names.iter().enumerate() {
        if !name.ends_with("_nmi") {
            continue;
        }
        for (n, e, radial) in [
            ("_north", "_east", ""),
            ("_latitude", "_longitude", "_position"),
        ] {
            if let Some(pos) = name.find(n) {
                let east = format!("{}{e}{}", &name[..pos], &name[pos + n.len()..]);
                if let Some(j) = metric_names.iter().position(|m| *m == east) {
                    let label = format!("{}{radial}{}", &name[..pos], &name[pos + n.len()..]);
                    out.push(PositionPair {
                        label,
                        north: i,
                        east: j,
                    });
                }
            }
        }
    }
    out
}

fn ok_series(records: &[RunRecord]) -> Vec<&crate::simulate::RunSeries> {
    records
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect()
}

/// Per-run quantities derived from the series, appended to `runs.parquet`: for each position
/// pair the final north and east errors (`…_final_nmi`, unless the system already has that
/// column) and the least-squares growth rate of the radial error after the settling window
/// (`<label without _nmi>_growth_nmi_h`). Values per record, NaN for failed runs.
pub fn derived_per_run(view: &View, records: &[RunRecord]) -> Vec<(String, Vec<f64>)> {
    let mut cols = Vec::new();
    let last = view.times_s.len().saturating_sub(1);
    let first = view
        .times_s
        .iter()
        .position(|t| *t >= view.settling_window_s)
        .unwrap_or(0);
    let t_h: Vec<f64> = view.times_s[first..].iter().map(|t| t / 3600.0).collect();
    let value = |f: &dyn Fn(&crate::simulate::RunSeries) -> f64| -> Vec<f64> {
        records
            .iter()
            .map(|r| r.outcome.as_ref().map(|s| f(s)).unwrap_or(f64::NAN))
            .collect()
    };
    for pair in position_pairs(&view.metric_names) {
        for m in [pair.north, pair.east] {
            let base = &view.metric_names[m];
            let name = format!("{}_final_nmi", base.trim_end_matches("_nmi"));
            if !view.summary_names.contains(&name) && !view.times_s.is_empty() {
                cols.push((name, value(&|s| s.metrics[m][last])));
            }
        }
        if t_h.len() >= 2 {
            let name = format!("{}_growth_nmi_h", pair.label.trim_end_matches("_nmi"));
            cols.push((
                name,
                value(&|s| {
                    let r: Vec<f64> = (first..view.times_s.len())
                        .map(|k| s.metrics[pair.north][k].hypot(s.metrics[pair.east][k]))
                        .collect();
                    growth_rate(&t_h, &r)
                }),
            ));
        }
    }
    cols
}

/// Every per-run quantity: the system's summaries, then the derived ones.
pub fn per_run_columns(view: &View, records: &[RunRecord]) -> Vec<(String, Vec<f64>)> {
    let mut cols: Vec<(String, Vec<f64>)> = view
        .summary_names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let v = records
                .iter()
                .map(|r| r.outcome.as_ref().map(|s| s.summary[j]).unwrap_or(f64::NAN))
                .collect();
            (name.clone(), v)
        })
        .collect();
    cols.extend(derived_per_run(view, records));
    cols
}

/// Interval columns of one `stats.parquet` row (same order of rows).
#[derive(Debug, Clone, PartialEq)]
pub struct CiRow {
    pub t_s: f64,
    pub metric: String,
    pub n: usize,
    pub mean_se: f64,
    pub mean_lo: f64,
    pub mean_hi: f64,
    /// 95 % order-statistic intervals of p05, p50, p95, p99.
    pub pct_lo: [f64; 4],
    pub pct_hi: [f64; 4],
    /// Wilks 95 %/95 % upper tolerance bound of the value and of its magnitude.
    pub tol95_95: f64,
    pub abs_tol95_95: f64,
}

pub const CI_PERCENTILES: [f64; 4] = [0.05, 0.50, 0.95, 0.99];

/// Intervals for every (time, metric) of `stats.parquet`. The order-statistic ranks depend only
/// on n, so they are computed once per n.
pub fn ci_over_runs(view: &View, records: &[RunRecord]) -> Vec<CiRow> {
    let ok = ok_series(records);
    let z = two_sided_z(LEVEL);
    let mut ranks: HashMap<usize, [RankInterval; 4]> = HashMap::new();
    let mut rows = Vec::with_capacity(view.times_s.len() * view.metric_names.len());
    let mut v = Vec::with_capacity(ok.len());
    let mut a = Vec::with_capacity(ok.len());
    for (k, &t_s) in view.times_s.iter().enumerate() {
        for (m, metric) in view.metric_names.iter().enumerate() {
            v.clear();
            v.extend(ok.iter().map(|s| s.metrics[m][k]).filter(|x| x.is_finite()));
            v.sort_unstable_by(f64::total_cmp);
            a.clear();
            a.extend(v.iter().map(|x| x.abs()));
            a.sort_unstable_by(f64::total_cmp);
            let n = v.len();
            let r = ranks
                .entry(n)
                .or_insert_with(|| CI_PERCENTILES.map(|p| percentile_ranks(n, p, LEVEL)));
            let (mut pct_lo, mut pct_hi) = ([f64::NAN; 4], [f64::NAN; 4]);
            for i in 0..4 {
                if n > 0 {
                    (pct_lo[i], pct_hi[i]) = interval_values(&v, r[i]);
                }
            }
            let (mean, se) = if n > 1 {
                let nf = n as f64;
                let mean = v.iter().sum::<f64>() / nf;
                let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nf - 1.0);
                (mean, (var / nf).sqrt())
            } else {
                (f64::NAN, f64::NAN)
            };
            rows.push(CiRow {
                t_s,
                metric: metric.clone(),
                n,
                mean_se: se,
                mean_lo: mean - z * se,
                mean_hi: mean + z * se,
                pct_lo,
                pct_hi,
                tol95_95: upper_tolerance_bound_sorted(&v, 0.95, 0.95),
                abs_tol95_95: upper_tolerance_bound_sorted(&a, 0.95, 0.95),
            });
        }
    }
    rows
}

/// One (time, position pair) row of `position_stats.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionRow {
    pub t_s: f64,
    pub label: String,
    pub n: usize,
    pub stats: Option<PositionStats>,
}

/// Position statistics of (north, east) over the good runs at time index `k`.
pub fn position_at(
    ok: &[&crate::simulate::RunSeries],
    pair: &PositionPair,
    k: usize,
) -> Option<PositionStats> {
    let (north, east): (Vec<f64>, Vec<f64>) = ok
        .iter()
        .map(|s| (s.metrics[pair.north][k], s.metrics[pair.east][k]))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .unzip();
    position_stats(&north, &east, LEVEL)
}

pub fn position_over_runs(view: &View, records: &[RunRecord]) -> Vec<PositionRow> {
    let ok = ok_series(records);
    let pairs = position_pairs(&view.metric_names);
    // The fitted-normal radii need root finding at every time: spread the times over the
    // thread pool (rows stay in time order).
    use rayon::prelude::*;
    (0..view.times_s.len())
        .into_par_iter()
        .flat_map_iter(|k| {
            let ok = &ok;
            pairs.iter().map(move |pair| {
                let stats = position_at(ok, pair, k);
                PositionRow {
                    t_s: view.times_s[k],
                    label: pair.label.clone(),
                    n: stats.map_or(0, |s| s.n),
                    stats,
                }
            })
        })
        .collect()
}

/// One (time, heading metric) row of `heading_stats.parquet`, in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingRow {
    pub t_s: f64,
    pub metric: String,
    pub n: usize,
    pub circular_mean_deg: Estimate,
    pub circular_std_deg: f64,
    /// Percentiles of |error| (p50, p95, p99) with the p95 interval.
    pub abs_p50_deg: f64,
    pub abs_p95_deg: Estimate,
    pub abs_p99_deg: f64,
    pub abs_tol95_95_deg: f64,
}

pub fn heading_over_runs(view: &View, records: &[RunRecord]) -> Vec<HeadingRow> {
    let ok = ok_series(records);
    let metrics: Vec<(usize, f64)> = view
        .metric_names
        .iter()
        .enumerate()
        .filter_map(|(i, m)| heading_unit(m).map(|(_, f)| (i, f)))
        .collect();
    let z = two_sided_z(LEVEL);
    let mut rows = Vec::new();
    for (k, &t_s) in view.times_s.iter().enumerate() {
        for &(m, to_rad) in &metrics {
            let rad: Vec<f64> = ok
                .iter()
                .map(|s| s.metrics[m][k] * to_rad)
                .filter(|x| x.is_finite())
                .collect();
            let n = rad.len();
            let c = circular_stats(&rad);
            let abs = sorted_abs_wrapped(&rad);
            let d = 180.0 / std::f64::consts::PI;
            let pct = |p: f64| {
                if n > 0 {
                    percentile_sorted(&abs, p) * d
                } else {
                    f64::NAN
                }
            };
            let (lo, hi) = if n > 0 {
                interval_values(&abs, percentile_ranks(n, 0.95, LEVEL))
            } else {
                (f64::NAN, f64::NAN)
            };
            rows.push(HeadingRow {
                t_s,
                metric: view.metric_names[m].clone(),
                n,
                circular_mean_deg: Estimate {
                    n,
                    value: c.mean_rad * d,
                    lo: (c.mean_rad - z * c.mean_se_rad) * d,
                    hi: (c.mean_rad + z * c.mean_se_rad) * d,
                },
                circular_std_deg: c.std_rad * d,
                abs_p50_deg: pct(0.5),
                abs_p95_deg: Estimate {
                    n,
                    value: pct(0.95),
                    lo: lo * d,
                    hi: hi * d,
                },
                abs_p99_deg: pct(0.99),
                abs_tol95_95_deg: upper_tolerance_bound_sorted(&abs, 0.95, 0.95) * d,
            });
        }
    }
    rows
}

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
    let iv = |i: super::position::Interval, k: f64| Estimate {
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
pub fn summary_statistics(name: &str) -> Vec<String> {
    if name.starts_with("pass_") {
        return vec!["pass_probability".into()];
    }
    let mut s: Vec<String> = [
        "mean", "mean_se", "std", "rms", "min", "max", "p05", "p50", "p95", "p99", "tol95_95",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if let Some((unit, _)) = heading_unit(name) {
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
        if unit == "deg" {
            s.extend(["circular_std_arcmin", "abs_p95_arcmin"].map(String::from));
        }
    }
    s
}

fn sample_of(name: &str, values: &[f64]) -> Sample {
    Sample::new(values.iter().copied(), heading_unit(name).map(|(_, f)| f))
}

/// The per-study summary: every per-run quantity's statistics (pass columns as probabilities
/// with Clopper–Pearson intervals), then the position statistics at the final time.
pub fn study_summary(view: &View, records: &[RunRecord]) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for (name, values) in per_run_columns(view, records) {
        let sample = sample_of(&name, &values);
        for stat in summary_statistics(&name) {
            let parsed = Statistic::parse(&stat).expect("summary statistics parse");
            if let Some(estimate) = sample.estimate(&parsed) {
                rows.push(SummaryRow {
                    quantity: name.clone(),
                    t_s: None,
                    statistic: stat,
                    estimate,
                });
            }
        }
    }
    if let Some(k) = view.times_s.len().checked_sub(1) {
        let ok = ok_series(records);
        for pair in position_pairs(&view.metric_names) {
            if let Some(s) = position_at(&ok, &pair, k) {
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
/// mean and p95 of every per-run quantity, pass probabilities, and final-time CEP and R95.
pub fn convergence(view: &View, records: &[RunRecord]) -> Vec<SummaryRow> {
    let ok_idx: Vec<usize> = (0..records.len())
        .filter(|&i| records[i].outcome.is_ok())
        .collect();
    let cols = per_run_columns(view, records);
    let mut rows = Vec::new();
    let last = view.times_s.len().checked_sub(1);
    let pairs = position_pairs(&view.metric_names);
    for n in convergence_counts(ok_idx.len()) {
        let take = &ok_idx[..n];
        for (name, values) in &cols {
            let v: Vec<f64> = take.iter().map(|&i| values[i]).collect();
            let sample = sample_of(name, &v);
            let stats: &[&str] = if name.starts_with("pass_") {
                &["pass_probability"]
            } else {
                &["mean", "p95"]
            };
            for stat in stats {
                let estimate = sample.estimate(&Statistic::parse(stat).unwrap()).unwrap();
                rows.push(SummaryRow {
                    quantity: name.clone(),
                    t_s: None,
                    statistic: stat.to_string(),
                    estimate,
                });
            }
        }
        if let Some(k) = last {
            for pair in &pairs {
                let r: Vec<f64> = take
                    .iter()
                    .filter_map(|&i| records[i].outcome.as_ref().ok())
                    .map(|s| s.metrics[pair.north][k].hypot(s.metrics[pair.east][k]))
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
    pub input: String,
    pub n: usize,
    pub spearman: f64,
    pub src: f64,
    pub r2: f64,
    pub rank: usize,
}

/// Spearman ρ, SRC and R² of every per-run quantity (pass verdicts excepted) on every sampled
/// input, over the good runs where the output is finite; rows in tornado order per output.
pub fn sensitivity_table(view: &View, records: &[RunRecord]) -> Vec<SensitivityRow> {
    let mut rows = Vec::new();
    if view.inputs.is_empty() {
        return rows;
    }
    let names: Vec<String> = view.inputs.iter().map(|(p, _)| p.clone()).collect();
    for (output, values) in per_run_columns(view, records) {
        if output.starts_with("pass_") {
            continue;
        }
        let keep: Vec<usize> = (0..records.len())
            .filter(|&i| {
                values[i].is_finite()
                    && view
                        .inputs
                        .iter()
                        .all(|(_, id)| records[i].drawn.get(*id).is_some_and(|x| x.is_finite()))
            })
            .collect();
        if keep.len() < 3 {
            continue;
        }
        let y: Vec<f64> = keep.iter().map(|&i| values[i]).collect();
        let x: Vec<Vec<f64>> = view
            .inputs
            .iter()
            .map(|(_, id)| keep.iter().map(|&i| records[i].drawn[*id]).collect())
            .collect();
        let (sens, r2) = sensitivity::analyse(&names, &x, &y);
        for s in sens {
            rows.push(SensitivityRow {
                output: output.clone(),
                input: s.input,
                n: keep.len(),
                spearman: s.spearman,
                src: s.src,
                r2,
                rank: s.rank,
            });
        }
    }
    rows
}
