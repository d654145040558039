//! The study-level analysis of the run records: the per-time tables ([`per_time`]: `stats`,
//! interval columns, position and heading statistics over time, in one pass over the series a
//! window of output times at a time), the per-study summary, convergence in N and
//! sensitivities ([`summary`]). It reads a study's runs as [`StudyData`] (per-run rows plus
//! the good runs' series, in memory, spilled to a file or read from chunk files) and
//! quantities' identities (a
//! [`StudyView`]), so tests can feed it synthetic records; what it computes for a quantity follows
//! from the quantity's [`Role`].

pub mod checks;
pub mod data;
pub mod per_time;
pub mod results;
pub mod summary;

use crate::record::{position_pairs, MetricId, PositionPair, Role, Unit};
use crate::spec::SpecLimit;
pub use data::{RunRow, StudyData, StudyDataBuilder};
pub use per_time::{
    per_time_tables, per_time_tables_windowed, CiRow, HeadingRow, PerTimeTables, PositionRow,
    StatsRow, TimeSlices, CI_PERCENTILES,
};
// The per-study tables live in `summary`; re-exported so callers see one analysis API.
pub use summary::*;

/// What the analysis needs to know of a study.
#[derive(Debug, Clone)]
pub struct StudyView {
    /// The system's per-time metrics, in table order.
    pub metrics: Vec<MetricId>,
    /// The system's per-run summary columns (`runs.parquet`), in order.
    pub summaries: Vec<MetricId>,
    /// The times of the per-time tables: every output time, or every `study.stats_interval_s`
    /// (a whole multiple of the output interval; the final time is one).
    pub times_s: Vec<f64>,
    /// Every output time: the per-run quantities derived from the series (final values,
    /// growth rates) take them all, whatever the tables' times.
    pub output_times_s: Vec<f64>,
    pub settling_window_s: f64,
    /// Sampled inputs: (config path with unit, index into `RunRecord::drawn`).
    pub inputs: Vec<(String, usize)>,
    /// The study's `[[specification]]` verdicts, the last per-run quantities.
    pub verdicts: Vec<VerdictColumn>,
}

/// A `[[specification]]`'s verdict: column `pass_<name>` is true when per-run quantity
/// `quantity` (an index into the per-run quantities that come before the verdicts) meets
/// `limit`.
#[derive(Debug, Clone, PartialEq)]
pub struct VerdictColumn {
    pub column: String,
    pub quantity: usize,
    pub limit: SpecLimit,
}

impl StudyView {
    pub fn metric_names(&self) -> Vec<String> {
        self.metrics.iter().map(|m| m.name.clone()).collect()
    }

    /// Every how many output times the per-time tables take one ([`StudyView::times_s`]).
    pub fn stats_stride(&self) -> usize {
        match (self.output_times_s.len(), self.times_s.len()) {
            (outputs, times) if times > 1 && outputs > times => (outputs - 1) / (times - 1),
            _ => 1,
        }
    }

    /// The horizontal position errors among the metrics.
    pub fn position_pairs(&self) -> Vec<PositionPair> {
        position_pairs(&self.metrics)
    }
}

/// Per-run quantities derived from the series, appended to `runs.parquet`: for each position
/// pair the final north and east errors (`…_final_nmi`, unless the system already has that
/// column) and the least-squares growth rate of the radial error after the settling window
/// (`<position without unit>_growth_nmi_h`), then the verdict of each `[[specification]]`
/// (`pass_<name>`). Identities only; [`StudyDataBuilder`] computes the values.
pub fn derived_ids(view: &StudyView) -> Vec<(MetricId, DerivedKind)> {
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
            if !summary_names.contains(&name.as_str()) && !view.output_times_s.is_empty() {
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
    for v in &view.verdicts {
        out.push((
            MetricId::new(v.column.clone(), Unit::Flag, Role::PassFlag),
            DerivedKind::Verdict {
                quantity: v.quantity,
                limit: v.limit,
            },
        ));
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
    /// 1 when per-run quantity `quantity` meets `limit`, else 0 (a specification's verdict).
    Verdict { quantity: usize, limit: SpecLimit },
}

/// Whether each value of `v` is the radial error √(N² + E²) of its run bit for bit, as libm's
/// hypot gives it (a system's radial metric) or as the root of the sum of squares (the two
/// differ by an ulp at most). hypot costs several times that root, which rounds to the same
/// value for most points: the roots are taken a block at a time (vectorised), and hypot only
/// where a value differs from its root.
pub(crate) fn is_radial(v: &[f64], north: &[f64], east: &[f64]) -> bool {
    const BLOCK: usize = 64;
    if v.len() != north.len() || v.len() != east.len() {
        return false;
    }
    let mut root = [0.0; BLOCK];
    for ((vb, nb), eb) in v
        .chunks(BLOCK)
        .zip(north.chunks(BLOCK))
        .zip(east.chunks(BLOCK))
    {
        for ((r, x), y) in root.iter_mut().zip(nb).zip(eb) {
            *r = (x * x + y * y).sqrt();
        }
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        for (i, a) in vb.iter().enumerate() {
            if !same(*a, root[i]) && !same(*a, nb[i].hypot(eb[i])) {
                return false;
            }
        }
    }
    true
}

/// `name` without its `_<unit>` suffix (the name itself when it has none).
fn without_unit(name: &str, unit: Unit) -> &str {
    name.strip_suffix(unit.symbol())
        .and_then(|h| h.strip_suffix('_'))
        .unwrap_or(name)
}

/// The first output time (index into [`StudyView::output_times_s`]) of the settled part.
pub(crate) fn first_settled(view: &StudyView) -> usize {
    view.output_times_s
        .iter()
        .position(|t| *t >= view.settling_window_s)
        .unwrap_or(0)
}

fn growth_times(view: &StudyView) -> usize {
    view.output_times_s.len() - first_settled(view)
}

/// Every `stride`-th value of `v` from the first (the statistics times of the output times).
pub fn every_nth<T: Copy>(v: &[T], stride: usize) -> Vec<T> {
    v.iter().copied().step_by(stride.max(1)).collect()
}

/// Every per-run quantity's identity: the system's summaries, then the derived ones.
pub fn per_run_ids(view: &StudyView) -> Vec<MetricId> {
    let mut ids = view.summaries.clone();
    ids.extend(derived_ids(view).into_iter().map(|(id, _)| id));
    ids
}

/// Every per-run quantity with its values per run (NaN for a failed run): the system's
/// summaries, then the derived ones (the order of [`per_run_ids`]).
pub fn per_run_columns(view: &StudyView, data: &StudyData) -> Vec<(MetricId, Vec<f64>)> {
    per_run_ids(view)
        .into_iter()
        .enumerate()
        .map(|(j, id)| (id, per_run_column(data, j)))
        .collect()
}

/// Per-run quantity `j` (in [`per_run_ids`] order) per run, NaN for a failed run: one of
/// [`per_run_columns`]. The study-level tables take one column at a time, so their memory is
/// a column (8 bytes a run), not every quantity's copy of the per-run rows.
pub fn per_run_column(data: &StudyData, j: usize) -> Vec<f64> {
    per_run_column_of(&data.rows, j)
}

/// [`per_run_column`] over some of the rows (`runs.parquet` is written a batch of rows at a
/// time).
pub fn per_run_column_of(rows: &[RunRow], j: usize) -> Vec<f64> {
    rows.iter()
        .map(|r| r.outcome.as_ref().map_or(f64::NAN, |v| v[j]))
        .collect()
}
