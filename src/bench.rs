//! Throughput benchmark: runs/s and integration steps/s of a study on given thread counts.
//! Used by `gyromc bench` and `cargo bench`.

use crate::runner::run_study;
use crate::study::Study;

#[derive(Debug, Clone, Copy)]
pub struct BenchResult {
    pub threads: usize,
    pub runs: usize,
    pub wall_s: f64,
    pub runs_per_s: f64,
    pub steps_per_s: f64,
}

/// Runs the first `runs` runs of `study` once per thread count (after one warm-up run).
pub fn bench_study(
    study: &Study,
    runs: usize,
    thread_counts: &[usize],
) -> Result<Vec<BenchResult>, rayon::ThreadPoolBuildError> {
    let runs = runs.min(study.runs).max(1);
    run_study(study, 0..1, 1, &|| {})?;
    let steps_per_run = study.system.steps_per_run(&study.grid) as f64;
    thread_counts
        .iter()
        .map(|&threads| {
            let r = run_study(study, 0..runs, threads, &|| {})?;
            Ok(BenchResult {
                threads: r.threads,
                runs,
                wall_s: r.wall_s,
                runs_per_s: runs as f64 / r.wall_s,
                steps_per_s: runs as f64 * steps_per_run / r.wall_s,
            })
        })
        .collect()
}

/// A Markdown table of results.
pub fn format_results(study: &Study, results: &[BenchResult]) -> String {
    let mut s = format!(
        "study `{}`: {} steps of {} s per run ({} h)\n\n| threads | runs | wall (s) | runs/s | steps/s |\n|---|---|---|---|---|\n",
        study.name,
        study.total_steps(),
        study.grid.step_s,
        study.grid.duration_s / 3600.0
    );
    for r in results {
        s += &format!(
            "| {} | {} | {:.2} | {:.1} | {:.3e} |\n",
            r.threads, r.runs, r.wall_s, r.runs_per_s, r.steps_per_s
        );
    }
    s
}
