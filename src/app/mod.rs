//! What each command does, as library calls that print into a [`ConsoleText`] and return
//! `Result<_, CommandError>`: the binary parses arguments, prints the text and exits with
//! [`exit_code`] of the result. The parts a command is made of live beside it: the pipeline
//! from finished runs to results ([`pipeline`]), the memory and disk checks ([`resources`]),
//! taking the results directory (`out_dir`), what a finished run prints ([`headline`]) and
//! the JUnit report ([`junit`]).

mod console;
mod error;
pub mod headline;
pub mod junit;
mod out_dir;
pub mod pipeline;
pub mod resources;

pub use console::ConsoleText;
pub use error::{exit_code, CommandError};

use crate::bench;
use crate::output;
use crate::shard::{self, ShardSpec};
use crate::study::{load_study, Overrides, Study};
use crate::sweep::{self, Loaded, Sweep};
use crate::verify::auto_step::StepChoice;
use crate::verify::StepVerification;
use pipeline::FinishedRuns;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Loads a study with command-line overrides.
pub fn load(config: &Path, overrides: &Overrides) -> Result<Study, CommandError> {
    Ok(load_study(config, overrides)?)
}

/// Loads a study file that may be a sweep (`[sweep]`).
pub fn load_any(config: &Path, overrides: &Overrides) -> Result<Loaded, CommandError> {
    Ok(sweep::load(config, overrides)?)
}

/// `gyromc check` on a sweep: its cells.
pub fn describe_sweep(d: &Sweep) -> ConsoleText {
    let mut p = describe_swept(&d.studies[0], &d.sweep.variables);
    p.out(format!(
        "  sweep ({}): {} cells × {} runs = {} runs",
        match d.sweep.design {
            sweep::variables::DesignKind::FullFactorial => "full factorial",
            sweep::variables::DesignKind::OneAtATime => "one at a time",
        },
        d.cells.len(),
        d.studies[0].runs,
        d.total_runs()
    ));
    for c in &d.cells {
        p.out(format!("    cell {}: {}", c.cell, d.describe_cell(c)));
    }
    p.out(format!(
        "  the sweep needs about {:.1} MB of memory and {:.1} MB of disk under --out while it runs",
        resources::memory_need_bytes(&d.studies.iter().collect::<Vec<_>>()) / 1e6,
        d.studies
            .iter()
            .map(|s| s.disk_estimate_bytes())
            .sum::<f64>()
            / 1e6
    ));
    if let Some(s) = d.joint() {
        for line in headline::sweep_specification_lines(d) {
            p.out(line);
        }
        if let Some(r) = s.resolution {
            p.out(format!(
                "  refinement: each line's largest level meeting it bracketed within {r}, in at most {} runs (the grid's included; the refined levels' runs are held in memory one level at a time)",
                s.budget_runs(d.total_runs())
            ));
        }
    }
    p
}
/// `gyromc check`: what a valid study resolves to.
pub fn describe(s: &Study) -> ConsoleText {
    describe_swept(s, &[])
}

/// [`describe`] of a sweep's first cell: a parameter a sweep variable sets shows its levels,
/// not the first cell's value.
fn describe_swept(s: &Study, swept: &[sweep::variables::Variable]) -> ConsoleText {
    let mut p = ConsoleText::default();
    p.out(format!(
        "{}: study `{}` is valid: {} system, {} runs, {} h, {} steps per run, {}",
        s.source.display(),
        s.name,
        s.system.name(),
        s.runs,
        s.grid.duration_s / 3600.0,
        s.total_steps(),
        plural(s.sampled_params().len(), "sampled parameter")
    ));
    p.out(format!(
        "  needs about {:.1} MB of memory and {:.1} MB of disk under --out while it runs",
        s.memory_estimate_bytes() / 1e6,
        s.disk_estimate_bytes() / 1e6
    ));
    let config = serde_json::to_value(s).expect("study serialises");
    let levels: Vec<(String, String)> = swept
        .iter()
        .map(|v| {
            let l: Vec<String> = v.levels.iter().map(|x| v.label(*x)).collect();
            (v.path.clone(), l.join(", "))
        })
        .collect();
    let as_written = crate::report::simulated::mark_swept(&config, &s.inputs_as_written(), &levels);
    p.out("  what is simulated:");
    for [item, value] in crate::report::simulated::simulated_rows(&config, &as_written) {
        p.out(format!(
            "    {}: {}",
            item.replace('`', ""),
            value.replace('`', "")
        ));
    }
    for (path, levels) in &levels {
        p.out(format!(
            "  {path} swept over {{{levels}}} (one level per cell)"
        ));
    }
    let is_swept = |path: &str| {
        swept
            .iter()
            .any(|v| v.path == path || v.path.starts_with(&format!("{path}.")))
    };
    for par in s
        .sampled_params()
        .into_iter()
        .filter(|q| !is_swept(&q.path))
    {
        match &par.written {
            Some(w) => p.out(format!("  {} ~ {w} = {}", par.path, par.dist)),
            None => p.out(format!("  {} ~ {}", par.path, par.dist)),
        }
    }
    for c in &s.checks {
        p.out(format!("  {}: {}", c.label(), c.describe()));
    }
    if let Some(line) = random_voyage_bounds(s) {
        p.out(line);
    }
    // Distributions whose tails leave the parameter's domain: those draws fail their runs.
    let mut survive = 1.0;
    for par in s.sampled_params() {
        let d = &par.domain;
        let out = par.dist.cdf(d.low) + (1.0 - par.dist.cdf(d.high));
        if out > 1e-6 {
            survive *= 1.0 - out;
            p.err(format!(
                "warning: {} reaches outside its domain ({}): about {:.3} % of runs will fail with an impossible draw",
                par.path,
                d.describe(),
                100.0 * out
            ));
        }
    }
    if survive < 1.0 {
        p.err(format!(
            "warning: in all about {:.3} % of the {} runs will fail (study.max_failed_fraction = {})",
            100.0 * (1.0 - survive),
            s.runs,
            s.max_failed_fraction
        ));
    }
    p
}

/// "1 sampled parameter", "3 sampled parameters".
pub fn plural(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

/// What bounds a random voyage's legs (`[vessel.random_voyage]`, found in the resolved
/// config whatever system holds it): the shortest leg and the most legs a run can have.
fn random_voyage_bounds(s: &Study) -> Option<String> {
    fn find(v: &serde_json::Value) -> Option<f64> {
        match v {
            serde_json::Value::Object(m) => m
                .get("random_voyage")
                .and_then(|r| r["mean_leg_h"].as_f64())
                .or_else(|| m.values().find_map(find)),
            serde_json::Value::Array(a) => a.iter().find_map(find),
            _ => None,
        }
    }
    let mean_leg_h = find(&serde_json::to_value(s).ok()?)?;
    // Every random leg lasts at least a tenth of the mean (trajectory::random_voyage).
    let shortest_h = 0.1 * mean_leg_h;
    let most = (s.grid.duration_s / (shortest_h * 3600.0)).ceil() + 1.0;
    Some(format!(
        "  random voyage: legs of at least {shortest_h:.3} h (a tenth of mean_leg_h), at most {most:.0} legs a run (the limit is {:.0})",
        crate::trajectory::config::MAX_RANDOM_LEGS
    ))
}

/// Threads to use: `requested` (0 = all cores), capped at the machine's cores with a note.
pub fn threads(requested: usize, con: &mut ConsoleText) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if requested > cores {
        con.err(format!(
            "note: --threads {requested} capped at this machine's {cores} cores"
        ));
        cores
    } else {
        requested
    }
}

/// How `gyromc run` runs a study or a sweep.
pub struct RunOptions<'a> {
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// Replace another study's results in the directory.
    pub force: bool,
    /// Run only this shard (`--shard I/N`) and write its chunks; `gyromc merge` writes tables.
    pub shard: Option<ShardSpec>,
    /// Keep the valid chunk files of an earlier, unfinished run and run only the others.
    pub resume: bool,
    /// `--runs` given: a resume may top up an earlier run of fewer runs of the same study
    /// (runs N₀..N of the same streams; [`crate::shard`]'s top-up).
    pub top_up: bool,
    /// `--keep-chunks`: keep the chunk files once the tables are written, so that a later
    /// `--resume --runs N` tops the run up instead of computing it again.
    pub keep_chunks: bool,
    /// Set by SIGINT/SIGTERM: stop at a chunk boundary.
    pub stop: &'a AtomicBool,
    /// The command that resumes this run (printed when it is stopped).
    pub resume_command: String,
    /// `--verify-step N`: after a study's tables, its first N runs again at step_s/2 and /4.
    pub verify_step: Option<usize>,
    /// `--junit FILE`: the checks and pass probabilities as a JUnit XML report.
    pub junit: Option<PathBuf>,
}

/// With `--resume`: the refusals of a resume or top-up of shard `spec` in `out`, before
/// anything in `out` is prepared, so that a refused one leaves the earlier run's tables.
fn check_resume(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    opts: &RunOptions,
) -> Result<(), CommandError> {
    if opts.resume {
        shard::check_resume(study, out, spec, opts.top_up)?;
    }
    Ok(())
}

/// Runs shard `spec` of `study` into `out`'s chunk files with the options' resume and stop;
/// a run stopped before its last chunk is [`CommandError::Interrupted`].
fn run_checkpointed(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    threads: usize,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<shard::ShardRun, CommandError> {
    let ran = shard::run_shard(
        study,
        out,
        spec,
        threads,
        opts.resume,
        opts.top_up,
        opts.stop,
        on_run_done,
    )?;
    if !ran.complete() {
        return Err(CommandError::Interrupted {
            kept: format!(
                "{} of {} chunks of runs {}..{} finished and kept in {}",
                ran.reused + ran.ran,
                ran.chunks,
                ran.range.start,
                ran.range.end,
                shard::shard_dir(out, ran.spec).display()
            ),
            resume_command: opts.resume_command.clone(),
        });
    }
    Ok(ran)
}

/// `gyromc run`: runs the study (or one shard of it) on `threads` threads, each finished chunk
/// of runs written under `out/shards/` (the checkpoint `--resume` continues from); a whole
/// study then writes its results into `out` ([`pipeline`]), removes its chunks and records the
/// numerical error beside its statistics: from `--verify-step`'s runs, else from the automatic
/// step's pilot (`choice`). `on_run_done` is called once per finished run (progress).
pub fn run(
    study: &mut Study,
    out: &Path,
    opts: &RunOptions,
    choice: Option<&StepChoice>,
    on_run_done: &(dyn Fn() + Sync),
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    let threads = self::threads(opts.threads, con);
    if let Some(spec) = opts.shard {
        resources::check_disk_for_run(&[&*study], out, spec, false)?;
        return run_one_shard(study, out, spec, threads, opts, on_run_done, con);
    }
    resources::check_memory(&[&*study])?;
    let spec = ShardSpec::WHOLE;
    resources::check_disk_for_run(&[&*study], out, spec, true)?;
    check_resume(study, out, spec, opts)?;
    let results = {
        let _lock = out_dir::take(study, out, opts.force, &["shards"])?;
        let ran = run_checkpointed(study, out, spec, threads, opts, on_run_done)?;
        if opts.resume && ran.reused > 0 {
            con.err(format!(
                "note: resumed: {} of {} chunks kept, {} run",
                ran.reused, ran.chunks, ran.ran
            ));
        }
        if opts.resume && opts.top_up && ran.reused == 0 {
            con.err(nothing_to_top_up(out, study.runs));
        }
        let manifest = shard::finished_manifest(out, spec)?;
        let runs = FinishedRuns::Study {
            study: &*study,
            shards: &[manifest],
        };
        let results = pipeline::write_results(runs, out, opts.junit.as_deref(), con)?;
        // The tables are written: the checkpoint is no longer needed (unless kept for a
        // top-up).
        if !opts.keep_chunks {
            shard::remove_finished(out, spec);
        }
        results
    };
    let verified;
    let step_error = match (opts.verify_step, choice) {
        (Some(n), _) => {
            verified = crate::verify::verify_step(study, n);
            Some(&verified)
        }
        (None, c) => c.map(|c| &c.verification),
    };
    if let Some(v) = step_error {
        record_numerical_error(out, v, choice, &results.summary, con)?;
    }
    results.verdict
}

/// `gyromc run --shard I/N`: the shard's chunks only; the tables come from `gyromc merge`.
fn run_one_shard(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    threads: usize,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    check_resume(study, out, spec, opts)?;
    // Shards of one study run at once into one directory: each locks only its own folder.
    out_dir::prepare(study, out, opts.force, &["shards"])?;
    let ran = run_checkpointed(study, out, spec, threads, opts, on_run_done)?;
    con.out(format!(
        "{}: shard {spec}: runs {}..{} ({} chunks{}) in {:.1} s on {} threads -> {}",
        study.name,
        ran.range.start,
        ran.range.end,
        ran.chunks,
        if ran.reused > 0 {
            format!(", {} kept from before", ran.reused)
        } else {
            String::new()
        },
        ran.wall_s,
        ran.threads,
        shard::shard_dir(out, spec).display()
    ));
    con.out(format!(
        "  when all {} shards are done: gyromc merge {}",
        spec.count,
        out.display()
    ));
    Ok(())
}

/// `gyromc run` on a sweep: every cell's runs as one job, the results with their cells
/// ([`pipeline`]); a sweep exits like a study: 1 beyond the failed-run allowance of all
/// cells together, 3 when a `[[check]]` fails in any cell.
pub fn run_sweep(
    d: &Sweep,
    out: &Path,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    let studies: Vec<&Study> = d.studies.iter().collect();
    resources::check_memory(&studies)?;
    let spec = opts.shard.unwrap_or(ShardSpec::WHOLE);
    resources::check_disk_for_run(&studies, out, spec, opts.shard.is_none())?;
    let threads = self::threads(opts.threads, con);
    for (k, study) in d.studies.iter().enumerate() {
        check_resume(study, &sweep::cell_dir(out, k), spec, opts)?;
    }
    // A whole sweep takes the directory; shards of one sweep run at once into it, each locking
    // only its own folders.
    let _lock = match opts.shard {
        None => Some(out_dir::take(&d.studies[0], out, opts.force, &["cells"])?),
        Some(_) => {
            out_dir::prepare(&d.studies[0], out, opts.force, &["cells"])?;
            None
        }
    };
    // Every cell's runs go through chunk files under `out/cells/cell-<k>/` (the checkpoint
    // `--resume` continues from), cell after cell, each cell's chunks over all threads.
    let mut kept = 0;
    for (k, study) in d.studies.iter().enumerate() {
        // The cell's folders must be gyromc's own, not links planted under --out.
        let cell = format!("cell-{k}");
        let cell_out = output::safe::real_dirs_under(out, &["cells", cell.as_str()])
            .map_err(|e| CommandError::BadInput(e.to_string()))?;
        debug_assert_eq!(cell_out, sweep::cell_dir(out, k));
        kept += run_checkpointed(study, &cell_out, spec, threads, opts, on_run_done)?.reused;
    }
    if opts.resume && opts.top_up && kept == 0 {
        con.err(nothing_to_top_up(out, d.total_runs()));
    }
    if opts.shard.is_some() {
        con.out(format!(
            "{}: shard {spec} of each of {} cells -> {}",
            d.studies[0].name,
            d.cells.len(),
            sweep::cells_dir(out).display()
        ));
        con.out(format!(
            "  when all {} shards are done: gyromc merge {}",
            spec.count,
            out.display()
        ));
        return Ok(());
    }
    let shards = (0..d.studies.len())
        .map(|k| {
            Ok(vec![shard::finished_manifest(
                &sweep::cell_dir(out, k),
                spec,
            )?])
        })
        .collect::<Result<Vec<_>, CommandError>>()?;
    let runs = FinishedRuns::Sweep {
        design: d,
        shards: &shards,
        threads,
    };
    let results = pipeline::write_results(runs, out, opts.junit.as_deref(), con)?;
    if opts.keep_chunks {
        return results.verdict;
    }
    // The tables are written: the checkpoint is no longer needed.
    for k in 0..d.studies.len() {
        let cell_out = sweep::cell_dir(out, k);
        shard::remove_finished(&cell_out, spec);
        output::safe::remove_dir_if_empty(&cell_out);
    }
    output::safe::remove_dir_if_empty(&sweep::cells_dir(out));
    results.verdict
}

/// The note of a `--resume --runs N` that found no chunk of an earlier run to keep.
fn nothing_to_top_up(out: &Path, runs: usize) -> String {
    format!(
        "note: --resume --runs: no chunk files of an earlier run in {} to keep (a finished run removes them unless it was run with --keep-chunks): all {runs} runs computed",
        out.display()
    )
}

/// `study.step_s = "auto"`: the step its pilot runs choose ([`crate::verify::auto_step`]),
/// set in `study` and printed into `con`; None (nothing changed) for a step given in seconds.
pub fn choose_step(study: &mut Study, con: &mut ConsoleText) -> Option<StepChoice> {
    let choice = crate::verify::auto_step::choose_step(study)?;
    let (line, warning) = choice.lines(&study.name);
    con.out(line);
    if let Some(w) = warning {
        con.err(w);
    }
    Some(choice)
}

/// What [`choose_cell_steps`] does with each cell's pilot runs at its chosen step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PilotRuns {
    /// The cell takes them as its first runs (`run`).
    Keep,
    /// Dropped: the step is all that is wanted (`merge`, whose runs are in the shards).
    Drop,
}

/// [`choose_step`] for every cell of a sweep with `step_s = "auto"` (each cell its own pilot:
/// its levels may need another step), summarised in one line: the steps chosen and how many
/// cells chose each. Nothing for a sweep whose step is given.
pub fn choose_cell_steps(cells: &mut [Study], pilot_runs: PilotRuns) -> ConsoleText {
    let mut p = ConsoleText::default();
    let mut chosen: Vec<(f64, usize)> = Vec::new();
    let mut not_converged = 0;
    for cell in cells.iter_mut() {
        let Some(mut c) = crate::verify::auto_step::choose_step(cell) else {
            return p;
        };
        if pilot_runs == PilotRuns::Keep {
            crate::verify::auto_step::keep_pilot_runs(cell, &mut c);
        }
        not_converged += usize::from(!c.converged);
        match chosen.iter_mut().find(|(s, _)| *s == c.chosen_s) {
            Some((_, n)) => *n += 1,
            None => chosen.push((c.chosen_s, 1)),
        }
    }
    chosen.sort_by(|a, b| b.0.total_cmp(&a.0));
    let steps: Vec<String> = chosen
        .iter()
        .map(|(s, n)| format!("{s} s in {}", plural(*n, "cell")))
        .collect();
    p.out(format!(
        "step_s = auto (each cell's runs 0..{} at h and h/2): {}",
        cells[0]
            .auto_step
            .map_or(0, |a| a.pilot_runs.min(cells[0].runs)),
        steps.join(", ")
    ));
    if not_converged > 0 {
        p.err(format!(
            "warning: step_s = auto: {} not converged at the smallest step tried (lower study.auto_step_smallest_s, or see gyromc verify-step)",
            plural(not_converged, "cell")
        ));
    }
    p
}

/// A verification `v` of the study written in `out` set beside its statistics (`summary`, its
/// `summary.parquet` rows; printed, with a warning per quantity above a tenth of its narrowest
/// interval) and recorded in `manifest.json` as `numerical_error`, with the automatic step's
/// `step_choice` when there is one.
pub fn record_numerical_error(
    out: &Path,
    v: &StepVerification,
    choice: Option<&StepChoice>,
    summary: &[crate::analysis::SummaryRow],
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    let intervals: Vec<crate::verify::Interval> = summary
        .iter()
        .filter(|r| r.t_s.is_none())
        .map(|r| crate::verify::Interval {
            quantity: &r.quantity,
            statistic: &r.statistic,
            lo: r.estimate.lo,
            hi: r.estimate.hi,
        })
        .collect();
    let beside = crate::verify::beside_statistics(v, &intervals);
    let (lines, warnings) = crate::verify::beside_lines(v, &beside);
    lines.into_iter().for_each(|l| con.out(l));
    warnings.into_iter().for_each(|l| con.err(l));
    // The manifest with the record added replaces the one written (atomically, under the
    // directory's lock: the results stay complete throughout).
    let _lock =
        output::write::DirLock::acquire(out).map_err(|e| CommandError::Io(e.to_string()))?;
    let path = out.join("manifest.json");
    let mut manifest: serde_json::Value = std::fs::read_to_string(&path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
        .map_err(|e| {
            CommandError::Io(format!(
                "recording the numerical error: reading {}: {e}",
                path.display()
            ))
        })?;
    manifest["numerical_error"] = crate::verify::manifest_record(v, &beside);
    if let Some(c) = choice {
        manifest["step_choice"] = c.manifest_record();
    }
    output::write::write_json(&path, &manifest)
        .map_err(|e| CommandError::Io(format!("recording the numerical error: {e}")))
}

/// `gyromc merge DIR`: reads every shard under `DIR/shards` (refusing shards of different
/// configs, seeds, versions or N, and naming missing shards or chunks), rebuilds the records
/// in run order and writes the study's results into `DIR` ([`pipeline`]). The study is loaded
/// from the config file the shards recorded (or `config`) and must have the shards' config
/// hash. A sweep's cells (`DIR/cells/`) are merged cell by cell.
pub fn merge(
    dir: &Path,
    config: Option<&Path>,
    force: bool,
    junit: Option<&Path>,
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    if sweep::cells_dir(dir).is_dir() && !shard::shards_dir(dir).is_dir() {
        return merge_sweep(dir, config, force, junit, con);
    }
    let set = shard::find_shards(dir)?;
    let first = set.first().clone();
    let path = config.map_or_else(|| PathBuf::from(&first.config_file), Path::to_path_buf);
    let overrides = Overrides {
        runs: Some(first.runs),
        seed: Some(first.seed),
    };
    let mut study = load(&path, &overrides).inspect_err(|_| {
        con.err(format!(
            "note: the shards were run from {}; pass --config to load it from elsewhere",
            first.config_file
        ))
    })?;
    // The shards ran at the step the pilot chose; it chooses the same again (the pilot's runs
    // give the same bits on any machine and thread count).
    let choice = choose_step(&mut study, con);
    if !matches_shards(&mut study, &first.config_hash) {
        return Err(CommandError::BadInput(format!(
            "{}: resolves to config {}, but the shards were run with config {}; the file changed since (pass --config with the file they ran)",
            path.display(),
            output::config_hash(&study),
            first.config_hash
        )));
    }
    if let Some(m) = set
        .manifests
        .iter()
        .find(|m| m.git_commit.is_some() && m.git_commit != output::GIT_COMMIT.map(String::from))
    {
        con.err(format!(
            "note: shard {} was built from commit {}, this gyromc from {}",
            m.spec(),
            m.git_commit.as_deref().unwrap_or("?"),
            output::GIT_COMMIT.unwrap_or("an unknown commit")
        ));
    }
    resources::check_disk_for_merge(&[&study], dir)?;
    con.out(format!(
        "merged {} shards of {} runs from {}",
        set.manifests.len(),
        first.runs,
        shard::shards_dir(dir).display()
    ));
    let results = {
        let _lock = out_dir::take(&study, dir, force, &["shards"])?;
        let runs = FinishedRuns::Study {
            study: &study,
            shards: &set.manifests,
        };
        pipeline::write_results(runs, dir, junit, con)?
    };
    // The record takes the directory's lock itself.
    if let Some(c) = &choice {
        record_numerical_error(dir, &c.verification, Some(c), &results.summary, con)?;
    }
    results.verdict
}

/// Whether `study` is the study the shards ran (config hash `hash`), as written or with
/// `--strict` (which the shards may have been run with; the study is then made strict).
fn matches_shards(study: &mut Study, hash: &str) -> bool {
    if output::config_hash(study) != hash {
        make_strict(study);
    }
    output::config_hash(study) == hash
}

/// `gyromc merge DIR` of a sweep: every cell's shards under `DIR/cells/cell-<k>/`, checked
/// like a study's, then the sweep's results.
fn merge_sweep(
    dir: &Path,
    config: Option<&Path>,
    force: bool,
    junit: Option<&Path>,
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    let first = shard::find_shards(&sweep::cell_dir(dir, 0))?
        .first()
        .clone();
    let path = config.map_or_else(|| PathBuf::from(&first.config_file), Path::to_path_buf);
    let overrides = Overrides {
        runs: Some(first.runs),
        seed: Some(first.seed),
    };
    let mut d = match load_any(&path, &overrides)? {
        Loaded::Sweep(d) => d,
        Loaded::Study(_) => {
            return Err(CommandError::BadInput(format!(
                "{}: has no [sweep], but {} holds the cells of a sweep",
                path.display(),
                dir.display()
            )))
        }
    };
    resources::check_disk_for_merge(&d.studies.iter().collect::<Vec<_>>(), dir)?;
    con.append(choose_cell_steps(&mut d.studies, PilotRuns::Drop));
    let mut shards = Vec::with_capacity(d.studies.len());
    for k in 0..d.studies.len() {
        let set = shard::find_shards(&sweep::cell_dir(dir, k))?;
        let m = set.first();
        if !matches_shards(&mut d.studies[k], &m.config_hash) {
            return Err(CommandError::BadInput(format!(
                "{}: cell {k} resolves to config {}, but its shards were run with config {}; the file changed since",
                path.display(),
                output::config_hash(&d.studies[k]),
                m.config_hash
            )));
        }
        shards.push(set.manifests);
    }
    let _lock = out_dir::take(&d.studies[0], dir, force, &["cells"])?;
    con.out(format!(
        "merged the shards of {} cells from {}",
        d.cells.len(),
        sweep::cells_dir(dir).display()
    ));
    // A merge's refinement (if the file asks for one) runs on all cores.
    let runs = FinishedRuns::Sweep {
        design: &d,
        shards: &shards,
        threads: 0,
    };
    pipeline::write_results(runs, dir, junit, con)?.verdict
}

/// `gyromc run --strict`: every check of the study becomes strict (an inconclusive verdict
/// fails the gate, exit 3), as if each `[[check]]` said `strict = true`.
pub fn make_strict(study: &mut Study) {
    for c in &mut study.checks {
        c.strict = true;
    }
}

/// `gyromc report`.
pub fn report(
    results: &Path,
    opts: &crate::report::ReportOptions,
    csv: bool,
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    for (flag, value, max) in [
        ("--rel-half-width", opts.rel_half_width, 1.0),
        ("--pass-half-width", opts.pass_half_width, 0.5),
    ] {
        if !(value > 0.0 && value <= max) {
            return Err(CommandError::BadInput(format!(
                "{flag} {value}: expected a number in (0, {max}] (a target interval half-width)"
            )));
        }
    }
    let start = std::time::Instant::now();
    let files = crate::report::write_report(results, opts, csv)?;
    con.out(format!(
        "{}: report.md, report.html and {} other files in {:.1} s",
        results.display(),
        files.len() - 2,
        start.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// `gyromc compare A B [--out DIR]`. Two studies that cannot be compared (different systems,
/// no common quantity) are bad input (exit 2); a missing or incomplete directory exit 1, as
/// for `report`.
pub fn compare(
    a: &Path,
    b: &Path,
    out: Option<&PathBuf>,
    con: &mut ConsoleText,
) -> Result<(), CommandError> {
    let c = crate::report::compare::compare_dirs(a, b)?;
    con.stdout.push_str(&c.markdown());
    if let Some(dir) = out {
        c.write(dir)?;
    }
    Ok(())
}

/// `gyromc bench`: throughput of the study's runs on each thread count, the accuracy of its step
/// (8 runs against a 10× smaller step), and where a whole run's time goes.
pub fn bench(study: &Study, threads: &[usize], con: &mut ConsoleText) -> Result<(), CommandError> {
    // Capped like `run`'s: thousands of OS threads on a few cores measure nothing.
    let mut capped: Vec<usize> = Vec::new();
    for &t in threads {
        let t = self::threads(t, con);
        if !capped.contains(&t) {
            capped.push(t);
        }
    }
    let threads = &capped[..];
    let results = bench::bench_study(study, study.runs, threads)
        .map_err(|e| CommandError::Threads(e.to_string()))?;
    con.stdout.push_str(&bench::format_results(study, &results));
    if let Some(Ok(rates)) = bench::kernel_flops(study) {
        con.stdout.push_str(&bench::format_flops(&rates, &results));
    }
    let threads = threads.iter().copied().max().unwrap_or(1);
    match bench::accuracy(study, 8, threads) {
        Ok(a) => {
            con.stdout.push_str(&bench::format_accuracy(study, &a));
            con.stdout
                .push_str(&bench::format_time_to_accuracy(study, &results, &a));
        }
        Err(e) => con
            .stdout
            .push_str(&format!("\naccuracy check not run: {e}\n")),
    }
    // The study as `gyromc run` runs it: loaded with the bench's run count and, with
    // `step_s = "auto"`, at the step chosen for it.
    match bench::phases_median(study, threads) {
        Ok(ph) => con
            .stdout
            .push_str(&bench::format_phases(study, threads, &ph)),
        Err(e) => con
            .stdout
            .push_str(&format!("\nphases not measured: {e}\n")),
    }
    Ok(())
}
