//! `[sweep.specification]`: what a design must meet — a per-run quantity, a limit and the
//! required pass probability (see `allocation` for what is computed from it). The limit is
//! read as a study's `[[specification]]` reads it (`crate::spec`); a specification with a
//! limit is also added to every cell's study as one, so each cell's rows of `runs.parquet`
//! carry its verdict `pass_<name>` (`name` defaults to `specification`).

use crate::config::{ConfigError, Section};
use crate::sampling::Domain;
pub use crate::spec::SpecLimit;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Specification {
    /// Its verdict column is `pass_<name>` (a limit on a quantity; a pass flag is its own).
    #[serde(default = "default_name")]
    pub name: String,
    pub quantity: String,
    pub limit: SpecLimit,
    pub required_probability: f64,
}

/// The name of a `[sweep.specification]` that gives none.
pub const DEFAULT_NAME: &str = "specification";

fn default_name() -> String {
    DEFAULT_NAME.to_string()
}

impl Specification {
    /// The specification as each cell's study takes it (None for a pass flag, which is
    /// already a column of its own).
    pub fn for_cells(&self) -> Option<crate::spec::StudySpecification> {
        (self.limit != SpecLimit::Flag).then(|| crate::spec::StudySpecification {
            key: "sweep.specification".into(),
            name: self.name.clone(),
            quantity: self.quantity.clone(),
            limit: self.limit,
        })
    }
}

/// Reads `[sweep.specification]` (None when absent). The quantity is checked against the
/// system's per-run quantities once the cells are read.
pub fn read_specification(sweep: &Section) -> Result<Option<Specification>, ConfigError> {
    let Some(s) = sweep.opt_section("specification")? else {
        return Ok(None);
    };
    let name = crate::spec::read_name(&s)?.unwrap_or_else(default_name);
    let quantity = crate::spec::read_quantity(&s)?;
    let limit = crate::spec::read_limit(&s)?;
    let required_probability = s.f64_in("required_probability", None, Domain::open(0.0, 1.0))?;
    s.finish()?;
    Ok(Some(Specification {
        name,
        quantity,
        limit,
        required_probability,
    }))
}
