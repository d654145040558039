//! Systems under test. Each one reads its own config sections, names its per-time metrics and
//! per-run summaries, and simulates one run from a [`Sampler`]. The runner, statistics and
//! output only see this interface.

pub mod ishlinsky;
pub mod marine;
pub mod theodolite;

use crate::config::Study;
use crate::sampling::{Param, Sampler};
use crate::simulate::RunSeries;
use serde::Serialize;

/// The system a study simulates, chosen by `study.system`.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "system", rename_all = "snake_case")]
pub enum SystemConfig {
    /// Marine pendulous gyrocompass + dead reckoning on a voyage (seed 001 ch. 6).
    MarineGyrocompass(marine::MarineConfig),
    /// Tape-suspended gyro-theodolite north finding (seed 000).
    GyroTheodolite(theodolite::TheodoliteConfig),
    /// Ishlinsky's autonomous navigator (spatial gyrocompass, directional gyro, integrator;
    /// seed 002) beside the gyrocompass dead reckoning on the same voyage.
    Ishlinsky(ishlinsky::IshlinskyConfig),
}

impl SystemConfig {
    /// Names accepted by `study.system`, in the order of [`SystemConfig`]'s variants.
    pub const NAMES: [&'static str; 3] = ["marine_gyrocompass", "gyro_theodolite", "ishlinsky"];

    /// Per-output-time metrics, in table order.
    pub fn metric_names(&self) -> Vec<&'static str> {
        match self {
            SystemConfig::MarineGyrocompass(_) => marine::METRICS.to_vec(),
            SystemConfig::GyroTheodolite(t) => t.metric_names(),
            SystemConfig::Ishlinsky(_) => ishlinsky::metric_names(),
        }
    }

    /// Per-run summary columns of `runs.parquet`, in order.
    pub fn summary_names(&self) -> Vec<String> {
        match self {
            SystemConfig::MarineGyrocompass(m) => m.summary_names(),
            SystemConfig::GyroTheodolite(t) => t.summary_names(),
            SystemConfig::Ishlinsky(i) => i.summary_names(),
        }
    }

    /// Parameters that are always `runs.parquet` columns, sampled or not.
    pub fn initial_conditions(&self) -> Vec<&Param> {
        match self {
            SystemConfig::MarineGyrocompass(m) => m.initial_conditions(),
            SystemConfig::GyroTheodolite(t) => t.initial_conditions(),
            SystemConfig::Ishlinsky(i) => i.initial_conditions(),
        }
    }

    /// Integrations steps of one run (for throughput figures).
    pub fn steps_per_run(&self, study: &Study) -> usize {
        match self {
            SystemConfig::MarineGyrocompass(_) => study.total_steps(),
            SystemConfig::GyroTheodolite(t) => t.steps_per_run(study),
            // Both navigators integrate the whole voyage.
            SystemConfig::Ishlinsky(_) => 2 * study.total_steps(),
        }
    }

    pub fn simulate(&self, study: &Study, sampler: &mut Sampler) -> Result<RunSeries, String> {
        match self {
            SystemConfig::MarineGyrocompass(m) => marine::simulate(study, m, sampler),
            SystemConfig::GyroTheodolite(t) => theodolite::simulate(study, t, sampler),
            SystemConfig::Ishlinsky(i) => ishlinsky::simulate(study, i, sampler),
        }
    }

    pub fn marine(&self) -> Option<&marine::MarineConfig> {
        match self {
            SystemConfig::MarineGyrocompass(m) => Some(m),
            SystemConfig::Ishlinsky(i) => Some(&i.marine),
            _ => None,
        }
    }
}
