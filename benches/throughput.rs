//! `cargo bench`: the throughput benchmark. For each benchmark study: wall time, runs/s,
//! run-steps/s and peak memory on 1 and 2 threads, and the accuracy of its step (largest per-run
//! difference of each metric's final value against the same runs at a 10× smaller step); then
//! the NumPy peer (benches/peers/numpy_linear.py) on the linear study side by side, with the
//! ratio, when `python3` with NumPy is available (`pip install numpy`).
//! GYROMC_BENCH_SCALE multiplies every run count (default 1); GYROMC_BENCH_ONLY=<substring>
//! keeps only the studies whose file name contains it.

use gyromc::bench::{
    accuracy, bench_study, format_accuracy, format_flops, format_results, kernel_flops, BenchResult,
};
use gyromc::study::{load_study, Overrides};
use std::path::Path;
use std::process::Command;

/// (config, runs measured, runs in the accuracy check). The kernel does a run-step in tens of
/// nanoseconds, so the runs are enough for a measurement of over a second: shorter ones
/// scattered by ±15 % on a shared machine.
const STUDIES: &[(&str, usize, usize)] = &[
    ("configs/tolerance_study.toml", 1600, 8),
    ("configs/bench_linear.toml", 16000, 64),
    ("configs/gyrotheodolite.toml", 4000, 64),
    ("configs/ishlinsky.toml", 100, 8),
    ("configs/bench_sea.toml", 32, 4),
];

/// Runs the NumPy peer on `runs` runs; its run-steps/s, or why not.
fn numpy_peer(runs: usize) -> Result<f64, String> {
    let out = Command::new("python3")
        .arg("benches/peers/numpy_linear.py")
        .arg("--runs")
        .arg(runs.to_string())
        // These two together break OpenBLAS's start-up on these machines: unset for the peer only.
        .env_remove("OPENBLAS_CORETYPE")
        .env_remove("OPENBLAS_L2_SIZE")
        .output()
        .map_err(|e| format!("python3 not runnable: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).trim().to_string());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(text.trim()).map_err(|e| e.to_string())?;
    v["run_steps_per_s"]
        .as_f64()
        .ok_or_else(|| "no run_steps_per_s".into())
}

fn main() {
    let scale: f64 = std::env::var("GYROMC_BENCH_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0);
    let only = std::env::var("GYROMC_BENCH_ONLY").unwrap_or_default();
    let mut linear: Option<(usize, BenchResult)> = None;
    for &(path, runs, acc_runs) in STUDIES {
        if !path.contains(&only) {
            continue;
        }
        let study = load_study(Path::new(path), &Overrides::default()).expect("study parses");
        let runs = ((runs as f64 * scale).round() as usize).max(1);
        let results = bench_study(&study, runs, &[1, 2]).expect("thread pool");
        print!("\n{}", format_results(&study, &results));
        match kernel_flops(&study) {
            Some(Ok(rates)) => print!("{}", format_flops(&rates, &results)),
            Some(Err(e)) => println!("\nkernel flops not counted: {e}"),
            None => println!(
                "\nkernel flops: not counted (this system's kernel is not written over `Real`)"
            ),
        }
        match accuracy(&study, acc_runs, 2) {
            Ok(a) => print!("{}", format_accuracy(&study, &a)),
            Err(e) => println!("\naccuracy check not run: {e}"),
        }
        if path.ends_with("bench_linear.toml") {
            linear = results.iter().find(|r| r.threads == 1).map(|r| (runs, *r));
        }
    }
    if let Some((runs, r)) = linear {
        // The peer measured as often as gyromc's rows, its fastest kept (the same estimator).
        let peer = (0..gyromc::bench::BENCH_REPEATS)
            .map(|_| numpy_peer(runs))
            .try_fold(0.0_f64, |best, p| p.map(|v| best.max(v)));
        match peer {
            Ok(peer) => println!(
                "\nNumPy peer (benches/peers/numpy_linear.py, {runs} runs, 1 process, fastest of {}): {peer:.3e} run-steps/s; gyromc 1 thread {:.3e}: {:.1}× the peer\n",
                gyromc::bench::BENCH_REPEATS,
                r.steps_per_s,
                r.steps_per_s / peer
            ),
            Err(e) => println!("\nNumPy peer not run: {e}\n"),
        }
    }
}
