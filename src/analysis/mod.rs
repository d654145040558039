//! The study-level analysis of the run records: `stats.parquet` ([`over_runs`]), interval
//! columns of every per-time statistic, position and heading statistics over time (here), the
//! per-study summary, convergence in N and sensitivities ([`summary`]). It sees quantities'
//! identities and numbers only (a [`View`]), so tests can feed it synthetic records; what it
//! computes for a quantity follows from the quantity's [`Role`].

pub mod over_runs;
pub mod summary;

use crate::record::{position_pairs, MetricId, PositionPair, Role, RunRecord, RunSeries, Unit};
use crate::stats::circular::{circular_stats, sorted_abs_wrapped};
use crate::stats::estimate::{Estimate, LEVEL};
use crate::stats::normal::two_sided_z;
use crate::stats::order::{interval_values, percentile_ranks, upper_tolerance_bound_sorted};
use crate::stats::percentile_sorted;
use crate::stats::position::{growth_rate, position_stats, PositionStats};
pub use over_runs::{stats_over_runs, StatsRow};
// The per-study tables live in `summary`; re-exported so callers see one analysis API.
pub use summary::*;

/// What the analysis needs to know of a study.
#[derive(Debug, Clone)]
pub struct View {
    /// The system's per-time metrics, in table order.
    pub metrics: Vec<MetricId>,
    /// The system's per-run summary columns (`runs.parquet`), in order.
    pub summaries: Vec<MetricId>,
    pub times_s: Vec<f64>,
    pub settling_window_s: f64,
    /// Sampled inputs: (config path with unit, index into `RunRecord::drawn`).
    pub inputs: Vec<(String, usize)>,
}

impl View {
    pub fn metric_names(&self) -> Vec<String> {
        self.metrics.iter().map(|m| m.name.clone()).collect()
    }

    /// The horizontal position errors among the metrics.
    pub fn position_pairs(&self) -> Vec<PositionPair> {
        position_pairs(&self.metrics)
    }
}

pub(crate) fn ok_series(records: &[RunRecord]) -> Vec<&RunSeries> {
    records
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect()
}

/// One metric over the good runs, stored time-major (`at(k)` is the runs' values at output
/// time k, contiguous): the per-time statistics read each time's values once, and reading
/// them from the run-major series would miss the cache at every run.
pub(crate) struct ByTime {
    runs: usize,
    data: Vec<f64>,
}

impl ByTime {
    pub(crate) fn new(ok: &[&RunSeries], m: usize, times: usize) -> ByTime {
        let runs = ok.len();
        let mut data = vec![0.0; runs * times];
        // Blocks of runs keep both the reads and the strided writes in cache.
        for (b, block) in ok.chunks(64).enumerate() {
            for k in 0..times {
                for (j, s) in block.iter().enumerate() {
                    data[k * runs + b * 64 + j] = s.metrics[m][k];
                }
            }
        }
        ByTime { runs, data }
    }

    pub(crate) fn at(&self, k: usize) -> &[f64] {
        &self.data[k * self.runs..(k + 1) * self.runs]
    }
}

/// |x| sorted, from x sorted: the negative part reversed merged with the rest, O(n).
fn sorted_abs(sorted: &[f64]) -> Vec<f64> {
    let split = sorted.partition_point(|x| *x < 0.0);
    let (mut i, mut j) = (split, split);
    let mut out = Vec::with_capacity(sorted.len());
    while i > 0 || j < sorted.len() {
        let take_neg = j == sorted.len() || (i > 0 && -sorted[i - 1] <= sorted[j]);
        if take_neg {
            i -= 1;
            out.push(-sorted[i]);
        } else {
            out.push(sorted[j]);
            j += 1;
        }
    }
    out
}

/// Per-run quantities derived from the series, appended to `runs.parquet`: for each position
/// pair the final north and east errors (`…_final_nmi`, unless the system already has that
/// column) and the least-squares growth rate of the radial error after the settling window
/// (`<position without unit>_growth_nmi_h`). Identities only; [`derived_per_run`] has the values.
pub fn derived_ids(view: &View) -> Vec<(MetricId, DerivedKind)> {
    let mut out = Vec::new();
    let summary_names: Vec<&str> = view.summaries.iter().map(|m| m.name.as_str()).collect();
    for pair in view.position_pairs() {
        let final_label = format!(
            "{}_final_{}",
            without_unit(&pair.label, Unit::Nmi),
            Unit::Nmi.symbol()
        );
        for (m, north) in [(pair.north, true), (pair.east, false)] {
            let metric = &view.metrics[m];
            let name = format!(
                "{}_final_{}",
                without_unit(&metric.name, metric.unit),
                metric.unit.symbol()
            );
            if !summary_names.contains(&name.as_str()) && !view.times_s.is_empty() {
                let position = final_label.clone();
                let role = if north {
                    Role::PositionNorth { position }
                } else {
                    Role::PositionEast { position }
                };
                out.push((
                    MetricId::new(name, metric.unit, role),
                    DerivedKind::Final(m),
                ));
            }
        }
        if growth_times(view) >= 2 {
            let name = format!(
                "{}_growth_{}",
                without_unit(&pair.label, Unit::Nmi),
                Unit::NmiPerH.symbol()
            );
            out.push((
                MetricId::new(name, Unit::NmiPerH, Role::Scalar),
                DerivedKind::Growth(pair),
            ));
        }
    }
    out
}

/// How a derived per-run quantity comes from the series.
#[derive(Debug, Clone, PartialEq)]
pub enum DerivedKind {
    /// The final value of metric m.
    Final(usize),
    /// The growth rate of the pair's radial error after the settling window.
    Growth(PositionPair),
}

/// `name` without its `_<unit>` suffix (the name itself when it has none).
fn without_unit(name: &str, unit: Unit) -> &str {
    name.strip_suffix(unit.symbol())
        .and_then(|h| h.strip_suffix('_'))
        .unwrap_or(name)
}

fn first_settled(view: &View) -> usize {
    view.times_s
        .iter()
        .position(|t| *t >= view.settling_window_s)
        .unwrap_or(0)
}

fn growth_times(view: &View) -> usize {
    view.times_s.len() - first_settled(view)
}

/// Values of [`derived_ids`] per record, NaN for failed runs.
pub fn derived_per_run(view: &View, records: &[RunRecord]) -> Vec<(MetricId, Vec<f64>)> {
    let last = view.times_s.len().saturating_sub(1);
    let first = first_settled(view);
    let t_h: Vec<f64> = view.times_s[first..].iter().map(|t| t / 3600.0).collect();
    let value = |f: &dyn Fn(&RunSeries) -> f64| -> Vec<f64> {
        records
            .iter()
            .map(|r| r.outcome.as_ref().map(|s| f(s)).unwrap_or(f64::NAN))
            .collect()
    };
    derived_ids(view)
        .into_iter()
        .map(|(id, kind)| {
            let v = match kind {
                DerivedKind::Final(m) => value(&|s| s.metrics[m][last]),
                DerivedKind::Growth(pair) => value(&|s| {
                    let r: Vec<f64> = (first..view.times_s.len())
                        .map(|k| s.metrics[pair.north][k].hypot(s.metrics[pair.east][k]))
                        .collect();
                    growth_rate(&t_h, &r)
                }),
            };
            (id, v)
        })
        .collect()
}

/// Every per-run quantity's identity: the system's summaries, then the derived ones.
pub fn per_run_ids(view: &View) -> Vec<MetricId> {
    let mut ids = view.summaries.clone();
    ids.extend(derived_ids(view).into_iter().map(|(id, _)| id));
    ids
}

/// Every per-run quantity with its values per record: the system's summaries, then the
/// derived ones (the order of [`per_run_ids`]).
pub fn per_run_columns(view: &View, records: &[RunRecord]) -> Vec<(MetricId, Vec<f64>)> {
    let mut cols: Vec<(MetricId, Vec<f64>)> = view
        .summaries
        .iter()
        .enumerate()
        .map(|(j, id)| {
            let v = records
                .iter()
                .map(|r| r.outcome.as_ref().map(|s| s.summary[j]).unwrap_or(f64::NAN))
                .collect();
            (id.clone(), v)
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
    use rayon::prelude::*;
    let ok = ok_series(records);
    let z = two_sided_z(LEVEL);
    let cols: Vec<ByTime> = (0..view.metrics.len())
        .map(|m| ByTime::new(&ok, m, view.times_s.len()))
        .collect();
    let row = |k: usize, m: usize| {
        let mut v: Vec<f64> = cols[m]
            .at(k)
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        v.sort_unstable_by(f64::total_cmp);
        let a = sorted_abs(&v);
        let n = v.len();
        let (mut pct_lo, mut pct_hi) = ([f64::NAN; 4], [f64::NAN; 4]);
        if n > 0 {
            for (i, p) in CI_PERCENTILES.iter().enumerate() {
                (pct_lo[i], pct_hi[i]) = interval_values(&v, percentile_ranks(n, *p, LEVEL));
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
        CiRow {
            t_s: view.times_s[k],
            metric: view.metrics[m].name.clone(),
            n,
            mean_se: se,
            mean_lo: mean - z * se,
            mean_hi: mean + z * se,
            pct_lo,
            pct_hi,
            tol95_95: upper_tolerance_bound_sorted(&v, 0.95, 0.95),
            abs_tol95_95: upper_tolerance_bound_sorted(&a, 0.95, 0.95),
        }
    };
    (0..view.times_s.len())
        .into_par_iter()
        .flat_map_iter(|k| (0..view.metrics.len()).map(move |m| row(k, m)))
        .collect()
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
pub fn position_at(ok: &[&RunSeries], pair: &PositionPair, k: usize) -> Option<PositionStats> {
    let (north, east): (Vec<f64>, Vec<f64>) = ok
        .iter()
        .map(|s| (s.metrics[pair.north][k], s.metrics[pair.east][k]))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .unzip();
    position_stats(&north, &east, LEVEL)
}

pub fn position_over_runs(view: &View, records: &[RunRecord]) -> Vec<PositionRow> {
    // The fitted-normal radii need root finding at every time: spread the times over the
    // thread pool (rows stay in time order).
    use rayon::prelude::*;
    let ok = ok_series(records);
    let times = view.times_s.len();
    let cols: Vec<(PositionPair, ByTime, ByTime)> = view
        .position_pairs()
        .into_iter()
        .map(|p| {
            let (n, e) = (
                ByTime::new(&ok, p.north, times),
                ByTime::new(&ok, p.east, times),
            );
            (p, n, e)
        })
        .collect();
    (0..times)
        .into_par_iter()
        .flat_map_iter(|k| {
            cols.iter().map(move |(pair, n, e)| {
                let (north, east): (Vec<f64>, Vec<f64>) = n
                    .at(k)
                    .iter()
                    .zip(e.at(k))
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(a, b)| (*a, *b))
                    .unzip();
                let stats = position_stats(&north, &east, LEVEL);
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
        .metrics
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.angle_error_rad_per_unit().map(|f| (i, f)))
        .collect();
    let z = two_sided_z(LEVEL);
    let cols: Vec<ByTime> = metrics
        .iter()
        .map(|(m, _)| ByTime::new(&ok, *m, view.times_s.len()))
        .collect();
    let row = |k: usize, c: usize| {
        let (m, to_rad) = metrics[c];
        let t_s = view.times_s[k];
        {
            let rad: Vec<f64> = cols[c]
                .at(k)
                .iter()
                .map(|x| x * to_rad)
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
            HeadingRow {
                t_s,
                metric: view.metrics[m].name.clone(),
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
            }
        }
    };
    use rayon::prelude::*;
    (0..view.times_s.len())
        .into_par_iter()
        .flat_map_iter(|k| (0..metrics.len()).map(move |c| row(k, c)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorted_abs_merges_both_signs() {
        let v = [-3.0, -1.0, -0.5, 0.0, 0.7, 2.0];
        assert_eq!(sorted_abs(&v), vec![0.0, 0.5, 0.7, 1.0, 2.0, 3.0]);
        assert_eq!(sorted_abs(&[-2.0, -1.0]), vec![1.0, 2.0]);
        assert!(sorted_abs(&[]).is_empty());
    }

    #[test]
    fn by_time_transposes_across_blocks() {
        let series: Vec<RunSeries> = (0..130)
            .map(|i| RunSeries {
                metrics: vec![(0..3).map(|k| (i * 10 + k) as f64).collect()],
                summary: vec![],
            })
            .collect();
        let ok: Vec<&RunSeries> = series.iter().collect();
        let t = ByTime::new(&ok, 0, 3);
        assert_eq!(t.at(2)[129], 1292.0);
        assert_eq!(t.at(1)[64], 641.0);
    }
}
