//! The study's tables as polars DataFrames: `runs` (one row per run) and `stats` (long format,
//! one row per output time and metric). Undefined numbers (a failed run's summaries, a
//! parameter never drawn, the std of one value) are nulls, not NaNs.

use super::manifest::{ColumnInfo, Quantities, TableInfo};
use crate::analysis::{per_run_column_of, per_run_ids, StatsRow, StudyData};
use crate::stats::STAT_COLUMNS;
use crate::study::Study;
use polars::prelude::*;

/// The values with every non-finite one (NaN: undefined) as a null.
pub fn nullable(values: impl Iterator<Item = f64>) -> Vec<Option<f64>> {
    values
        .map(|v| if v.is_finite() { Some(v) } else { None })
        .collect()
}

/// `runs.parquet`: run, status, error, error_kind, every sampled parameter (column = config
/// path with unit), the initial conditions, the per-run summaries, and the quantities derived
/// from the series (`analysis::derived_ids`).
pub fn runs_frame(study: &Study, data: &StudyData) -> PolarsResult<DataFrame> {
    runs_frame_of(study, data, 0..data.rows.len())
}

/// Rows `rows` of [`runs_frame`], with its columns and types whatever the rows hold (a
/// batch of a large study's `runs.parquet`).
pub fn runs_frame_of(
    study: &Study,
    data: &StudyData,
    rows: std::ops::Range<usize>,
) -> PolarsResult<DataFrame> {
    let records = &data.rows[rows];
    let mut cols: Vec<Column> = vec![
        Column::new(
            "run".into(),
            records.iter().map(|r| r.run as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            "status".into(),
            records
                .iter()
                .map(|r| if r.outcome.is_ok() { "ok" } else { "failed" })
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "error".into(),
            records
                .iter()
                .map(|r| r.outcome.as_ref().err().map(|f| f.detail.as_str()))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "error_kind".into(),
            records
                .iter()
                .map(|r| r.outcome.as_ref().err().map(|f| f.kind.name()))
                .collect::<Vec<_>>(),
        ),
    ];
    let mut param_ids: Vec<usize> = study.sampled_params().iter().map(|p| p.id).collect();
    // Initial conditions are always columns, sampled or not.
    for p in study.system.initial_conditions() {
        if !param_ids.contains(&p.id) {
            param_ids.push(p.id);
        }
    }
    param_ids.sort_unstable();
    for id in param_ids {
        let name = study.params[id].path.as_str();
        cols.push(Column::new(
            name.into(),
            nullable(records.iter().map(|r| r.drawn[id])),
        ));
    }
    // The system's summaries, then the quantities derived from the series (final north/east
    // errors, growth rates).
    for (j, id) in per_run_ids(&study.view()).into_iter().enumerate() {
        let values = per_run_column_of(records, j);
        if id.is_pass_flag() {
            // A verdict is a Boolean column (true = pass), null for a failed run.
            let flags: Vec<Option<bool>> = nullable(values.into_iter())
                .into_iter()
                .map(|v| v.map(|x| x != 0.0))
                .collect();
            cols.push(Column::new(id.name.as_str().into(), flags));
        } else {
            cols.push(Column::new(
                id.name.as_str().into(),
                nullable(values.into_iter()),
            ));
        }
    }
    DataFrame::new(records.len(), cols)
}

/// `stats.parquet`: t_s, metric, n, mean, std, rms, min, max, p01, p05, p50, p95, p99.
pub fn stats_frame(rows: &[StatsRow]) -> PolarsResult<DataFrame> {
    let mut cols: Vec<Column> = vec![
        Column::new("t_s".into(), rows.iter().map(|r| r.t_s).collect::<Vec<_>>()),
        Column::new(
            "metric".into(),
            rows.iter().map(|r| r.metric.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "n".into(),
            rows.iter().map(|r| r.stats.n as u32).collect::<Vec<_>>(),
        ),
    ];
    for (j, name) in STAT_COLUMNS[1..].iter().enumerate() {
        cols.push(Column::new(
            (*name).into(),
            nullable(rows.iter().map(|r| r.stats.values()[j])),
        ));
    }
    DataFrame::new(rows.len(), cols)
}

/// `example_runs.parquet`: a few individual runs (the first good ones) at a subset of the
/// output times, as `series.parquet` writes them — `run`, `t_s`, then one column per metric.
pub fn examples_frame(
    view: &crate::analysis::StudyView,
    data: &crate::analysis::StudyData,
    examples: &[(usize, Vec<Vec<f64>>)],
) -> PolarsResult<DataFrame> {
    let runs: Vec<u32> = data
        .ok_rows()
        .into_iter()
        .map(|i| data.rows[i].run as u32)
        .collect();
    let (mut run, mut t_s) = (Vec::new(), Vec::new());
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); view.metrics.len()];
    // Rows in run order, then time order.
    let count = examples
        .first()
        .map_or(0, |(_, v)| v.first().map_or(0, Vec::len));
    for j in 0..count {
        for (k, per_metric) in examples {
            run.push(runs[j]);
            t_s.push(view.times_s[*k]);
            for (m, col) in values.iter_mut().enumerate() {
                col.push(per_metric[m][j]);
            }
        }
    }
    let n = run.len();
    let mut cols = vec![
        Column::new("run".into(), run),
        Column::new("t_s".into(), t_s),
    ];
    for (id, v) in view.metrics.iter().zip(values) {
        cols.push(Column::new(
            id.name.as_str().into(),
            nullable(v.into_iter()),
        ));
    }
    DataFrame::new(n, cols)
}

/// Column names, types and (where the column is one quantity) units and roles, for the
/// manifest and the Parquet metadata.
pub fn table_info(df: &DataFrame, quantities: &Quantities) -> TableInfo {
    let columns = df
        .schema()
        .iter()
        .map(|(name, dtype)| {
            let id = quantities.find(name.as_str());
            let unit = match name.as_str() {
                "t_s" => Some("s".to_string()),
                _ => id.map(|m| m.unit.symbol().to_string()),
            };
            ColumnInfo {
                name: name.to_string(),
                dtype: dtype.to_string(),
                unit,
                role: id.map(|m| m.role.clone()),
            }
        })
        .collect();
    TableInfo {
        rows: df.height(),
        columns,
    }
}
