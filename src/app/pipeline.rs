//! The one way finished runs become results, shared by `run`, `merge` and their sweep forms:
//! the chunk files of the finished shards are read into study data (per-run series streamed
//! into `series.parquet` on the way), the tables and manifest written, what they show printed,
//! the `--junit` report written, and the verdict formed: more failed runs than the allowance
//! (exit 1), then any `[[check]]` failing its gate (exit 3) — in a study, or in any cell of a
//! sweep. A specification (`[[specification]]`, `[sweep.specification]`) is a measurement, not
//! a gate: its pass probability is printed and reported; a `[[check]]` with `statistic =
//! "pass_probability"` makes it one.

use super::console::ConsoleText;
use super::error::CommandError;
use super::{headline, junit};
use crate::analysis::checks::CheckResult;
use crate::analysis::{StudyData, SummaryRow};
use crate::output::{self, Computation};
use crate::record::RunRecord;
use crate::shard::{self, ShardError, ShardManifest};
use crate::study::Study;
use crate::sweep::{self, Sweep, SweepWritten};
use std::path::Path;

/// The finished runs to make results of: a study's, or every cell's of a sweep, each with the
/// manifests of its finished shards (one for a run, N for a merge).
pub enum FinishedRuns<'a> {
    Study {
        study: &'a Study,
        shards: &'a [ShardManifest],
    },
    Sweep {
        design: &'a Sweep,
        /// One list per cell, in cell order; cell `k`'s chunks are under `cells/cell-<k>/`.
        shards: &'a [Vec<ShardManifest>],
        /// Threads for a refinement's runs (`[sweep.specification] resolution`; 0 = all cores).
        threads: usize,
    },
}

/// What the written results say besides their files.
pub struct Results {
    /// A study's `summary.parquet` rows, in memory (the numerical error is set beside them);
    /// empty for a sweep.
    pub summary: Vec<SummaryRow>,
    /// The gates: `Err` when more runs failed than allowed or a check fails. The results are
    /// written either way; the command ends with it once it has done the rest.
    pub verdict: Result<(), CommandError>,
}

/// Writes the results of `runs` into `out` (the caller holds its lock) and the JUnit report
/// into `junit` when given, printing what they show into `con`.
pub fn write_results(
    runs: FinishedRuns,
    out: &Path,
    junit: Option<&Path>,
    con: &mut ConsoleText,
) -> Result<Results, CommandError> {
    match runs {
        FinishedRuns::Study { study, shards } => write_study(study, shards, out, junit, con),
        FinishedRuns::Sweep {
            design,
            shards,
            threads,
        } => write_sweep(design, shards, threads, out, junit, con),
    }
}

fn write_study(
    study: &Study,
    shards: &[ShardManifest],
    out: &Path,
    junit: Option<&Path>,
    con: &mut ConsoleText,
) -> Result<Results, CommandError> {
    let mut series = series_writer(study, out)?;
    let mut add_series = series_sink(&mut series);
    let (data, computed) = shard::study_data(study, out, shards, 1, &mut add_series)?;
    drop(add_series);
    let written =
        output::write_study(out, study, &data, computed, series).map_err(CommandError::Writing)?;
    headline::study_lines(study, out, &data, computed, &written, con);
    if let Some(path) = junit {
        let suite = junit::study_suite(
            study,
            None,
            data.failed(),
            &written.checks,
            &written.summary,
            computed.wall_s,
        );
        write_junit(path, &study.name, &[suite])?;
    }
    let allowed = allowed_failures(study);
    let verdict = if data.failed() > allowed {
        Err(CommandError::RunsFailed {
            failed: data.failed(),
            runs: study.runs,
            allowance: format!(
                "study.max_failed_fraction = {} allows {allowed}",
                study.max_failed_fraction
            ),
        })
    } else {
        checks_verdict(&[&written.checks[..]])
    };
    Ok(Results {
        summary: written.summary,
        verdict,
    })
}

fn write_sweep(
    d: &Sweep,
    shards: &[Vec<ShardManifest>],
    threads: usize,
    out: &Path,
    junit: Option<&Path>,
    con: &mut ConsoleText,
) -> Result<Results, CommandError> {
    let cells = d.studies.len();
    let mut runs: Vec<(StudyData, Computation)> = Vec::with_capacity(cells);
    for (k, (study, manifests)) in d.studies.iter().zip(shards).enumerate() {
        let cell_out = sweep::cell_dir(out, k);
        runs.push(shard::study_data(
            study,
            &cell_out,
            manifests,
            cells,
            &mut |_| Ok(()),
        )?);
    }
    // A refinement's levels and runs beyond the grid's (nothing without a resolution).
    let refined = sweep::refine(d, &runs, threads).map_err(|e| match e {
        sweep::refine_runs::RefineError::Config(c) => CommandError::Config(c),
        sweep::refine_runs::RefineError::Threads(t) => CommandError::Threads(t),
    })?;
    let written = sweep::write_sweep(out, d, &runs, refined).map_err(CommandError::Writing)?;
    headline::sweep_lines(d, out, &runs, &written, con);
    if let Some(path) = junit {
        write_junit(path, &d.studies[0].name, &sweep_suites(d, &runs, &written))?;
    }
    let allowed: usize = d.studies.iter().map(allowed_failures).sum();
    let verdict = if written.failed > allowed {
        Err(CommandError::RunsFailed {
            failed: written.failed,
            runs: d.total_runs(),
            allowance: format!("study.max_failed_fraction allows {allowed}"),
        })
    } else {
        checks_verdict(&written.checks.iter().map(|c| &c[..]).collect::<Vec<_>>())
    };
    Ok(Results {
        summary: Vec::new(),
        verdict,
    })
}

/// The JUnit suites of a sweep: its failed runs against the allowance of all cells together
/// (what the exit code follows), then one suite per cell — its checks and its verdict (the
/// specification's, or without one `pass_all`); a cell's failed runs are shown there, not
/// judged.
fn sweep_suites(
    d: &Sweep,
    runs: &[(StudyData, Computation)],
    written: &SweepWritten,
) -> Vec<junit::TestSuite> {
    let base = &d.studies[0];
    let allowed: usize = d.studies.iter().map(allowed_failures).sum();
    let mut suites = vec![junit::TestSuite {
        name: format!("{} (sweep of {} cells)", base.name, d.cells.len()),
        cases: vec![junit::runs_case(
            &base.name,
            written.failed,
            d.total_runs(),
            &format!("study.max_failed_fraction allows {allowed}"),
            written.failed > allowed,
        )],
        properties: junit::properties(base, None),
        time_s: 0.0,
    }];
    for (k, ((study, c), (data, computed))) in d.studies.iter().zip(&d.cells).zip(runs).enumerate()
    {
        let label = format!("cell {} ({})", c.cell, d.describe_cell(c));
        let mut suite = junit::study_suite(
            study,
            Some(&label),
            data.failed(),
            &written.checks[k],
            &[],
            computed.wall_s,
        );
        suite.cases[0].failure = None;
        suite
            .cases
            .extend(junit::pass_all_case(study, written.pass_all[k]));
        suite
            .cases
            .extend(junit::specification_case(d, written.verdicts[k].as_ref()));
        suites.push(suite);
    }
    suites
}

fn write_junit(path: &Path, name: &str, suites: &[junit::TestSuite]) -> Result<(), CommandError> {
    junit::write(path, name, suites)
        .map_err(|e| CommandError::Io(format!("writing the JUnit report: {e}")))
}

/// Failed runs a study allows: `study.max_failed_fraction` of its runs, rounded down.
fn allowed_failures(study: &Study) -> usize {
    (study.max_failed_fraction * study.runs as f64).floor() as usize
}

/// `Err(ChecksViolated)` when any check of any cell (a study is one) fails its gate: violated,
/// or, strict, not conclusively passed.
fn checks_verdict(cells: &[&[CheckResult]]) -> Result<(), CommandError> {
    let all = || cells.iter().flat_map(|c| c.iter());
    let violated = all().filter(|r| !r.gate_passed()).count();
    if violated == 0 {
        return Ok(());
    }
    let inconclusive = all().filter(|r| r.passed && !r.gate_passed()).count();
    let strict = if inconclusive > 0 {
        format!(" ({inconclusive} passed but not conclusively, and are strict)")
    } else {
        String::new()
    };
    let failing_cells = cells
        .iter()
        .filter(|c| c.iter().any(|r| !r.gate_passed()))
        .count();
    let cells_text = if cells.len() > 1 {
        format!(" in {failing_cells} of {} cells", cells.len())
    } else {
        String::new()
    };
    Err(CommandError::ChecksViolated {
        violated,
        checks: all().count(),
        strict,
        cells: cells_text,
    })
}

/// The writer of `series.parquet` when the study asks for per-run series.
fn series_writer(
    study: &Study,
    out: &Path,
) -> Result<Option<output::series::SeriesWriter>, CommandError> {
    let metadata = output::provenance(study, &output::quantities(study));
    output::series::SeriesWriter::create(out, study, metadata).map_err(CommandError::Writing)
}

/// Hands each chunk of records to the series writer, if there is one.
fn series_sink(
    series: &mut Option<output::series::SeriesWriter>,
) -> impl FnMut(&[RunRecord]) -> Result<(), ShardError> + '_ {
    move |block| match series {
        Some(w) => w.add(block).map_err(ShardError::Output),
        None => Ok(()),
    }
}
