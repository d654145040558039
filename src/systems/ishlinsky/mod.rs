//! Ishlinsky's autonomous positioning (Ishlinsky 1958) as a system under test: a spatial gyrocompass
//! measures v through σ (eq. (1)), a directional gyro gives the azimuth α (eq. (12)), and an
//! integrating device solves eqs. (13) for φ, ϑ, λ. On each sampled voyage the marine
//! gyrocompass + dead reckoning runs too, so the two navigators are compared on the same
//! voyages: the DR keeps its metric names, this navigator's carry the prefix `ishlinsky_`.

mod navigator;

use crate::config::{ConfigError, Section};
use crate::grid::StudyGrid;
use crate::models::config::{read_drift, DriftConfig};
use crate::record::{MetricId, Role, RunFailure, RunSeries, Unit};
use crate::sampling::{Domain, Param, Sampler};
use crate::systems::marine::{self, read_marine, MarineConfig};
use crate::systems::{System, SystemKind};
use crate::units::*;
use serde::Serialize;

pub const KIND: SystemKind = SystemKind {
    name: "ishlinsky",
    description: "Ishlinsky's autonomous navigator beside the gyrocompass dead reckoning",
    read: |root, grid| Ok(Box::new(read_config(root, grid)?)),
};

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
    pub fn summaries(&self) -> Vec<MetricId> {
        let mut v = marine::summaries(&self.marine);
        let pos = |name: &str| MetricId::new(name, Unit::Nmi, Role::Distance);
        v.extend([
            pos(NAVIGATOR_SUMMARIES[0]),
            pos(NAVIGATOR_SUMMARIES[1]),
            MetricId::new(
                NAVIGATOR_SUMMARIES[2],
                Unit::Nmi,
                Role::PositionNorth {
                    position: "ishlinsky_position_error_final_nmi".into(),
                },
            ),
            MetricId::new(
                NAVIGATOR_SUMMARIES[3],
                Unit::Nmi,
                Role::PositionEast {
                    position: "ishlinsky_position_error_final_nmi".into(),
                },
            ),
            MetricId::new(NAVIGATOR_SUMMARIES[4], Unit::Arcmin, Role::Angle),
            MetricId::new(NAVIGATOR_SUMMARIES[5], Unit::Ppm, Role::Scalar),
        ]);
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

/// The DR's metrics, then the navigator's: its latitude/longitude errors pair as the position
/// error `ishlinsky_position_error_nmi`. The meridian error ϑ̂ − ϑ is small and gets linear
/// statistics.
pub fn metrics() -> Vec<MetricId> {
    let position = "ishlinsky_position_error_nmi";
    let mut v = marine::metrics();
    v.extend([
        MetricId::new(
            NAVIGATOR_METRICS[0],
            Unit::Nmi,
            Role::PositionNorth {
                position: position.into(),
            },
        ),
        MetricId::new(
            NAVIGATOR_METRICS[1],
            Unit::Nmi,
            Role::PositionEast {
                position: position.into(),
            },
        ),
        MetricId::new(NAVIGATOR_METRICS[2], Unit::Nmi, Role::Distance),
        MetricId::new(NAVIGATOR_METRICS[3], Unit::Arcmin, Role::Angle),
        MetricId::new(NAVIGATOR_METRICS[4], Unit::Arcmin, Role::Angle),
        MetricId::new(NAVIGATOR_METRICS[5], Unit::Ppm, Role::Scalar),
    ]);
    v
}

pub fn metric_names() -> Vec<String> {
    metrics().into_iter().map(|m| m.name).collect()
}

impl System for IshlinskyConfig {
    fn name(&self) -> &'static str {
        KIND.name
    }
    fn metrics(&self) -> Vec<MetricId> {
        metrics()
    }
    fn summaries(&self) -> Vec<MetricId> {
        IshlinskyConfig::summaries(self)
    }
    fn initial_conditions(&self) -> Vec<&Param> {
        IshlinskyConfig::initial_conditions(self)
    }
    /// Both navigators integrate the whole voyage.
    fn steps_per_run(&self, grid: &StudyGrid) -> usize {
        2 * grid.total_steps()
    }
    fn simulate(&self, grid: &StudyGrid, sampler: &mut Sampler) -> Result<RunSeries, RunFailure> {
        simulate(grid, self, sampler)
    }
    fn count_flops(
        &self,
        grid: &StudyGrid,
        sampler: &mut Sampler,
    ) -> Option<Result<crate::systems::FlopCount, RunFailure>> {
        let scope = "its compass + DR part only: the navigator's own integrator is not counted, so the share of peak below is a lower bound";
        Some(
            crate::systems::marine::count_flops(grid, &self.marine, sampler)
                .map(|(counts, _run)| crate::systems::FlopCount { counts, scope }),
        )
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn config_json(&self) -> serde_json::Value {
        crate::systems::tagged_json(KIND.name, self)
    }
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
    grid: &StudyGrid,
    cfg: &IshlinskyConfig,
    sampler: &mut Sampler,
) -> Result<RunSeries, RunFailure> {
    let mut dr = marine::simulate(grid, &cfg.marine, sampler)?;
    let nav = navigator::simulate(grid, cfg, sampler)?;
    dr.metrics.extend(nav.metrics);
    dr.summary.extend(nav.summary);
    Ok(dr)
}
