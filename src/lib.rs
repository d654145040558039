//! gyromc: a Monte Carlo error-analysis batch engine for navigation instruments.
//!
//! ```text
//! configs/*.toml ──config::load_study──▶ Study (validated; Params know their path and unit)
//!     │
//!     ├─ runner::run_study: rayon over run indices, in chunks, results in run order
//!     │     simulate::simulate_run(study, i):
//!     │       Sampler (stream of (seed, parameter path, i)) ──▶ compass, sensors, voyage
//!     │       trajectory ──▶ hull motion; earth ──▶ frame rates, specific force
//!     │       models::gyrocompass + models::dead_reckoning, integrate::rk4_step
//!     │       ──▶ RunRecord (drawn values, error series on the output grid, summary | reason)
//!     ├─ stats::stats_over_runs: n, mean, std, rms, min, max, p05…p99 per time and metric
//!     └─ output::write_study: runs.parquet, stats.parquet, manifest.json (atomic renames)
//! ```
//!
//! The models never see threads, files or progress; the runner never sees the physics.

pub mod bench;
pub mod compliance;
pub mod config;
pub mod earth;
pub mod integrate;
pub mod models;
pub mod output;
pub mod report;
pub mod runner;
pub mod sampling;
pub mod simulate;
pub mod stats;
pub mod systems;
pub mod trajectory;
pub mod units;
