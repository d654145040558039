//! gyromc: a Monte Carlo error-analysis batch engine for navigation instruments.
//!
//! ```text
//! configs/*.toml ──config::load_study──▶ Study (validated; Params know their path and unit)
//!     │
//!     ├─ runner::run_study: rayon over run indices, in chunks, results in run order
//!     │     simulate::simulate_run(study, i) ──▶ study.system.simulate (systems::marine,
//!     │       systems::theodolite, systems::ishlinsky)
//!     │       Sampler (stream of (seed, parameter path, i)) ──▶ instruments, voyage, sea state
//!     │       trajectory ──▶ hull motion; earth ──▶ frame rates, specific force
//!     │       models::* right-hand sides, integrate::rk4_step
//!     │       ──▶ RunRecord (drawn values, metric series on the output grid, summary | reason)
//!     ├─ stats::stats_over_runs: n, mean, std, rms, min, max, p05…p99 per time and metric;
//!     │  stats::{analysis, summary}: intervals, CEP/R95, circular stats, sensitivity, convergence
//!     ├─ output::write_study: runs, stats and analysis tables, manifest.json (atomic renames)
//!     └─ report: [[check]] gates, `gyromc report` (Markdown, HTML, plots), `gyromc compare`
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
