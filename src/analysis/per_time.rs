//! Every per-time table in one pass over the good runs' series, a window of output times at a
//! time: `stats.parquet` (n, mean, std, rms, min, max, exact type-7 percentiles), the interval
//! columns of `stats_ci.parquet`, `position_stats.parquet` and `heading_stats.parquet`. Each
//! row sees the same values in the same run order as if every series were held in memory, so
//! the tables are exact; memory is one window ([`WINDOW_BYTES`]) whatever the number of runs.

use super::data::{SeriesStore, Window, WINDOW_BYTES};
use super::StudyView;
use crate::record::PositionPair;
use crate::stats::circular::{circular_stats, sorted_abs_wrapped, wrap_pi};
use crate::stats::estimate::{Estimate, LEVEL};
use crate::stats::merged::{abs_of_sorted, Merged};
use crate::stats::normal::two_sided_z;
use crate::stats::order::{
    interval_values, percentile_ranks, upper_tolerance_bound_sorted, upper_tolerance_rank,
};
use crate::stats::position::{position_stats, position_stats_sorted, radial, PositionStats};
use crate::stats::{percentile_at, SampleStats};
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
    /// The first [`EXAMPLE_RUNS`] good runs' values at every [`example_stride`]-th output time
    /// (and the last): (time index, per metric the runs' values), for the report to draw a few
    /// individual runs over the envelope.
    pub examples: Vec<(usize, Vec<Vec<f64>>)>,
}

/// How many individual runs `example_runs.parquet` keeps.
pub const EXAMPLE_RUNS: usize = 5;
/// At most this many output times per example run.
pub const EXAMPLE_TIMES: usize = 200;

/// Every how many output times an example run is kept, so that it has at most
/// [`EXAMPLE_TIMES`] (plus the last).
pub fn example_stride(times: usize) -> usize {
    times.div_ceil(EXAMPLE_TIMES).max(1)
}

/// Computes every per-time table from the series in one pass, keeping the slices of the
/// output times in `keep` (indices; those beyond the grid are ignored).
pub fn per_time_tables(
    view: &StudyView,
    series: &SeriesStore,
    keep: &[usize],
) -> std::io::Result<PerTimeTables> {
    per_time_tables_windowed(view, series, keep, window_budget_bytes(series))
}

/// Bytes of a window of the per-time pass: [`WINDOW_BYTES`], or one output time per thread
/// when that is more (a window's times are computed in parallel; fewer times than threads
/// would leave cores idle). Each time computed holds two copies of its values besides (in
/// run order and sorted), so the pass peaks near `window + 2 · threads · time_bytes`.
pub fn window_budget_bytes(series: &SeriesStore) -> usize {
    WINDOW_BYTES.max(rayon::current_num_threads() * series.time_bytes())
}

/// [`per_time_tables`] reading windows of about `window_bytes` (the tables do not depend on
/// it; tests use small windows to cross many window boundaries).
pub fn per_time_tables_windowed(
    view: &StudyView,
    series: &SeriesStore,
    keep: &[usize],
    window_bytes: usize,
) -> std::io::Result<PerTimeTables> {
    let times = view.times_s.len().min(series.times());
    let step = series.window_times(window_bytes);
    let mut out = PerTimeTables::default();
    let mut buf = Vec::new();
    let pairs: Vec<(PositionPair, Option<usize>)> = view
        .position_pairs()
        .into_iter()
        .map(|p| {
            let m = series.radial_metric(p.north, p.east);
            (p, m)
        })
        .collect();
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
        let stride = example_stride(times);
        for k in w.ks().filter(|k| k % stride == 0 || k + 1 == times) {
            let per_metric = (0..view.metrics.len())
                .map(|m| w.column_head(m, k, EXAMPLE_RUNS))
                .collect();
            out.examples.push((k, per_metric));
        }
        for &k in keep.iter().filter(|k| w.ks().contains(k)) {
            let per_metric = (0..view.metrics.len()).map(|m| w.column(m, k)).collect();
            out.slices.by_time.insert(k, per_metric);
        }
        k0 = k1;
    }
    Ok(out)
}

type TimeRows = (Vec<StatsRow>, Vec<CiRow>, Vec<PositionRow>, Vec<HeadingRow>);

fn time_rows(
    view: &StudyView,
    w: &Window,
    k: usize,
    pairs: &[(PositionPair, Option<usize>)],
    headings: &[(usize, f64)],
) -> TimeRows {
    let t_s = view.times_s[k];
    let mut stats = Vec::with_capacity(view.metrics.len());
    let mut ci = Vec::with_capacity(view.metrics.len());
    // Each metric's values in run order and sorted, kept for the position and heading rows
    // (their inputs are metrics).
    let values: Vec<Vec<f64>> = (0..view.metrics.len()).map(|m| w.column(m, k)).collect();
    let mut sorted = Vec::with_capacity(view.metrics.len());
    for (metric, v) in view.metrics.iter().zip(&values) {
        let mut buf = v.clone();
        let (s, squares) = SampleStats::of_with_squares(&mut buf);
        stats.push(StatsRow {
            t_s,
            metric: metric.name.clone(),
            stats: s,
        });
        // `buf` is now sorted: its finite values are the interval columns' sorted sample.
        ci.push(ci_row(t_s, &metric.name, &buf, (s.mean, squares)));
        sorted.push(buf);
    }
    let position = pairs
        .iter()
        .map(|(pair, radial_metric)| {
            let (north, east) = (&values[pair.north], &values[pair.east]);
            let stats = position_of_sorted(north, east, *radial_metric, &values, &sorted);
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
        .map(|&(m, to_rad)| heading_row(t_s, &view.metrics[m].name, &values[m], &sorted[m], to_rad))
        .collect();
    (stats, ci, position, heading)
}

/// Position statistics over the runs where both north and east errors are finite.
fn position_of(north: &[f64], east: &[f64]) -> Option<PositionStats> {
    position_of_sorted(north, east, None, &[], &[])
}

/// [`position_of`] given every metric's values in run order and sorted: when no run is left
/// out and a metric is bit for bit the radial error √(N² + E²) (a system's position error
/// usually is), its sorted values are the radial errors sorted, and need no sort of their own.
/// `radial_metric`: a metric the records showed to be that radial error at every time (see
/// `SeriesStore::radial_metric`), which needs no check here.
fn position_of_sorted(
    north: &[f64],
    east: &[f64],
    radial_metric: Option<usize>,
    values: &[Vec<f64>],
    sorted: &[Vec<f64>],
) -> Option<PositionStats> {
    let all_finite = north.iter().chain(east).all(|x| x.is_finite());
    if !all_finite {
        let (n, e): (Vec<f64>, Vec<f64>) = north
            .iter()
            .zip(east)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (*a, *b))
            .unzip();
        return position_stats(&n, &e, LEVEL);
    }
    let known = radial_metric.filter(|m| *m < values.len());
    match known.or_else(|| values.iter().position(|v| super::is_radial(v, north, east))) {
        Some(m) => position_stats_sorted(north, east, &sorted[m], LEVEL),
        None => {
            let mut r = radial(north, east);
            crate::stats::sort_total(&mut r);
            position_stats_sorted(north, east, &r, LEVEL)
        }
    }
}

/// The finite values of a sample sorted by `f64::total_cmp`: one contiguous run, between the
/// negative NaNs and −∞ below and +∞ and the NaNs above.
fn finite_part(sorted: &[f64]) -> &[f64] {
    let lo = sorted.partition_point(|x| !x.is_finite() && x.is_sign_negative());
    let hi = sorted.partition_point(|x| x.is_finite() || x.is_sign_negative());
    &sorted[lo..hi]
}

/// The interval columns of one (time, metric) from its values sorted by `f64::total_cmp`
/// (non-finite values are left out) and the mean and sum of squared deviations of all of
/// them ([`SampleStats::of_with_squares`]): the finite sample's own when every value is finite.
fn ci_row(t_s: f64, metric: &str, sorted: &[f64], moments: (f64, f64)) -> CiRow {
    let z = two_sided_z(LEVEL);
    let v = finite_part(sorted);
    let n = v.len();
    let (mut pct_lo, mut pct_hi) = ([f64::NAN; 4], [f64::NAN; 4]);
    if n > 0 {
        for (i, p) in CI_PERCENTILES.iter().enumerate() {
            (pct_lo[i], pct_hi[i]) = interval_values(v, percentile_ranks(n, *p, LEVEL));
        }
    }
    let (mean, se) = if n > 1 {
        let nf = n as f64;
        let (mean, squares) = if n == sorted.len() {
            moments
        } else {
            let mean = v.iter().sum::<f64>() / nf;
            (mean, v.iter().map(|x| (x - mean).powi(2)).sum::<f64>())
        };
        let var = squares / (nf - 1.0);
        (mean, (var / nf).sqrt())
    } else {
        (f64::NAN, f64::NAN)
    };
    // |x| sorted is wanted for one order statistic only: read it off the merge of the two
    // signs rather than build it.
    let abs = abs_of_sorted(v);
    CiRow {
        t_s,
        metric: metric.to_string(),
        n,
        mean_se: se,
        mean_lo: mean - z * se,
        mean_hi: mean + z * se,
        pct_lo,
        pct_hi,
        tol95_95: upper_tolerance_bound_sorted(v, 0.95, 0.95),
        abs_tol95_95: upper_tolerance_rank(n, 0.95, 0.95).map_or(f64::NAN, |k| abs.at(k - 1)),
    }
}

/// Below this |angle| (rad, under π) the wrapped magnitude |wrap(a)| is monotone on each sign
/// of a, so the sorted magnitudes of a sample are a merge of its two signs' (see
/// [`heading_row`]).
const UNWRAPPED_BELOW_RAD: f64 = 3.0;

/// `values` in run order, `sorted` the same sorted by `f64::total_cmp`.
fn heading_row(t_s: f64, metric: &str, values: &[f64], sorted: &[f64], to_rad: f64) -> HeadingRow {
    let z = two_sided_z(LEVEL);
    let rad: Vec<f64> = values
        .iter()
        .map(|x| x * to_rad)
        .filter(|x| x.is_finite())
        .collect();
    let n = rad.len();
    let c = circular_stats(&rad);
    let d = 180.0 / std::f64::consts::PI;
    // The magnitudes' order statistics. Within ±UNWRAPPED_BELOW_RAD, a ↦ |wrap(a)| is
    // non-increasing for a < 0 and non-decreasing for a ≥ 0, and a = x·to_rad keeps the
    // order of x: the sorted magnitudes are the merge of the negative part of `sorted`
    // reversed and the rest, read a few values at a time. Otherwise (or for a wrapped sample)
    // they are sorted as such.
    let v = finite_part(sorted);
    let unwrapped = v.len() == n
        && v.first().is_none_or(|x| x * to_rad > -UNWRAPPED_BELOW_RAD)
        && v.last().is_none_or(|x| x * to_rad < UNWRAPPED_BELOW_RAD);
    let magnitude = |x: f64| wrap_pi(x * to_rad).abs();
    let split = v.partition_point(|x| x * to_rad < 0.0);
    let merged = Merged::new(
        split,
        |i| magnitude(v[split - 1 - i]),
        v.len() - split,
        |j| magnitude(v[split + j]),
    );
    let wrapped_sorted = if unwrapped {
        Vec::new()
    } else {
        sorted_abs_wrapped(&rad)
    };
    let at = |i: usize| {
        if unwrapped {
            merged.at(i)
        } else {
            wrapped_sorted[i]
        }
    };
    let pct = |p: f64| {
        if n > 0 {
            percentile_at(n, p, at) * d
        } else {
            f64::NAN
        }
    };
    let (lo, hi) = if n > 0 {
        let r = percentile_ranks(n, 0.95, LEVEL);
        (
            r.lower.map_or(f64::NAN, |l| at(l - 1)),
            r.upper.map_or(f64::NAN, |u| at(u - 1)),
        )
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
        abs_tol95_95_deg: upper_tolerance_rank(n, 0.95, 0.95).map_or(f64::NAN, |k| at(k - 1)) * d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::percentile_sorted;

    #[test]
    fn finite_part_drops_nans_and_infinities_of_both_signs() {
        let mut v = vec![
            f64::NAN,
            -f64::NAN,
            1.0,
            f64::INFINITY,
            -0.0,
            f64::NEG_INFINITY,
            -2.0,
        ];
        crate::stats::sort_total(&mut v);
        let bits = |x: &[f64]| x.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(finite_part(&v)), bits(&[-2.0, -0.0, 1.0]));
        assert!(finite_part(&[f64::NAN]).is_empty() && finite_part(&[]).is_empty());
    }

    #[test]
    fn heading_magnitudes_from_the_merge_equal_the_sorted_wrapped_magnitudes() {
        // Degrees within and beyond ±UNWRAPPED_BELOW_RAD, signed zeros, a NaN.
        let mut s: u64 = 5;
        for span_deg in [0.001, 1.0, 170.0, 171.9, 400.0] {
            let mut values: Vec<f64> = (0..999)
                .map(|_| (crate::test_points::lcg_unit(&mut s) - 0.5) * 2.0 * span_deg)
                .collect();
            values.extend([0.0, -0.0, f64::NAN]);
            let mut sorted = values.clone();
            crate::stats::sort_total(&mut sorted);
            let to_rad = std::f64::consts::PI / 180.0;
            let got = heading_row(0.0, "h", &values, &sorted, to_rad);
            let rad: Vec<f64> = values
                .iter()
                .map(|x| x * to_rad)
                .filter(|x| x.is_finite())
                .collect();
            let abs = sorted_abs_wrapped(&rad);
            let d = 180.0 / std::f64::consts::PI;
            let r = percentile_ranks(abs.len(), 0.95, LEVEL);
            let want = [
                percentile_sorted(&abs, 0.5) * d,
                percentile_sorted(&abs, 0.95) * d,
                percentile_sorted(&abs, 0.99) * d,
                abs[r.lower.unwrap() - 1] * d,
                abs[r.upper.unwrap() - 1] * d,
                upper_tolerance_bound_sorted(&abs, 0.95, 0.95) * d,
            ];
            let have = [
                got.abs_p50_deg,
                got.abs_p95_deg.value,
                got.abs_p99_deg,
                got.abs_p95_deg.lo,
                got.abs_p95_deg.hi,
                got.abs_tol95_95_deg,
            ];
            for (h, w) in have.iter().zip(&want) {
                assert_eq!(h.to_bits(), w.to_bits(), "span {span_deg}°: {h} vs {w}");
            }
        }
    }
}
