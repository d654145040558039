//! The resolved study: every value validated, in config units inside its [`Param`]s (each
//! knows its factor to SI). This is what the engine runs and what the manifest records.

use crate::earth::Earth;
use crate::sampling::Param;
pub use crate::systems::SystemConfig;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Serialize)]
pub struct Study {
    /// The config file it came from (for messages and the manifest).
    pub source: PathBuf,
    pub name: String,
    pub runs: usize,
    pub seed: u64,
    pub duration_s: f64,
    pub step_s: f64,
    pub output_interval_s: f64,
    pub settling_window_s: f64,
    /// Fraction of runs allowed to fail before the exit code becomes 1.
    pub max_failed_fraction: f64,
    pub earth: Earth,
    /// The system under test and its own sections.
    pub system: SystemConfig,
    /// `[[check]]` gates evaluated after the run.
    pub checks: Vec<crate::report::checks::Check>,
    /// Every numeric parameter, in the order the config was read; `Param::id` indexes it.
    #[serde(skip)]
    pub params: Vec<Param>,
}

impl Study {
    /// Output times t = 0, Δ, 2Δ, …, duration.
    pub fn output_times_s(&self) -> Vec<f64> {
        let n = self.output_count();
        (0..n).map(|i| i as f64 * self.output_interval_s).collect()
    }

    pub fn output_count(&self) -> usize {
        (self.duration_s / self.output_interval_s).round() as usize + 1
    }

    pub fn steps_per_output(&self) -> usize {
        (self.output_interval_s / self.step_s).round() as usize
    }

    pub fn total_steps(&self) -> usize {
        (self.duration_s / self.step_s).round() as usize
    }

    /// Parameters that vary between runs: one `runs.parquet` column each.
    pub fn sampled_params(&self) -> Vec<&Param> {
        self.params.iter().filter(|p| p.is_random()).collect()
    }
}

/// The study's time grid and Earth, validated, for the system readers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyGrid {
    pub duration_s: f64,
    pub step_s: f64,
    pub output_interval_s: f64,
    pub settling_window_s: f64,
    pub earth: Earth,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CompassVariant {
    Undamped,
    HorizontalDamping,
    VerticalDamping,
    Electric,
}

impl CompassVariant {
    pub const NAMES: [&'static str; 4] = [
        "undamped",
        "horizontal_damping",
        "vertical_damping",
        "electric",
    ];
    pub const ALL: [CompassVariant; 4] = [
        CompassVariant::Undamped,
        CompassVariant::HorizontalDamping,
        CompassVariant::VerticalDamping,
        CompassVariant::Electric,
    ];
}

/// How α₀, β₀ are meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    /// α₀, β₀ are the spin axis's azimuth and tilt at switch-on.
    Absolute,
    /// α₀, β₀ are offsets from the compass's own equilibrium for the initial vessel state
    /// (its drift biases included): a compass that was running before t = 0.
    Settled,
}

/// A gyro drift rate: bias plus an optional random walk and first-order Gauss–Markov part.
#[derive(Debug, Clone, Serialize)]
pub struct DriftConfig {
    pub bias_deg_h: Param,
    pub random_walk_deg_h_sqrt_h: Param,
    pub markov_std_deg_h: Param,
    pub markov_tau_h: Param,
}

#[derive(Debug, Clone, Serialize)]
pub struct CompassConfig {
    pub variant: CompassVariant,
    /// H.
    pub spin_momentum_n_m_s: Param,
    /// K = m g l (not used by the electric variant).
    pub pendulosity_n_m: Option<Param>,
    /// C of M_E = −K s − C ṡ (horizontal_damping).
    pub horizontal_damping_n_m_s: Option<Param>,
    /// Oil-vessel lag τ through which the damper sees the tilt (horizontal_damping).
    pub damping_lag_s: Option<Param>,
    /// D of M_U = −D s (vertical_damping).
    pub vertical_damping_n_m: Option<Param>,
    /// K_h (electric); None: Schuler-tuned from the latitude input at every step.
    pub horizontal_gain_n_m: Option<Param>,
    /// K_v (electric).
    pub vertical_gain_n_m: Option<Param>,
    pub drift_azimuth: DriftConfig,
    pub drift_tilt: DriftConfig,
    pub initial_state: InitialState,
    pub alpha0_deg: Param,
    pub beta0_arcmin: Param,
    /// Subtract the speed error computed from the log and latitude inputs.
    pub speed_error_correction: bool,
    /// Error of the latitude set on the compass (speed-error corrector, electric torquers).
    pub latitude_input_error_deg: Param,
    /// The element's pendulous swing about its spin axis (the degree of freedom that gives the
    /// rolling error); None: the element does not swing (the linear precession model).
    pub element_swing: Option<SwingConfig>,
    /// Twin-gyro (Anschütz) element: gyroscopically stiff about the spin axis, so it cannot
    /// swing there and has no rolling error.
    pub twin_gyro: bool,
}

/// Pendulous swing of a single-gyro element about its spin axis: γ̈ + 2ζ ω_p γ̇ +
/// (ω_p²/g)(f_U sin γ + f_⊥ cos γ) = 0, ω_p = 2π/period.
#[derive(Debug, Clone, Serialize)]
pub struct SwingConfig {
    pub period_s: Param,
    pub damping_ratio: Param,
}

/// One harmonic of roll, pitch or yaw.
#[derive(Debug, Clone, Serialize)]
pub struct HarmonicConfig {
    pub amplitude_deg: Param,
    pub period_s: Param,
    pub phase_deg: Param,
}

/// An irregular sea: random phases over a Pierson–Moskowitz-shaped spectrum.
#[derive(Debug, Clone, Serialize)]
pub struct IrregularSeaConfig {
    pub roll_significant_amplitude_deg: Param,
    pub pitch_significant_amplitude_deg: Param,
    pub peak_period_s: Param,
    pub components: usize,
}

/// Ship motion in a seaway (`[sea]`).
#[derive(Debug, Clone, Serialize)]
pub struct SeaConfig {
    pub lever_arm_forward_m: Param,
    pub lever_arm_starboard_m: Param,
    pub lever_arm_up_m: Param,
    pub roll: Vec<HarmonicConfig>,
    pub pitch: Vec<HarmonicConfig>,
    pub yaw: Vec<HarmonicConfig>,
    pub irregular: Option<IrregularSeaConfig>,
}

/// Type-approval criteria evaluated on each run's heading-error series (`[compliance]`; IMO
/// A.424(XI)/ISO 8728, IMO A.821(19), ISO 22090-1 as listed in PHYSICS.md). Each limit that is
/// given becomes a `pass_*` column; limits "sec_lat" are multiplied by sec φ of the start.
#[derive(Debug, Clone, Serialize)]
pub struct ComplianceConfig {
    /// Settling is looked for from this time on (after a change of condition; default 0).
    pub settle_search_start_h: f64,
    /// Settled = three readings `settle_reading_interval_min` apart within `settle_band_deg`.
    pub settle_band_deg: f64,
    pub settle_reading_interval_min: f64,
    /// Settle-point heading = mean of `settle_point_readings` readings `settle_point_interval_min` apart.
    pub settle_point_readings: usize,
    pub settle_point_interval_min: f64,
    pub settle_time_max_h: Option<f64>,
    pub settle_point_error_max_deg_sec_lat: Option<f64>,
    pub settle_point_rms_max_deg_sec_lat: Option<f64>,
    /// Dynamic error: max |heading error| from `dynamic_window_start_h` to the end.
    pub dynamic_window_start_h: f64,
    pub dynamic_error_max_deg: Option<f64>,
    pub dynamic_error_max_deg_sec_lat: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TurnDirection {
    Shortest,
    Starboard,
    Port,
}

#[derive(Debug, Clone, Serialize)]
pub struct LegConfig {
    /// Course steered (ship's head), true, degrees.
    pub course_deg: Param,
    /// Speed through the water.
    pub speed_kn: Param,
    pub duration_h: Param,
    pub turn: TurnDirection,
}

#[derive(Debug, Clone, Serialize)]
pub struct RandomVoyageConfig {
    pub mean_leg_h: f64,
    pub max_course_change_deg: f64,
    pub speed_min_kn: f64,
    pub speed_max_kn: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct VesselConfig {
    pub start_latitude_deg: Param,
    pub start_longitude_deg: Param,
    pub turn_rate_deg_s: Param,
    pub acceleration_m_s2: Param,
    pub legs: Vec<LegConfig>,
    pub random_voyage: Option<RandomVoyageConfig>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LogConfig {
    /// Speed-log reading = (1 + k) V_water + bias + noise, k in percent.
    pub scale_factor_pct: Param,
    pub bias_kn: Param,
    pub noise_std_kn: Param,
    pub noise_tau_s: Param,
}

#[derive(Debug, Clone, Serialize)]
pub struct CurrentConfig {
    /// Direction the current sets towards, true.
    pub set_deg: Param,
    /// Current speed.
    pub drift_kn: Param,
}
