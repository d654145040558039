//! Sweep studies: a `[sweep]` of design variables over levels, each cell a full Monte Carlo
//! study of N runs, run as one job on one runner, and the tables that compare the cells.
//!
//! **Common random numbers.** Every random number of run i is a function of (seed, stream key,
//! i) — a parameter's stream key is its config path, which a sweep does not change. So run i of
//! every cell draws the same random inputs: a tolerance swept from 1 % to 2 % scales the same
//! uniform draw, and differences between cells are the design's, not sampling noise. The
//! neighbouring-cell differences in `cell_differences.parquet` are therefore paired run by run.

pub mod allocation;
mod answer_tables;
pub mod cells;
pub mod frontier;
pub mod refine;
pub mod refine_runs;
pub mod spec;
pub mod variables;

use crate::analysis::checks::CheckResult;
use crate::analysis::{per_run_ids, StudyData};
use crate::config::{ConfigError, ReadContext, Section};
use crate::output::manifest::Quantities;
use crate::output::tables::nullable;
use crate::output::{self, Computation, OutputError};
use crate::record::RunFailure;
use crate::study::{parse_study_table, Overrides, Study};
use crate::systems::{SystemKind, REGISTRY};
use allocation::{allocate, cell_verdict, verdict_of, AllocationRow, CellVerdict, Specification};
use cells::{cell_checks, cell_statistics, differences, CellDifference, CellQuantities};
use polars::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;
use variables::{read_sweep, CellCoords, SweepConfig};

/// Where a sweep keeps its cells' chunk files while it runs: `out/cells/`.
pub fn cells_dir(out: &Path) -> std::path::PathBuf {
    out.join("cells")
}

/// The chunk-file folder of cell `k`: `out/cells/cell-<k>/` (its shards below it).
pub fn cell_dir(out: &Path, k: usize) -> std::path::PathBuf {
    cells_dir(out).join(format!("cell-{k}"))
}

/// A study file read: one study, or a sweep of cells.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // one value per command, matched once: a box buys nothing
pub enum Loaded {
    Study(Study),
    Sweep(Sweep),
}

/// A sweep: its variables, its cells and each cell's validated study.
#[derive(Debug)]
pub struct Sweep {
    pub sweep: SweepConfig,
    pub cells: Vec<CellCoords>,
    pub studies: Vec<Study>,
    /// `[sweep.specification]` (one) or `[[sweep.specification]]` (several, judged together:
    /// see [`Sweep::joint`]); empty without one.
    pub specifications: Vec<Specification>,
    /// What the cells were read from (a refinement reads cells at new levels from it).
    pub source: CellSource,
}

impl Sweep {
    /// The study at coordinates `values` (a cell between the grid's levels), with the
    /// specification judged in it as in every cell; `like` is the grid cell it stands beside
    /// (its index names it in errors, its one-at-a-time variable is kept).
    pub fn study_at(&self, values: &[f64], like: &CellCoords) -> Result<Study, ConfigError> {
        let c = CellCoords {
            cell: like.cell,
            values: values.to_vec(),
            varied: like.varied,
        };
        let mut study = self.source.study(&self.sweep, &c)?;
        for cell_spec in self.specifications.iter().filter_map(|s| s.for_cells()) {
            crate::spec::resolve_specifications(
                std::slice::from_ref(&cell_spec),
                &per_run_ids(&study.view()),
                &self.sweep.file,
            )?;
            study.specifications.push(cell_spec);
        }
        Ok(study)
    }

    /// The settings every specification shares — the required probability and the
    /// refinement (`resolution`, `run_budget`, `confirmation_runs`) — held by the first
    /// (None without a specification). With several, the allocation, the refinement and the
    /// frontier judge the joint flag, "every specification passes in this run"
    /// ([`cells::CellQuantities::joint_passes`]), against them.
    pub fn joint(&self) -> Option<&Specification> {
        self.specifications.first()
    }

    /// What a run must meet: "settle_point_error_deg |x| ≤ 1.5" for one specification, each
    /// one's name and limit joined by "and" for several.
    pub fn describe_specifications(&self) -> String {
        match &self.specifications[..] {
            [one] => one.limit.describe(&one.quantity),
            several => several
                .iter()
                .map(|s| format!("{} ({})", s.limit.describe(&s.quantity), s.name))
                .collect::<Vec<_>>()
                .join(" and "),
        }
    }

    /// Runs per cell × cells.
    pub fn total_runs(&self) -> usize {
        self.studies.iter().map(|s| s.runs).sum()
    }

    /// "compass.x = 1, compass.y = 5" for a cell.
    pub fn describe_cell(&self, c: &CellCoords) -> String {
        describe(&self.sweep, c)
    }
}

/// Reads a study file: a sweep if it has `[sweep]`, else one study.
pub fn load(path: &Path, overrides: &Overrides) -> Result<Loaded, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    parse(&text, path, overrides, REGISTRY)
}

/// [`load`] on text; `file` is the name errors give (with the line and column of the key).
pub fn parse(
    text: &str,
    file: &Path,
    overrides: &Overrides,
    registry: &[SystemKind],
) -> Result<Loaded, ConfigError> {
    parse_text(text, file, overrides, registry).map_err(|e| e.located(text))
}

fn parse_text(
    text: &str,
    file: &Path,
    overrides: &Overrides,
    registry: &[SystemKind],
) -> Result<Loaded, ConfigError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let ctx = ReadContext::new(file);
    let root = Section::root(&ctx, &table);
    let Some((sweep, specifications)) = read_sweep(&root, &table)? else {
        return parse_study_table(table, file, overrides, registry).map(Loaded::Study);
    };
    let cells = sweep.cells();
    let source = CellSource {
        table,
        overrides: overrides.clone(),
        registry: registry.to_vec(),
    };
    let mut studies = Vec::with_capacity(cells.len());
    for c in &cells {
        studies.push(source.study(&sweep, c)?);
    }
    for spec in &specifications {
        let ids = per_run_ids(&studies[0].view());
        match ids.iter().find(|m| m.name == spec.quantity) {
            None => {
                return Err(ConfigError::Invalid {
                    file: file.to_path_buf(),
                    key: format!("{}.quantity", spec.key),
                    reason: format!(
                        "{}expected a per-run quantity of this system ({}), got \"{}\"",
                        ids.iter()
                            .find(|m| crate::config::is_near(&m.name, &spec.quantity))
                            .map(|m| format!("did you mean \"{}\"? ", m.name))
                            .unwrap_or_default(),
                        ids.iter().map(|m| format!("\"{}\"", m.name)).collect::<Vec<_>>().join(", "),
                        spec.quantity
                    ),
                })
            }
            Some(m) if m.is_pass_flag() != (spec.limit == allocation::SpecLimit::Flag) => {
                return Err(ConfigError::Invalid {
                    file: file.to_path_buf(),
                    key: format!("{}.quantity", spec.key),
                    reason: format!(
                        "\"{}\" {}; a pass_* flag takes no limit, any other quantity needs `below`, `above` or `abs_below`",
                        spec.quantity,
                        if m.is_pass_flag() { "is a pass flag" } else { "is not a pass flag" }
                    ),
                })
            }
            Some(_) => {}
        }
        // With a limit, each cell's study judges it as a `[[specification]]`: its rows of
        // runs.parquet carry `pass_<name>`, and its summary the pass probability.
        if let Some(cell_spec) = spec.for_cells() {
            for study in &mut studies {
                crate::spec::resolve_specifications(
                    std::slice::from_ref(&cell_spec),
                    &per_run_ids(&study.view()),
                    file,
                )?;
                study.specifications.push(cell_spec.clone());
            }
        }
    }
    if let Some(spec) = specifications.first() {
        refine_runs::check_refinable(spec, &sweep.variables, &studies, file)?;
    }
    Ok(Loaded::Sweep(Sweep {
        sweep,
        cells,
        studies,
        specifications,
        source,
    }))
}

/// What a cell's study is read from: the study file's table, the command line's overrides and
/// the systems it may name — kept so that a refinement can read a cell at a level between the
/// grid's.
pub struct CellSource {
    table: toml::Table,
    overrides: Overrides,
    registry: Vec<SystemKind>,
}

impl std::fmt::Debug for CellSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CellSource").finish_non_exhaustive()
    }
}

impl CellSource {
    /// The study of cell `c`: the study file with the cell's levels set, read and validated
    /// like any study (an error names the cell).
    fn study(&self, sweep: &SweepConfig, c: &CellCoords) -> Result<Study, ConfigError> {
        let file = sweep.file.as_path();
        let t = sweep
            .cell_table(&self.table, c)
            .map_err(|(k, reason)| ConfigError::Invalid {
                file: file.to_path_buf(),
                key: format!("sweep.variable[{k}].path"),
                reason: format!(
                    "in sweep cell {} ({}): {reason}",
                    c.cell,
                    describe(sweep, c)
                ),
            })?;
        let in_cell = |reason: String| {
            format!(
                "in sweep cell {} ({}): {reason}",
                c.cell,
                describe(sweep, c)
            )
        };
        parse_study_table(t, file, &self.overrides, &self.registry).map_err(|e| match e {
            ConfigError::Invalid { file, key, reason } => ConfigError::Invalid {
                file,
                key,
                reason: in_cell(reason),
            },
            // An error in a design file the cell names (located in that file).
            ConfigError::Located {
                file,
                line,
                column,
                key,
                reason,
            } => ConfigError::Located {
                file,
                line,
                column,
                key,
                reason: in_cell(reason),
            },
            other => other,
        })
    }
}

fn describe(sweep: &SweepConfig, c: &CellCoords) -> String {
    sweep
        .variables
        .iter()
        .zip(&c.values)
        .map(|(v, x)| format!("{} = {}", v.path, v.label(*x)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The refined allocation, one row per line (with `resolution`).
pub const REFINED_TABLE: &str = "allocation_refined.parquet";
/// Every look of a refinement: level, stage, runs, passes, bound.
pub const LOOKS_TABLE: &str = "refinement_looks.parquet";
/// The feasible frontier (two or more numeric variables of a full factorial, a specification).
pub const FRONTIER_TABLE: &str = "frontier.parquet";

/// The refinement of a finished grid (`[sweep.specification] resolution`; nothing without
/// one): each line's levels between the grid's and runs beyond them, on `threads` threads.
pub fn refine(
    d: &Sweep,
    runs: &[(StudyData, Computation)],
    threads: usize,
) -> Result<Vec<refine_runs::LineResult>, refine_runs::RefineError> {
    let Some(spec) = d.joint().filter(|s| s.resolution.is_some()) else {
        return Ok(Vec::new());
    };
    let grid: Vec<Vec<bool>> = d
        .studies
        .iter()
        .zip(runs)
        .map(|(study, (data, _))| {
            CellQuantities::of(&study.view(), data).joint_passes(&d.specifications)
        })
        .collect();
    refine_runs::refine_sweep(d, spec, &grid, threads)
}

/// What a finished sweep wrote, for the command line.
pub struct SweepWritten {
    /// Each cell's verdict: its specification's, or with several the joint one (every
    /// specification passes); None without a specification.
    pub verdicts: Vec<Option<CellVerdict>>,
    /// With several specifications, each cell's verdict of each (in their order); empty
    /// lists otherwise.
    pub each: Vec<Vec<CellVerdict>>,
    /// Each cell's `pass_all` probability with its 95 % Clopper–Pearson interval (None for a
    /// system without pass flags): a compliance scenario's verdict per design.
    pub pass_all: Vec<Option<[f64; 3]>>,
    pub allocation: Vec<AllocationRow>,
    /// The refined allocation per line (`resolution`; empty without one).
    pub refined: Vec<refine_runs::LineResult>,
    /// The feasible frontier (empty without one: see [`frontier::applies`]).
    pub frontier: Vec<frontier::FrontierPoint>,
    pub failed: usize,
    /// Each cell's `[[check]]` results (the gates a sweep's exit code follows).
    pub checks: Vec<Vec<CheckResult>>,
}

/// The coordinate columns a sweep adds to every table: `cell`, then one per variable named by
/// its path (`<path>.level` when the table already has a column of that name, as runs.parquet
/// has for a swept parameter that is also sampled).
fn add_cell_columns(df: &mut DataFrame, design: &Sweep, c: &CellCoords) -> PolarsResult<()> {
    let h = df.height();
    df.insert_column(0, Column::new("cell".into(), vec![c.cell as u32; h]))?;
    for (k, (v, x)) in design.sweep.variables.iter().zip(&c.values).enumerate() {
        let name = if df.column(&v.path).is_ok() {
            format!("{}.level", v.path)
        } else {
            v.path.clone()
        };
        let column = match v.is_categorical() {
            true => Column::new(name.into(), vec![v.label(*x); h]),
            false => Column::new(name.into(), vec![*x; h]),
        };
        df.insert_column(1 + k, column)?;
    }
    Ok(())
}

/// Stacks frames with possibly different columns (a parameter fixed in one cell and sampled
/// in another): the union of columns in order of appearance, nulls where a cell has none.
fn stack(frames: Vec<DataFrame>) -> PolarsResult<DataFrame> {
    let mut names: Vec<PlSmallStr> = Vec::new();
    let mut dtypes: BTreeMap<String, DataType> = BTreeMap::new();
    for f in &frames {
        for (n, d) in f.schema().iter() {
            if !dtypes.contains_key(n.as_str()) {
                names.push(n.clone());
                dtypes.insert(n.to_string(), d.clone());
            }
        }
    }
    let mut out: Option<DataFrame> = None;
    for mut f in frames {
        for n in &names {
            if f.column(n).is_err() {
                let h = f.height();
                f.with_column(Column::full_null(n.clone(), h, &dtypes[n.as_str()]))?;
            }
        }
        let f = f.select(names.iter().cloned())?;
        match &mut out {
            None => out = Some(f),
            Some(o) => {
                o.vstack_mut_owned(f)?;
            }
        }
    }
    Ok(out.unwrap_or_default())
}

fn polars_err(dir: &Path, name: &str) -> impl FnOnce(PolarsError) -> OutputError {
    let path = dir.join(name);
    move |source| OutputError::Polars { path, source }
}

/// Writes every table of a finished sweep into `dir` (each with the cell columns), plus
/// `cells.parquet`, `cell_differences.parquet` and, with a specification, `allocation.parquet`;
/// the manifest last. `runs` holds each cell's runs and how they were computed.
pub fn write_sweep(
    dir: &Path,
    design: &Sweep,
    runs: &[(StudyData, Computation)],
    refined: Vec<refine_runs::LineResult>,
) -> Result<SweepWritten, OutputError> {
    let started = std::time::Instant::now();
    output::write::clear_for_tables(dir)?;
    let mut by_table: Vec<(String, Vec<DataFrame>)> = Vec::new();
    let mut per_cell = Vec::new();
    let mut cell_rows: Vec<cells::CellRow> = Vec::new();
    let mut verdicts = Vec::new();
    let mut each = Vec::new();
    let mut cell_gates = Vec::new();
    let mut quantities = Quantities::default();
    for ((study, (data, _)), c) in design.studies.iter().zip(runs).zip(&design.cells) {
        let t = output::study_tables(study, data, dir)?;
        // A sweep joins its cells' tables, so its runs table is a frame like the others.
        let runs =
            output::tables::runs_frame(study, data).map_err(polars_err(dir, output::RUNS_FILE))?;
        let frames = std::iter::once((output::RUNS_FILE.to_string(), runs)).chain(t.frames);
        for (name, mut df) in frames {
            add_cell_columns(&mut df, design, c).map_err(polars_err(dir, &name))?;
            match by_table.iter_mut().find(|(n, _)| *n == name) {
                Some((_, v)) => v.push(df),
                None => by_table.push((name, vec![df])),
            }
        }
        let view = study.view();
        let q = CellQuantities::of(&view, data);
        let stats = cell_statistics(&q);
        let checks = cell_checks(&t.checks);
        cell_gates.push(t.checks);
        verdicts.push(
            design
                .joint()
                .map(|_| verdict_of(&q.joint_passes(&design.specifications))),
        );
        each.push(match design.specifications.len() {
            0 | 1 => Vec::new(),
            _ => design
                .specifications
                .iter()
                .map(|spec| cell_verdict(spec, q.specified(&spec.quantity)))
                .collect(),
        });
        cell_rows.push((stats, checks));
        per_cell.push(q);
        quantities = t.quantities;
    }
    let mut frames: Vec<(String, DataFrame)> = Vec::new();
    for (name, dfs) in by_table {
        let df = stack(dfs).map_err(polars_err(dir, &name))?;
        frames.push((name, df));
    }
    frames.push((
        "cells.parquet".into(),
        cells_frame(design, runs, &cell_rows, &verdicts, &each)
            .map_err(polars_err(dir, "cells.parquet"))?,
    ));
    let diffs = differences(&design.sweep, &design.cells, &per_cell);
    frames.push((
        "cell_differences.parquet".into(),
        differences_frame(&diffs).map_err(polars_err(dir, "cell_differences.parquet"))?,
    ));
    let allocation = match design.joint() {
        Some(spec) => {
            let v: Vec<CellVerdict> = verdicts.iter().map(|v| v.expect("one per cell")).collect();
            allocate(spec, &design.sweep, &design.cells, &v)
        }
        None => Vec::new(),
    };
    if design.joint().is_some() {
        frames.push((
            "allocation.parquet".into(),
            allocation_frame(&allocation).map_err(polars_err(dir, "allocation.parquet"))?,
        ));
    } else {
        let _ = output::safe::remove_name(&dir.join("allocation.parquet"));
    }
    let refining = design.joint().is_some_and(|s| s.resolution.is_some());
    for (name, frame) in [
        (
            REFINED_TABLE,
            answer_tables::refined_frame as fn(&Sweep, &[refine_runs::LineResult]) -> _,
        ),
        (LOOKS_TABLE, answer_tables::looks_frame),
    ] {
        if refining {
            frames.push((
                name.into(),
                frame(design, &refined).map_err(polars_err(dir, name))?,
            ));
        } else {
            let _ = output::safe::remove_name(&dir.join(name));
        }
    }
    let frontier = match design.joint() {
        Some(spec) if frontier::applies(&design.sweep) => {
            let v: Vec<CellVerdict> = verdicts.iter().map(|v| v.expect("one per cell")).collect();
            frontier::frontier(spec, &design.sweep, &design.cells, &v, &refined)
        }
        _ => Vec::new(),
    };
    if design.joint().is_some() && frontier::applies(&design.sweep) {
        frames.push((
            FRONTIER_TABLE.into(),
            answer_tables::frontier_frame(design, &frontier)
                .map_err(polars_err(dir, FRONTIER_TABLE))?,
        ));
    } else {
        let _ = output::safe::remove_name(&dir.join(FRONTIER_TABLE));
    }
    let base = &design.studies[0];
    let mut metadata = output::provenance(base, &quantities);
    metadata.push((
        "gyromc:sweep".into(),
        serde_json::to_string(&design.sweep).expect("sweep serialises"),
    ));
    let tables = output::write_frames(dir, &mut frames, &metadata, &quantities)?;
    // The manifest's counts: all cells together.
    let failures: Vec<&RunFailure> = runs
        .iter()
        .flat_map(|(d, _)| d.failures().map(|(_, f)| f))
        .collect();
    let computed = Computation {
        threads: runs.first().map_or(0, |(_, c)| c.threads),
        wall_s: runs.iter().map(|(_, c)| c.wall_s).sum(),
        read_s: runs.iter().map(|(_, c)| c.read_s).sum(),
    };
    let mut manifest = output::manifest(base, &failures, computed, quantities, tables);
    manifest.runs = design.total_runs();
    let refined_runs: usize = refined
        .iter()
        .map(|r| r.refinement.runs_search + r.refinement.runs_confirmation)
        .sum();
    manifest.wall_time_s = computed.wall_s + computed.read_s + started.elapsed().as_secs_f64();
    manifest.sweep = Some(serde_json::json!({
        "design": design.sweep.design,
        "variables": design.sweep.variables,
        "cells": design.cells,
        "runs_per_cell": base.runs,
        "specification": match &design.specifications[..] {
            [one] => Some(one),
            _ => None,
        },
    }));
    // Several specifications: each as written, judged together (the report reads the joint
    // verdict's columns, `spec.joint.*`).
    if design.specifications.len() > 1 {
        if let Some(sweep) = manifest.sweep.as_mut() {
            sweep["specifications"] = serde_json::json!(design.specifications);
        }
    }
    if refining {
        if let Some(sweep) = manifest.sweep.as_mut() {
            sweep["refinement_runs"] = serde_json::json!(refined_runs);
        }
    }
    // The design files the cells name (`compass.design` swept or written): each cell's, with
    // its text, since the manifest's resolved config is the first cell's.
    if design.studies.iter().any(|s| !s.designs.is_empty()) {
        if let Some(sweep) = manifest.sweep.as_mut() {
            sweep["cell_designs"] = serde_json::json!(design
                .studies
                .iter()
                .map(|s| &s.designs)
                .collect::<Vec<_>>());
        }
    }
    let json = serde_json::to_value(&manifest).expect("manifest serialises");
    output::write::write_json(&dir.join("manifest.json"), &json)?;
    let pass_all = cell_rows
        .iter()
        .map(|(stats, _)| {
            let get = |n: &str| stats.iter().find(|(k, _)| k == n).map(|(_, v)| *v);
            Some([
                get("pass_all.probability")?,
                get("pass_all.probability_lo")?,
                get("pass_all.probability_hi")?,
            ])
        })
        .collect();
    Ok(SweepWritten {
        verdicts,
        each,
        pass_all,
        allocation,
        refined,
        frontier,
        failed: failures.len(),
        checks: cell_gates,
    })
}

fn cells_frame(
    design: &Sweep,
    runs: &[(StudyData, Computation)],
    rows: &[cells::CellRow],
    verdicts: &[Option<CellVerdict>],
    each: &[Vec<CellVerdict>],
) -> PolarsResult<DataFrame> {
    let n = design.cells.len();
    let mut cols = vec![Column::new(
        "cell".into(),
        design
            .cells
            .iter()
            .map(|c| c.cell as u32)
            .collect::<Vec<_>>(),
    )];
    for (k, v) in design.sweep.variables.iter().enumerate() {
        cols.push(match v.is_categorical() {
            true => Column::new(
                v.path.as_str().into(),
                design
                    .cells
                    .iter()
                    .map(|c| v.label(c.values[k]))
                    .collect::<Vec<_>>(),
            ),
            false => Column::new(
                v.path.as_str().into(),
                design.cells.iter().map(|c| c.values[k]).collect::<Vec<_>>(),
            ),
        });
    }
    cols.push(Column::new(
        "runs".into(),
        runs.iter()
            .map(|(d, _)| d.runs() as u32)
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "runs_failed".into(),
        runs.iter()
            .map(|(d, _)| d.failed() as u32)
            .collect::<Vec<_>>(),
    ));
    if let Some((stats, checks)) = rows.first() {
        for (j, (name, _)) in stats.iter().enumerate() {
            cols.push(Column::new(
                name.as_str().into(),
                nullable(rows.iter().map(|r| r.0[j].1)),
            ));
        }
        for (j, (name, _, _)) in checks.iter().enumerate() {
            cols.push(Column::new(
                format!("{name}.verdict").into(),
                rows.iter().map(|r| r.1[j].1.clone()).collect::<Vec<_>>(),
            ));
            cols.push(Column::new(
                format!("{name}.value").into(),
                nullable(rows.iter().map(|r| r.1[j].2)),
            ));
        }
    }
    if let (Some(joint), true) = (design.joint(), verdicts.iter().all(|v| v.is_some())) {
        // One specification: `spec.<quantity>.*`. Several: `spec.<name>.*` for each, then
        // `spec.joint.*` for every one passing together, which `spec.meets` judges.
        let mut judged: Vec<(String, Vec<CellVerdict>)> = Vec::new();
        if design.specifications.len() > 1 {
            for (i, s) in design.specifications.iter().enumerate() {
                judged.push((s.name.clone(), each.iter().map(|e| e[i]).collect()));
            }
        }
        let joint_key = match &design.specifications[..] {
            [one] => one.quantity.clone(),
            _ => spec::JOINT.to_string(),
        };
        let v: Vec<CellVerdict> = verdicts.iter().map(|v| v.unwrap()).collect();
        judged.push((joint_key, v.clone()));
        for (q, v) in &judged {
            cols.push(Column::new(
                format!("spec.{q}.passed").into(),
                v.iter().map(|x| x.passed as u32).collect::<Vec<_>>(),
            ));
            for (suffix, f) in [
                (
                    "probability",
                    (|x: &CellVerdict| x.probability) as fn(&CellVerdict) -> f64,
                ),
                ("probability_lo", |x| x.lo),
                ("probability_hi", |x| x.hi),
            ] {
                cols.push(Column::new(
                    format!("spec.{q}.{suffix}").into(),
                    nullable(v.iter().map(f)),
                ));
            }
        }
        cols.push(Column::new(
            "spec.meets".into(),
            v.iter()
                .map(|x| x.lo >= joint.required_probability)
                .collect::<Vec<_>>(),
        ));
    }
    DataFrame::new(n, cols)
}

fn differences_frame(d: &[CellDifference]) -> PolarsResult<DataFrame> {
    DataFrame::new(
        d.len(),
        vec![
            Column::new(
                "cell_a".into(),
                d.iter().map(|r| r.cell_a as u32).collect::<Vec<_>>(),
            ),
            Column::new(
                "cell_b".into(),
                d.iter().map(|r| r.cell_b as u32).collect::<Vec<_>>(),
            ),
            Column::new(
                "variable".into(),
                d.iter().map(|r| r.variable.as_str()).collect::<Vec<_>>(),
            ),
            Column::new("level_a".into(), nullable(d.iter().map(|r| r.level_a))),
            Column::new("level_b".into(), nullable(d.iter().map(|r| r.level_b))),
            Column::new(
                "label_a".into(),
                d.iter().map(|r| r.label_a.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "label_b".into(),
                d.iter().map(|r| r.label_b.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "quantity".into(),
                d.iter().map(|r| r.quantity.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "statistic".into(),
                d.iter().map(|r| r.statistic).collect::<Vec<_>>(),
            ),
            Column::new(
                "n_pairs".into(),
                d.iter().map(|r| r.n_pairs as u32).collect::<Vec<_>>(),
            ),
            Column::new(
                "difference".into(),
                nullable(d.iter().map(|r| r.difference.value)),
            ),
            Column::new("lo".into(), nullable(d.iter().map(|r| r.difference.lo))),
            Column::new("hi".into(), nullable(d.iter().map(|r| r.difference.hi))),
        ],
    )
}

fn allocation_frame(a: &[AllocationRow]) -> PolarsResult<DataFrame> {
    DataFrame::new(
        a.len(),
        vec![
            Column::new(
                "variable".into(),
                a.iter().map(|r| r.variable.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "fixed".into(),
                a.iter().map(|r| r.fixed.as_str()).collect::<Vec<_>>(),
            ),
            Column::new("level_max".into(), nullable(a.iter().map(|r| r.level_max))),
            Column::new(
                "status".into(),
                a.iter().map(|r| r.status).collect::<Vec<_>>(),
            ),
            Column::new(
                "runs_per_cell_to_decide".into(),
                a.iter()
                    .map(|r| r.runs_needed.map(|n| n as u64))
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "explanation".into(),
                a.iter().map(|r| r.explanation.as_str()).collect::<Vec<_>>(),
            ),
        ],
    )
}
