//! `[sweep.specification]`: what a design must meet — a per-run quantity, a limit and the
//! required pass probability (see `allocation` for what is computed from it). The limit is
//! read as a study's `[[specification]]` reads it (`crate::spec`).

use crate::config::{ConfigError, Section};
use crate::sampling::Domain;
pub use crate::spec::SpecLimit;
use serde::{Deserialize, Serialize};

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
    let quantity = crate::spec::read_quantity(&s)?;
    let limit = crate::spec::read_limit(&s)?;
    let required_probability = s.f64_in("required_probability", None, Domain::open(0.0, 1.0))?;
    s.finish()?;
    Ok(Some(Specification {
        quantity,
        limit,
        required_probability,
    }))
}
