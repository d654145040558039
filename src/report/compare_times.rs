//! `gyromc compare`, per output time: the difference B − A of the p95 envelope of every metric
//! (stats.parquet, its order-statistic interval from stats_ci.parquet) and of the CEP of every
//! position (position_stats.parquet), at the times both studies output.
//!
//! The interval of a difference of two estimates, each with its own interval, is the MOVER
//! square-and-add (G. Y. Zou and A. Donner, "Construction of confidence limits about effect
//! measures: a general approach", *Statistics in Medicine* 27, 1693–1702, 2008; the same
//! construction as Newcombe's interval for proportions):
//! L = Δ − √((b − l_b)² + (u_a − a)²), U = Δ + √((u_b − b)² + (a − l_a)²). It assumes the two
//! estimates independent; on paired studies (same seed) their positive correlation makes it
//! conservative (wider than the paired truth). The intervals are pointwise: at each time 95 %.

use super::doc::{interval, num, Block};
use super::load::{f64s, strs, Results};
use polars::prelude::*;
use std::collections::HashMap;

/// One quantity's estimate at one time in A and B, and their difference.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDiff {
    /// Metric (for `p95`) or position (for `cep_nmi`).
    pub quantity: String,
    pub statistic: &'static str,
    pub t_s: f64,
    /// (estimate, lo, hi) of A and of B; NaN bounds when the interval is open.
    pub a: (f64, f64, f64),
    pub b: (f64, f64, f64),
    /// B − A with its MOVER interval.
    pub diff: (f64, f64, f64),
}

/// b − a and its MOVER interval, (Δ, lo, hi), from each estimate's interval (NaN when a bound is missing).
pub fn mover(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    let d = b.0 - a.0;
    (
        d,
        d - ((b.0 - b.1).powi(2) + (a.2 - a.0).powi(2)).sqrt(),
        d + ((b.2 - b.0).powi(2) + (a.0 - a.1).powi(2)).sqrt(),
    )
}

/// (quantity, t_s bits) → (estimate, lo, hi) of a per-time table.
fn keyed(
    df: &DataFrame,
    key: &str,
    value: &str,
    lo: &str,
    hi: &str,
    ci: Option<&DataFrame>,
) -> HashMap<(String, u64), (f64, f64, f64)> {
    let (q, t, v) = (strs(df, key), f64s(df, "t_s"), f64s(df, value));
    let src = ci.unwrap_or(df);
    let (ql, tl, l, h) = (
        strs(src, key),
        f64s(src, "t_s"),
        f64s(src, lo),
        f64s(src, hi),
    );
    let mut bounds: HashMap<(String, u64), (f64, f64)> = HashMap::new();
    for i in 0..src.height() {
        if let Some(t) = tl[i] {
            bounds.insert(
                (ql[i].clone(), t.to_bits()),
                (l[i].unwrap_or(f64::NAN), h[i].unwrap_or(f64::NAN)),
            );
        }
    }
    let mut out = HashMap::new();
    for i in 0..df.height() {
        if let (Some(t), Some(v)) = (t[i], v[i]) {
            let k = (q[i].clone(), t.to_bits());
            let (l, h) = bounds.get(&k).copied().unwrap_or((f64::NAN, f64::NAN));
            out.insert(k, (v, l, h));
        }
    }
    out
}

/// Every per-time difference of the p95 envelopes and the CEPs, in quantity then time order.
pub fn time_differences(ra: &Results, rb: &Results) -> Vec<TimeDiff> {
    let mut rows = Vec::new();
    let p95 = |r: &Results| {
        keyed(
            &r.stats,
            "metric",
            "p95",
            "p95_lo",
            "p95_hi",
            Some(&r.stats_ci),
        )
    };
    let cep = |r: &Results| {
        keyed(
            &r.position,
            "position",
            "cep_nmi",
            "cep_lo_nmi",
            "cep_hi_nmi",
            None,
        )
    };
    for (statistic, ta, tb) in [("p95", p95(ra), p95(rb)), ("cep_nmi", cep(ra), cep(rb))] {
        let mut keys: Vec<&(String, u64)> = ta.keys().filter(|k| tb.contains_key(*k)).collect();
        keys.sort_by(|x, y| {
            x.0.cmp(&y.0)
                .then(f64::from_bits(x.1).total_cmp(&f64::from_bits(y.1)))
        });
        for k in keys {
            let (a, b) = (ta[k], tb[k]);
            rows.push(TimeDiff {
                quantity: k.0.clone(),
                statistic,
                t_s: f64::from_bits(k.1),
                a,
                b,
                diff: mover(a, b),
            });
        }
    }
    rows
}

/// A summary table per (quantity, statistic): times compared, how many intervals exclude 0,
/// the difference at the last time and where it is largest.
pub fn blocks(rows: &[TimeDiff]) -> Vec<Block> {
    if rows.is_empty() {
        return Vec::new();
    }
    let mut groups: Vec<(&str, &str, Vec<&TimeDiff>)> = Vec::new();
    for r in rows {
        match groups.last_mut() {
            Some(g) if g.0 == r.quantity && g.1 == r.statistic => g.2.push(r),
            _ => groups.push((&r.quantity, r.statistic, vec![r])),
        }
    }
    let cell = |d: &TimeDiff| {
        format!(
            "{} {}",
            num(d.diff.0),
            interval(finite(d.diff.1), finite(d.diff.2))
        )
    };
    let table = groups
        .iter()
        .map(|(q, s, v)| {
            let excluding = v
                .iter()
                .filter(|d| d.diff.1 > 0.0 || d.diff.2 < 0.0)
                .count();
            let last = v.last().expect("a group has a row");
            let largest = v
                .iter()
                .max_by(|x, y| x.diff.0.abs().total_cmp(&y.diff.0.abs()))
                .expect("a group has a row");
            vec![
                format!("`{q}`"),
                s.to_string(),
                v.len().to_string(),
                excluding.to_string(),
                format!("{} s: {}", num(last.t_s), cell(last)),
                format!("{} s: {}", num(largest.t_s), cell(largest)),
            ]
        })
        .collect();
    vec![
        Block::Heading(2, "Differences over time".into()),
        Block::Paragraph("Per output time, B − A of the p95 envelope of each metric and of the CEP of each position, with the MOVER interval (Zou & Donner 2008: the square-and-add of the two sides' own intervals, order-statistic ones for percentiles and CEP). The intervals are pointwise, 95 % at each time: with no difference, about 5 % of the times (in runs of neighbouring times) still exclude 0. They treat the two sides as independent, so on paired studies they are wider than necessary. Every time is in `compare_times.parquet`.".into()),
        Block::Table {
            header: [
                "quantity",
                "statistic",
                "times",
                "times excluding 0",
                "Δ at the last time [95 % CI]",
                "largest |Δ| [95 % CI]",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows: table,
        },
    ]
}

fn finite(x: f64) -> Option<f64> {
    Some(x).filter(|v| v.is_finite())
}

/// The rows as compare_times.parquet.
pub fn frame(rows: &[TimeDiff]) -> PolarsResult<DataFrame> {
    let f = |g: &dyn Fn(&TimeDiff) -> f64| -> Vec<Option<f64>> {
        rows.iter().map(|r| finite(g(r))).collect()
    };
    DataFrame::new(
        rows.len(),
        vec![
            Column::new(
                "quantity".into(),
                rows.iter().map(|r| r.quantity.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "statistic".into(),
                rows.iter().map(|r| r.statistic).collect::<Vec<_>>(),
            ),
            Column::new("t_s".into(), rows.iter().map(|r| r.t_s).collect::<Vec<_>>()),
            Column::new("a".into(), f(&|r| r.a.0)),
            Column::new("a_lo".into(), f(&|r| r.a.1)),
            Column::new("a_hi".into(), f(&|r| r.a.2)),
            Column::new("b".into(), f(&|r| r.b.0)),
            Column::new("b_lo".into(), f(&|r| r.b.1)),
            Column::new("b_hi".into(), f(&|r| r.b.2)),
            Column::new("diff".into(), f(&|r| r.diff.0)),
            Column::new("diff_lo".into(), f(&|r| r.diff.1)),
            Column::new("diff_hi".into(), f(&|r| r.diff.2)),
        ],
    )
}
