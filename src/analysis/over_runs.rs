//! `stats.parquet`'s rows: n, mean, std, rms, min, max, p05…p99 of every metric at every
//! output time, over the runs that succeeded (exact type-7 percentiles).

use crate::record::RunRecord;
use crate::stats::SampleStats;

/// One row of the long statistics table.
#[derive(Debug, Clone, PartialEq)]
pub struct StatsRow {
    pub t_s: f64,
    pub metric: String,
    pub stats: SampleStats,
}

/// Statistics of every metric at every output time, over the runs that succeeded.
pub fn stats_over_runs(
    records: &[RunRecord],
    times_s: &[f64],
    metric_names: &[String],
) -> Vec<StatsRow> {
    let ok: Vec<_> = records
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let mut buf = Vec::with_capacity(ok.len());
    let mut rows = Vec::with_capacity(times_s.len() * metric_names.len());
    for (k, &t_s) in times_s.iter().enumerate() {
        for (m, metric) in metric_names.iter().enumerate() {
            buf.clear();
            buf.extend(ok.iter().map(|s| s.metrics[m][k]));
            rows.push(StatsRow {
                t_s,
                metric: metric.clone(),
                stats: SampleStats::of(&mut buf),
            });
        }
    }
    rows
}
