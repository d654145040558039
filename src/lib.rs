//! gyromc: a Monte Carlo error-analysis batch engine for navigation instruments.
//!
//! # Layers
//!
//! Modules import only from their own layer or below; `tests/suite/layering.rs` fails the
//! build's tests when an import points upward or two top-level modules import each other.
//!
//! | layer | modules | what they hold |
//! |---|---|---|
//! | low | `units`, `earth`, `integrate`, `config`, `sampling`, `stats`, `simd`, `grid`, `record`, `spec`, `test_points` | units and conversions, the Earth model, RK4, the path-aware TOML reader, distributions and per-run streams, pure numerics, numbers a block of runs wide (the portable, AVX2 and AVX-512 kernel paths, polynomial sin and cos, counted operations), the time grid, a run's quantities/series/failures, what a run must meet (a per-run quantity against a limit), unit tests' reproducible input points (test builds only) |
//! | middle | `models`, `trajectory`, `systems` | instrument models, vessel motion and sea state (each with its config schema and reader), the systems under test behind `systems::System` |
//! | high | `study`, `runner`, `analysis`, `output`, `sweep`, `shard`, `report`, `app`, `bench`, `verify` | a study from its file, the parallel runner, statistics over runs and the `[[check]]` gates on them, tables and manifest, sweeps of cells over levels and tolerance allocation, shards and chunk files (merge, resume), report and compare, what a command does and its exit code, the numerical error of the answers (runs at h, h/2, h/4) |
//!
//! ```text
//! configs/*.toml ──study::load_study──▶ Study (validated; checks resolved; Params know path and unit)
//!     │
//!     ├─ shard::run_shard ──▶ runner::run_chunk_list: rayon over chunks of run indices
//!     │     (runner::run_study: the same in memory, for `gyromc bench` and tests)
//!     │     runner::simulate_chunk(study, runs) ──▶ study.system.simulate_block(grid, samplers)
//!     │       (systems::marine, systems::theodolite, systems::ishlinsky)
//!     │       Sampler (stream of (seed, parameter path, i)) ──▶ instruments, voyage, sea state
//!     │       trajectory ──▶ hull motion; earth ──▶ frame rates, specific force
//!     │       models::* right-hand sides, integrate::rk4_step
//!     │       ──▶ record::RunRecord (drawn values, series + summaries | RunFailure)
//!     ├─ shard: each chunk of records to a chunk file; streamed back in run order into
//!     │  analysis::StudyData (per-run rows + series store: in memory to 128 MB, else the chunk files)
//!     ├─ analysis: per-time statistics in one windowed pass, intervals, CEP/R95, circular
//!     │  statistics, summary, convergence, sensitivity — chosen by each quantity's record::Role
//!     ├─ analysis::checks: [[check]] gates evaluated on the rows and kept time slices
//!     ├─ output::write_study: runs, stats and analysis tables, manifest.json (atomic renames)
//!     └─ report: `gyromc report` (Markdown, HTML, plots), `gyromc compare`
//! ```
//!
//! The models never see threads, files or progress; the runner never sees the physics.
//!
//! # References
//!
//! Comments cite the papers the models follow by author and year, with their equation numbers:
//!
//! - Wang 1986: Wang Hong-lan, *Analysis of the motion of a gyro-theodolite* (1986, in Chinese):
//!   the tape-suspended pendulous gyro, `systems::theodolite`.
//! - Guo 1985: Guo Su-yun, *Gyroscope principles and applications* (1985, in Chinese): frames and
//!   gimbal rotations (ch. 1), the marine gyrocompass (ch. 6), `models::gyrocompass`.
//! - Ishlinsky 1958: A. Yu. Ishlinsky, *On autonomous determination of the position of a moving
//!   object by a spatial gyrocompass, a directional gyroscope and an integrating device* (1958,
//!   in Russian): frame rates, the spatial gyrocompass, `systems::ishlinsky`.

// low
pub mod config;
pub mod earth;
pub mod grid;
pub mod integrate;
pub mod record;
pub mod sampling;
pub mod simd;
pub mod spec;
pub mod stats;
#[cfg(test)]
pub(crate) mod test_points;
pub mod units;
// middle
pub mod models;
pub mod systems;
pub mod trajectory;
// high
pub mod analysis;
pub mod app;
pub mod bench;
pub mod output;
pub mod report;
pub mod runner;
pub mod shard;
pub mod study;
pub mod sweep;
pub mod verify;
