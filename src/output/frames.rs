//! DataFrames of the analysis tables (see docs/tables.md): `stats_ci`, `position_stats`,
//! `heading_stats`, `summary`, `convergence`, `sensitivity`. NaN becomes null, as in
//! `tables.rs`.

use crate::analysis::{CiRow, HeadingRow, PositionRow, SensitivityRow, SobolRow, SummaryRow};
use polars::prelude::*;

fn nullable(values: impl Iterator<Item = f64>) -> Vec<Option<f64>> {
    values.map(|v| v.is_finite().then_some(v)).collect()
}

/// Builds a frame from named f64 columns after the leading key columns.
fn frame(
    height: usize,
    mut keys: Vec<Column>,
    values: Vec<(&str, Vec<f64>)>,
) -> PolarsResult<DataFrame> {
    for (name, v) in values {
        keys.push(Column::new(name.into(), nullable(v.into_iter())));
    }
    DataFrame::new(height, keys)
}

fn col<T>(rows: &[T], f: impl Fn(&T) -> f64) -> Vec<f64> {
    rows.iter().map(f).collect()
}

/// `stats_ci.parquet`: t_s, metric, n, mean_se, mean_lo, mean_hi, p05_lo, p05_hi, p50_lo,
/// p50_hi, p95_lo, p95_hi, p99_lo, p99_hi, tol95_95, abs_tol95_95; rows as in stats.parquet.
pub fn ci_frame(rows: &[CiRow]) -> PolarsResult<DataFrame> {
    let keys = vec![
        Column::new("t_s".into(), col(rows, |r| r.t_s)),
        Column::new(
            "metric".into(),
            rows.iter().map(|r| r.metric.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "n".into(),
            rows.iter().map(|r| r.n as u32).collect::<Vec<_>>(),
        ),
    ];
    let mut values = vec![
        ("mean_se", col(rows, |r| r.mean_se)),
        ("mean_lo", col(rows, |r| r.mean_lo)),
        ("mean_hi", col(rows, |r| r.mean_hi)),
    ];
    let names = [
        ("p05_lo", "p05_hi"),
        ("p50_lo", "p50_hi"),
        ("p95_lo", "p95_hi"),
        ("p99_lo", "p99_hi"),
    ];
    for (i, (lo, hi)) in names.iter().enumerate() {
        values.push((lo, col(rows, |r| r.pct_lo[i])));
        values.push((hi, col(rows, |r| r.pct_hi[i])));
    }
    values.push(("tol95_95", col(rows, |r| r.tol95_95)));
    values.push(("abs_tol95_95", col(rows, |r| r.abs_tol95_95)));
    frame(rows.len(), keys, values)
}

/// `position_stats.parquet`: t_s, position, n, then the empirical and fitted radii (nmi), the
/// bias, the 1σ ellipse and the CEP rate.
pub fn position_frame(rows: &[PositionRow]) -> PolarsResult<DataFrame> {
    let keys = vec![
        Column::new("t_s".into(), col(rows, |r| r.t_s)),
        Column::new(
            "position".into(),
            rows.iter().map(|r| r.label.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "n".into(),
            rows.iter().map(|r| r.n as u32).collect::<Vec<_>>(),
        ),
    ];
    let nan = f64::NAN;
    let g = |f: &dyn Fn(&crate::stats::position::PositionStats) -> f64| -> Vec<f64> {
        rows.iter()
            .map(|r| r.stats.as_ref().map_or(nan, f))
            .collect()
    };
    let values = vec![
        ("cep_nmi", g(&|s| s.cep.value)),
        ("cep_lo_nmi", g(&|s| s.cep.lo)),
        ("cep_hi_nmi", g(&|s| s.cep.hi)),
        ("r95_nmi", g(&|s| s.r95.value)),
        ("r95_lo_nmi", g(&|s| s.r95.lo)),
        ("r95_hi_nmi", g(&|s| s.r95.hi)),
        ("drms_nmi", g(&|s| s.drms.value)),
        ("two_drms_nmi", g(&|s| 2.0 * s.drms.value)),
        ("cep_normal_nmi", g(&|s| s.cep_normal)),
        ("r95_normal_nmi", g(&|s| s.r95_normal)),
        ("drms_normal_nmi", g(&|s| s.drms_normal)),
        ("two_drms_normal_nmi", g(&|s| 2.0 * s.drms_normal)),
        ("mean_north_nmi", g(&|s| s.fit.mean_north)),
        ("mean_east_nmi", g(&|s| s.fit.mean_east)),
        ("ellipse_major_1sigma_nmi", g(&|s| s.ellipse.major_1sigma)),
        ("ellipse_minor_1sigma_nmi", g(&|s| s.ellipse.minor_1sigma)),
        ("ellipse_orientation_deg", g(&|s| s.ellipse.orientation_deg)),
        (
            "cep_rate_nmi_h",
            rows.iter()
                .map(|r| match &r.stats {
                    Some(s) if r.t_s > 0.0 => s.cep.value / (r.t_s / 3600.0),
                    _ => nan,
                })
                .collect(),
        ),
    ];
    frame(rows.len(), keys, values)
}

/// `heading_stats.parquet`: t_s, metric, n, wrap-aware mean/std and |error| percentiles in
/// degrees and arcminutes.
pub fn heading_frame(rows: &[HeadingRow]) -> PolarsResult<DataFrame> {
    let keys = vec![
        Column::new("t_s".into(), col(rows, |r| r.t_s)),
        Column::new(
            "metric".into(),
            rows.iter().map(|r| r.metric.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "n".into(),
            rows.iter().map(|r| r.n as u32).collect::<Vec<_>>(),
        ),
    ];
    let values = vec![
        (
            "circular_mean_deg",
            col(rows, |r| r.circular_mean_deg.value),
        ),
        (
            "circular_mean_lo_deg",
            col(rows, |r| r.circular_mean_deg.lo),
        ),
        (
            "circular_mean_hi_deg",
            col(rows, |r| r.circular_mean_deg.hi),
        ),
        ("circular_std_deg", col(rows, |r| r.circular_std_deg)),
        (
            "circular_std_arcmin",
            col(rows, |r| 60.0 * r.circular_std_deg),
        ),
        ("abs_p50_deg", col(rows, |r| r.abs_p50_deg)),
        ("abs_p95_deg", col(rows, |r| r.abs_p95_deg.value)),
        ("abs_p95_lo_deg", col(rows, |r| r.abs_p95_deg.lo)),
        ("abs_p95_hi_deg", col(rows, |r| r.abs_p95_deg.hi)),
        ("abs_p99_deg", col(rows, |r| r.abs_p99_deg)),
        ("abs_p95_arcmin", col(rows, |r| 60.0 * r.abs_p95_deg.value)),
        ("abs_tol95_95_deg", col(rows, |r| r.abs_tol95_95_deg)),
    ];
    frame(rows.len(), keys, values)
}

/// `summary.parquet` and `convergence.parquet`: quantity, t_s (null for per-run quantities),
/// statistic, n, value, lo, hi.
pub fn summary_frame(rows: &[SummaryRow]) -> PolarsResult<DataFrame> {
    let keys = vec![
        Column::new(
            "quantity".into(),
            rows.iter().map(|r| r.quantity.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "t_s".into(),
            rows.iter().map(|r| r.t_s).collect::<Vec<Option<f64>>>(),
        ),
        Column::new(
            "statistic".into(),
            rows.iter()
                .map(|r| r.statistic.as_str())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "n".into(),
            rows.iter().map(|r| r.estimate.n as u32).collect::<Vec<_>>(),
        ),
    ];
    let values = vec![
        ("value", col(rows, |r| r.estimate.value)),
        ("lo", col(rows, |r| r.estimate.lo)),
        ("hi", col(rows, |r| r.estimate.hi)),
    ];
    frame(rows.len(), keys, values)
}

/// `sensitivity.parquet`: output, input, n, spearman and src with their 95 % intervals, r2,
/// rank (1 = largest |SRC|), noise (both intervals cover 0).
pub fn sensitivity_frame(rows: &[SensitivityRow]) -> PolarsResult<DataFrame> {
    let keys = vec![
        Column::new(
            "output".into(),
            rows.iter().map(|r| r.output.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "input".into(),
            rows.iter().map(|r| r.input.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "parameter".into(),
            rows.iter()
                .map(|r| r.parameter.as_str())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "transform".into(),
            rows.iter().map(|r| r.transform).collect::<Vec<_>>(),
        ),
        Column::new(
            "n".into(),
            rows.iter().map(|r| r.n as u32).collect::<Vec<_>>(),
        ),
    ];
    let mut df = frame(
        rows.len(),
        keys,
        vec![
            ("spearman", col(rows, |r| r.spearman)),
            ("spearman_lo", col(rows, |r| r.spearman_lo)),
            ("spearman_hi", col(rows, |r| r.spearman_hi)),
            ("src", col(rows, |r| r.src)),
            ("src_lo", col(rows, |r| r.src_lo)),
            ("src_hi", col(rows, |r| r.src_hi)),
            ("r2", col(rows, |r| r.r2)),
        ],
    )?;
    df.with_column(Column::new(
        "rank".into(),
        rows.iter().map(|r| r.rank as u32).collect::<Vec<_>>(),
    ))?;
    df.with_column(Column::new(
        "noise".into(),
        rows.iter().map(|r| r.noise).collect::<Vec<_>>(),
    ))?;
    Ok(df)
}

/// `sobol_indices.parquet`: output, input, n, first_order, total.
pub fn sobol_frame(rows: &[SobolRow]) -> PolarsResult<DataFrame> {
    DataFrame::new(
        rows.len(),
        vec![
            Column::new(
                "output".into(),
                rows.iter().map(|r| r.output.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "input".into(),
                rows.iter().map(|r| r.input.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "n".into(),
                rows.iter().map(|r| r.n as u32).collect::<Vec<_>>(),
            ),
            Column::new(
                "first_order".into(),
                rows.iter().map(|r| r.first_order).collect::<Vec<_>>(),
            ),
            Column::new(
                "total".into(),
                rows.iter().map(|r| r.total).collect::<Vec<_>>(),
            ),
        ],
    )
}
