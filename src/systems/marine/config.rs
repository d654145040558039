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
    Ok(MarineConfig {
        compass: read_compass(&root.required_section("compass")?, grid.step_s)?,
        vessel: read_vessel(&root.required_section("vessel")?)?,
        log: read_log(root)?,
        current: read_current(root)?,
        sea: read_sea(root, grid.step_s)?,
        compliance: read_compliance(root, grid.output_interval_s)?,
    })
}
