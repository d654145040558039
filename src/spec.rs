//! What a run must meet: a per-run quantity against a limit. A study's `[[specification]]`
//! entries each become a `pass_<name>` column of `runs.parquet` (true when the run meets it),
//! whose pass probability the summary gives with its Clopper–Pearson interval; a sweep's
//! `[sweep.specification]` uses the same limits (`sweep::spec`) and, with a limit, becomes
//! the same `pass_<name>` column in every cell.
//!
//! ```toml
//! [[specification]]
//! name = "dynamic_error"                 # the column is pass_dynamic_error
//! quantity = "heading_error_max_abs_deg" # a per-run quantity of runs.parquet
//! below = 3.0                            # or `above = x`, or `abs_below = x` (|value| ≤ x)
//! ```
//!
//! A run whose quantity is not a finite number (a settle point never reached) does not pass.

use crate::config::{is_near, ConfigError, Section};
use crate::record::MetricId;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How a run passes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpecLimit {
    /// A pass flag: the run passes when it is 1.
    Flag,
    Below(f64),
    Above(f64),
    AbsBelow(f64),
}

impl std::fmt::Display for SpecLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpecLimit::Flag => write!(f, "= pass"),
            SpecLimit::Below(x) => write!(f, "≤ {x}"),
            SpecLimit::Above(x) => write!(f, "≥ {x}"),
            SpecLimit::AbsBelow(x) => write!(f, "|·| ≤ {x}"),
        }
    }
}

impl SpecLimit {
    pub fn passes(&self, v: f64) -> bool {
        v.is_finite()
            && match *self {
                SpecLimit::Flag => v >= 0.5,
                SpecLimit::Below(x) => v <= x,
                SpecLimit::Above(x) => v >= x,
                SpecLimit::AbsBelow(x) => v.abs() <= x,
            }
    }

    /// The limit's value (None for a pass flag).
    pub fn value(&self) -> Option<f64> {
        match *self {
            SpecLimit::Flag => None,
            SpecLimit::Below(x) | SpecLimit::Above(x) | SpecLimit::AbsBelow(x) => Some(x),
        }
    }

    /// "heading_error_max_abs_deg ≤ 3", "|settle_point_error_deg| ≤ 1.5".
    pub fn describe(&self, quantity: &str) -> String {
        match self {
            SpecLimit::AbsBelow(x) => format!("|{quantity}| ≤ {x}"),
            other => format!("{quantity} {other}"),
        }
    }
}

/// Reads the limit of a specification section: one of `below`, `above`, `abs_below`, or none
/// (a pass flag).
pub fn read_limit(s: &Section) -> Result<SpecLimit, ConfigError> {
    let limits = [
        ("below", s.opt_f64("below")?),
        ("above", s.opt_f64("above")?),
        ("abs_below", s.opt_f64("abs_below")?),
    ];
    let given: Vec<_> = limits.iter().filter(|(_, v)| v.is_some()).collect();
    match given.as_slice() {
        [] => Ok(SpecLimit::Flag),
        [("below", Some(x))] => Ok(SpecLimit::Below(*x)),
        [("above", Some(x))] => Ok(SpecLimit::Above(*x)),
        [("abs_below", Some(x))] => Ok(SpecLimit::AbsBelow(*x)),
        _ => Err(s.error(
            given[1].0,
            "give one of `below`, `above`, `abs_below`, not several",
        )),
    }
}

/// Reads a specification's `name` (None when absent): up to 64 lower-case letters, digits
/// and `_`, since its verdict is the column `pass_<name>`.
pub fn read_name(s: &Section) -> Result<Option<String>, ConfigError> {
    let Some(name) = s.opt_str("name")? else {
        return Ok(None);
    };
    if name.is_empty()
        || name.len() > 64
        || !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    {
        return Err(s.error(
            "name",
            format!("expected up to 64 lower-case letters, digits and _ (the column is pass_<name>), got \"{name}\""),
        ));
    }
    Ok(Some(name.to_string()))
}

/// Reads a specification's `quantity` (a per-run quantity, resolved later).
pub fn read_quantity(s: &Section) -> Result<String, ConfigError> {
    Ok(s.opt_str("quantity")?
        .ok_or_else(|| {
            s.error(
                "quantity",
                "missing; expected a per-run quantity of runs.parquet",
            )
        })?
        .to_string())
}

/// A study-level `[[specification]]`: a name, a per-run quantity and its limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudySpecification {
    /// Its key path in the file, `specification[i]`, for messages.
    #[serde(skip)]
    pub key: String,
    pub name: String,
    pub quantity: String,
    pub limit: SpecLimit,
}

impl StudySpecification {
    /// The `runs.parquet` column of its verdict.
    pub fn column(&self) -> String {
        format!("pass_{}", self.name)
    }
}

/// Reads the study's `[[specification]]` array. Names are checked here (letters, digits and
/// `_`, distinct); quantities are resolved against the system's per-run quantities by the
/// study once its system is read.
pub fn read_specifications(root: &Section) -> Result<Vec<StudySpecification>, ConfigError> {
    let mut out: Vec<StudySpecification> = Vec::new();
    for (i, s) in root.array_of_sections("specification")?.iter().enumerate() {
        let name = read_name(s)?.ok_or_else(|| {
            s.error(
                "name",
                "missing; expected a name of letters, digits and _ (the column is pass_<name>)",
            )
        })?;
        if let Some(j) = out.iter().position(|o| o.name == name) {
            return Err(s.error(
                "name",
                format!("expected a name no other specification has; specification[{j}] is also \"{name}\""),
            ));
        }
        let quantity = read_quantity(s)?;
        let limit = read_limit(s)?;
        if limit == SpecLimit::Flag {
            return Err(s.error(
                "below",
                "missing; expected a limit `below = x`, `above = x` or `abs_below = x`",
            ));
        }
        s.finish()?;
        out.push(StudySpecification {
            key: format!("specification[{i}]"),
            name,
            quantity,
            limit,
        });
    }
    Ok(out)
}

/// Checks each specification against the study's per-run quantities `per_run` (those before
/// the verdicts): its quantity must be one of them and not a pass flag, and its column
/// `pass_<name>` must not be one. `file` is the name errors give.
pub fn resolve_specifications(
    specs: &[StudySpecification],
    per_run: &[MetricId],
    file: &Path,
) -> Result<(), ConfigError> {
    let invalid = |key: String, reason: String| ConfigError::Invalid {
        file: file.to_path_buf(),
        key,
        reason,
    };
    for s in specs {
        match per_run.iter().find(|m| m.name == s.quantity) {
            None => {
                let names: Vec<&str> = per_run
                    .iter()
                    .filter(|m| !m.is_pass_flag())
                    .map(|m| m.name.as_str())
                    .collect();
                let hint = names
                    .iter()
                    .find(|n| is_near(n, &s.quantity))
                    .map(|n| format!("did you mean \"{n}\"? "))
                    .unwrap_or_default();
                return Err(invalid(
                    format!("{}.quantity", s.key),
                    format!(
                        "{hint}expected a per-run quantity of this study ({}), got \"{}\"",
                        names
                            .iter()
                            .map(|n| format!("\"{n}\""))
                            .collect::<Vec<_>>()
                            .join(", "),
                        s.quantity
                    ),
                ));
            }
            Some(m) if m.is_pass_flag() => {
                return Err(invalid(
                    format!("{}.quantity", s.key),
                    format!(
                        "expected a numeric per-run quantity; \"{}\" is already a pass flag (its pass probability is in the summary)",
                        s.quantity
                    ),
                ))
            }
            Some(_) => {}
        }
        if per_run.iter().any(|m| m.name == s.column()) {
            return Err(invalid(
                format!("{}.name", s.key),
                format!(
                    "expected a name whose column is new; runs.parquet already has \"{}\"",
                    s.column()
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::SpecLimit;

    #[test]
    fn limits_pass_by_their_inequality_and_never_on_nan() {
        assert!(SpecLimit::Below(3.0).passes(3.0));
        assert!(!SpecLimit::Below(3.0).passes(3.01));
        assert!(SpecLimit::Above(1.0).passes(1.5));
        assert!(SpecLimit::AbsBelow(1.5).passes(-1.5));
        assert!(!SpecLimit::AbsBelow(1.5).passes(-1.51));
        assert!(!SpecLimit::Below(3.0).passes(f64::NAN));
        assert!(!SpecLimit::AbsBelow(3.0).passes(f64::INFINITY));
    }
}
