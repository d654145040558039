//! Tape-suspended gyro-theodolite north finding (seed 000). PLACEHOLDER: being implemented.

use crate::config::reader::Section;
use crate::config::{ConfigError, Study, StudyGrid};
use crate::sampling::{Param, Sampler};
use crate::simulate::RunSeries;
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct TheodoliteConfig {}

impl TheodoliteConfig {
    pub fn metric_names(&self) -> Vec<&'static str> {
        vec![]
    }
    pub fn summary_names(&self) -> Vec<String> {
        vec![]
    }
    pub fn initial_conditions(&self) -> Vec<&Param> {
        vec![]
    }
    pub fn steps_per_run(&self, study: &Study) -> usize {
        study.total_steps()
    }
}

pub fn read_config(root: &Section, _grid: &StudyGrid) -> Result<TheodoliteConfig, ConfigError> {
    Err(root.error("study.system", "gyro_theodolite is not available yet"))
}

pub fn simulate(
    _study: &Study,
    _cfg: &TheodoliteConfig,
    _sampler: &mut Sampler,
) -> Result<RunSeries, String> {
    Err("gyro_theodolite is not available yet".into())
}
