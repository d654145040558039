//! Tape-suspended gyro-theodolite north finding (Wang Hong-lan 1986, *Analysis of the motion of a gyro-theodolite*), the second
//! system under test.
//!
//! A pendulous gyro hangs from a thin metal tape inside a theodolite at rest at latitude φ.
//! Earth rotation and the pendulous moment make its spin axis swing about the meridian with a
//! period of minutes; the observer reads the swing and computes north. Each run draws the
//! instrument (H, P·a, tape torsion D_B, air damping n, tape zero A₀), the site latitude, the
//! release and the observer's errors, integrates Wang's precession equations with RK4,
//! lets the observer reduce what they read, and reports the azimuth error of the computed
//! north (true north is 0 in the engine frame; azimuth is positive **east**, Wang's α is
//! positive west: see [`dynamics`] for the sign mapping and the equations).
//!
//! | file | one job |
//! |---|---|
//! | [`config`] | `[theodolite]`, `[observation]` → validated config; nominal grid checks |
//! | [`dynamics`] | Wang's eq. (4.3) full / (4.4) linear in the engine frame; closed forms |
//! | [`events`] | turning points and scale-zero transits inside a step (Hermite cubic) |
//! | [`observation`] | Schuler mean, transit formula, set layouts, torsion correction |
//! | `run` | one run: draw, integrate, record α(t), β(t), reduce, summarise |

pub mod config;
pub mod dynamics;
pub mod events;
pub mod observation;
mod run;

pub use config::{read_config, InstrumentConfig, Model, ObservationConfig};
pub use run::simulate;

use crate::grid::StudyGrid;
use crate::record::{MetricId, Role, RunFailure, RunSeries, Unit};
use crate::sampling::{Param, Sampler};
use crate::systems::{System, SystemKind};
use observation::Method;
use serde::Serialize;

pub const KIND: SystemKind = SystemKind {
    name: "gyro_theodolite",
    description: "tape-suspended gyro-theodolite north finding",
    read: |root, grid| Ok(Box::new(read_config(root, grid)?)),
};

/// Per-output-time metrics: the spin axis's azimuth α (east of north) and tilt β (up).
pub const METRICS: [&str; 2] = ["alpha_arcmin", "beta_arcsec"];

/// The summaries every gyro-theodolite run has, first in `runs.parquet` (the readings follow).
pub const LEADING_SUMMARIES: [&str; 7] = [
    // computed north + calibration error − true north (0)
    "azimuth_error_arcsec",
    // N = N′ + λ(N′ − A₀) from the readings, before the calibration constant
    "north_computed_arcsec",
    // N′: mean centre of swing from the readings (Schuler means or transit formula)
    "swing_centre_arcsec",
    // λ(N′ − A₀) as the observer applied it
    "torsion_correction_arcsec",
    // true centre of swing of this run's instrument (α*, exact for the equations integrated)
    "equilibrium_arcsec",
    // swing period from the event times (reversal: exact turning-point times; transit: as timed)
    "period_measured_s",
    // half the first peak-to-peak of the true turning points
    "swing_amplitude_arcmin",
];

/// The gyro-theodolite system's config: the instrument (`[theodolite]`) and the observation
/// procedure (`[observation]`).
#[derive(Debug, Clone, Serialize)]
pub struct TheodoliteConfig {
    pub theodolite: InstrumentConfig,
    pub observation: ObservationConfig,
}

impl TheodoliteConfig {
    /// [`METRICS`]: the swing itself, a signed angle about north (linear statistics).
    pub fn metrics(&self) -> Vec<MetricId> {
        vec![
            MetricId::new(METRICS[0], Unit::Arcmin, Role::Angle),
            MetricId::new(METRICS[1], Unit::Arcsec, Role::Angle),
        ]
    }

    /// [`Self::summary_names`] with their units and roles: the azimuth error is the one angle
    /// error (wrap-aware statistics); readings, centres and corrections are angles.
    pub fn summaries(&self) -> Vec<MetricId> {
        self.summary_names()
            .into_iter()
            .map(|name| {
                let (unit, role) = match name.as_str() {
                    "azimuth_error_arcsec" => (Unit::Arcsec, Role::AngleError),
                    "period_measured_s" => (Unit::S, Role::Scalar),
                    "swing_amplitude_arcmin" => (Unit::Arcmin, Role::AngleMagnitude),
                    n if n.starts_with("transit_") => (Unit::S, Role::Scalar),
                    n if n.starts_with("reversal_") => (Unit::Arcmin, Role::Angle),
                    _ => (Unit::Arcsec, Role::Angle),
                };
                MetricId::new(name, unit, role)
            })
            .collect()
    }

    /// [`LEADING_SUMMARIES`], then each turning point read (`reversal_<i>_arcmin`, with its reading error) and, for
    /// the transit method, each timed transit (`transit_<i>_s`, with its timing error).
    pub fn summary_names(&self) -> Vec<String> {
        let o = &self.observation;
        let mut names: Vec<String> = LEADING_SUMMARIES.iter().map(|s| s.to_string()).collect();
        names.extend((1..=o.readings()).map(|i| format!("reversal_{i}_arcmin")));
        if o.method == Method::Transit {
            names.extend((1..=o.events()).map(|i| format!("transit_{i}_s")));
        }
        names
    }

    /// The release and the site: always `runs.parquet` columns.
    pub fn initial_conditions(&self) -> Vec<&Param> {
        let t = &self.theodolite;
        vec![
            &t.release_offset_deg,
            &t.release_tilt_arcsec,
            &t.latitude_deg,
        ]
    }
}

impl System for TheodoliteConfig {
    fn name(&self) -> &'static str {
        KIND.name
    }
    fn metrics(&self) -> Vec<MetricId> {
        TheodoliteConfig::metrics(self)
    }
    fn summaries(&self) -> Vec<MetricId> {
        TheodoliteConfig::summaries(self)
    }
    fn initial_conditions(&self) -> Vec<&Param> {
        TheodoliteConfig::initial_conditions(self)
    }
    /// RK4 steps of one run: the whole study duration (α(t) is recorded throughout).
    fn steps_per_run(&self, grid: &StudyGrid) -> usize {
        grid.total_steps()
    }
    fn simulate(&self, grid: &StudyGrid, sampler: &mut Sampler) -> Result<RunSeries, RunFailure> {
        simulate(grid, self, sampler)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn config_json(&self) -> serde_json::Value {
        crate::systems::tagged_json(KIND.name, self)
    }
}
