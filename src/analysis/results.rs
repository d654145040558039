//! Every statistic of a finished study, computed from its runs in one place: the per-time
//! tables (one windowed pass over the series, which also keeps the time slices the summary and
//! the checks read), the summary, the convergence of its statistics with the run count,
//! sensitivity, Sobol indices for a Saltelli plan, and the `[[check]]` verdicts. No I/O but
//! reading series from the chunk files when they are not held in memory; `output` turns the
//! result into tables.

use super::checks::{check_times, evaluate_checks, Check, CheckResult};
use super::{
    convergence, per_time_tables, sensitivity_table, sobol_table, study_summary, PerTimeTables,
    SensitivityRow, SobolRow, StudyData, StudyView, SummaryRow,
};

/// A finished study's statistics.
pub struct StudyResults {
    pub per_time: PerTimeTables,
    pub summary: Vec<SummaryRow>,
    pub convergence: Vec<SummaryRow>,
    pub sensitivity: Vec<SensitivityRow>,
    /// For a Saltelli plan only.
    pub sobol: Option<Vec<SobolRow>>,
    pub checks: Vec<CheckResult>,
}

/// Computes every statistic of the study seen through `view` from `data`: `checks` are its
/// `[[check]]`s, `periodic_inputs` the sampled inputs that enter sensitivity as sin and cos,
/// `saltelli_base_runs` the base sample of a Saltelli plan. Fails only when series read from
/// the chunk files cannot be read.
pub fn study_results(
    view: &StudyView,
    data: &StudyData,
    checks: &[Check],
    periodic_inputs: &[String],
    saltelli_base_runs: Option<usize>,
) -> std::io::Result<StudyResults> {
    // One pass over the series gives every per-time table and the slices at the times the
    // summary (the final time) and the checks read.
    let mut keep = check_times(checks);
    keep.extend(view.times_s.len().checked_sub(1));
    let per_time = per_time_tables(view, &data.series, &keep)?;
    let slices = &per_time.slices;
    let summary = study_summary(view, data, slices);
    let convergence = convergence(view, data, slices);
    let sensitivity = sensitivity_table(view, data, periodic_inputs);
    let sobol = saltelli_base_runs.map(|n| sobol_table(view, data, n));
    let checks = evaluate_checks(view, checks, data, slices);
    Ok(StudyResults {
        per_time,
        summary,
        convergence,
        sensitivity,
        sobol,
        checks,
    })
}
