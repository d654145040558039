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

use crate::analysis::{
    per_run_columns, per_run_ids, position_value, StudyData, StudyView, TimeSlices,
    POSITION_STATISTICS,
};
use crate::config::{ConfigError, Section};
use crate::grid::StudyGrid;
use crate::record::{PositionPair, Role};
use crate::stats::estimate::{Estimate, Sample, Statistic};
use serde::Serialize;
use std::path::Path;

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

/// The statistic of a check, parsed once.
#[derive(Debug, Clone, PartialEq)]
pub enum CheckStatistic {
    /// A statistic of one sample (`stats::estimate`'s vocabulary).
    Sample(Statistic),
    /// A position statistic of a north/east pair (one of [`POSITION_STATISTICS`]).
    Position(&'static str),
}

impl CheckStatistic {
    /// Parses a statistic name; None when it is not one.
    pub fn parse(name: &str) -> Option<CheckStatistic> {
        if let Some(p) = POSITION_STATISTICS.iter().find(|p| **p == name) {
            return Some(CheckStatistic::Position(p));
        }
        Statistic::parse(name).map(CheckStatistic::Sample)
    }
}

/// What a check's statistic is taken of, resolved against the study's quantities at load time.
#[derive(Debug, Clone, PartialEq)]
pub enum CheckTarget {
    /// Per-time metric `metric` (index into the system's metrics) at output index `time`.
    Metric { metric: usize, time: usize },
    /// Position pair at output index `time`.
    Position { pair: PositionPair, time: usize },
    /// Per-run quantity `column` (index into `analysis::per_run_ids`).
    PerRun { column: usize },
}

/// A `[[check]]` as written (before it is resolved against the study's system).
#[derive(Debug, Clone)]
pub struct CheckSpec {
    /// Its key path in the file, `check[i]`, for messages.
    pub key: String,
    pub name: Option<String>,
    pub metric: String,
    pub statistic_name: String,
    pub statistic: CheckStatistic,
    /// Output time for a per-time metric; None for a per-run quantity.
    pub time_s: Option<f64>,
    pub limit: Limit,
    /// An inconclusive verdict fails the gate (`strict = true`, or `gyromc run --strict`).
    pub strict: bool,
}

/// A validated check: its statistic parsed, its quantity found, its time on the grid.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// Its key path in the file, `check[i]`, for messages.
    pub key: String,
    pub name: Option<String>,
    pub metric: String,
    #[serde(rename = "statistic")]
    pub statistic_name: String,
    #[serde(skip)]
    pub statistic: CheckStatistic,
    /// Output time for a per-time metric; None for a per-run quantity.
    pub time_s: Option<f64>,
    pub limit: Limit,
    /// An inconclusive verdict fails the gate (`strict = true`, or `gyromc run --strict`).
    pub strict: bool,
    #[serde(skip)]
    pub target: CheckTarget,
    /// Radians per unit when the quantity is an angle error (wrap-aware statistics).
    #[serde(skip)]
    pub angle_rad_per_unit: Option<f64>,
}

impl Check {
    /// "p95 of heading_error_deg at 12 h ≤ 0.5".
    pub fn describe(&self) -> String {
        let when = match self.time_s {
            Some(t) => format!(" at {} h", t / 3600.0),
            None => " (per run)".to_string(),
        };
        format!(
            "{} of {}{when} {} {}{}",
            self.statistic_name,
            self.metric,
            self.limit.symbol(),
            self.limit.value(),
            if self.strict { " (strict)" } else { "" }
        )
    }

    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.key.clone())
    }
}

/// Reads the study's `[[check]]` array. Names are resolved against the system's quantities by
/// [`resolve_checks`] once the system is read.
pub fn read_checks(root: &Section) -> Result<Vec<CheckSpec>, ConfigError> {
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
        let Some(parsed) = CheckStatistic::parse(&statistic) else {
            return Err(c.error(
                "statistic",
                format!(
                    "expected mean, mean_se, std, rms, min, max, pNN, abs_pNN, tolGG_CC, abs_tolGG_CC, circular_mean, circular_std, pass_probability or one of {}, got \"{statistic}\"",
                    POSITION_STATISTICS.join(", ")
                ),
            ));
        };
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
        let strict = c.opt_bool("strict")?.unwrap_or(false);
        c.finish()?;
        out.push(CheckSpec {
            key: format!("check[{i}]"),
            name,
            metric,
            statistic_name: statistic,
            statistic: parsed,
            time_s,
            limit,
            strict,
        });
    }
    Ok(out)
}

fn invalid(file: &Path, key: String, reason: String) -> ConfigError {
    ConfigError::Invalid {
        file: file.to_path_buf(),
        key,
        reason,
    }
}

/// Resolves every check against the study's quantities and grid: the metric must exist with
/// the right kind (per-time with `time_h`, per-run without, a position pair for a position
/// statistic), the time must be an output time, and the statistic must suit the quantity's
/// role. `file` is the name errors give.
pub fn resolve_checks(
    specs: Vec<CheckSpec>,
    view: &StudyView,
    grid: &StudyGrid,
    file: &Path,
) -> Result<Vec<Check>, ConfigError> {
    let per_run = per_run_ids(view);
    let per_run_names: Vec<String> = per_run.iter().map(|m| m.name.clone()).collect();
    let pairs = view.position_pairs();
    let positions: Vec<String> = pairs.iter().map(|p| p.label.clone()).collect();
    let metric_names = view.metric_names();
    let mut out = Vec::with_capacity(specs.len());
    for c in specs {
        let is_position_stat = matches!(c.statistic, CheckStatistic::Position(_));
        let (target, id) = match c.time_s {
            Some(t) => {
                // Indices into the tables' times (every stride-th output time).
                let stride = view.stats_stride();
                let interval_s = grid.output_interval_s * stride as f64;
                let steps = t / interval_s;
                if t > grid.duration_s * (1.0 + 1e-12) || (steps - steps.round()).abs() > 1e-6 {
                    let expected = if stride > 1 {
                        format!(
                            "a statistics time: a multiple of stats_interval_s = {interval_s} s"
                        )
                    } else {
                        format!("an output time: a multiple of output_interval_s = {interval_s} s")
                    };
                    return Err(invalid(
                        file,
                        format!("{}.time_h", c.key),
                        format!(
                            "expected {expected} up to duration_h = {} h, got {} h",
                            grid.duration_s / 3600.0,
                            t / 3600.0
                        ),
                    ));
                }
                let time = steps.round() as usize;
                if is_position_stat {
                    let Some(pair) = pairs.iter().find(|p| p.label == c.metric) else {
                        return Err(invalid(
                            file,
                            format!("{}.metric", c.key),
                            format!(
                                "statistic \"{}\" needs a position; expected one of {}, got \"{}\"",
                                c.statistic_name,
                                quoted(&positions),
                                c.metric
                            ),
                        ));
                    };
                    (
                        CheckTarget::Position {
                            pair: pair.clone(),
                            time,
                        },
                        None,
                    )
                } else {
                    let Some(m) = metric_names.iter().position(|m| *m == c.metric) else {
                        return Err(invalid(file, format!("{}.metric", c.key), format!(
                            "expected a per-time metric of this system ({}) with time_h, got \"{}\"; per-run quantities take no time_h",
                            quoted(&metric_names), c.metric)));
                    };
                    (
                        CheckTarget::Metric { metric: m, time },
                        Some(&view.metrics[m]),
                    )
                }
            }
            None => {
                if is_position_stat {
                    return Err(invalid(
                        file,
                        format!("{}.time_h", c.key),
                        format!(
                            "missing; position statistic \"{}\" is taken at an output time",
                            c.statistic_name
                        ),
                    ));
                }
                let Some(column) = per_run_names.iter().position(|n| *n == c.metric) else {
                    return Err(invalid(file, format!("{}.metric", c.key), format!(
                        "expected a per-run quantity ({}), or a per-time metric with time_h; got \"{}\"",
                        quoted(&per_run_names), c.metric)));
                };
                (CheckTarget::PerRun { column }, Some(&per_run[column]))
            }
        };
        let angle_rad_per_unit = id.and_then(|m| m.angle_error_rad_per_unit());
        if let (CheckStatistic::Sample(s), Some(id)) = (&c.statistic, id) {
            if s.needs_angle() && angle_rad_per_unit.is_none() {
                return Err(invalid(file, format!("{}.statistic", c.key), format!(
                    "\"{}\" needs a heading or azimuth error in deg, arcmin or arcsec; \"{}\" is not one", c.statistic_name, c.metric)));
            }
            if *s == Statistic::PassProbability && id.role != Role::PassFlag {
                return Err(invalid(
                    file,
                    format!("{}.statistic", c.key),
                    format!(
                        "\"pass_probability\" needs a pass_* column, got \"{}\"",
                        c.metric
                    ),
                ));
            }
        }
        out.push(Check {
            key: c.key,
            name: c.name,
            metric: c.metric,
            statistic_name: c.statistic_name,
            statistic: c.statistic,
            time_s: c.time_s,
            limit: c.limit,
            strict: c.strict,
            target,
            angle_rad_per_unit,
        });
    }
    Ok(out)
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
    /// Whether the check lets the study through: it passed, and, when strict, conclusively.
    /// A non-strict check gates on its value alone.
    pub fn gate_passed(&self) -> bool {
        self.passed && (self.conclusive || !self.check.strict)
    }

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
        let sure = match (self.conclusive, self.gate_passed()) {
            (true, _) => "",
            (false, true) => ", not conclusive at 95 %",
            (false, false) if self.passed => ", not conclusive at 95 %: fails the strict gate",
            (false, false) => ", not conclusive at 95 %",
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

/// The output times the checks read (indices into the study's output times): the slices
/// [`evaluate_checks`] needs from the per-time pass.
pub fn check_times(checks: &[Check]) -> Vec<usize> {
    checks
        .iter()
        .filter_map(|c| match &c.target {
            CheckTarget::Metric { time, .. } | CheckTarget::Position { time, .. } => Some(*time),
            CheckTarget::PerRun { .. } => None,
        })
        .collect()
}

/// Evaluates every check on a study's runs (checks are resolved against `view`'s study);
/// `slices` must hold the [`check_times`].
pub fn evaluate_checks(
    view: &StudyView,
    checks: &[Check],
    data: &StudyData,
    slices: &TimeSlices,
) -> Vec<CheckResult> {
    let per_run = if checks
        .iter()
        .any(|c| matches!(c.target, CheckTarget::PerRun { .. }))
    {
        per_run_columns(view, data)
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
            let sample = |values: &mut dyn Iterator<Item = f64>| match &c.statistic {
                CheckStatistic::Sample(s) => Sample::new(values, c.angle_rad_per_unit).estimate(s),
                CheckStatistic::Position(_) => None,
            };
            let estimate = match (&c.target, &c.statistic) {
                (CheckTarget::Position { pair, time }, CheckStatistic::Position(stat)) => slices
                    .position_at(pair, *time)
                    .and_then(|s| position_value(&s, stat)),
                (CheckTarget::Metric { metric, time }, _) => slices
                    .at(*metric, *time)
                    .and_then(|v| sample(&mut v.iter().copied())),
                (CheckTarget::PerRun { column }, _) => per_run
                    .get(*column)
                    .and_then(|(_, v)| sample(&mut v.iter().copied())),
                _ => None,
            }
            .unwrap_or(nan);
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
