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
    /// `resolution`: refine the allocation to a bracket this wide, in the swept variable's
    /// unit (`super::refine`). Absent from the manifest without it, so the config hash of a
    /// sweep without it is unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<f64>,
    /// `run_budget`: most runs of the whole sweep, the grid's included (default ten times the
    /// grid's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run_budget: Option<u64>,
    /// `confirmation_runs`: runs per confirmation level (default from the budget).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confirmation_runs: Option<u64>,
}

/// The run budget of a refinement that gives none: this many times the grid's runs.
pub const DEFAULT_BUDGET_FACTOR: u64 = 10;

/// The name of a `[sweep.specification]` that gives none.
pub const DEFAULT_NAME: &str = "specification";

fn default_name() -> String {
    DEFAULT_NAME.to_string()
}

impl Specification {
    /// The refinement's budget: `run_budget`, or ten times the grid's runs.
    pub fn budget_runs(&self, grid_runs: usize) -> usize {
        self.run_budget
            .map_or(DEFAULT_BUDGET_FACTOR as usize * grid_runs, |b| b as usize)
    }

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
    let resolution = match s.opt_f64("resolution")? {
        Some(r) if r <= 0.0 => {
            return Err(s.error(
                "resolution",
                format!("expected a width > 0 in the swept variable's unit, got {r}"),
            ))
        }
        r => r,
    };
    let run_budget = s.opt_u64("run_budget")?;
    let confirmation_runs = s.opt_u64("confirmation_runs")?;
    for (key, given) in [
        ("run_budget", run_budget.is_some()),
        ("confirmation_runs", confirmation_runs.is_some()),
    ] {
        if given && resolution.is_none() {
            return Err(s.error(
                key,
                "applies to a refinement: give `resolution` too (the bracket's width in the swept variable's unit)",
            ));
        }
    }
    if confirmation_runs == Some(0) {
        return Err(s.error("confirmation_runs", "expected a whole number ≥ 1, got 0"));
    }
    s.finish()?;
    Ok(Some(Specification {
        name,
        quantity,
        limit,
        required_probability,
        resolution,
        run_budget,
        confirmation_runs,
    }))
}
