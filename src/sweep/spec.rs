//! `[sweep.specification]`: what a design must meet — a per-run quantity, a limit and the
//! required pass probability (see `allocation` for what is computed from it). The limit is
//! read as a study's `[[specification]]` reads it (`crate::spec`); a specification with a
//! limit is also added to every cell's study as one, so each cell's rows of `runs.parquet`
//! carry its verdict `pass_<name>` (`name` defaults to `specification`).
//!
//! **Several specifications** (`[[sweep.specification]]`, an array of tables) are judged
//! together by one per-run flag: run i passes when it passes every specification. The
//! allocation, the refinement and the frontier are of that joint flag, so their statements
//! stay single 95 % statements about P(every specification passes) — no split of the 5 %
//! between specifications is needed, since the joint flag is one Bernoulli variable per run.
//! That needs one required probability and one refinement for all: `required_probability`
//! is the same in each, and `resolution`, `run_budget` and `confirmation_runs` are given on
//! the first (a later one may repeat them with the same value).

use crate::config::{ConfigError, Section};
use crate::sampling::Domain;
pub use crate::spec::SpecLimit;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Specification {
    /// Its key path in the file (`sweep.specification`, or `sweep.specification[i]` in an
    /// array), for messages.
    #[serde(skip)]
    pub key: String,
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
            key: self.key.clone(),
            name: self.name.clone(),
            quantity: self.quantity.clone(),
            limit: self.limit,
        })
    }
}

/// The column prefix of several specifications' joint verdict in `cells.parquet`
/// (`spec.joint.probability`, …); a specification of several may not take it as its name.
pub const JOINT: &str = "joint";

/// Reads `[sweep.specification]` or `[[sweep.specification]]` (empty when absent). The
/// quantities are checked against the system's per-run quantities once the cells are read.
pub fn read_specifications(sweep: &Section) -> Result<Vec<Specification>, ConfigError> {
    let sections = sweep.table_or_array_of_sections("specification")?;
    let mut out: Vec<Specification> = Vec::with_capacity(sections.len());
    for s in &sections {
        let spec = read_one(s, out.first())?;
        if sections.len() > 1 {
            if spec.name == JOINT {
                return Err(s.error(
                    "name",
                    format!("expected another name: \"{JOINT}\" names the joint verdict of several specifications (spec.{JOINT}.* in cells.parquet)"),
                ));
            }
            if let Some(other) = out.iter().find(|o| o.name == spec.name) {
                return Err(s.error(
                    "name",
                    format!(
                        "expected a name of its own: {} is already named \"{}\" (each specification of several needs a `name`: its verdict column is pass_<name>)",
                        other.key, spec.name
                    ),
                ));
            }
        }
        out.push(spec);
    }
    Ok(out)
}

/// One specification; `first` is the first of several (whose required probability and
/// refinement every later one shares).
fn read_one(s: &Section, first: Option<&Specification>) -> Result<Specification, ConfigError> {
    let name = crate::spec::read_name(s)?.unwrap_or_else(default_name);
    let quantity = crate::spec::read_quantity(s)?;
    let limit = crate::spec::read_limit(s)?;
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
    if first.is_none() {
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
    }
    if confirmation_runs == Some(0) {
        return Err(s.error("confirmation_runs", "expected a whole number ≥ 1, got 0"));
    }
    s.finish()?;
    let mut spec = Specification {
        key: s.key_path("").trim_end_matches('.').to_string(),
        name,
        quantity,
        limit,
        required_probability,
        resolution,
        run_budget,
        confirmation_runs,
    };
    if let Some(f) = first {
        shared_with_first(s, &mut spec, f)?;
    }
    Ok(spec)
}

/// A later specification of several shares the first's required probability and refinement:
/// a value it repeats must be the first's, one it leaves out is the first's.
fn shared_with_first(
    s: &Section,
    spec: &mut Specification,
    first: &Specification,
) -> Result<(), ConfigError> {
    let why = "several specifications are judged together by one per-run flag (every specification passes), with one required probability and one refinement";
    if spec.required_probability != first.required_probability {
        return Err(s.error(
            "required_probability",
            format!(
                "expected {} as in {} ({why}), got {}",
                first.required_probability, first.key, spec.required_probability
            ),
        ));
    }
    let differs = |key: &str, given: Option<String>, firsts: Option<String>| {
        match (given, firsts)
    {
        (Some(g), Some(f)) if g != f => Some(s.error(
            key,
            format!("expected {f} as in {} ({why}), got {g}", first.key),
        )),
        (Some(g), None) => Some(s.error(
            key,
            format!(
                "expected it on the first specification, {} ({why}; a later one may only repeat it), got {g} here alone",
                first.key
            ),
        )),
        _ => None,
    }
    };
    let text = |x: Option<f64>| x.map(|v| v.to_string());
    let whole = |x: Option<u64>| x.map(|v| v.to_string());
    for (key, given, firsts) in [
        ("resolution", text(spec.resolution), text(first.resolution)),
        (
            "run_budget",
            whole(spec.run_budget),
            whole(first.run_budget),
        ),
        (
            "confirmation_runs",
            whole(spec.confirmation_runs),
            whole(first.confirmation_runs),
        ),
    ] {
        if let Some(e) = differs(key, given, firsts) {
            return Err(e);
        }
    }
    spec.resolution = first.resolution;
    spec.run_budget = first.run_budget;
    spec.confirmation_runs = first.confirmation_runs;
    Ok(())
}
