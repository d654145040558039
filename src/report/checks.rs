//! `[[check]]` gates of a study: a statistic of a metric at a time (or of a per-run quantity)
//! against a limit, evaluated after the run. A violated check makes `gyromc run` exit 3.
//!
//! ```toml
//! [[check]]
//! name = "heading p95 at 12 h"      # optional label
//! metric = "heading_error_deg"      # per-time metric, position (e.g. position_error_nmi) or runs.parquet column
//! statistic = "p95"                 # see stats::estimate, plus cep, r95, drms, … for positions
//! time_h = 12.0                     # for a per-time metric; omit for a per-run quantity
//! below = 0.5                       # passes when value ≤ 0.5 (or `above = x`: value ≥ x)
//! ```

use crate::config::reader::Section;
use crate::config::{ConfigError, Study};
use crate::simulate::RunRecord;
use crate::stats::analysis::{
    per_run_columns, position_at, position_pairs, position_value, View, POSITION_STATISTICS,
};
use crate::stats::estimate::{heading_unit, Estimate, Sample, Statistic};
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    /// Passes when the value is ≤ the limit.
    Below(f64),
    /// Passes when the value is ≥ the limit.
    Above(f64),
}

impl Limit {
    pub fn value(&self) -> f64 {
        match self {
            Limit::Below(x) | Limit::Above(x) => *x,
        }
    }
    pub fn kind(&self) -> &'static str {
        match self {
            Limit::Below(_) => "below",
            Limit::Above(_) => "above",
        }
    }
    pub fn symbol(&self) -> &'static str {
        match self {
            Limit::Below(_) => "≤",
            Limit::Above(_) => "≥",
        }
    }
    pub fn passes(&self, v: f64) -> bool {
        match self {
            Limit::Below(x) => v <= *x,
            Limit::Above(x) => v >= *x,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// Its key path in the file, `check[i]`, for messages.
    pub key: String,
    pub name: Option<String>,
    pub metric: String,
    pub statistic: String,
    /// Output time for a per-time metric; None for a per-run quantity.
    pub time_s: Option<f64>,
    pub limit: Limit,
}

impl Check {
    /// "p95 of heading_error_deg at 12 h ≤ 0.5".
    pub fn describe(&self) -> String {
        let when = match self.time_s {
            Some(t) => format!(" at {} h", t / 3600.0),
            None => " (per run)".to_string(),
        };
        format!(
            "{} of {}{when} {} {}",
            self.statistic,
            self.metric,
            self.limit.symbol(),
            self.limit.value()
        )
    }

    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.key.clone())
    }
}

fn known_statistic(s: &str) -> bool {
    Statistic::parse(s).is_some() || POSITION_STATISTICS.contains(&s)
}

/// Reads the study's `[[check]]` array. Names are checked against the system's metrics later
/// ([`validate_checks`]): the system is read after the checks.
pub fn read_checks(root: &Section) -> Result<Vec<Check>, ConfigError> {
    let mut out = Vec::new();
    for (i, c) in root.array_of_sections("check")?.iter().enumerate() {
        let name = c.opt_str("name")?.map(str::to_string);
        let metric = c
            .opt_str("metric")?
            .ok_or_else(|| {
                c.error(
                    "metric",
                    "missing; expected a metric or runs.parquet column name",
                )
            })?
            .to_string();
        let statistic = c
            .opt_str("statistic")?
            .ok_or_else(|| {
                c.error(
                    "statistic",
                    "missing; expected a statistic such as \"p95\", \"mean\", \"cep\"",
                )
            })?
            .to_string();
        if !known_statistic(&statistic) {
            return Err(c.error(
                "statistic",
                format!(
                    "expected mean, mean_se, std, rms, min, max, pNN, abs_pNN, tolGG_CC, abs_tolGG_CC, circular_mean, circular_std, pass_probability or one of {}, got \"{statistic}\"",
                    POSITION_STATISTICS.join(", ")
                ),
            ));
        }
        let time_s = match c.opt_f64("time_h")? {
            Some(t) if t < 0.0 => {
                return Err(c.error("time_h", format!("expected a time ≥ 0 h, got {t}")))
            }
            Some(t) => Some(t * 3600.0),
            None => None,
        };
        let limit = match (c.opt_f64("below")?, c.opt_f64("above")?) {
            (Some(x), None) => Limit::Below(x),
            (None, Some(x)) => Limit::Above(x),
            (Some(_), Some(_)) => {
                return Err(c.error("above", "give either `below` or `above`, not both"))
            }
            (None, None) => {
                return Err(c.error(
                    "below",
                    "missing; expected a limit `below = x` or `above = x`",
                ))
            }
        };
        c.finish()?;
        out.push(Check {
            key: format!("check[{i}]"),
            name,
            metric,
            statistic,
            time_s,
            limit,
        });
    }
    Ok(out)
}

fn invalid(study: &Study, key: String, reason: String) -> ConfigError {
    ConfigError::Invalid {
        file: study.source.clone(),
        key,
        reason,
    }
}

/// Checks the names and times of every check against the study's system and grid.
pub fn validate_checks(study: &Study) -> Result<(), ConfigError> {
    let view = View::of(study);
    let per_run: Vec<String> = per_run_columns(&view, &[])
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let positions: Vec<String> = position_pairs(&view.metric_names)
        .into_iter()
        .map(|p| p.label)
        .collect();
    for c in &study.checks {
        let is_position_stat = POSITION_STATISTICS.contains(&c.statistic.as_str());
        match c.time_s {
            Some(t) => {
                if is_position_stat && !positions.contains(&c.metric) {
                    return Err(invalid(
                        study,
                        format!("{}.metric", c.key),
                        format!(
                            "statistic \"{}\" needs a position; expected one of {}, got \"{}\"",
                            c.statistic,
                            quoted(&positions),
                            c.metric
                        ),
                    ));
                }
                if !is_position_stat && !view.metric_names.contains(&c.metric) {
                    return Err(invalid(study, format!("{}.metric", c.key), format!(
                        "expected a per-time metric of this system ({}) with time_h, got \"{}\"; per-run quantities take no time_h",
                        quoted(&view.metric_names), c.metric)));
                }
                let steps = t / study.output_interval_s;
                if t > study.duration_s * (1.0 + 1e-12) || (steps - steps.round()).abs() > 1e-6 {
                    return Err(invalid(study, format!("{}.time_h", c.key), format!(
                        "expected an output time: a multiple of output_interval_s = {} s up to duration_h = {} h, got {} h",
                        study.output_interval_s, study.duration_s / 3600.0, t / 3600.0)));
                }
            }
            None => {
                if is_position_stat {
                    return Err(invalid(
                        study,
                        format!("{}.time_h", c.key),
                        format!(
                            "missing; position statistic \"{}\" is taken at an output time",
                            c.statistic
                        ),
                    ));
                }
                if !per_run.contains(&c.metric) {
                    return Err(invalid(study, format!("{}.metric", c.key), format!(
                        "expected a per-run quantity ({}), or a per-time metric with time_h; got \"{}\"",
                        quoted(&per_run), c.metric)));
                }
            }
        }
        if let Some(s) = Statistic::parse(&c.statistic) {
            if s.needs_angle() && heading_unit(&c.metric).is_none() {
                return Err(invalid(study, format!("{}.statistic", c.key), format!(
                    "\"{}\" needs a heading or azimuth error in deg, arcmin or arcsec; \"{}\" is not one", c.statistic, c.metric)));
            }
            if s == Statistic::PassProbability && !c.metric.starts_with("pass_") {
                return Err(invalid(
                    study,
                    format!("{}.statistic", c.key),
                    format!(
                        "\"pass_probability\" needs a pass_* column, got \"{}\"",
                        c.metric
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn quoted(v: &[String]) -> String {
    v.iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A check's outcome.
#[derive(Debug, Clone)]
pub struct CheckResult {
    pub check: Check,
    pub estimate: Estimate,
    pub passed: bool,
    /// The whole 95 % interval lies on the passing side (or on the failing side for a
    /// failure): sampling error cannot flip the verdict.
    pub conclusive: bool,
}

impl CheckResult {
    pub fn verdict(&self) -> &'static str {
        if self.passed {
            "pass"
        } else {
            "FAIL"
        }
    }

    /// One line for the terminal and the report.
    pub fn line(&self) -> String {
        let e = &self.estimate;
        let side = |x: f64, open: &str| {
            if x.is_finite() {
                format!("{x:.4}")
            } else {
                open.to_string()
            }
        };
        let ci = if e.lo.is_finite() || e.hi.is_finite() {
            format!(" (95 % CI {} … {})", side(e.lo, "−∞"), side(e.hi, "+∞"))
        } else {
            String::new()
        };
        let sure = if self.conclusive {
            ""
        } else {
            ", not conclusive at 95 %"
        };
        format!(
            "{}: {}: {:.4}{ci}, n = {}: {}{sure}",
            self.check.label(),
            self.check.describe(),
            e.value,
            e.n,
            self.verdict()
        )
    }
}

/// Evaluates every check on the records (checks already validated).
pub fn evaluate_checks(view: &View, checks: &[Check], records: &[RunRecord]) -> Vec<CheckResult> {
    let ok: Vec<_> = records
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let per_run = if checks.iter().any(|c| c.time_s.is_none()) {
        per_run_columns(view, records)
    } else {
        Vec::new()
    };
    checks
        .iter()
        .map(|c| {
            let nan = Estimate {
                n: 0,
                value: f64::NAN,
                lo: f64::NAN,
                hi: f64::NAN,
            };
            let angle = heading_unit(&c.metric).map(|(_, f)| f);
            let estimate = match c.time_s {
                Some(t) => {
                    let k = view.times_s.iter().position(|x| {
                        (x - t).abs() < 1e-6 * view.times_s.last().copied().unwrap_or(1.0).max(1.0)
                    });
                    match k {
                        None => nan,
                        Some(k) if POSITION_STATISTICS.contains(&c.statistic.as_str()) => {
                            position_pairs(&view.metric_names)
                                .into_iter()
                                .find(|p| p.label == c.metric)
                                .and_then(|p| position_at(&ok, &p, k))
                                .and_then(|s| position_value(&s, &c.statistic))
                                .unwrap_or(nan)
                        }
                        Some(k) => match view.metric_names.iter().position(|m| *m == c.metric) {
                            Some(m) => Statistic::parse(&c.statistic)
                                .and_then(|s| {
                                    Sample::new(ok.iter().map(|r| r.metrics[m][k]), angle)
                                        .estimate(&s)
                                })
                                .unwrap_or(nan),
                            None => nan,
                        },
                    }
                }
                None => match per_run.iter().find(|(n, _)| *n == c.metric) {
                    Some((_, v)) => Statistic::parse(&c.statistic)
                        .and_then(|s| Sample::new(v.iter().copied(), angle).estimate(&s))
                        .unwrap_or(nan),
                    None => nan,
                },
            };
            let passed = estimate.value.is_finite() && c.limit.passes(estimate.value);
            // An interval open on one side (too few runs for that order statistic) reaches
            // ±∞ there; a statistic without an interval is taken at its value.
            let conclusive = if estimate.lo.is_finite() || estimate.hi.is_finite() {
                let lo = if estimate.lo.is_finite() {
                    estimate.lo
                } else {
                    f64::NEG_INFINITY
                };
                let hi = if estimate.hi.is_finite() {
                    estimate.hi
                } else {
                    f64::INFINITY
                };
                c.limit.passes(lo) == passed && c.limit.passes(hi) == passed
            } else {
                true
            };
            CheckResult {
                check: c.clone(),
                estimate,
                passed,
                conclusive,
            }
        })
        .collect()
}
