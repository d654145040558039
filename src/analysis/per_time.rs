//! Every per-time table in one pass over the good runs' series, a window of output times at a
//! time: `stats.parquet` (n, mean, std, rms, min, max, exact type-7 percentiles), the interval
//! columns of `stats_ci.parquet`, `position_stats.parquet` and `heading_stats.parquet`. Each
//! row sees the same values in the same run order as if every series were held in memory, so
//! the tables are exact; memory is one window ([`WINDOW_BYTES`]) whatever the number of runs.

use super::data::{SeriesStore, Window, WINDOW_BYTES};
use super::View;
use crate::record::PositionPair;
use crate::stats::circular::{circular_stats, sorted_abs_wrapped};
use crate::stats::estimate::{Estimate, LEVEL};
use crate::stats::normal::two_sided_z;
use crate::stats::order::{interval_values, percentile_ranks, upper_tolerance_bound_sorted};
use crate::stats::position::{position_stats, PositionStats};
use crate::stats::{percentile_sorted, SampleStats};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// One row of the long statistics table.
#[derive(Debug, Clone, PartialEq)]
pub struct StatsRow {
    pub t_s: f64,
    pub metric: String,
    pub stats: SampleStats,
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

/// One (time, position pair) row of `position_stats.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionRow {
    pub t_s: f64,
    pub label: String,
    pub n: usize,
    pub stats: Option<PositionStats>,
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

/// Every metric's values over the good runs at a few output times, kept from the pass for the
/// statistics taken at one time (the summary's final position, checks at a time).
#[derive(Debug, Clone, Default)]
pub struct TimeSlices {
    /// time index → per metric, the good runs' values in run order.
    by_time: BTreeMap<usize, Vec<Vec<f64>>>,
}

impl TimeSlices {
    /// Metric m at output time k, if time k was kept.
    pub fn at(&self, m: usize, k: usize) -> Option<&[f64]> {
        self.by_time.get(&k).map(|v| v[m].as_slice())
    }

    /// Position statistics of a pair at time k over the good runs (None: time not kept, or no
    /// run with finite north and east errors).
    pub fn position_at(&self, pair: &PositionPair, k: usize) -> Option<PositionStats> {
        let (north, east) = (self.at(pair.north, k)?, self.at(pair.east, k)?);
        position_of(north, east)
    }
}

/// The per-time tables of a study, rows in time order (then metric or pair order).
#[derive(Debug, Clone, Default)]
pub struct PerTimeTables {
    pub stats: Vec<StatsRow>,
    pub ci: Vec<CiRow>,
    pub position: Vec<PositionRow>,
    pub heading: Vec<HeadingRow>,
    /// The times asked for in [`per_time_tables`]' `keep`.
    pub slices: TimeSlices,
}

/// Computes every per-time table from the series in one pass, keeping the slices of the
/// output times in `keep` (indices; those beyond the grid are ignored).
pub fn per_time_tables(
    view: &View,
    series: &SeriesStore,
    keep: &[usize],
) -> std::io::Result<PerTimeTables> {
    per_time_tables_windowed(view, series, keep, WINDOW_BYTES)
}

/// [`per_time_tables`] reading windows of about `window_bytes` (the tables do not depend on
/// it; tests use small windows to cross many window boundaries).
pub fn per_time_tables_windowed(
    view: &View,
    series: &SeriesStore,
    keep: &[usize],
    window_bytes: usize,
) -> std::io::Result<PerTimeTables> {
    let times = view.times_s.len().min(series.times());
    let step = series.window_times(window_bytes);
    let mut out = PerTimeTables::default();
    let mut buf = Vec::new();
    let pairs = view.position_pairs();
    let headings: Vec<(usize, f64)> = view
        .metrics
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.angle_error_rad_per_unit().map(|f| (i, f)))
        .collect();
    let mut k0 = 0;
    while k0 < times {
        let k1 = (k0 + step).min(times);
        let w = series.read_window(k0, k1, &mut buf)?;
        // Rows of a window computed in parallel over its times, collected in time order.
        let rows: Vec<_> = w
            .ks()
            .into_par_iter()
            .map(|k| time_rows(view, &w, k, &pairs, &headings))
            .collect();
        for (stats, ci, position, heading) in rows {
            out.stats.extend(stats);
            out.ci.extend(ci);
            out.position.extend(position);
            out.heading.extend(heading);
        }
        for &k in keep.iter().filter(|k| w.ks().contains(k)) {
            let per_metric = (0..view.metrics.len())
                .map(|m| w.at(m, k).to_vec())
                .collect();
            out.slices.by_time.insert(k, per_metric);
        }
        k0 = k1;
    }
    Ok(out)
}

type TimeRows = (Vec<StatsRow>, Vec<CiRow>, Vec<PositionRow>, Vec<HeadingRow>);

fn time_rows(
    view: &View,
    w: &Window,
    k: usize,
    pairs: &[PositionPair],
    headings: &[(usize, f64)],
) -> TimeRows {
    let t_s = view.times_s[k];
    let mut buf = Vec::new();
    let mut stats = Vec::with_capacity(view.metrics.len());
    let mut ci = Vec::with_capacity(view.metrics.len());
    for (m, metric) in view.metrics.iter().enumerate() {
        buf.clear();
        buf.extend_from_slice(w.at(m, k));
        stats.push(StatsRow {
            t_s,
            metric: metric.name.clone(),
            stats: SampleStats::of(&mut buf),
        });
        // `buf` is now sorted: its finite values are the interval columns' sorted sample.
        ci.push(ci_row(t_s, &metric.name, &buf));
    }
    let position = pairs
        .iter()
        .map(|pair| {
            let stats = position_of(w.at(pair.north, k), w.at(pair.east, k));
            PositionRow {
                t_s,
                label: pair.label.clone(),
                n: stats.map_or(0, |s| s.n),
                stats,
            }
        })
        .collect();
    let heading = headings
        .iter()
        .map(|&(m, to_rad)| heading_row(t_s, &view.metrics[m].name, w.at(m, k), to_rad))
        .collect();
    (stats, ci, position, heading)
}

/// Position statistics over the runs where both north and east errors are finite.
fn position_of(north: &[f64], east: &[f64]) -> Option<PositionStats> {
    let (n, e): (Vec<f64>, Vec<f64>) = north
        .iter()
        .zip(east)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    position_stats(&n, &e, LEVEL)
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

/// The interval columns of one (time, metric) from its values sorted by `f64::total_cmp`
/// (non-finite values are left out).
fn ci_row(t_s: f64, metric: &str, sorted: &[f64]) -> CiRow {
    let z = two_sided_z(LEVEL);
    let v: Vec<f64> = sorted.iter().copied().filter(|x| x.is_finite()).collect();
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
        t_s,
        metric: metric.to_string(),
        n,
        mean_se: se,
        mean_lo: mean - z * se,
        mean_hi: mean + z * se,
        pct_lo,
        pct_hi,
        tol95_95: upper_tolerance_bound_sorted(&v, 0.95, 0.95),
        abs_tol95_95: upper_tolerance_bound_sorted(&a, 0.95, 0.95),
    }
}

fn heading_row(t_s: f64, metric: &str, values: &[f64], to_rad: f64) -> HeadingRow {
    let z = two_sided_z(LEVEL);
    let rad: Vec<f64> = values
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
        metric: metric.to_string(),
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
}
