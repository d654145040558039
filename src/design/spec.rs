//! `[sweep.specification]`: what a design must meet — a per-run quantity, a limit and the
//! required pass probability (see `allocation` for what is computed from it).

use crate::config::{ConfigError, Section};
use crate::sampling::Domain;
use serde::{Deserialize, Serialize};

/// How a run passes the specification.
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
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Specification {
    pub quantity: String,
    pub limit: SpecLimit,
    pub required_probability: f64,
}

/// Reads `[sweep.specification]` (None when absent). The quantity is checked against the
/// system's per-run quantities once the cells are read.
pub fn read_specification(sweep: &Section) -> Result<Option<Specification>, ConfigError> {
    let Some(s) = sweep.opt_section("specification")? else {
        return Ok(None);
    };
    let quantity = s
        .opt_str("quantity")?
        .ok_or_else(|| {
            s.error(
                "quantity",
                "missing; expected a per-run quantity of runs.parquet",
            )
        })?
        .to_string();
    let limits = [
        ("below", s.opt_f64("below")?),
        ("above", s.opt_f64("above")?),
        ("abs_below", s.opt_f64("abs_below")?),
    ];
    let given: Vec<_> = limits.iter().filter(|(_, v)| v.is_some()).collect();
    let limit = match given.as_slice() {
        [] => SpecLimit::Flag,
        [("below", Some(x))] => SpecLimit::Below(*x),
        [("above", Some(x))] => SpecLimit::Above(*x),
        [("abs_below", Some(x))] => SpecLimit::AbsBelow(*x),
        _ => {
            return Err(s.error(
                given[1].0,
                "give one of `below`, `above`, `abs_below`, not several",
            ))
        }
    };
    let required_probability = s.f64_in("required_probability", None, Domain::open(0.0, 1.0))?;
    s.finish()?;
    Ok(Some(Specification {
        quantity,
        limit,
        required_probability,
    }))
}
