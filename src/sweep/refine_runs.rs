//! The engine side of a refinement ([`mod@super::refine`]): which lines are refined and with how
//! many runs each, a cell read at each new level, its runs simulated, and the specification's
//! pass flags handed to the procedure.
//!
//! **The budget.** `run_budget` counts every run of the sweep, the grid's included (default ten
//! times the grid's). What is left after the grid is split evenly over the lines whose grid
//! straddles the confirmation threshold (a line where every level or none reaches it has
//! nothing to bracket and spends nothing); what a line leaves unspent goes to the lines after
//! it, and what is left at the end continues the confirmations the budget cut short
//! ([`super::refine::extend_confirmation`]). The confirmation runs m default to a twelfth of a line's share, in whole multiples of
//! the grid's runs per cell (at least one multiple): the confirmation climbs a lattice from a
//! start a few steps below the search's estimate, so it needs room for about eight levels
//! (fewer runs per level raise the threshold t a little, but a bracket needs the level that fails).
//!
//! **Exactness.** A level's runs are the same run indices as the grid's cells use, so run i
//! draws the same random inputs at every level (common random numbers) and a refined grid
//! level repeats the grid cell's runs exactly. That needs plain Monte Carlo (a Latin hypercube
//! or Sobol plan depends on the run count) and a step every cell shares.

use super::allocation::{fixed_label, lines, Specification};
use super::cells::CellQuantities;
use super::refine::{extend_confirmation, refine_line, threshold, LineRefinement, Settings};
use super::Sweep;
use crate::analysis::StudyData;
use crate::config::ConfigError;
use crate::sampling::Method;
use crate::study::Study;
use std::ops::Range;
use std::path::Path;

/// Runs simulated at a time for one level (bounds the records held in memory).
const BLOCK_RUNS: usize = 2000;

/// One refined line.
#[derive(Debug, Clone)]
pub struct LineResult {
    pub variable: String,
    /// The variable's index in the sweep.
    pub variable_index: usize,
    /// A cell of the line (its other coordinates are the line's).
    pub line_cell: usize,
    /// The other variables' levels on the line ("a = 1"; empty for one variable).
    pub fixed: String,
    pub refinement: LineRefinement,
}

/// Why a refinement could not run its levels.
#[derive(Debug, thiserror::Error)]
pub enum RefineError {
    /// A level the procedure chose that the study cannot take (a whole-number key, a domain).
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("cannot start threads: {0}")]
    Threads(String),
}

/// Refuses a refinement the engine cannot make exact: any sampling plan but plain Monte
/// Carlo, an automatic step, no numeric variable, a budget below the grid's runs.
pub fn check_refinable(
    spec: &Specification,
    variables: &[super::variables::Variable],
    studies: &[Study],
    file: &Path,
) -> Result<(), ConfigError> {
    if spec.resolution.is_none() {
        return Ok(());
    }
    let invalid = |key: &str, reason: String| ConfigError::Invalid {
        file: file.to_path_buf(),
        key: format!("{}.{key}", spec.key),
        reason,
    };
    if variables.iter().all(|v| v.is_categorical()) {
        return Err(invalid(
            "resolution",
            "a refinement adds levels between a numeric variable's: every swept variable here takes strings (designs), which have no levels between".into(),
        ));
    }
    for s in studies {
        if s.sampling.method != Method::MonteCarlo {
            let name = Method::ALL
                .iter()
                .position(|m| *m == s.sampling.method)
                .map_or("?", |k| Method::NAMES[k]);
            return Err(invalid(
                "resolution",
                format!("a refinement adds levels and runs 0..N of the same streams, which needs sampling.method = \"monte_carlo\" (a Latin hypercube or Sobol plan changes with the run count), got \"{name}\""),
            ));
        }
        if s.auto_step.is_some() {
            return Err(invalid(
                "resolution",
                "a refinement reads cells at new levels with the grid's step: expected study.step_s in seconds, got \"auto\"".into(),
            ));
        }
    }
    let grid: u64 = studies.iter().map(|s| s.runs as u64).sum();
    if let Some(b) = spec.run_budget {
        if b < grid {
            return Err(invalid(
                "run_budget",
                format!("expected at least the grid's {grid} runs (cells × runs per cell; the budget counts them), got {b}"),
            ));
        }
    }
    Ok(())
}

/// Refines every line of every numeric variable; `grid[k]` is cell k's pass flags (of every
/// specification together: [`CellQuantities::joint_passes`]). `spec` carries the settings
/// (required probability, resolution, budget) all the sweep's specifications share.
pub fn refine_sweep(
    d: &Sweep,
    spec: &Specification,
    grid: &[Vec<bool>],
    threads: usize,
) -> Result<Vec<LineResult>, RefineError> {
    let specs = &d.specifications;
    let Some(resolution) = spec.resolution else {
        return Ok(Vec::new());
    };
    let per_cell = d.studies[0].runs;
    let grid_runs = d.total_runs();
    let budget = spec.budget_runs(grid_runs);
    let left = budget.saturating_sub(grid_runs);
    let mut all: Vec<(usize, Vec<usize>)> = Vec::new();
    for (j, v) in d.sweep.variables.iter().enumerate() {
        if !v.is_categorical() {
            all.extend(lines(&d.cells, j).into_iter().map(|l| (j, l)));
        }
    }
    let fraction =
        |k: usize| grid[k].iter().filter(|p| **p).count() as f64 / grid[k].len().max(1) as f64;
    let straddles =
        |line: &[usize], t: f64| fraction(line[0]) >= t && line.iter().any(|k| fraction(*k) < t);
    let confirmation = |share: usize| {
        spec.confirmation_runs.map_or_else(
            || (share / 12 / per_cell.max(1)).max(1) * per_cell,
            |m| m as usize,
        )
    };
    // The lines to refine and each one's share: the share sets m, m the threshold, the
    // threshold which lines straddle it; a few rounds settle it (the count only falls).
    let mut count = all.len().max(1);
    for _ in 0..4 {
        let t = threshold(spec.required_probability, confirmation(left / count));
        let n = all.iter().filter(|(_, l)| straddles(l, t)).count().max(1);
        if n == count {
            break;
        }
        count = n;
    }
    let m = confirmation(left / count);
    let t = threshold(spec.required_probability, m);
    let mut straddling_left = all.iter().filter(|(_, l)| straddles(l, t)).count();
    let mut remaining = left;
    let mut out: Vec<LineResult> = Vec::new();
    let mut lines_settings: Vec<Settings> = Vec::new();
    for (j, line) in all {
        let share = match straddles(&line, t) {
            true => remaining / straddling_left.max(1),
            false => 0,
        };
        straddling_left = straddling_left.saturating_sub(usize::from(share > 0));
        let settings = Settings {
            required: spec.required_probability,
            resolution,
            budget_runs: share,
            confirmation_runs: m,
        };
        let levels: Vec<(f64, Vec<bool>)> = line
            .iter()
            .map(|k| (d.cells[*k].values[j], grid[*k].clone()))
            .collect();
        let like = &d.cells[line[0]];
        let mut studies: Vec<(f64, Study)> = Vec::new();
        let mut source = |x: f64, runs: Range<usize>| -> Result<Vec<bool>, RefineError> {
            let i = match studies.iter().position(|(y, _)| *y == x) {
                Some(i) => i,
                None => {
                    let mut values = like.values.clone();
                    values[j] = x;
                    studies.push((x, d.study_at(&values, like)?));
                    studies.len() - 1
                }
            };
            level_passes(&studies[i].1, specs, runs, threads)
        };
        let refinement = refine_line(&levels, &settings, &mut source)?;
        remaining -= refinement.runs_search + refinement.runs_confirmation;
        lines_settings.push(settings);
        out.push(LineResult {
            variable: d.sweep.variables[j].path.clone(),
            variable_index: j,
            line_cell: line[0],
            fixed: fixed_label(&d.sweep, &d.cells, &line, j),
            refinement,
        });
    }
    // What the lines left unspent goes on with the confirmations the budget cut short, in
    // line order (each continues its own fixed sequence: see `refine::extend_confirmation`).
    for (r, settings) in out.iter_mut().zip(&lines_settings) {
        if remaining < m {
            break;
        }
        let (j, like) = (r.variable_index, &d.cells[r.line_cell]);
        let mut source = |x: f64, runs: Range<usize>| -> Result<Vec<bool>, RefineError> {
            let mut values = like.values.clone();
            values[j] = x;
            level_passes(&d.study_at(&values, like)?, specs, runs, threads)
        };
        remaining -= extend_confirmation(&mut r.refinement, settings, remaining, &mut source)?;
    }
    Ok(out)
}

/// The pass flags of `runs` of `study`, each run passing when it passes every one of `specs`
/// (a failed run does not pass).
pub fn level_passes(
    study: &Study,
    specs: &[Specification],
    runs: Range<usize>,
    threads: usize,
) -> Result<Vec<bool>, RefineError> {
    let view = study.view();
    let mut out = Vec::with_capacity(runs.len());
    for block in crate::runner::chunks(runs, BLOCK_RUNS) {
        let ran = crate::runner::run_study(study, block, threads, &|| ())
            .map_err(|e| RefineError::Threads(e.to_string()))?;
        let data = StudyData::from_records(&view, &ran.records);
        let q = CellQuantities::of(&view, &data);
        out.extend(q.joint_passes(specs));
    }
    Ok(out)
}
