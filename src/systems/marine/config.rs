//! The marine system's config: `[compass]`, `[vessel]`, `[log]`, `[current]`, `[sea]`,
//! `[compliance]`, each read by the module that owns its schema.

use super::compliance::{read_compliance, ComplianceConfig};
use crate::config::{ConfigError, Section};
use crate::grid::StudyGrid;
use crate::models::config::{read_compass, read_log, CompassConfig, LogConfig};
use crate::sampling::Param;
use crate::trajectory::config::{
    read_current, read_sea, read_vessel, CurrentConfig, SeaConfig, VesselConfig,
};
use serde::Serialize;

/// The marine system's config: the compass, the vessel, its speed log and the current.
#[derive(Debug, Clone, Serialize)]
pub struct MarineConfig {
    pub compass: CompassConfig,
    pub vessel: VesselConfig,
    pub log: LogConfig,
    pub current: CurrentConfig,
    /// Ship motion in a seaway; None: calm water.
    pub sea: Option<SeaConfig>,
    /// Type-approval criteria evaluated per run; None: none.
    pub compliance: Option<ComplianceConfig>,
}

impl MarineConfig {
    pub fn initial_conditions(&self) -> Vec<&Param> {
        vec![
            &self.compass.alpha0_deg,
            &self.compass.beta0_arcmin,
            &self.vessel.start_latitude_deg,
            &self.vessel.start_longitude_deg,
        ]
    }
}

/// Reads the marine system's sections.
pub fn read_marine(root: &Section, grid: &StudyGrid) -> Result<MarineConfig, ConfigError> {
    let compass = read_compass(&root.required_section("compass")?, grid)?;
    let vessel = read_vessel(&root.required_section("vessel")?, grid.duration_s)?;
    let log = read_log(root)?;
    let current = read_current(root)?;
    let sea = read_sea(root, grid)?;
    let compliance = read_compliance(root, grid.output_interval_s)?;
    if let Some(c) = &compliance {
        // Each run lists the readings' indices: more readings than output times cannot be
        // taken, and 10¹⁵ of them was an allocation abort in every run.
        let outputs = grid.output_count();
        if c.settle_point_readings > outputs {
            return Err(root.error(
                "compliance.settle_point_readings",
                format!(
                    "expected at most {outputs} readings (the output times of a run), got {}",
                    c.settle_point_readings
                ),
            ));
        }
        // The dynamic window runs from its start to the study's end: a start at or past the
        // end would clamp it to the last reading, and one sample would "pass".
        let start_s = c.dynamic_window_start_h * 3600.0;
        if start_s >= grid.duration_s {
            return Err(root.error(
                "compliance.dynamic_window_start_h",
                format!(
                    "expected less than study.duration_h = {} h (the window runs from it to the study's end), got {}",
                    grid.duration_s / 3600.0,
                    c.dynamic_window_start_h
                ),
            ));
        }
    }
    Ok(MarineConfig {
        compass,
        vessel,
        log,
        current,
        sea,
        compliance,
    })
}
