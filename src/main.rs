//! The `gyromc` command line: parse arguments, call the library (`gyromc::app`), print the text
//! it gathers, and exit with `app::exit_code` of its result (0 success; 1 failed runs beyond
//! the allowance, an I/O error or threads that would not start; 2 bad command line or config;
//! 3 a `[[check]]` violated, in a study or any cell of a sweep; 130 stopped by a signal,
//! resumable).

use clap::{Parser, Subcommand};
use gyromc::app::{self, CommandError, ConsoleText};
use gyromc::shard::ShardSpec;
use gyromc::study::Overrides;
use gyromc::sweep::Loaded;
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
    keep_chunks: bool,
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
    if keep_chunks {
        c.push("--keep-chunks".into());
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
        /// With --runs N above the earlier run's N₀: a top-up, runs N₀..N of the same streams
        /// added to the kept ones (plain Monte Carlo; the tables equal a fresh run of N).
        #[arg(long)]
        resume: bool,
        /// Keep the chunk files once the tables are written (they are removed otherwise), so
        /// that a later --resume --runs N tops the run up instead of computing it again.
        #[arg(long)]
        keep_chunks: bool,
        /// After the tables: run the first RUNS runs again at step_s/2 and step_s/4, warn where
        /// a quantity's numerical error is more than a tenth of its narrowest 95 % interval,
        /// and record it in manifest.json (`numerical_error`). A study only, not a sweep or shard.
        #[arg(long, value_name = "RUNS")]
        verify_step: Option<usize>,
        /// Also write the checks and pass probabilities as a JUnit XML report (for CI
        /// dashboards): one testcase per check, failed where the exit code fails. Not with
        /// --shard (a shard has no tables: give it to `gyromc merge`).
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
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
        /// Also write the checks and pass probabilities as a JUnit XML report (see `run`).
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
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
fn emit(text: &ConsoleText) {
    let _ = std::io::stdout().lock().write_all(text.stdout.as_bytes());
    let _ = std::io::stderr().lock().write_all(text.stderr.as_bytes());
}

/// `study.step_s = "auto"`: the step chosen and set ([`app::choose_step`]), its line printed
/// at once (before the study's own output); None for a step given in seconds.
fn choose_step_now(
    study: &mut gyromc::study::Study,
) -> Option<gyromc::verify::auto_step::StepChoice> {
    let mut text = ConsoleText::default();
    let choice = app::choose_step(study, &mut text);
    emit(&text);
    choice
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let mut text = ConsoleText::default();
    // A bad GYROMC_KERNEL is bad input, refused before any work.
    let result = gyromc::simd::dispatch::path_from_env()
        .map_err(|e| CommandError::BadInput(e.to_string()))
        .and_then(|_| command(cli.command, &mut text));
    if let Err(e) = &result {
        text.err(e.message());
    }
    emit(&text);
    ExitCode::from(app::exit_code(&result))
}

/// Runs one command, its text gathered into `text`.
fn command(command: Command, text: &mut ConsoleText) -> Result<(), CommandError> {
    let loaded = |args: &StudyArgs| app::load(&args.config, &args.overrides());
    match command {
        Command::Check { study } => {
            let described = match app::load_any(&study.config, &study.overrides())? {
                Loaded::Study(s) => app::describe(&s),
                Loaded::Sweep(d) => app::describe_sweep(&d),
            };
            text.append(described);
            Ok(())
        }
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
            app::report(&results, &opts, format.is_some(), text)
        }
        Command::Compare { a, b, out } => app::compare(&a, &b, out.as_ref(), text),
        Command::Merge {
            dir,
            config,
            force,
            junit,
        } => {
            if let Some(path) = &junit {
                check_junit_path(path)?;
            }
            app::merge(&dir, config.as_deref(), force, junit.as_deref(), text)
        }
        Command::Bench { study, threads } => {
            let mut s = loaded(&study)?;
            choose_step_now(&mut s);
            app::bench(&s, &threads, text)
        }
        Command::VerifyStep { study, sample } => {
            let mut s = loaded(&study)?;
            choose_step_now(&mut s);
            let runs = study.runs.unwrap_or(sample);
            let v = gyromc::verify::verify_step(&mut s, runs);
            text.stdout.push_str(&v.render(&s));
            match v.converged() {
                true => Ok(()),
                false => Err(CommandError::NotConverged),
            }
        }
        Command::Run {
            study,
            out,
            threads,
            quiet,
            force,
            strict,
            shard,
            resume,
            keep_chunks,
            verify_step,
            junit,
        } => {
            if let Some(path) = &junit {
                check_junit_path(path)?;
            }
            let mut loaded = app::load_any(&study.config, &study.overrides())?;
            let bad = |why: &str| Err(CommandError::BadInput(why.into()));
            match (&loaded, verify_step, shard) {
                (Loaded::Study(_), Some(_), Some(_)) => return bad(
                    "--verify-step needs the whole study's tables: use it without --shard, or run `gyromc verify-step` on the config",
                ),
                (Loaded::Sweep(_), Some(_), _) => return bad(
                    "--verify-step verifies a study, not a sweep: run `gyromc verify-step` on the sweep file (its first cell) or on a study",
                ),
                (_, _, Some(_)) if junit.is_some() => return bad(
                    "--junit needs the tables, which a shard does not write: give it to `gyromc merge` once all shards are done",
                ),
                _ => {}
            }
            // --strict and the automatic step before anything else: the step line comes first.
            let choice = match &mut loaded {
                Loaded::Study(s) => {
                    if strict {
                        app::make_strict(s);
                    }
                    let mut choice = choose_step_now(s);
                    if let Some(c) = &mut choice {
                        gyromc::verify::auto_step::keep_pilot_runs(s, c);
                    }
                    choice
                }
                Loaded::Sweep(d) => {
                    if strict {
                        d.studies.iter_mut().for_each(app::make_strict);
                    }
                    emit(&app::choose_cell_steps(
                        &mut d.studies,
                        app::PilotRuns::Keep,
                    ));
                    None
                }
            };
            let (name, runs) = match &loaded {
                Loaded::Study(s) => (&s.name, vec![s.runs]),
                Loaded::Sweep(d) => (
                    &d.studies[0].name,
                    d.studies.iter().map(|s| s.runs).collect(),
                ),
            };
            let out = out.unwrap_or_else(|| PathBuf::from("results").join(name));
            let runs: usize = runs
                .iter()
                .map(|&r| shard.map_or(r, |sh| sh.range(r).len()))
                .sum();
            let bar = progress_bar(name, runs, quiet);
            let stop = stop_on_signals();
            let opts = app::RunOptions {
                threads,
                force,
                shard,
                resume,
                top_up: study.runs.is_some(),
                keep_chunks,
                stop: &stop,
                resume_command: resume_command(&study, &out, shard, strict, threads, keep_chunks),
                verify_step,
                junit,
            };
            let result = match &mut loaded {
                Loaded::Study(s) => app::run(s, &out, &opts, choice.as_ref(), &|| bar.inc(1), text),
                Loaded::Sweep(d) => app::run_sweep(d, &out, &opts, &|| bar.inc(1), text),
            };
            bar.finish_and_clear();
            result
        }
    }
}

/// Refuses (exit 2, before anything runs) a `--junit` path the report could not be written
/// to once the tables are: a directory, or a file in a folder that does not exist.
fn check_junit_path(path: &std::path::Path) -> Result<(), CommandError> {
    let refuse = |why: String| {
        Err(CommandError::BadInput(format!(
            "--junit {}: {why}",
            path.display()
        )))
    };
    if path.is_dir() {
        return refuse("is a directory; expected a file name (e.g. junit.xml)".into());
    }
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            refuse(format!("no folder {} to write it into", dir.display()))
        }
        _ => Ok(()),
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
