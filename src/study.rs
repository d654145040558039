//! A study from its file: `[study]`, `[earth]`, the system's sections (read by the system
//! named in `study.system`, from a registry), `[[specification]]`s and `[[check]]` gates, all
//! validated. A [`Study`] that exists is valid: its specifications and checks are resolved
//! against its system's quantities.

use crate::analysis::checks::{read_checks, resolve_checks, Check, CheckSpec};
use crate::analysis::{per_run_ids, StudyView, VerdictColumn};
use crate::config::{resolve_designs, ConfigError, DesignInclude, ReadContext, Section};
use crate::earth::Earth;
use crate::grid::{
    is_whole_multiple, whole_fraction_at_most, AutoStep, StepRule, StudyGrid,
    DEFAULT_NOISE_INTERVAL_S,
};
use crate::sampling::plan::{cholesky, Method};
use crate::sampling::{Domain, Param, SamplingPlan};
use crate::spec::{read_specifications, resolve_specifications, StudySpecification};
use crate::systems::{System, SystemKind, REGISTRY};
use crate::units::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The resolved study: every value validated, in config units inside its [`Param`]s (each
/// knows its factor to SI). This is what the engine runs and what the manifest records.
#[derive(Debug, Serialize)]
pub struct Study {
    /// The config file it came from (for messages and the manifest).
    pub source: PathBuf,
    pub name: String,
    pub runs: usize,
    pub seed: u64,
    /// Time grid and Earth (flattened into the manifest's resolved config).
    #[serde(flatten)]
    pub grid: StudyGrid,
    /// `study.step_s = "auto"`: how the step is chosen before the study runs (`grid.step_s`
    /// then holds the choice; until then the largest step to try). Absent for a given step,
    /// so the config hash of such a study is unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto_step: Option<AutoStep>,
    /// Fraction of runs allowed to fail before the exit code becomes 1.
    pub max_failed_fraction: f64,
    /// `study.series_interval_s`: write every run's series at this interval to
    /// `series.parquet` (None: no per-run series, the default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series_interval_s: Option<f64>,
    /// `study.stats_interval_s`: the per-time tables (`stats`, `stats_ci`, `position_stats`,
    /// `heading_stats`, `example_runs`, checks at a time) on every `stats_interval_s`, a whole
    /// multiple of the output interval (None: every output time, the default). The per-run
    /// quantities keep the output grid and every step; only the series the tables need are
    /// kept while the study runs. Absent from the manifest when unset, so the config hash of
    /// a study without it is unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stats_interval_s: Option<f64>,
    /// The system under test and its own sections.
    #[serde(serialize_with = "serialize_system")]
    pub system: Box<dyn System>,
    /// `[[check]]` gates evaluated after the run, resolved against the system.
    pub checks: Vec<Check>,
    /// `[[specification]]`s: each a `pass_<name>` column of `runs.parquet` (absent from the
    /// manifest when there are none, so the config hash of a study without any is unchanged).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub specifications: Vec<StudySpecification>,
    /// How the random parameters are sampled (`[sampling]`: method, correlated groups).
    pub sampling: SamplingPlan,
    /// Every numeric parameter, in the order the config was read; `Param::id` indexes it.
    #[serde(skip)]
    pub params: Vec<Param>,
    /// The design files a section named (`[compass] design = …`), with their text: the
    /// system's section above is already the resolved one. Absent when there are none, so the
    /// config hash of a study without any is unchanged.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub designs: Vec<DesignInclude>,
    /// Runs already made at the study's step (the automatic step's pilot), taken by the
    /// runner instead of simulating them again; set only by `run`
    /// ([`crate::verify::auto_step::keep_pilot_runs`]).
    #[serde(skip)]
    pub kept_runs: Option<crate::record::KeptRuns>,
}

#[allow(clippy::borrowed_box)] // serde's `serialize_with` hands over `&` of the field's type
fn serialize_system<S: serde::Serializer>(
    system: &Box<dyn System>,
    s: S,
) -> Result<S::Ok, S::Error> {
    system.config_json().serialize(s)
}

impl Study {
    /// Output times t = 0, Δ, 2Δ, …, duration.
    pub fn output_times_s(&self) -> Vec<f64> {
        self.grid.output_times_s()
    }

    pub fn total_steps(&self) -> usize {
        self.grid.total_steps()
    }

    /// Parameters that vary between runs: one `runs.parquet` column each.
    pub fn sampled_params(&self) -> Vec<&Param> {
        self.params.iter().filter(|p| p.is_random()).collect()
    }

    /// Parameters the file writes as a tolerance, as written, by path.
    pub fn inputs_as_written(&self) -> std::collections::BTreeMap<String, String> {
        self.params
            .iter()
            .filter_map(|p| p.written.as_ref().map(|w| (p.path.clone(), w.clone())))
            .collect()
    }

    /// Every how many output times the per-time tables take one (1 unless
    /// `study.stats_interval_s` is set).
    pub fn stats_stride(&self) -> usize {
        self.stats_interval_s.map_or(1, |every| {
            (every / self.grid.output_interval_s).round().max(1.0) as usize
        })
    }

    /// Output times the per-time tables are taken at: t = 0, Δs, 2Δs, …, duration
    /// (Δs = `study.stats_interval_s`, the output interval by default).
    pub fn stats_times_s(&self) -> Vec<f64> {
        crate::analysis::every_nth(&self.output_times_s(), self.stats_stride())
    }

    /// What the analysis needs to know of this study.
    pub fn view(&self) -> StudyView {
        let mut view = self.view_without_verdicts();
        let per_run = per_run_ids(&view);
        view.verdicts = self
            .specifications
            .iter()
            .map(|s| VerdictColumn {
                column: s.column(),
                quantity: per_run
                    .iter()
                    .position(|m| m.name == s.quantity)
                    .expect("specification quantities are resolved at load"),
                limit: s.limit,
            })
            .collect();
        view
    }

    fn view_without_verdicts(&self) -> StudyView {
        StudyView {
            metrics: self.system.metrics(),
            summaries: self.system.summaries(),
            times_s: self.stats_times_s(),
            output_times_s: self.output_times_s(),
            settling_window_s: self.grid.settling_window_s,
            inputs: self
                .sampled_params()
                .iter()
                .map(|p| (p.path.clone(), p.id))
                .collect(),
            verdicts: Vec::new(),
        }
    }
}

/// Longest study name: it names the results directory, and its files' temporary names add
/// about 25 characters within the file system's 255.
pub const MAX_NAME_CHARS: usize = 200;
/// What a process holds whatever the study (code, the thread pools, polars, buffers): part
/// of [`Study::memory_estimate_bytes`].
const MEMORY_BASE_BYTES: f64 = 40e6;
/// A run's row beyond its values: the row itself, its two allocations' headers and the
/// rows' vector's spare capacity (measured: about 100 bytes).
const ROW_OVERHEAD_BYTES: f64 = 110.0;
/// Runs per batch of `runs.parquet` (`output::write_runs_table`): ~50 MB of frame and
/// encoding at the tolerance study's 47 values a run; a study of up to this many runs is
/// written in one batch.
pub const RUNS_BATCH_ROWS: usize = 65_536;
/// Bytes per run and per-run value of a `runs.parquet` batch while it is built and encoded.
const RUNS_FRAME_BYTES_PER_VALUE: f64 = 16.0;

/// Most RK4 steps a run may take (10⁸ steps is minutes per run on these machines).
pub const MAX_STEPS_PER_RUN: f64 = 1e8;
/// Most output times a run may record.
pub const MAX_OUTPUTS_PER_RUN: f64 = 1e7;
/// Most Latin-hypercube strata (runs × sampled parameters) a study may have: the plan holds
/// them all (4 bytes each, 1 GB at this limit), built when the study is read.
pub const MAX_LHS_STRATA: f64 = 2.5e8;

impl Study {
    /// Bytes of one run's series at the times of the per-time tables
    /// ([`Study::stats_times_s`]): what its chunk file holds of it.
    pub fn series_bytes_per_run(&self) -> f64 {
        self.system.metrics().len() as f64 * self.stats_times_s().len() as f64 * 8.0
    }

    /// Memory `gyromc run` / `gyromc merge` need, in bytes: every run's row (held to the end)
    /// and the largest working set of the phases that follow one another. Simulating holds a
    /// few chunks of records; the per-time pass holds the series (in memory up to a fixed
    /// size, else one window read from the chunk files) and each thread's time in run order
    /// and sorted; sensitivity holds the inputs with their ranks and each output's regression
    /// at work; the tables hold a batch of `runs.parquet`'s rows while it is encoded. Measured on the
    /// 24-h tolerance study at 300-s statistics: docs/performance.md, "Memory".
    pub fn memory_estimate_bytes(&self) -> f64 {
        self.memory_working_bytes() + self.memory_rows_bytes()
    }

    /// The part of [`Study::memory_estimate_bytes`] one study holds at a time (a sweep's
    /// cells share it): a fixed base, the per-time tables' rows and the largest phase.
    pub fn memory_working_bytes(&self) -> f64 {
        use crate::analysis::data::{spill_above_bytes, GROUP_RUNS, WINDOW_BYTES};
        let runs = self.runs as f64;
        let threads = rayon::current_num_threads() as f64;
        let series = self.series_bytes_per_run();
        let metrics = self.system.metrics().len() as f64;
        // One output time of every metric over the runs: what a window holds per time.
        let time_bytes = runs * metrics * 8.0;
        let per_time_rows = self.stats_times_s().len() as f64 * metrics * 600.0;
        let held = if runs * series <= spill_above_bytes() as f64 {
            runs * series + 2.0 * GROUP_RUNS as f64 * series
        } else {
            (WINDOW_BYTES as f64).max(threads * time_bytes)
        };
        let per_time = held + 2.0 * threads * time_bytes;
        let regressors = self
            .sampled_params()
            .iter()
            .map(|p| {
                if crate::analysis::is_periodic_input(&p.path, &p.dist) {
                    2
                } else {
                    1
                }
            })
            .sum::<usize>();
        let at_once = crate::analysis::sensitivity_outputs_at_once(self.runs) as f64;
        // The regressors (8 bytes a run) and their doubled ranks (4), and each output's
        // working set.
        let sensitivity = runs
            * (12.0 * regressors as f64
                + at_once * crate::analysis::SENSITIVITY_BYTES_PER_RUN_AND_OUTPUT);
        // `runs.parquet` is encoded a batch of rows at a time.
        let batch = runs.min(RUNS_BATCH_ROWS as f64);
        let frame = batch * RUNS_FRAME_BYTES_PER_VALUE * self.per_run_values() as f64;
        MEMORY_BASE_BYTES + per_time_rows + per_time.max(sensitivity).max(frame)
    }

    /// The part of [`Study::memory_estimate_bytes`] that grows with the runs and is held to
    /// the end: each run's row (drawn values and per-run quantities, 8 bytes each, and the
    /// row's own framing).
    pub fn memory_rows_bytes(&self) -> f64 {
        self.runs as f64 * (8.0 * self.per_run_values() as f64 + ROW_OVERHEAD_BYTES)
    }

    /// Values a run's row holds: one per study parameter (drawn, or NaN) and one per per-run
    /// quantity (summaries, derived quantities, verdicts).
    fn per_run_values(&self) -> usize {
        self.params.len()
            + per_run_ids(&self.view_without_verdicts()).len()
            + self.specifications.len()
    }

    /// Disk a run takes under its results directory while it runs: every run's chunk file
    /// (the only copy of the series: the tables read them from there; removed once the tables
    /// are written) and the tables written beside them. Measured on the 24-h tolerance study at
    /// 20 000 runs: see docs/performance.md.
    pub fn disk_estimate_bytes(&self) -> f64 {
        self.runs as f64 * self.chunk_bytes_per_run() + self.tables_bytes_estimate()
    }

    /// Bytes of one run's record in its chunk file: the series at the tables' times, the
    /// drawn values and per-run quantities with their counts, and a share of the file's header
    /// and of the filesystem's last partly used block (4 kB per file).
    pub fn chunk_bytes_per_run(&self) -> f64 {
        let values = self.params.len() + per_run_ids(&self.view_without_verdicts()).len();
        let values = values + self.specifications.len();
        let counts = 3;
        let chunk_runs = crate::analysis::data::chunk_runs_for(self.runs) as f64;
        self.series_bytes_per_run() + 8.0 * (values + counts) as f64 + 1.0 + 4160.0 / chunk_runs
    }

    /// Bytes of the tables a run or a merge writes (`runs.parquet` and the per-time tables,
    /// about a tenth of them again as the CSV-free rest, plus `series.parquet` when
    /// `study.series_interval_s` asks for it): an upper estimate, Parquet compresses them.
    pub fn tables_bytes_estimate(&self) -> f64 {
        let per_run = 8.0 * (self.params.len() + 2 * self.system.summaries().len() + 8) as f64;
        let metrics = self.system.metrics().len() as f64;
        let per_time = self.stats_times_s().len() as f64 * metrics * 600.0;
        let series = self.series_interval_s.map_or(0.0, |every| {
            let rows = (self.grid.duration_s / every).floor() + 1.0;
            rows * (12.0 + 8.0 * metrics)
        });
        1.1 * (self.runs as f64 * (per_run + series) + per_time) + 1e6
    }
}

/// Command-line overrides applied on top of the file (validated like file values).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub runs: Option<usize>,
    pub seed: Option<u64>,
}

/// Reads and validates a study file.
pub fn load_study(path: &Path, overrides: &Overrides) -> Result<Study, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    parse_study(&text, path, overrides)
}

/// Parses and validates study text; `file` is the name errors give.
pub fn parse_study(text: &str, file: &Path, overrides: &Overrides) -> Result<Study, ConfigError> {
    parse_study_with(text, file, overrides, REGISTRY)
}

/// [`parse_study`] with the systems of `registry` (e.g. the built-in ones plus a test system).
pub fn parse_study_with(
    text: &str,
    file: &Path,
    overrides: &Overrides,
    registry: &[SystemKind],
) -> Result<Study, ConfigError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    parse_study_table(table, file, overrides, registry).map_err(|e| e.located(text))
}

/// [`parse_study_with`] on a parsed TOML table (a sweep's cell is one). A section's `design`
/// key is resolved first (`crate::config::include`); an error about a key a design file wrote
/// names that file.
pub fn parse_study_table(
    mut table: toml::Table,
    file: &Path,
    overrides: &Overrides,
    registry: &[SystemKind],
) -> Result<Study, ConfigError> {
    let (designs, origins) = resolve_designs(&mut table, file)?;
    let mut study =
        parse_resolved(table, file, overrides, registry).map_err(|e| origins.attribute(e))?;
    study.designs = designs;
    Ok(study)
}

fn parse_resolved(
    table: toml::Table,
    file: &Path,
    overrides: &Overrides,
    registry: &[SystemKind],
) -> Result<Study, ConfigError> {
    let ctx = ReadContext::new(file);
    let root = Section::root(&ctx, &table);
    let (mut study, check_specs) = read_study(&ctx, &root, overrides, registry)?;
    let specifications = read_specifications(&root)?;
    let sampling = read_sampling(&root)?;
    root.finish()?;
    study.params = ctx.params.into_inner();
    study.sampling = resolve_sampling(sampling, &study.params, study.runs, study.seed, file)?;
    if let Some((n, d)) = study.sampling.saltelli() {
        // `runs` is Saltelli's base N: the design evaluates N (d + 2) runs.
        study.runs = n * (d + 2);
    }
    resolve_specifications(
        &specifications,
        &per_run_ids(&study.view_without_verdicts()),
        file,
    )?;
    study.specifications = specifications;
    study.checks = resolve_checks(check_specs, &study.view(), &study.grid, file)?;
    Ok(study)
}

fn read_study(
    ctx: &ReadContext,
    root: &Section,
    overrides: &Overrides,
    registry: &[SystemKind],
) -> Result<(Study, Vec<CheckSpec>), ConfigError> {
    let s = root.required_section("study")?;
    let name = s
        .opt_str("name")?
        .ok_or_else(|| s.error("name", "missing; expected a study name"))?;
    // The length first: a name is echoed in errors only once it is known to be short.
    if name.len() > MAX_NAME_CHARS {
        return Err(s.error(
            "name",
            format!(
                "expected at most {MAX_NAME_CHARS} characters (it names the results directory and its files), got {}",
                name.len()
            ),
        ));
    }
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        || name.starts_with('.')
    {
        return Err(s.error(
            "name",
            format!("expected a directory-safe name (letters, digits, - _ .), got \"{name}\""),
        ));
    }
    // File values are always read (and validated), then the command line overrides them.
    let file_runs = s.opt_u64("runs")?;
    let runs = match overrides.runs {
        Some(r) => r as u64,
        None => file_runs.ok_or_else(|| s.error("runs", "missing; expected a whole number ≥ 1"))?,
    };
    let runs_error = |reason: String| match overrides.runs {
        Some(r) => ConfigError::Flag {
            file: ctx.file.to_path_buf(),
            flag: "--runs".into(),
            value: r.to_string(),
            key: "study.runs".into(),
            reason,
        },
        None => s.error("runs", reason),
    };
    if runs == 0 {
        return Err(runs_error("expected a whole number ≥ 1, got 0".into()));
    }
    if runs > u64::from(u32::MAX) {
        // The `run` column of runs.parquet is a u32.
        return Err(runs_error(format!(
            "expected at most {} runs, got {runs}",
            u32::MAX
        )));
    }
    let file_seed = s.opt_u64("seed")?;
    let seed = match overrides.seed {
        Some(x) => x,
        None => {
            file_seed.ok_or_else(|| s.error("seed", "missing; expected a non-negative integer"))?
        }
    };
    let duration_s = s.f64_in("duration_h", None, Domain::POSITIVE)? * S_PER_H;
    let output_interval_s = s.f64_in("output_interval_s", Some(60.0), Domain::POSITIVE)?;
    let noise_interval_s = s.f64_in(
        "noise_interval_s",
        Some(DEFAULT_NOISE_INTERVAL_S),
        Domain::POSITIVE,
    )?;
    let mut auto_step = read_auto_step(&s, output_interval_s, noise_interval_s)?;
    let step_s = match &auto_step {
        Some(plan) => plan.largest_s,
        None => s.f64_in("step_s", Some(5.0), Domain::POSITIVE)?,
    };
    let settling_window_s =
        s.f64_in("settling_window_h", Some(0.0), Domain::NON_NEGATIVE)? * S_PER_H;
    let max_failed_fraction =
        s.f64_in("max_failed_fraction", Some(0.0), Domain::closed(0.0, 1.0))?;
    let series_interval_s = s.opt_f64("series_interval_s")?;
    if let Some(every) = series_interval_s {
        if every <= 0.0 || !is_whole_multiple(every / output_interval_s) || every > duration_s {
            return Err(s.error(
                "series_interval_s",
                format!("expected a whole multiple of output_interval_s = {output_interval_s} s up to duration_h = {} h, got {every} s", duration_s / S_PER_H),
            ));
        }
    }
    let stats_interval_s = read_stats_interval(&s, output_interval_s, duration_s)?;
    if let (Some(series), Some(stats)) = (series_interval_s, stats_interval_s) {
        if !is_whole_multiple(series / stats) {
            return Err(s.error(
                "series_interval_s",
                format!("expected a whole multiple of stats_interval_s = {stats} s (only the series at those times are kept while the study runs), got {series} s"),
            ));
        }
    }
    let names: Vec<&str> = registry.iter().map(|k| k.name).collect();
    let system_kind = s.choice("system", &names, Some(0))?;
    if !is_whole_multiple(output_interval_s / step_s) {
        return Err(s.error(
            "output_interval_s",
            format!("expected a whole multiple of step_s = {step_s} s, got {output_interval_s} s"),
        ));
    }
    let outputs = duration_s / output_interval_s;
    if !is_whole_multiple(outputs) {
        return Err(s.error(
            "duration_h",
            format!("expected a whole multiple of output_interval_s = {output_interval_s} s, got {duration_s} s"),
        ));
    }
    if let Some(plan) = &mut auto_step {
        // No step tried takes more steps per run than a given step may.
        plan.smallest_s = plan
            .smallest_s
            .max(duration_s / MAX_STEPS_PER_RUN)
            .min(plan.largest_s);
    }
    let steps = duration_s / step_s;
    if steps > MAX_STEPS_PER_RUN {
        return Err(s.error(
            "step_s",
            format!(
                "a run of duration_h = {} h at step_s = {step_s} s takes {steps:.3e} steps; expected at most {MAX_STEPS_PER_RUN:.0e} (raise step_s or shorten duration_h)",
                duration_s / S_PER_H
            ),
        ));
    }
    let knots = duration_s / noise_interval_s;
    if knots > MAX_STEPS_PER_RUN {
        return Err(s.error(
            "noise_interval_s",
            format!(
                "a run of duration_h = {} h draws its noise {knots:.3e} times (and steps at least as often); expected at most {MAX_STEPS_PER_RUN:.0e} (raise noise_interval_s)",
                duration_s / S_PER_H
            ),
        ));
    }
    if outputs > MAX_OUTPUTS_PER_RUN {
        return Err(s.error(
            "output_interval_s",
            format!("a run records {outputs:.3e} output times; expected at most {MAX_OUTPUTS_PER_RUN:.0e} (raise output_interval_s)"),
        ));
    }
    if settling_window_s >= duration_s {
        return Err(s.error(
            "settling_window_h",
            format!("expected less than duration_h = {} h", duration_s / S_PER_H),
        ));
    }
    s.finish()?;

    let earth = match root.opt_section("earth")? {
        None => Earth::default(),
        Some(e) => {
            let d = Earth::default();
            let out = Earth {
                rate_rad_s: e.f64_in("rate_rad_s", Some(d.rate_rad_s), Domain::NON_NEGATIVE)?,
                radius_m: e.f64_in("radius_m", Some(d.radius_m), Domain::POSITIVE)?,
                gravity_m_s2: e.f64_in("gravity_m_s2", Some(d.gravity_m_s2), Domain::POSITIVE)?,
            };
            e.finish()?;
            out
        }
    };
    let check_specs = read_checks(root)?;
    let mut grid = StudyGrid {
        duration_s,
        step_s,
        output_interval_s,
        noise_interval_s,
        settling_window_s,
        earth,
        step_rule: match auto_step {
            Some(_) => StepRule::ByAccuracy,
            None => StepRule::Given,
        },
    };
    let system = match &mut auto_step {
        None => (registry[system_kind].read)(root, &grid)?,
        Some(plan) => {
            read_at_longest_admitted_step(ctx, root, &registry[system_kind], &mut grid, plan)?
        }
    };
    Ok((
        Study {
            source: ctx.file.clone(),
            name: name.to_string(),
            runs: runs as usize,
            seed,
            grid,
            auto_step,
            max_failed_fraction,
            series_interval_s,
            stats_interval_s,
            system,
            checks: Vec::new(),
            specifications: Vec::new(),
            sampling: SamplingPlan::default(),
            params: Vec::new(),
            designs: Vec::new(),
            kept_runs: None,
        },
        check_specs,
    ))
}

/// `study.stats_interval_s`: a whole multiple of the output interval that divides the
/// duration (so the final time is a statistics time); None when the file does not set it.
fn read_stats_interval(
    s: &Section,
    output_interval_s: f64,
    duration_s: f64,
) -> Result<Option<f64>, ConfigError> {
    let Some(every) = s.opt_f64("stats_interval_s")? else {
        return Ok(None);
    };
    if !(every.is_finite()
        && is_whole_multiple(every / output_interval_s)
        && is_whole_multiple(duration_s / every))
    {
        return Err(s.error(
            "stats_interval_s",
            format!(
                "expected a whole multiple of output_interval_s = {output_interval_s} s that divides duration_h = {} h ({duration_s} s), got {every} s",
                duration_s / S_PER_H
            ),
        ));
    }
    Ok(Some(every))
}

/// Default `study.auto_step_runs`: runs 0..16 decide the automatic step.
pub const DEFAULT_AUTO_STEP_RUNS: u64 = 16;

/// Halvings below the largest step an automatic step tries by default (1024× shorter).
const DEFAULT_AUTO_STEP_HALVINGS: i32 = 10;

/// `study.step_s = "auto"` and its options (`auto_step_largest_s`, `auto_step_smallest_s`,
/// `auto_step_runs`, allowed only with it); None for a step given in seconds.
fn read_auto_step(
    s: &Section,
    output_interval_s: f64,
    noise_interval_s: f64,
) -> Result<Option<AutoStep>, ConfigError> {
    const OPTIONS: [&str; 3] = [
        "auto_step_largest_s",
        "auto_step_smallest_s",
        "auto_step_runs",
    ];
    let auto = match s.opt_str("step_s") {
        Ok(Some("auto")) => true,
        Ok(Some(other)) => {
            return Err(s.error(
                "step_s",
                format!("expected a step in seconds or \"auto\", got \"{other}\""),
            ))
        }
        _ => false,
    };
    if !auto {
        return match OPTIONS.iter().find(|k| s.has(k)) {
            Some(k) => Err(s.error(
                k,
                "applies only with step_s = \"auto\" (the step is given in seconds here)",
            )),
            None => Ok(None),
        };
    }
    // Steps end on noise knots, so no step is longer than the noise interval; every step
    // divides the output interval.
    let bound_s = noise_interval_s.min(output_interval_s);
    let largest_s = match s.opt_f64("auto_step_largest_s")? {
        Some(x) if x > 0.0 => whole_fraction_at_most(output_interval_s, x.min(bound_s)),
        Some(x) => {
            return Err(s.error(
                "auto_step_largest_s",
                format!("expected a positive number of seconds, got {x}"),
            ))
        }
        None => whole_fraction_at_most(output_interval_s, bound_s),
    };
    let smallest_s = s.f64_in(
        "auto_step_smallest_s",
        Some(largest_s * 2f64.powi(-DEFAULT_AUTO_STEP_HALVINGS)),
        Domain::POSITIVE,
    )?;
    if smallest_s > largest_s {
        return Err(s.error(
            "auto_step_smallest_s",
            format!("expected at most the largest step tried, {largest_s} s, got {smallest_s} s"),
        ));
    }
    let pilot_runs = s
        .opt_u64("auto_step_runs")?
        .unwrap_or(DEFAULT_AUTO_STEP_RUNS);
    if pilot_runs == 0 {
        return Err(s.error("auto_step_runs", "expected a whole number ≥ 1, got 0"));
    }
    Ok(Some(AutoStep {
        largest_s,
        smallest_s,
        pilot_runs: pilot_runs as usize,
    }))
}

/// The system read at the longest step of `plan`'s ladder its reader admits (its sea-state,
/// swing and lag periods need enough steps each): `plan.largest_s` and `grid.step_s` become
/// that step. A config error at every step is the error at the smallest (an error that has
/// nothing to do with the step is the same at all of them).
fn read_at_longest_admitted_step(
    ctx: &ReadContext,
    root: &Section,
    kind: &SystemKind,
    grid: &mut StudyGrid,
    plan: &mut AutoStep,
) -> Result<Box<dyn System>, ConfigError> {
    let params_before = ctx.params.borrow().len();
    let mut last_error = None;
    for step_s in plan.ladder() {
        // A failed reading's parameters are forgotten: ids index the parameters kept.
        ctx.params.borrow_mut().truncate(params_before);
        grid.step_s = step_s;
        match (kind.read)(root, grid) {
            Ok(system) => {
                plan.largest_s = step_s;
                return Ok(system);
            }
            Err(e) => last_error = Some(e),
        }
    }
    Err(last_error.expect("a ladder has at least one step"))
}

/// `[sampling]` as written: the method and the correlation groups (paths, matrix, key path).
struct SamplingSpec {
    method: Method,
    groups: Vec<(Vec<String>, Vec<Vec<f64>>, String)>,
}

/// Reads `[sampling]`: `method` and `[[sampling.correlation]]` groups, each with
/// `parameters` (config paths) and a symmetric positive-definite `matrix` with unit diagonal.
fn read_sampling(root: &Section) -> Result<SamplingSpec, ConfigError> {
    let Some(s) = root.opt_section("sampling")? else {
        return Ok(SamplingSpec {
            method: Method::MonteCarlo,
            groups: Vec::new(),
        });
    };
    let method = Method::ALL[s.choice("method", &Method::NAMES, Some(0))?];
    let mut groups = Vec::new();
    for c in s.array_of_sections("correlation")? {
        let paths: Vec<String> = match c.opt_strings("parameters")? {
            Some(p) if p.len() >= 2 => p,
            _ => {
                return Err(c.error(
                    "parameters",
                    "missing; expected a list of at least two parameter paths",
                ))
            }
        };
        let m = c.f64_matrix("matrix")?;
        let n = paths.len();
        if m.len() != n || m.iter().any(|r| r.len() != n) {
            return Err(c.error(
                "matrix",
                format!("expected a {n} × {n} matrix (one row and column per parameter)"),
            ));
        }
        #[allow(clippy::needless_range_loop)] // compares m[i][j] with m[j][i]: indices read best
        for i in 0..n {
            if (m[i][i] - 1.0).abs() > 1e-12 {
                return Err(c.error(
                    "matrix",
                    format!("expected 1 on the diagonal, got {} at [{i}][{i}]", m[i][i]),
                ));
            }
            for j in 0..n {
                if (m[i][j] - m[j][i]).abs() > 1e-12 {
                    return Err(c.error(
                        "matrix",
                        format!(
                            "expected a symmetric matrix: [{i}][{j}] = {} but [{j}][{i}] = {}",
                            m[i][j], m[j][i]
                        ),
                    ));
                }
                if m[i][j].abs() > 1.0 {
                    return Err(c.error(
                        "matrix",
                        format!(
                            "expected correlations in [−1, 1], got {} at [{i}][{j}]",
                            m[i][j]
                        ),
                    ));
                }
            }
        }
        if cholesky(&m).is_none() {
            return Err(c.error("matrix", "expected a positive-definite correlation matrix (its Cholesky factorisation fails)"));
        }
        groups.push((paths, m, c.key_path("parameters")));
        c.finish()?;
    }
    s.finish()?;
    Ok(SamplingSpec { method, groups })
}

/// Checks the groups' parameters against the study's random parameters and builds the plan.
fn resolve_sampling(
    spec: SamplingSpec,
    params: &[Param],
    runs: usize,
    seed: u64,
    file: &Path,
) -> Result<SamplingPlan, ConfigError> {
    let invalid = |key: &str, reason: String| ConfigError::Invalid {
        file: file.to_path_buf(),
        key: key.to_string(),
        reason,
    };
    let mut seen: Vec<&str> = Vec::new();
    for (paths, _, key) in &spec.groups {
        for path in paths {
            match params.iter().find(|p| p.path == *path) {
                None => {
                    return Err(invalid(
                        key,
                        format!("\"{path}\" is not a parameter of this study"),
                    ))
                }
                Some(p) if !p.is_random() => {
                    return Err(invalid(
                        key,
                        format!("\"{path}\" is fixed; only sampled parameters can be correlated"),
                    ))
                }
                Some(_) if seen.contains(&path.as_str()) => {
                    return Err(invalid(
                        key,
                        format!("\"{path}\" is in two correlation groups (or twice in one)"),
                    ))
                }
                Some(_) => seen.push(path),
            }
        }
    }
    let random = params.iter().filter(|p| p.is_random()).count();
    if spec.method == Method::Saltelli && !spec.groups.is_empty() {
        return Err(invalid(
            "sampling.method",
            "a Saltelli design needs independent inputs (Sobol indices of correlated inputs are not defined this way); remove [[sampling.correlation]]".to_string(),
        ));
    }
    if spec.method == Method::Saltelli && 2 * random > sobol_burley::NUM_DIMENSIONS as usize {
        return Err(invalid(
            "sampling.method",
            format!("a Saltelli design needs 2d ≤ {} Sobol dimensions; this study samples d = {random} parameters", sobol_burley::NUM_DIMENSIONS),
        ));
    }
    if spec.method == Method::Saltelli && random == 0 {
        return Err(invalid(
            "sampling.method",
            "a Saltelli design needs at least one sampled parameter".to_string(),
        ));
    }
    if spec.method == Method::LatinHypercube && runs as f64 * random as f64 > MAX_LHS_STRATA {
        return Err(invalid(
            "sampling.method",
            format!(
                "a Latin hypercube of study.runs = {runs} runs × {random} sampled parameters has {:.3e} strata, held in memory; expected at most {MAX_LHS_STRATA:.1e} (fewer runs, or method = \"sobol\")",
                runs as f64 * random as f64
            ),
        ));
    }
    if spec.method == Method::Saltelli
        && (runs as u64).saturating_mul(random as u64 + 2) > u64::from(u32::MAX)
    {
        return Err(invalid(
            "study.runs",
            format!(
                "a Saltelli design runs study.runs × (d + 2) = {runs} × {} runs; expected at most {} in all (the `run` column is a u32)",
                random + 2,
                u32::MAX
            ),
        ));
    }
    if spec.method == Method::Sobol && random > sobol_burley::NUM_DIMENSIONS as usize {
        return Err(invalid(
            "sampling.method",
            format!(
                "a Sobol design has at most {} dimensions; this study samples {random} parameters",
                sobol_burley::NUM_DIMENSIONS
            ),
        ));
    }
    Ok(SamplingPlan::new(
        spec.method,
        spec.groups.into_iter().map(|(p, m, _)| (p, m)).collect(),
        params,
        runs,
        seed,
    ))
}
