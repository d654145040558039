//! Ishlinsky's autonomous positioning (seed 002) as a system under test: a spatial gyrocompass
//! measures v through σ (eq. (1)), a directional gyro gives the azimuth α (eq. (12)), and an
//! integrating device solves eqs. (13) for φ, ϑ, λ. On each sampled voyage the marine
//! gyrocompass + dead reckoning runs too, so the two navigators are compared on the same
//! voyages: the DR keeps its metric names, this navigator's carry the prefix `ishlinsky_`.

mod navigator;

use crate::config::reader::Section;
use crate::config::{read_drift, read_marine, ConfigError, DriftConfig, Study, StudyGrid};
use crate::sampling::{Domain, Param, Sampler};
use crate::simulate::RunSeries;
use crate::systems::marine::{self, MarineConfig};
use crate::units::*;
use serde::Serialize;

/// Per-output-time metrics of the navigator (after the marine ones).
pub const NAVIGATOR_METRICS: [&str; 6] = [
    "ishlinsky_latitude_error_nmi",
    "ishlinsky_longitude_error_nmi",
    "ishlinsky_position_error_nmi",
    "ishlinsky_meridian_error_arcmin",
    "ishlinsky_element_azimuth_arcmin",
    "ishlinsky_speed_error_ppm",
];

/// Per-run summaries of the navigator (after the marine ones).
pub const NAVIGATOR_SUMMARIES: [&str; 6] = [
    "ishlinsky_position_error_final_nmi",
    "ishlinsky_position_error_max_nmi",
    "ishlinsky_latitude_error_final_nmi",
    "ishlinsky_longitude_error_final_nmi",
    "ishlinsky_meridian_error_final_arcmin",
    "ishlinsky_speed_error_mean_ppm",
];

/// The navigator's instruments and initial errors; config section `[ishlinsky]`.
#[derive(Debug, Clone, Serialize)]
pub struct NavigatorConfig {
    /// B of each gyro of the sensing element. The nominal value is what the instrument assumes
    /// when it converts σ to v; the drawn value is the real instrument's.
    pub gyro_momentum_n_m_s: Param,
    /// m of the sensing element (nominal assumed, drawn real).
    pub element_mass_kg: Param,
    /// a: centre of gravity below the suspension point (nominal assumed, drawn real).
    pub pendulum_arm_m: Param,
    /// Constant error of the σ pick-off.
    pub sigma_bias_arcsec: Param,
    /// Gauss–Markov noise of the σ pick-off: std and correlation time.
    pub sigma_noise_arcsec: Param,
    pub sigma_noise_tau_s: Param,
    /// Quantum of the σ pick-off (0 = continuous).
    pub sigma_resolution_arcsec: f64,
    /// Drift of the directional gyro (`[ishlinsky.directional_gyro]`).
    pub directional_gyro: DriftConfig,
    /// Scale-factor error of the directional gyro's azimuth angle.
    pub directional_gyro_scale_factor_ppm: Param,
    /// Initial misalignment of the element from the Darboux trihedron (9°).
    pub element_tilt_x_arcmin: Param,
    pub element_tilt_y_arcmin: Param,
    pub element_azimuth_arcmin: Param,
    pub element_speed_ratio_ppm: Param,
    /// Errors of the initial φ₀, λ₀, ϑ₀ set into the integrating device.
    pub latitude0_error_arcmin: Param,
    pub longitude0_error_arcmin: Param,
    pub meridian0_error_arcmin: Param,
}

#[derive(Debug, Clone, Serialize)]
pub struct IshlinskyConfig {
    /// The gyrocompass + DR navigator and the voyage both navigators sail.
    pub marine: MarineConfig,
    pub navigator: NavigatorConfig,
}

impl IshlinskyConfig {
    /// The DR's summaries (with compliance columns if any), then the navigator's.
    pub fn summary_names(&self) -> Vec<String> {
        let mut v = self.marine.summary_names();
        v.extend(NAVIGATOR_SUMMARIES.iter().map(|s| s.to_string()));
        v
    }

    pub fn initial_conditions(&self) -> Vec<&Param> {
        let n = &self.navigator;
        let mut v = self.marine.initial_conditions();
        v.extend([
            &n.element_tilt_x_arcmin,
            &n.element_tilt_y_arcmin,
            &n.element_azimuth_arcmin,
            &n.element_speed_ratio_ppm,
            &n.latitude0_error_arcmin,
            &n.longitude0_error_arcmin,
            &n.meridian0_error_arcmin,
        ]);
        v
    }
}

pub fn metric_names() -> Vec<&'static str> {
    marine::METRICS
        .iter()
        .chain(NAVIGATOR_METRICS.iter())
        .copied()
        .collect()
}

/// Speed relative to the non-rotating sphere that the element must cover: a vessel at up to
/// 40 kn east on the equator.
const MAX_SPEED_M_S: f64 = 6_371_000.0 * 7.292115e-5 + 40.0 * M_S_PER_KN;

pub fn read_config(root: &Section, grid: &StudyGrid) -> Result<IshlinskyConfig, ConfigError> {
    let marine = read_marine(root, grid)?;
    let empty = toml::Table::new();
    let s = &root.section_or_empty("ishlinsky", &empty)?;
    let angle = Domain::open(-600.0, 600.0);
    let n = NavigatorConfig {
        gyro_momentum_n_m_s: s.param("gyro_momentum_n_m_s", None, 1.0, Domain::POSITIVE)?,
        element_mass_kg: s.param("element_mass_kg", None, 1.0, Domain::POSITIVE)?,
        pendulum_arm_m: s.param("pendulum_arm_m", None, 1.0, Domain::POSITIVE)?,
        sigma_bias_arcsec: s.param(
            "sigma_bias_arcsec",
            Some(0.0),
            RAD_PER_ARCMIN / 60.0,
            Domain::ANY,
        )?,
        sigma_noise_arcsec: s.param(
            "sigma_noise_arcsec",
            Some(0.0),
            RAD_PER_ARCMIN / 60.0,
            Domain::NON_NEGATIVE,
        )?,
        sigma_noise_tau_s: s.param("sigma_noise_tau_s", Some(60.0), 1.0, Domain::POSITIVE)?,
        sigma_resolution_arcsec: s.f64_in(
            "sigma_resolution_arcsec",
            Some(0.0),
            Domain::NON_NEGATIVE,
        )?,
        directional_gyro: read_drift(s, "directional_gyro")?,
        directional_gyro_scale_factor_ppm: s.param(
            "directional_gyro_scale_factor_ppm",
            Some(0.0),
            1e-6,
            Domain::open(-1e5, 1e5),
        )?,
        element_tilt_x_arcmin: s.param(
            "element_tilt_x_arcmin",
            Some(0.0),
            RAD_PER_ARCMIN,
            angle,
        )?,
        element_tilt_y_arcmin: s.param(
            "element_tilt_y_arcmin",
            Some(0.0),
            RAD_PER_ARCMIN,
            angle,
        )?,
        element_azimuth_arcmin: s.param(
            "element_azimuth_arcmin",
            Some(0.0),
            RAD_PER_ARCMIN,
            angle,
        )?,
        element_speed_ratio_ppm: s.param(
            "element_speed_ratio_ppm",
            Some(0.0),
            1e-6,
            Domain::open(-1e5, 1e5),
        )?,
        latitude0_error_arcmin: s.param(
            "latitude0_error_arcmin",
            Some(0.0),
            RAD_PER_ARCMIN,
            angle,
        )?,
        longitude0_error_arcmin: s.param(
            "longitude0_error_arcmin",
            Some(0.0),
            RAD_PER_ARCMIN,
            angle,
        )?,
        meridian0_error_arcmin: s.param(
            "meridian0_error_arcmin",
            Some(0.0),
            RAD_PER_ARCMIN,
            angle,
        )?,
    };
    // The nominal element must measure every speed a vessel can have: m a v/(2B) < 1.
    let c = n.element_mass_kg.nominal_si() * n.pendulum_arm_m.nominal_si() * MAX_SPEED_M_S
        / (2.0 * n.gyro_momentum_n_m_s.nominal_si());
    if c >= 0.98 {
        return Err(s.error(
            "gyro_momentum_n_m_s",
            format!(
                "the sensing element saturates: m a v/(2B) = {c:.3} at v = {MAX_SPEED_M_S:.0} m/s; expected < 0.98 (raise B or lower m·a)"
            ),
        ));
    }
    s.finish()?;
    Ok(IshlinskyConfig {
        marine,
        navigator: n,
    })
}

/// Both navigators on one voyage: the gyrocompass DR's series, then this navigator's.
pub fn simulate(
    study: &Study,
    cfg: &IshlinskyConfig,
    sampler: &mut Sampler,
) -> Result<RunSeries, String> {
    let mut dr = marine::simulate(study, &cfg.marine, sampler)?;
    let nav = navigator::simulate(study, cfg, sampler)?;
    dr.metrics.extend(nav.metrics);
    dr.summary.extend(nav.summary);
    Ok(dr)
}
