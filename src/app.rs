//! What each command does, as library calls that return text and an [`Outcome`]: the binary
//! only parses arguments, prints what it is given and maps the outcome to its exit code.

use crate::analysis::{RunRow, StudyData, SummaryRow};
use crate::bench;
use crate::checks::CheckResult;
use crate::config::ConfigError;
use crate::design::{self, Design, Loaded};
use crate::output::{self, Computed, Written};
use crate::record::{failures_by_kind, RunRecord};
use crate::shard::{self, ShardError, ShardSpec};
use crate::stats::SampleStats;
use crate::study::{load_study, Overrides, Study};
use crate::verify::auto_step::StepChoice;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// How a command ended; one exit code each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Success,
    /// More runs failed than `study.max_failed_fraction` allows, or an I/O error.
    Failed,
    /// A bad command line or config: nothing was run or written.
    BadInput,
    /// A `[[check]]` of the study was violated.
    CheckViolated,
    /// Stopped by SIGINT/SIGTERM at a chunk boundary; finished chunks kept for `--resume`.
    Interrupted,
}

impl Outcome {
    /// 0 success, 1 failed runs beyond the allowance or an I/O error, 2 bad command line or
    /// config, 3 a `[[check]]` violated, 130 stopped by a signal (resumable).
    pub fn exit_code(self) -> u8 {
        match self {
            Outcome::Success => 0,
            Outcome::Failed => 1,
            Outcome::BadInput => 2,
            Outcome::CheckViolated => 3,
            Outcome::Interrupted => 130,
        }
    }
}

/// What a command prints: `stdout` for results, `stderr` for errors and warnings.
#[derive(Debug, Default, Clone)]
pub struct Printed {
    pub stdout: String,
    pub stderr: String,
}

impl Printed {
    fn out(&mut self, line: impl AsRef<str>) {
        self.stdout.push_str(line.as_ref());
        self.stdout.push('\n');
    }
    fn err(&mut self, line: impl AsRef<str>) {
        self.stderr.push_str(line.as_ref());
        self.stderr.push('\n');
    }
    pub fn error(e: impl std::fmt::Display) -> Printed {
        let mut p = Printed::default();
        p.err(format!("error: {e}"));
        p
    }
}

/// Loads a study with command-line overrides; a config error is [`Outcome::BadInput`].
pub fn load(config: &Path, overrides: &Overrides) -> Result<Study, (Outcome, Printed)> {
    load_study(config, overrides).map_err(|e: ConfigError| (Outcome::BadInput, Printed::error(e)))
}

/// Loads a study file that may be a sweep (`[sweep]`); a config error is [`Outcome::BadInput`].
pub fn load_any(config: &Path, overrides: &Overrides) -> Result<Loaded, (Outcome, Printed)> {
    design::load(config, overrides).map_err(|e| (Outcome::BadInput, Printed::error(e)))
}

/// `gyromc check` on a sweep: its cells.
pub fn describe_design(d: &Design) -> Printed {
    let mut p = describe_swept(&d.studies[0], &d.sweep.variables);
    p.out(format!(
        "  sweep ({}): {} cells × {} runs = {} runs",
        match d.sweep.design {
            design::sweep::DesignKind::FullFactorial => "full factorial",
            design::sweep::DesignKind::OneAtATime => "one at a time",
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
        memory_need_bytes(&d.studies.iter().collect::<Vec<_>>()) / 1e6,
        d.studies
            .iter()
            .map(|s| s.disk_estimate_bytes())
            .sum::<f64>()
            / 1e6
    ));
    if let Some(s) = &d.specification {
        p.out(format!(
            "  specification: {} {}, required pass probability {}",
            s.quantity, s.limit, s.required_probability
        ));
    }
    p
}

/// `gyromc run` on a sweep: every cell's runs as one job, the tables with their cells.
pub fn run_design(
    d: &Design,
    out: &Path,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
) -> (Outcome, Printed) {
    let studies: Vec<&Study> = d.studies.iter().collect();
    if let Err(e) = check_memory(&studies) {
        return e;
    }
    let spec = opts.shard.unwrap_or(ShardSpec::WHOLE);
    if let Err(e) = check_disk_for_run(&studies, out, spec, opts.shard.is_none()) {
        return e;
    }
    let mut p = Printed::default();
    let threads = self::threads(opts.threads, &mut p);
    // A whole sweep takes the directory; shards of one sweep run at once into it, each locking
    // only its own folders.
    let _lock = match opts.shard {
        None => match take_out_dir(&d.studies[0], out, opts.force, &["cells"]) {
            Ok(l) => Some(l),
            Err(e) => return e,
        },
        Some(_) => match prepare_out_dir(&d.studies[0], out, opts.force, &["cells"]) {
            Ok(()) => None,
            Err(e) => return e,
        },
    };
    // Every cell's runs go through chunk files under `out/cells/cell-<k>/` (the checkpoint
    // `--resume` continues from), cell after cell, each cell's chunks over all threads.
    for (k, study) in d.studies.iter().enumerate() {
        // The cell's folders must be gyromc's own, not links planted under --out.
        let cell = format!("cell-{k}");
        let cell_out = match output::safe::real_dirs_under(out, &["cells", cell.as_str()]) {
            Ok(p) => p,
            Err(e) => return (Outcome::BadInput, Printed::error(e)),
        };
        debug_assert_eq!(cell_out, design::cell_dir(out, k));
        if let Err((o, q)) = run_checkpointed(study, &cell_out, spec, threads, opts, on_run_done) {
            p.stderr.push_str(&q.stderr);
            return (o, p);
        }
    }
    if opts.shard.is_some() {
        p.out(format!(
            "{}: shard {spec} of each of {} cells -> {}",
            d.studies[0].name,
            d.cells.len(),
            design::cells_dir(out).display()
        ));
        p.out(format!(
            "  when all {} shards are done: gyromc merge {}",
            spec.count,
            out.display()
        ));
        return (Outcome::Success, p);
    }
    let mut runs = Vec::with_capacity(d.studies.len());
    for (k, study) in d.studies.iter().enumerate() {
        let cell_out = design::cell_dir(out, k);
        match finished_data(study, &cell_out, spec, d.studies.len(), &mut |_| Ok(())) {
            Ok(r) => runs.push(r),
            Err(e) => return e,
        }
    }
    let result = design_summary(d, out, &runs, p);
    // The tables are written: the checkpoint is no longer needed.
    if result.0 != Outcome::Failed || out.join("manifest.json").exists() {
        for k in 0..d.studies.len() {
            let cell_out = design::cell_dir(out, k);
            shard::remove_finished(&cell_out, spec);
            output::safe::remove_dir_if_empty(&cell_out);
        }
        output::safe::remove_dir_if_empty(&design::cells_dir(out));
    }
    result
}

/// Writes a finished sweep's tables and says what they show (cells, specification,
/// allocation) with the outcome.
fn design_summary(
    d: &Design,
    out: &Path,
    runs: &[(StudyData, Computed)],
    mut p: Printed,
) -> (Outcome, Printed) {
    let written = match design::write_design(out, d, runs) {
        Ok(w) => w,
        Err(e) => {
            return (
                Outcome::Failed,
                Printed::error(format!("writing results: {e}")),
            )
        }
    };
    let base = &d.studies[0];
    p.out(format!(
        "{}: {} cells × {} runs ({} failed) in {:.1} s on {} threads -> {}",
        base.name,
        d.cells.len(),
        base.runs,
        written.failed,
        runs.iter().map(|(_, c)| c.wall_s).sum::<f64>(),
        runs.first().map_or(0, |(_, c)| c.threads),
        out.display()
    ));
    if d.specification.is_none() {
        // Without a specification: each cell's overall verdict (a compliance scenario's
        // pass probability per design).
        for (c, v) in d.cells.iter().zip(&written.pass_all) {
            if let Some([p_all, lo, hi]) = v {
                p.out(format!(
                    "    cell {} ({}): pass_all P = {p_all:.4} (95 % CI {lo:.4} … {hi:.4})",
                    c.cell,
                    d.describe_cell(c)
                ));
            }
        }
    }
    if let Some(spec) = &d.specification {
        p.out(format!(
            "  specification: {} {} with P ≥ {} (95 % lower bound)",
            spec.quantity, spec.limit, spec.required_probability
        ));
        for (c, v) in d.cells.iter().zip(&written.verdicts) {
            if let Some(v) = v {
                p.out(format!(
                    "    cell {} ({}): P = {:.4} (95 % CI {:.4} … {:.4}){}",
                    c.cell,
                    d.describe_cell(c),
                    v.probability,
                    v.lo,
                    v.hi,
                    if v.lo >= spec.required_probability {
                        "  meets"
                    } else {
                        ""
                    }
                ));
            }
        }
        p.out("  allocation:");
        for a in &written.allocation {
            let on = if a.fixed.is_empty() {
                String::new()
            } else {
                format!(" at {}", a.fixed)
            };
            p.out(format!(
                "    {}{on}: {} — {}",
                a.variable, a.status, a.explanation
            ));
        }
    }
    let allowed: usize = d
        .studies
        .iter()
        .map(|s| (s.max_failed_fraction * s.runs as f64).floor() as usize)
        .sum();
    if written.failed > allowed {
        p.err(format!(
            "error: {} of {} runs failed; study.max_failed_fraction allows {allowed}",
            written.failed,
            d.total_runs()
        ));
        return (Outcome::Failed, p);
    }
    (Outcome::Success, p)
}

/// `gyromc check`: what a valid study resolves to.
pub fn describe(s: &Study) -> Printed {
    describe_swept(s, &[])
}

/// [`describe`] of a sweep's first cell: a parameter a sweep variable sets shows its levels,
/// not the first cell's value.
fn describe_swept(s: &Study, swept: &[design::sweep::Variable]) -> Printed {
    let mut p = Printed::default();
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

/// One line per `[[specification]]`: its name, what a run must meet and its column.
fn specification_lines(s: &Study) -> Vec<String> {
    s.specifications
        .iter()
        .map(|sp| {
            format!(
                "  specification {}: per run {} (column {})",
                sp.name,
                sp.limit.describe(&sp.quantity),
                sp.column()
            )
        })
        .collect()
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
pub fn threads(requested: usize, p: &mut Printed) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if requested > cores {
        p.err(format!(
            "note: --threads {requested} capped at this machine's {cores} cores"
        ));
        cores
    } else {
        requested
    }
}

/// Bytes the kernel reports as available (MemAvailable of /proc/meminfo), when known.
fn memory_available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Memory a study or a sweep's cells need: the cells share one bounded working set (their
/// stores split the in-memory limit) and hold every run's row.
fn memory_need_bytes(studies: &[&Study]) -> f64 {
    let working = studies
        .iter()
        .map(|s| s.memory_working_bytes())
        .fold(0.0, f64::max);
    working + studies.iter().map(|s| s.memory_rows_bytes()).sum::<f64>()
}

/// Refuses a study (or a sweep's cells, whose per-run rows are held together until the
/// sweep's tables are written) that would not fit in memory ([`Study::memory_estimate_bytes`]).
pub fn check_memory(studies: &[&Study]) -> Result<(), (Outcome, Printed)> {
    let need = memory_need_bytes(studies);
    if let Some(avail) = memory_available_bytes() {
        if need > 0.8 * avail {
            let s = studies[0];
            let per_run = need / studies.iter().map(|s| s.runs).sum::<usize>() as f64;
            let fit = (0.8 * avail / per_run / studies.len() as f64).floor();
            return Err((
                Outcome::BadInput,
                Printed::error(format!(
                    "{}: `study.runs` = {} needs about {:.1} GB of memory, more than the {:.1} GB available; at most about {fit} runs{} fit (or run it as shards, --shard I/N, on machines with more memory)",
                    s.source.display(),
                    s.runs,
                    need / 1e9,
                    avail / 1e9,
                    if studies.len() > 1 { " per cell" } else { "" }
                )),
            ));
        }
    }
    Ok(())
}

/// Refuses to start (exit 2) when the filesystem under `out` has less free space than the
/// runs of `spec` of `studies` (a study, or a sweep's cells) take while they run
/// ([`Study::disk_estimate_bytes`]: chunk files, and with `tables` the tables beside them),
/// less what an earlier run of them already left there (a resumed run keeps it; a fresh one
/// removes it first).
pub fn check_disk_for_run(
    studies: &[&Study],
    out: &Path,
    spec: ShardSpec,
    tables: bool,
) -> Result<(), (Outcome, Printed)> {
    let mut need = 0.0;
    let mut runs = 0;
    for (k, s) in studies.iter().enumerate() {
        let shard_runs = spec.range(s.runs).len();
        runs += shard_runs;
        need += shard_runs as f64 * s.chunk_bytes_per_run();
        if tables {
            need += s.tables_bytes_estimate();
        }
        let dir = if studies.len() > 1 {
            design::cell_dir(out, k)
        } else {
            out.to_path_buf()
        };
        need -= output::space::bytes_under(&shard::shard_dir(&dir, spec)) as f64;
    }
    let doing = format!("`gyromc run` of {}", plural(runs, "run"));
    output::space::check_free(
        out,
        need,
        &doing,
        "free some space, choose an --out on a larger filesystem, run fewer runs (--runs), or run it as shards (--shard I/N) on machines with their own disks",
    )
    .map_err(|e| (Outcome::BadInput, Printed::error(e)))
}

/// Refuses a merge (exit 2) when the filesystem under `out` cannot take the tables of
/// `studies` (the chunk files are already there; the tables read the series from them).
pub fn check_disk_for_merge(studies: &[&Study], out: &Path) -> Result<(), (Outcome, Printed)> {
    let need = studies.iter().map(|s| s.tables_bytes_estimate()).sum();
    output::space::check_free(
        out,
        need,
        "`gyromc merge`",
        "free space beside the shards (their chunk files stay until the tables are written)",
    )
    .map_err(|e| (Outcome::BadInput, Printed::error(e)))
}

/// Takes the results directory before computing: refuses a directory that is not gyromc's
/// ([`output::owned::classify`]) before anything is written into it, then the lock (a second
/// run into the same directory is refused), the check that it does not hold another study's
/// results (unless `force`), and the removal of the old manifest and derived files with a
/// write probe — so an unwritable `--out` fails now, not after the computation.
pub fn take_out_dir(
    study: &Study,
    out: &Path,
    force: bool,
    claims: &[&str],
) -> Result<output::write::DirLock, (Outcome, Printed)> {
    output::owned::classify(out).map_err(output_error)?;
    let lock = output::write::DirLock::acquire(out).map_err(|e| match e {
        output::write::LockError::Output(e) => output_error(e),
        _ => (Outcome::BadInput, Printed::error(e)),
    })?;
    prepare_out_dir(study, out, force, claims)?;
    Ok(lock)
}

/// An output error as an outcome: a directory gyromc will not write is bad input (exit 2),
/// anything else an I/O failure (exit 1).
fn output_error(e: output::OutputError) -> (Outcome, Printed) {
    match e {
        output::OutputError::Refused { .. } => (Outcome::BadInput, Printed::error(e)),
        _ => (Outcome::Failed, Printed::error(e)),
    }
}

/// Refuses a directory holding another study's results (unless `force`), then removes its old
/// manifest and derived files and probes it ([`output::write::prepare_dir`]), claiming the
/// working folders `claims` the run creates. Shards call it without the directory's lock: they
/// run at once into one directory, each locking its folder.
fn prepare_out_dir(
    study: &Study,
    out: &Path,
    force: bool,
    claims: &[&str],
) -> Result<(), (Outcome, Printed)> {
    output::owned::classify(out).map_err(output_error)?;
    if !force {
        refuse_other_study(study, out)?;
    }
    output::write::prepare_dir(out, claims).map_err(output_error)
}

/// How `gyromc run` runs a study.
pub struct RunOptions<'a> {
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// Replace another study's results in the directory.
    pub force: bool,
    /// Run only this shard (`--shard I/N`) and write its chunks; `gyromc merge` writes tables.
    pub shard: Option<ShardSpec>,
    /// Keep the valid chunk files of an earlier, unfinished run and run only the others.
    pub resume: bool,
    /// Set by SIGINT/SIGTERM: stop at a chunk boundary.
    pub stop: &'a AtomicBool,
    /// The command that resumes this run (printed when it is stopped).
    pub resume_command: String,
}

/// Runs shard `spec` of `study` into `out`'s chunk files with the options' resume and stop;
/// a run stopped before its last chunk is `Err` with the resume message.
fn run_checkpointed(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    threads: usize,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<shard::ShardRun, (Outcome, Printed)> {
    let ran = shard::run_shard(
        study,
        out,
        spec,
        threads,
        opts.resume,
        opts.stop,
        on_run_done,
    )
    .map_err(shard_error)?;
    if !ran.complete() {
        return Err(interrupted(&ran, out, &opts.resume_command));
    }
    Ok(ran)
}

fn shard_error(e: ShardError) -> (Outcome, Printed) {
    match e {
        ShardError::Refused(_) => (Outcome::BadInput, Printed::error(e)),
        _ => (Outcome::Failed, Printed::error(e)),
    }
}

fn interrupted(run: &shard::ShardRun, out: &Path, command: &str) -> (Outcome, Printed) {
    let mut p = Printed::default();
    p.err(format!(
        "stopped: {} of {} chunks of runs {}..{} finished and kept in {}",
        run.reused + run.ran,
        run.chunks,
        run.range.start,
        run.range.end,
        shard::shard_dir(out, run.spec).display()
    ));
    p.err(format!("resume with: {command}"));
    (Outcome::Interrupted, p)
}

/// `gyromc run`: runs the study (or one shard of it) on `threads` threads, each finished chunk
/// of runs written under `out/shards/` (the checkpoint `--resume` continues from); a whole
/// study then writes its tables into `out` and removes its chunks. `on_run_done` is called
/// once per finished run (progress).
pub fn run(
    study: &Study,
    out: &Path,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
) -> (Outcome, Printed) {
    let mut notes = Printed::default();
    let threads = self::threads(opts.threads, &mut notes);
    if let Some(spec) = opts.shard {
        if let Err(e) = check_disk_for_run(&[study], out, spec, false) {
            return e;
        }
        return run_one_shard(study, out, spec, threads, opts, on_run_done, notes);
    }
    if let Err(e) = check_memory(&[study]) {
        return e;
    }
    let spec = ShardSpec::WHOLE;
    if let Err(e) = check_disk_for_run(&[study], out, spec, true) {
        return e;
    }
    let _lock = match take_out_dir(study, out, opts.force, &["shards"]) {
        Ok(l) => l,
        Err(e) => return e,
    };
    let ran = match run_checkpointed(study, out, spec, threads, opts, on_run_done) {
        Ok(r) => r,
        Err(e) => return e,
    };
    if opts.resume && ran.reused > 0 {
        notes.err(format!(
            "note: resumed: {} of {} chunks kept, {} run",
            ran.reused, ran.chunks, ran.ran
        ));
    }
    let mut series = match series_writer(study, out) {
        Ok(w) => w,
        Err(e) => return e,
    };
    let mut add_series = series_sink(&mut series);
    let (data, computed) = match finished_data(study, out, spec, 1, &mut add_series) {
        Ok(r) => r,
        Err(e) => return e,
    };
    drop(add_series);
    let written = match output::write_study(out, study, &data, computed, series) {
        Ok(w) => w,
        Err(e) => {
            return (
                Outcome::Failed,
                Printed::error(format!("writing results: {e}")),
            )
        }
    };
    // The tables are written: the checkpoint is no longer needed.
    shard::remove_finished(out, spec);
    let (outcome, mut p) = run_summary(study, out, &data, computed, &written);
    p.stderr.insert_str(0, &notes.stderr);
    (outcome, p)
}

/// `gyromc run --verify-step N`, after a whole study's tables are written: its first `runs`
/// runs again at step_s/2 and step_s/4 ([`crate::verify`]), each quantity's numerical error set
/// beside the narrowest 95 % interval of its statistics in `summary.parquet` (a warning where it
/// is more than a tenth of it), and recorded in `manifest.json` as `numerical_error`.
pub fn verify_run(
    study: &mut Study,
    out: &Path,
    runs: usize,
    choice: Option<&StepChoice>,
) -> (Outcome, Printed) {
    let v = crate::verify::verify_step(study, runs);
    record_numerical_error(out, &v, choice)
}

/// `study.step_s = "auto"`: the step its pilot runs choose ([`crate::verify::auto_step`]),
/// set in `study` and printed into `p`; None (nothing changed) for a step given in seconds.
pub fn choose_step(study: &mut Study, p: &mut Printed) -> Option<StepChoice> {
    let choice = crate::verify::auto_step::choose_step(study)?;
    let (line, warning) = choice.lines(&study.name);
    p.out(line);
    if let Some(w) = warning {
        p.err(w);
    }
    Some(choice)
}

/// [`choose_step`] for every cell of a sweep with `step_s = "auto"` (each cell its own pilot:
/// its levels may need another step), summarised in one line: the steps chosen and how many
/// cells chose each. Nothing for a sweep whose step is given.
pub fn choose_cell_steps(cells: &mut [Study]) -> Printed {
    let mut p = Printed::default();
    let mut chosen: Vec<(f64, usize)> = Vec::new();
    let mut not_converged = 0;
    for cell in cells.iter_mut() {
        let Some(c) = crate::verify::auto_step::choose_step(cell) else {
            return p;
        };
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

/// A verification `v` of the study written in `out` set beside its statistics (printed, with a
/// warning per quantity above a tenth of its narrowest interval) and recorded in
/// `manifest.json` as `numerical_error`, with the automatic step's `step_choice` when there is
/// one.
pub fn record_numerical_error(
    out: &Path,
    v: &crate::verify::StepVerification,
    choice: Option<&StepChoice>,
) -> (Outcome, Printed) {
    let mut p = Printed::default();
    let summary = match crate::report::load::read_parquet(&out.join("summary.parquet")) {
        Ok(df) => crate::report::load::summary_rows(&df),
        Err(e) => {
            return (
                Outcome::Failed,
                Printed::error(format!("recording the numerical error: {e}")),
            )
        }
    };
    let intervals: Vec<crate::verify::Interval> = summary
        .iter()
        .filter(|r| r.t_s.is_none())
        .filter_map(|r| {
            Some(crate::verify::Interval {
                quantity: &r.quantity,
                statistic: &r.statistic,
                lo: r.lo?,
                hi: r.hi?,
            })
        })
        .collect();
    let beside = crate::verify::beside_statistics(v, &intervals);
    let (lines, warnings) = crate::verify::beside_lines(v, &beside);
    lines.into_iter().for_each(|l| p.out(l));
    warnings.into_iter().for_each(|l| p.err(l));
    // The manifest with the record added replaces the one written (atomically, under the
    // directory's lock: the results stay complete throughout).
    let _lock = match output::write::DirLock::acquire(out) {
        Ok(l) => l,
        Err(e) => return (Outcome::Failed, Printed::error(e)),
    };
    let path = out.join("manifest.json");
    let mut manifest: serde_json::Value = match std::fs::read_to_string(&path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
    {
        Ok(m) => m,
        Err(e) => {
            return (
                Outcome::Failed,
                Printed::error(format!(
                    "recording the numerical error: reading {}: {e}",
                    path.display()
                )),
            )
        }
    };
    manifest["numerical_error"] = crate::verify::manifest_record(v, &beside);
    if let Some(c) = choice {
        manifest["step_choice"] = c.manifest_record();
    }
    if let Err(e) = output::write::write_json(&path, &manifest) {
        return (
            Outcome::Failed,
            Printed::error(format!("recording the numerical error: {e}")),
        );
    }
    (Outcome::Success, p)
}

/// A finished shard `spec` under `out` streamed into [`StudyData`] (series spilled to a file
/// beside the results beyond the in-memory limit shared by `stores` such stores), with how
/// it was computed.
fn finished_data(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    stores: usize,
    each_chunk: &mut dyn FnMut(&[RunRecord]) -> Result<(), ShardError>,
) -> Result<(StudyData, Computed), (Outcome, Printed)> {
    let manifest = shard::finished_manifest(out, spec).map_err(shard_error)?;
    shard::study_data(study, out, &[manifest], stores, each_chunk).map_err(shard_error)
}

/// The writer of `series.parquet` when the study asks for per-run series.
fn series_writer(
    study: &Study,
    out: &Path,
) -> Result<Option<output::series::SeriesWriter>, (Outcome, Printed)> {
    let metadata = output::provenance(study, &output::quantities(study));
    output::series::SeriesWriter::create(out, study, metadata).map_err(|e| {
        (
            Outcome::Failed,
            Printed::error(format!("writing results: {e}")),
        )
    })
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

/// `gyromc run --shard I/N`: the shard's chunks only; the tables come from `gyromc merge`.
fn run_one_shard(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    threads: usize,
    opts: &RunOptions,
    on_run_done: &(dyn Fn() + Sync),
    mut p: Printed,
) -> (Outcome, Printed) {
    // Shards of one study run at once into one directory: each locks only its own folder.
    if let Err(e) = prepare_out_dir(study, out, opts.force, &["shards"]) {
        return e;
    }
    let ran = match run_checkpointed(study, out, spec, threads, opts, on_run_done) {
        Ok(r) => r,
        Err((o, q)) => {
            p.stderr.push_str(&q.stderr);
            return (o, p);
        }
    };
    p.out(format!(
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
    p.out(format!(
        "  when all {} shards are done: gyromc merge {}",
        spec.count,
        out.display()
    ));
    (Outcome::Success, p)
}

/// Refuses a directory whose tables are another study's (see [`take_out_dir`]).
fn refuse_other_study(study: &Study, out: &Path) -> Result<(), (Outcome, Printed)> {
    if let Ok(text) = std::fs::read_to_string(out.join("manifest.json")) {
        let other = serde_json::from_str::<serde_json::Value>(&text)
            .ok()
            .and_then(|m| m["study"].as_str().map(String::from));
        if let Some(other) = other.filter(|o| *o != study.name) {
            return Err((
                Outcome::BadInput,
                Printed::error(format!(
                    "{}: holds the results of study `{other}`, not `{}`; choose another --out or pass --force to replace them",
                    out.display(),
                    study.name
                )),
            ));
        }
    }
    Ok(())
}

/// `gyromc merge DIR`: reads every shard under `DIR/shards` (refusing shards of different
/// configs, seeds, versions or N, and naming missing shards or chunks), rebuilds the records
/// in run order and writes the study's tables into `DIR`. The study is loaded from the config
/// file the shards recorded (or `config`) and must have the shards' config hash.
pub fn merge(dir: &Path, config: Option<&Path>, force: bool) -> (Outcome, Printed) {
    if design::cells_dir(dir).is_dir() && !shard::shards_dir(dir).is_dir() {
        return merge_design(dir, config, force);
    }
    let set = match shard::find_shards(dir) {
        Ok(s) => s,
        Err(e) => return shard_error(e),
    };
    let first = set.first().clone();
    let path = config.map_or_else(|| PathBuf::from(&first.config_file), Path::to_path_buf);
    let overrides = Overrides {
        runs: Some(first.runs),
        seed: Some(first.seed),
    };
    let mut study = match load(&path, &overrides) {
        Ok(s) => s,
        Err((o, mut p)) => {
            p.err(format!(
                "note: the shards were run from {}; pass --config to load it from elsewhere",
                first.config_file
            ));
            return (o, p);
        }
    };
    // The shards ran at the step the pilot chose; it chooses the same again (the pilot's runs
    // give the same bits on any machine and thread count).
    let mut chose = Printed::default();
    let choice = choose_step(&mut study, &mut chose);
    if !matches_shards(&mut study, &first.config_hash) {
        return (
            Outcome::BadInput,
            Printed::error(format!(
                "{}: resolves to config {}, but the shards were run with config {}; the file changed since (pass --config with the file they ran)",
                path.display(),
                output::config_hash(&study),
                first.config_hash
            )),
        );
    }
    let mut notes = Printed::default();
    if let Some(m) = set
        .manifests
        .iter()
        .find(|m| m.git_commit.is_some() && m.git_commit != output::GIT_COMMIT.map(String::from))
    {
        notes.err(format!(
            "note: shard {} was built from commit {}, this gyromc from {}",
            m.spec(),
            m.git_commit.as_deref().unwrap_or("?"),
            output::GIT_COMMIT.unwrap_or("an unknown commit")
        ));
    }
    if let Err(e) = check_disk_for_merge(&[&study], dir) {
        return e;
    }
    let _lock = match take_out_dir(&study, dir, force, &["shards"]) {
        Ok(l) => l,
        Err(e) => return e,
    };
    let mut series = match series_writer(&study, dir) {
        Ok(w) => w,
        Err(e) => return e,
    };
    let mut add_series = series_sink(&mut series);
    let (data, computed) = match shard::study_data(&study, dir, &set.manifests, 1, &mut add_series)
    {
        Ok(d) => d,
        Err(e) => return shard_error(e),
    };
    drop(add_series);
    let written = match output::write_study(dir, &study, &data, computed, series) {
        Ok(w) => w,
        Err(e) => {
            return (
                Outcome::Failed,
                Printed::error(format!("writing results: {e}")),
            )
        }
    };
    let (outcome, mut p) = run_summary(&study, dir, &data, computed, &written);
    p.stdout.insert_str(
        0,
        &format!(
            "{}merged {} shards of {} runs from {}\n",
            chose.stdout,
            set.manifests.len(),
            first.runs,
            shard::shards_dir(dir).display()
        ),
    );
    p.stderr.insert_str(0, &notes.stderr);
    p.stderr.insert_str(0, &chose.stderr);
    // The record takes the directory's lock itself.
    drop(_lock);
    if let Some(c) = &choice {
        let (v_outcome, v) = record_numerical_error(dir, &c.verification, Some(c));
        p.stdout.push_str(&v.stdout);
        p.stderr.push_str(&v.stderr);
        if matches!(v_outcome, Outcome::Failed) {
            return (v_outcome, p);
        }
    }
    (outcome, p)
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
/// like a study's, then the sweep's tables.
fn merge_design(dir: &Path, config: Option<&Path>, force: bool) -> (Outcome, Printed) {
    let first = match shard::find_shards(&design::cell_dir(dir, 0)) {
        Ok(s) => s.first().clone(),
        Err(e) => return shard_error(e),
    };
    let path = config.map_or_else(|| PathBuf::from(&first.config_file), Path::to_path_buf);
    let overrides = Overrides {
        runs: Some(first.runs),
        seed: Some(first.seed),
    };
    let mut d = match load_any(&path, &overrides) {
        Ok(Loaded::Design(d)) => d,
        Ok(Loaded::Study(_)) => {
            return (
                Outcome::BadInput,
                Printed::error(format!(
                    "{}: has no [sweep], but {} holds the cells of a sweep",
                    path.display(),
                    dir.display()
                )),
            )
        }
        Err(e) => return e,
    };
    if let Err(e) = check_disk_for_merge(&d.studies.iter().collect::<Vec<_>>(), dir) {
        return e;
    }
    let chose = choose_cell_steps(&mut d.studies);
    let mut runs = Vec::with_capacity(d.studies.len());
    for k in 0..d.studies.len() {
        let cell_out = design::cell_dir(dir, k);
        let set = match shard::find_shards(&cell_out) {
            Ok(s) => s,
            Err(e) => return shard_error(e),
        };
        let m = set.first();
        if !matches_shards(&mut d.studies[k], &m.config_hash) {
            return (
                Outcome::BadInput,
                Printed::error(format!(
                    "{}: cell {k} resolves to config {}, but its shards were run with config {}; the file changed since",
                    path.display(),
                    output::config_hash(&d.studies[k]),
                    m.config_hash
                )),
            );
        }
        let cells = d.studies.len();
        match shard::study_data(&d.studies[k], &cell_out, &set.manifests, cells, &mut |_| {
            Ok(())
        }) {
            Ok(r) => runs.push(r),
            Err(e) => return shard_error(e),
        }
    }
    let _lock = match take_out_dir(&d.studies[0], dir, force, &["cells"]) {
        Ok(l) => l,
        Err(e) => return e,
    };
    let mut p = chose;
    p.out(format!(
        "merged the shards of {} cells from {}",
        d.cells.len(),
        design::cells_dir(dir).display()
    ));
    design_summary(&d, dir, &runs, p)
}

/// The run's summary lines and its outcome (failures beyond the allowance, then checks).
pub fn run_summary(
    study: &Study,
    out: &Path,
    data: &StudyData,
    computed: Computed,
    written: &Written,
) -> (Outcome, Printed) {
    let mut p = Printed::default();
    let failed = data.failed();
    let by_kind: Vec<String> = failures_by_kind(data.failures().map(|(_, f)| f))
        .iter()
        .map(|(k, n)| format!("{n} {}", k.name()))
        .collect();
    let kinds = if by_kind.is_empty() {
        String::new()
    } else {
        format!(": {}", by_kind.join(", "))
    };
    p.out(format!(
        "{}: {} runs ({} failed{kinds}) in {:.1} s on {} threads -> {}",
        study.name,
        study.runs,
        failed,
        computed.wall_s,
        computed.threads,
        out.display()
    ));
    for line in headline(study, &data.rows) {
        p.out(line);
    }
    for line in specification_lines(study) {
        p.out(line);
    }
    for line in pass_probabilities(&written.summary) {
        p.out(line);
    }
    if !written.checks.is_empty() {
        p.out("checks:");
    }
    for r in &written.checks {
        p.out(format!("  {}", r.line()));
    }
    for (run, e) in data.failures().take(5) {
        p.err(format!("  run {run} failed ({}): {e}", e.kind.name()));
    }
    let allowed = (study.max_failed_fraction * study.runs as f64).floor() as usize;
    if failed > allowed {
        p.err(format!(
            "error: {failed} of {} runs failed; study.max_failed_fraction = {} allows {allowed}",
            study.runs, study.max_failed_fraction
        ));
        return (Outcome::Failed, p);
    }
    let violated = violated(&written.checks);
    if violated > 0 {
        let inconclusive = written
            .checks
            .iter()
            .filter(|r| r.passed && !r.gate_passed())
            .count();
        let strict = if inconclusive > 0 {
            format!(" ({inconclusive} passed but not conclusively, and are strict)")
        } else {
            String::new()
        };
        p.err(format!(
            "error: {violated} of {} checks violated{strict}",
            written.checks.len()
        ));
        return (Outcome::CheckViolated, p);
    }
    (Outcome::Success, p)
}

/// How many checks fail the gate: violated, or (strict checks) not conclusive.
pub fn violated(results: &[CheckResult]) -> usize {
    results.iter().filter(|r| !r.gate_passed()).count()
}

/// `gyromc run --strict`: every check of the study becomes strict (an inconclusive verdict
/// fails the gate, exit 3), as if each `[[check]]` said `strict = true`.
pub fn make_strict(study: &mut Study) {
    for c in &mut study.checks {
        c.strict = true;
    }
}

/// Headline numbers of the per-run summaries: what a user looks at first. Pass verdicts
/// (`Role::PassFlag`) are left to [`pass_probabilities`]: a percentile of 1/0 says nothing.
pub fn headline(study: &Study, rows: &[RunRow]) -> Vec<String> {
    study
        .system
        .summaries()
        .iter()
        .enumerate()
        .filter(|(_, id)| !id.is_pass_flag())
        .map(|(j, id)| {
            // The system's summaries come first among a row's per-run quantities.
            let mut v: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.outcome.as_ref().ok().map(|s| s[j]))
                .filter(|v| v.is_finite())
                .collect();
            let s = SampleStats::of(&mut v);
            format!(
                "  {}: mean {:.4}  p50 {:.4}  p95 {:.4}  max {:.4}",
                id.name, s.mean, s.p50, s.p95, s.max
            )
        })
        .collect()
}

/// Pass probability of every `pass_*` column with its 95 % Clopper–Pearson interval.
pub fn pass_probabilities(summary: &[SummaryRow]) -> Vec<String> {
    summary
        .iter()
        .filter(|r| r.statistic == "pass_probability")
        .map(|r| {
            let e = &r.estimate;
            format!(
                "  {}: pass probability {:.4} (95 % CI {:.4} … {:.4}, {} of {} runs)",
                r.quantity,
                e.value,
                e.lo,
                e.hi,
                (e.value * e.n as f64).round() as usize,
                e.n
            )
        })
        .collect()
}

/// `gyromc report`.
pub fn report(
    results: &Path,
    opts: &crate::report::ReportOptions,
    csv: bool,
) -> (Outcome, Printed) {
    for (flag, value, max) in [
        ("--rel-half-width", opts.rel_half_width, 1.0),
        ("--pass-half-width", opts.pass_half_width, 0.5),
    ] {
        if !(value > 0.0 && value <= max) {
            return (
                Outcome::BadInput,
                Printed::error(format!(
                    "{flag} {value}: expected a number in (0, {max}] (a target interval half-width)"
                )),
            );
        }
    }
    let start = std::time::Instant::now();
    match crate::report::write_report(results, opts, csv) {
        Ok(files) => {
            let mut p = Printed::default();
            p.out(format!(
                "{}: report.md, report.html and {} other files in {:.1} s",
                results.display(),
                files.len() - 2,
                start.elapsed().as_secs_f64()
            ));
            (Outcome::Success, p)
        }
        Err(e) => (Outcome::Failed, Printed::error(e)),
    }
}

/// `gyromc compare A B [--out DIR]`. Two studies that cannot be compared (different systems,
/// no common quantity) are [`Outcome::BadInput`]; a missing or incomplete directory
/// [`Outcome::Failed`], as for `report`.
pub fn compare(a: &Path, b: &Path, out: Option<&PathBuf>) -> (Outcome, Printed) {
    match crate::report::compare::compare_dirs(a, b) {
        Ok(c) => {
            let mut p = Printed::default();
            p.stdout.push_str(&c.markdown());
            if let Some(dir) = out {
                if let Err(e) = c.write(dir) {
                    p.err(format!("error: {e}"));
                    return (Outcome::Failed, p);
                }
            }
            (Outcome::Success, p)
        }
        Err(e @ crate::report::ReportError::Incomparable(_)) => {
            (Outcome::BadInput, Printed::error(e))
        }
        Err(e) => (Outcome::Failed, Printed::error(e)),
    }
}

/// `gyromc bench`: throughput of the first `runs` runs on each thread count, and the accuracy of
/// the step (8 runs against a 10× smaller step).
pub fn bench(study: &Study, runs: usize, threads: &[usize]) -> (Outcome, Printed) {
    // Capped like `run`'s: thousands of OS threads on a few cores measure nothing.
    let mut notes = Printed::default();
    let mut capped: Vec<usize> = Vec::new();
    for &t in threads {
        let t = self::threads(t, &mut notes);
        if !capped.contains(&t) {
            capped.push(t);
        }
    }
    let threads = &capped[..];
    match bench::bench_study(study, runs, threads) {
        Ok(results) => {
            let mut p = notes;
            p.stdout.push_str(&bench::format_results(study, &results));
            if let Some(Ok(rates)) = bench::kernel_flops(study) {
                p.stdout.push_str(&bench::format_flops(&rates, &results));
            }
            let threads = threads.iter().copied().max().unwrap_or(1);
            match bench::accuracy(study, 8, threads) {
                Ok(a) => {
                    p.stdout.push_str(&bench::format_accuracy(study, &a));
                    p.stdout
                        .push_str(&bench::format_time_to_accuracy(study, &results, &a));
                }
                Err(e) => p
                    .stdout
                    .push_str(&format!("\naccuracy check not run: {e}\n")),
            }
            // The study as `gyromc run` would run it at the bench's run count.
            let overrides = Overrides {
                runs: Some(runs),
                seed: Some(study.seed),
            };
            match load_study(&study.source, &overrides)
                .map_err(|e| e.to_string())
                .and_then(|whole| Ok((bench::phases_median(&whole, threads)?, whole)))
            {
                Ok((ph, whole)) => p
                    .stdout
                    .push_str(&bench::format_phases(&whole, threads, &ph)),
                Err(e) => p.stdout.push_str(&format!("\nphases not measured: {e}\n")),
            }
            (Outcome::Success, p)
        }
        Err(e) => (
            Outcome::Failed,
            Printed::error(format!("cannot start threads: {e}")),
        ),
    }
}
