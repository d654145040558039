//! The `gyromc` command line: parse arguments, call the library (`gyromc::app`), print what it
//! returns, map its one outcome to one exit code (0 success, 1 failed runs beyond the allowance
//! or an I/O error, 2 bad command line or config, 3 a `[[check]]` of the study violated, 130
//! stopped by a signal, resumable).

use clap::{Parser, Subcommand};
use gyromc::app::{self, Outcome, Printed};
use gyromc::design::Loaded;
use gyromc::shard::ShardSpec;
use gyromc::study::Overrides;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn parse_shard(text: &str) -> Result<ShardSpec, String> {
    ShardSpec::parse(text)
}

/// SIGINT and SIGTERM set `stop` (the run ends at the next chunk boundary, keeping finished
/// chunks); a second signal ends the process at once (exit 130), as Ctrl-C usually does.
fn stop_on_signals() -> Arc<AtomicBool> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        let _ = signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(&stop));
        let _ = signal_hook::flag::register(sig, Arc::clone(&stop));
    }
    stop
}

/// The command line that resumes a run (printed when it is stopped): the binary as invoked,
/// every word shell-quoted, so it can be pasted whatever the paths hold.
fn resume_command(
    args: &StudyArgs,
    out: &std::path::Path,
    shard: Option<ShardSpec>,
    strict: bool,
    threads: usize,
) -> String {
    let mut c: Vec<String> = vec![
        gyromc::output::shell::gyromc_binary(),
        "run".into(),
        args.config.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    if let Some(r) = args.runs {
        c.extend(["--runs".into(), r.to_string()]);
    }
    if let Some(s) = args.seed {
        c.extend(["--seed".into(), s.to_string()]);
    }
    if threads > 0 {
        c.extend(["--threads".into(), threads.to_string()]);
    }
    if strict {
        c.push("--strict".into());
    }
    if let Some(s) = shard {
        c.extend(["--shard".into(), s.to_string()]);
    }
    c.push("--resume".into());
    gyromc::output::shell::command(&c)
}

#[derive(Parser)]
#[command(
    name = "gyromc",
    version,
    about = "Monte Carlo error analysis of gyrocompass and dead-reckoning navigation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct StudyArgs {
    /// Study file (TOML); see configs/reference.toml for every key.
    config: PathBuf,
    /// Number of runs (overrides study.runs; per cell for a sweep).
    #[arg(long)]
    runs: Option<usize>,
    /// Study seed (overrides study.seed).
    #[arg(long)]
    seed: Option<u64>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a study and write runs.parquet, stats.parquet and manifest.json.
    Run {
        #[command(flatten)]
        study: StudyArgs,
        /// Results directory (default: results/<study name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Replace another study's results in --out.
        #[arg(long)]
        force: bool,
        /// Every [[check]] strict: a verdict not conclusive at 95 % fails the gate (exit 3).
        #[arg(long)]
        strict: bool,
        /// Run only shard I of N (0 ≤ I < N): its chunks go to OUT/shards/; `gyromc merge OUT`
        /// writes the tables once all N shards are done.
        #[arg(long, value_name = "I/N", value_parser = parse_shard)]
        shard: Option<ShardSpec>,
        /// Continue an interrupted run: keep the chunks already in OUT/shards/, run the rest.
        #[arg(long)]
        resume: bool,
        /// After the tables: run the first RUNS runs again at step_s/2 and step_s/4, warn where
        /// a quantity's numerical error is more than a tenth of its narrowest 95 % interval,
        /// and record it in manifest.json (`numerical_error`). A study only, not a sweep or shard.
        #[arg(long, value_name = "RUNS")]
        verify_step: Option<usize>,
    },
    /// Merge the shards in a results directory (OUT/shards/) into the study's tables.
    Merge {
        /// Results directory the shards were written to (`gyromc run --out DIR --shard I/N`).
        dir: PathBuf,
        /// Study file to load instead of the one the shards recorded (same config hash).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Replace another study's results in DIR.
        #[arg(long)]
        force: bool,
    },
    /// Validate a study file and print what it resolves to; runs nothing, writes nothing.
    Check {
        #[command(flatten)]
        study: StudyArgs,
    },
    /// Write report.md, report.html and plots/ (PNG + SVG) into a results directory.
    Report {
        /// Results directory written by `gyromc run` (e.g. results/smoke).
        results: PathBuf,
        /// Also write every table as CSV next to its Parquet file.
        #[arg(long, value_enum)]
        format: Option<TableFormat>,
        /// Target half-width of the p95 interval relative to p95, for the "runs needed" column.
        #[arg(long, default_value_t = 0.05)]
        rel_half_width: f64,
        /// Target half-width of a pass-probability interval, for the "runs needed" column.
        #[arg(long, default_value_t = 0.01)]
        pass_half_width: f64,
    },
    /// Compare two results directories: differences of means and p95 with intervals, KS test.
    Compare {
        /// Results directory A (the baseline).
        a: PathBuf,
        /// Results directory B; differences are B − A.
        b: PathBuf,
        /// Also write compare.md and compare.parquet into this directory.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Numerical error of a study's answers: its first runs at step_s, step_s/2 and step_s/4
    /// (same inputs, same noise paths), compared run by run per runs.parquet column. Exit 3 when
    /// a quantity's largest difference between step_s and step_s/2 is above its tolerance.
    VerifyStep {
        #[command(flatten)]
        study: StudyArgs,
        /// Runs compared (default 16; --runs overrides).
        #[arg(long, default_value_t = 16)]
        sample: usize,
    },
    /// Measure throughput (runs/s, integration steps/s) on 1 and 2 threads.
    Bench {
        #[command(flatten)]
        study: StudyArgs,
        /// Thread counts to measure.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum TableFormat {
    Csv,
}

impl StudyArgs {
    fn overrides(&self) -> Overrides {
        Overrides {
            runs: self.runs,
            seed: self.seed,
        }
    }
}

/// Writes what a command printed. A closed stdout or stderr (`gyromc run … | head -1`) ends
/// the output quietly, like other Unix tools; the exit code still tells the outcome.
fn emit(printed: &Printed) {
    let _ = std::io::stdout()
        .lock()
        .write_all(printed.stdout.as_bytes());
    let _ = std::io::stderr()
        .lock()
        .write_all(printed.stderr.as_bytes());
}

/// `study.step_s = "auto"`: the step chosen and set ([`app::choose_step`]), its line printed
/// at once (before the study's own output); None for a step given in seconds.
fn choose_step_now(
    study: &mut gyromc::study::Study,
) -> Option<gyromc::verify::auto_step::StepChoice> {
    let mut p = Printed::default();
    let choice = app::choose_step(study, &mut p);
    emit(&p);
    choice
}

fn finish((outcome, printed): (Outcome, Printed)) -> ExitCode {
    emit(&printed);
    ExitCode::from(outcome.exit_code())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A bad GYROMC_KERNEL is bad input, refused before any work.
    if let Err(e) = gyromc::simd::dispatch::path_from_env() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let loaded = |args: &StudyArgs| app::load(&args.config, &args.overrides());
    match cli.command {
        Command::Check { study } => match app::load_any(&study.config, &study.overrides()) {
            Ok(Loaded::Study(s)) => finish((Outcome::Success, app::describe(&s))),
            Ok(Loaded::Design(d)) => finish((Outcome::Success, app::describe_design(&d))),
            Err(e) => finish(e),
        },
        Command::Report {
            results,
            format,
            rel_half_width,
            pass_half_width,
        } => {
            let opts = gyromc::report::ReportOptions {
                rel_half_width,
                pass_half_width,
            };
            finish(app::report(&results, &opts, format.is_some()))
        }
        Command::Compare { a, b, out } => finish(app::compare(&a, &b, out.as_ref())),
        Command::Merge { dir, config, force } => finish(app::merge(&dir, config.as_deref(), force)),
        Command::Bench { study, threads } => match loaded(&study) {
            Ok(mut s) => {
                choose_step_now(&mut s);
                let runs = study.runs.unwrap_or(s.runs);
                finish(app::bench(&s, runs, &threads))
            }
            Err(e) => finish(e),
        },
        Command::VerifyStep { study, sample } => match loaded(&study) {
            Ok(mut s) => {
                choose_step_now(&mut s);
                let runs = study.runs.unwrap_or(sample);
                let v = gyromc::verify::verify_step(&mut s, runs);
                print!("{}", v.render(&s));
                ExitCode::from(if v.converged() { 0 } else { 3 })
            }
            Err(e) => finish(e),
        },
        Command::Run {
            study,
            out,
            threads,
            quiet,
            force,
            strict,
            shard,
            resume,
            verify_step,
        } => match app::load_any(&study.config, &study.overrides()) {
            Ok(Loaded::Study(_)) if verify_step.is_some() && shard.is_some() => finish((
                Outcome::BadInput,
                app::Printed::error(
                    "--verify-step needs the whole study's tables: use it without --shard, or run `gyromc verify-step` on the config",
                ),
            )),
            Ok(Loaded::Study(mut s)) => {
                if strict {
                    app::make_strict(&mut s);
                }
                let choice = choose_step_now(&mut s);
                let out = out.unwrap_or_else(|| PathBuf::from("results").join(&s.name));
                let stop = stop_on_signals();
                let opts = app::RunOptions {
                    threads,
                    force,
                    shard,
                    resume,
                    stop: &stop,
                    resume_command: resume_command(&study, &out, shard, strict, threads),
                };
                let runs = shard.map_or(s.runs, |sh| sh.range(s.runs).len());
                let bar = progress_bar(&s.name, runs, quiet);
                let result = app::run(&s, &out, &opts, &|| bar.inc(1));
                bar.finish_and_clear();
                let (outcome, mut p) = result;
                let ran = matches!(outcome, app::Outcome::Success | app::Outcome::CheckViolated);
                // The numerical error beside the statistics: from --verify-step's runs, else
                // from the automatic step's pilot (a shard has no tables to set it beside).
                let recorded = match (verify_step, &choice, shard) {
                    _ if !ran || shard.is_some() => None,
                    (Some(n), _, _) => Some(app::verify_run(&mut s, &out, n, choice.as_ref())),
                    (None, Some(c), _) => {
                        Some(app::record_numerical_error(&out, &c.verification, Some(c)))
                    }
                    (None, None, _) => None,
                };
                match recorded {
                    Some((v_outcome, v)) => {
                        p.stdout.push_str(&v.stdout);
                        p.stderr.push_str(&v.stderr);
                        let failed = matches!(v_outcome, app::Outcome::Failed);
                        finish((if failed { v_outcome } else { outcome }, p))
                    }
                    None => finish((outcome, p)),
                }
            }
            Ok(Loaded::Design(_)) if verify_step.is_some() => finish((
                Outcome::BadInput,
                app::Printed::error(
                    "--verify-step verifies a study, not a sweep: run `gyromc verify-step` on the sweep file (its first cell) or on a study",
                ),
            )),
            Ok(Loaded::Design(mut d)) => {
                if strict {
                    d.studies.iter_mut().for_each(app::make_strict);
                }
                emit(&app::choose_cell_steps(&mut d.studies));
                let name = d.studies[0].name.clone();
                let out = out.unwrap_or_else(|| PathBuf::from("results").join(&name));
                let stop = stop_on_signals();
                let opts = app::RunOptions {
                    threads,
                    force,
                    shard,
                    resume,
                    stop: &stop,
                    resume_command: resume_command(&study, &out, shard, strict, threads),
                };
                let runs: usize = d
                    .studies
                    .iter()
                    .map(|s| shard.map_or(s.runs, |sh| sh.range(s.runs).len()))
                    .sum();
                let bar = progress_bar(&name, runs, quiet);
                let result = app::run_design(&d, &out, &opts, &|| bar.inc(1));
                bar.finish_and_clear();
                finish(result)
            }
            Err(e) => finish(e),
        },
    }
}

/// A progress bar on stderr when it is a terminal (hidden otherwise or with --quiet).
fn progress_bar(name: &str, runs: usize, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new(runs as u64);
    if quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} {msg} [{bar:40}] {pos}/{len} runs  {per_sec}  ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(name.to_string());
    bar
}
