//! `cargo bench`: throughput of the tolerance study (runs/s, integration steps/s) on 1 and 2
//! threads. Set GYROMC_BENCH_RUNS to change the number of runs measured (default 400).

use gyromc::bench::{bench_study, format_results};
use gyromc::config::{load_study, Overrides};
use std::path::Path;

fn main() {
    let runs = std::env::var("GYROMC_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(400);
    let study = load_study(
        Path::new("configs/tolerance_study.toml"),
        &Overrides::default(),
    )
    .expect("tolerance study parses");
    let results = bench_study(&study, runs, &[1, 2]).expect("thread pool");
    print!("{}", format_results(&study, &results));
}
