//! The `gyromc` command line: parse, call the library, map errors to exit codes
//! (0 success, 1 failed runs beyond the allowance or an I/O error, 2 bad command line or config,
//! 3 a `[[check]]` of the study violated).

use clap::{Parser, Subcommand};
use gyromc::config::{load_study, Overrides, Study};
use gyromc::{bench, output, runner};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Number of runs (overrides study.runs).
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

fn load(args: &StudyArgs) -> Result<Study, ExitCode> {
    load_study(
        &args.config,
        &Overrides {
            runs: args.runs,
            seed: args.seed,
        },
    )
    .and_then(|s| gyromc::report::checks::validate_checks(&s).map(|_| s))
    .map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { study } => match load(&study) {
            Ok(s) => {
                println!(
                    "{}: study `{}` is valid: {} runs, {} h, {} steps per run, {} sampled parameters",
                    s.source.display(),
                    s.name,
                    s.runs,
                    s.duration_s / 3600.0,
                    s.total_steps(),
                    s.sampled_params().len()
                );
                for p in s.sampled_params() {
                    println!("  {} ~ {:?}", p.path, p.dist);
                }
                for c in &s.checks {
                    println!("  {}: {}", c.label(), c.describe());
                }
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Command::Report {
            results,
            format,
            rel_half_width,
            pass_half_width,
        } => {
            let start = std::time::Instant::now();
            let opts = gyromc::report::ReportOptions {
                rel_half_width,
                pass_half_width,
            };
            match gyromc::report::write_report(&results, &opts, format.is_some()) {
                Ok(files) => {
                    println!(
                        "{}: report.md, report.html and {} other files in {:.1} s",
                        results.display(),
                        files.len() - 2,
                        start.elapsed().as_secs_f64()
                    );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Compare { a, b, out } => match gyromc::report::compare::compare_dirs(&a, &b) {
            Ok(c) => {
                let md = c.markdown();
                print!("{md}");
                if let Some(dir) = out {
                    if let Err(e) = c.write(&dir) {
                        eprintln!("error: {e}");
                        return ExitCode::from(1);
                    }
                }
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        },
        Command::Bench { study, threads } => {
            let s = match load(&study) {
                Ok(s) => s,
                Err(code) => return code,
            };
            let runs = study.runs.unwrap_or(s.runs);
            match bench::bench_study(&s, runs, &threads) {
                Ok(results) => {
                    print!("{}", bench::format_results(&s, &results));
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: cannot start threads: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Run {
            study,
            out,
            threads,
            quiet,
        } => {
            let s = match load(&study) {
                Ok(s) => s,
                Err(code) => return code,
            };
            run(
                &s,
                out.unwrap_or_else(|| PathBuf::from("results").join(&s.name)),
                threads,
                quiet,
            )
        }
    }
}

fn run(study: &Study, out: PathBuf, threads: usize, quiet: bool) -> ExitCode {
    let bar = ProgressBar::new(study.runs as u64);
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
    bar.set_message(study.name.clone());
    let result = runner::run_study(study, 0..study.runs, threads, &|| bar.inc(1));
    bar.finish_and_clear();
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start {threads} threads: {e}");
            return ExitCode::from(1);
        }
    };
    let written = match output::write_study(&out, study, &result) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: writing results: {e}");
            return ExitCode::from(1);
        }
    };
    let failed = result.failed();
    println!(
        "{}: {} runs ({} failed) in {:.1} s on {} threads -> {}",
        study.name,
        study.runs,
        failed,
        result.wall_s,
        result.threads,
        out.display()
    );
    print_headline(study, &result);
    print_pass_probabilities(&written.summary);
    let violated = print_checks(&written.checks);
    for r in result
        .records
        .iter()
        .filter_map(|r| r.outcome.as_ref().err().map(|e| (r.run, e)))
        .take(5)
    {
        eprintln!("  run {} failed: {}", r.0, r.1);
    }
    let allowed = (study.max_failed_fraction * study.runs as f64).floor() as usize;
    if failed > allowed {
        eprintln!(
            "error: {failed} of {} runs failed; study.max_failed_fraction = {} allows {allowed}",
            study.runs, study.max_failed_fraction
        );
        return ExitCode::from(1);
    }
    if violated > 0 {
        eprintln!(
            "error: {violated} of {} checks violated",
            written.checks.len()
        );
        return ExitCode::from(3);
    }
    ExitCode::SUCCESS
}

/// Pass probability of every `pass_*` column with its 95 % Clopper–Pearson interval.
fn print_pass_probabilities(summary: &[gyromc::stats::analysis::SummaryRow]) {
    for r in summary.iter().filter(|r| r.statistic == "pass_probability") {
        let e = &r.estimate;
        println!(
            "  {}: pass probability {:.4} (95 % CI {:.4} … {:.4}, {} of {} runs)",
            r.quantity,
            e.value,
            e.lo,
            e.hi,
            (e.value * e.n as f64).round() as usize,
            e.n
        );
    }
}

/// Prints every check's value, interval and verdict; returns how many were violated.
fn print_checks(results: &[gyromc::report::checks::CheckResult]) -> usize {
    if !results.is_empty() {
        println!("checks:");
    }
    for r in results {
        println!("  {}", r.line());
    }
    results.iter().filter(|r| !r.passed).count()
}

/// Headline numbers of the per-run summaries: what a user looks at first.
fn print_headline(study: &Study, result: &runner::StudyRun) {
    use gyromc::stats::SampleStats;
    for (j, name) in study.system.summary_names().iter().enumerate() {
        let mut v: Vec<f64> = result
            .records
            .iter()
            .filter_map(|r| r.outcome.as_ref().ok().map(|s| s.summary[j]))
            .filter(|v| v.is_finite())
            .collect();
        let s = SampleStats::of(&mut v);
        println!(
            "  {name}: mean {:.4}  p50 {:.4}  p95 {:.4}  max {:.4}",
            s.mean, s.p50, s.p95, s.max
        );
    }
}
