//! Config schemas of the instrument models and their readers: the compass (`[compass]`, its
//! element swing), gyro drifts and the speed log (`[log]`).

use crate::config::{ConfigError, Section};
use crate::grid::{check_period_resolved, StudyGrid};
use crate::sampling::{Domain, Param};
use crate::units::*;
use serde::Serialize;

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
    /// Lag τ_δ of the speed-error corrector (`speed_error_correction_lag_s`); None: instantaneous.
    pub speed_error_correction_lag_s: Option<Param>,
    /// `[compass.acceleration_compensation]` (electric): s_c = s − (dV̂_N/dt)/g; None: off.
    pub acceleration_compensation: Option<AccelCompensationConfig>,
    /// `[compass.damping_cutout]`: the damping switched off during manoeuvres; None: off.
    pub damping_cutout: Option<CutoutConfig>,
}

/// The level signal corrected by the log-derived acceleration (src/models/gyrocompass.rs,
/// "Manoeuvre control laws").
#[derive(Debug, Clone, Serialize)]
pub struct AccelCompensationConfig {
    /// τ_a of the first-order filter on the derivative of V̂_N.
    pub filter_tau_s: Param,
}

/// Damping cut-out: off while |dV̂/dt| or |turn rate| exceeds its threshold, on again after
/// the hold time (src/models/gyrocompass.rs, "Manoeuvre control laws").
#[derive(Debug, Clone, Serialize)]
pub struct CutoutConfig {
    pub acceleration_threshold_m_s2: Param,
    pub turn_rate_threshold_deg_s: Param,
    pub hold_s: Param,
    /// τ_c of the first-order filter on the derivative of the log speed.
    pub filter_tau_s: Param,
}

/// Pendulous swing of a single-gyro element about its spin axis: γ̈ + 2ζ ω_p γ̇ +
/// (ω_p²/g)(f_U sin γ + f_⊥ cos γ) = 0, ω_p = 2π/period.
#[derive(Debug, Clone, Serialize)]
pub struct SwingConfig {
    pub period_s: Param,
    pub damping_ratio: Param,
}

#[derive(Debug, Clone, Serialize)]
pub struct LogConfig {
    /// Speed-log reading = (1 + k) V_water + bias + noise, k in percent.
    pub scale_factor_pct: Param,
    pub bias_kn: Param,
    pub noise_std_kn: Param,
    pub noise_tau_s: Param,
}

/// A gyro drift section (bias, random walk, Gauss–Markov); absent means a perfect gyro.
pub(crate) fn read_drift(parent: &Section, key: &str) -> Result<DriftConfig, ConfigError> {
    // Absent: a perfect gyro. An empty table still gives the parameters their paths.
    let empty = toml::Table::new();
    let sec = &parent.section_or_empty(key, &empty)?;
    let d = DriftConfig {
        bias_deg_h: sec.param("bias_deg_h", Some(0.0), RAD_S_PER_DEG_H, Domain::ANY)?,
        random_walk_deg_h_sqrt_h: sec.param(
            "random_walk_deg_h_sqrt_h",
            Some(0.0),
            RAD_S_SQRT_S_PER_DEG_H_SQRT_H,
            Domain::NON_NEGATIVE,
        )?,
        markov_std_deg_h: sec.param(
            "markov_std_deg_h",
            Some(0.0),
            RAD_S_PER_DEG_H,
            Domain::NON_NEGATIVE,
        )?,
        markov_tau_h: sec.param("markov_tau_h", Some(1.0), S_PER_H, Domain::POSITIVE)?,
    };
    sec.finish()?;
    Ok(d)
}

pub(crate) fn read_compass(c: &Section, grid: &StudyGrid) -> Result<CompassConfig, ConfigError> {
    let step_s = grid.step_s;
    let variant = CompassVariant::ALL[c.choice("variant", &CompassVariant::NAMES, None)?];
    let need =
        |key: &str, want: bool, to_si: f64, domain: Domain| -> Result<Option<Param>, ConfigError> {
            if want {
                Ok(Some(c.param(key, None, to_si, domain)?))
            } else if c.has(key) {
                Err(c.error(
                    key,
                    format!(
                        "not used by variant \"{}\"; remove it",
                        CompassVariant::NAMES[variant as usize]
                    ),
                ))
            } else {
                Ok(None)
            }
        };
    use CompassVariant::*;
    let spin_momentum_n_m_s = c.param("spin_momentum_n_m_s", None, 1.0, Domain::POSITIVE)?;
    let pendulosity_n_m = need(
        "pendulosity_n_m",
        variant != Electric,
        1.0,
        Domain::POSITIVE,
    )?;
    let horizontal_damping_n_m_s = need(
        "horizontal_damping_n_m_s",
        variant == HorizontalDamping,
        1.0,
        Domain::NON_NEGATIVE,
    )?;
    let damping_lag_s = if variant == HorizontalDamping {
        let p = c.param("damping_lag_s", Some(30.0), 1.0, Domain::POSITIVE)?;
        // RK4 on ṡ_f = (s − s_f)/τ is accurate and stable for Δt ≤ τ.
        if p.dist.support().0 < step_s {
            return Err(c.error(
                "damping_lag_s",
                format!("expected every value ≥ study.step_s = {step_s} s (the oil-vessel lag must be resolved by the step)"),
            ));
        }
        Some(p)
    } else {
        need("damping_lag_s", false, 1.0, Domain::POSITIVE)?
    };
    let vertical_damping_n_m = need(
        "vertical_damping_n_m",
        variant == VerticalDamping,
        1.0,
        Domain::NON_NEGATIVE,
    )?;
    let horizontal_gain_n_m = if variant == Electric {
        if c.has("horizontal_gain_n_m") {
            Some(c.param("horizontal_gain_n_m", None, 1.0, Domain::POSITIVE)?)
        } else {
            None
        }
    } else {
        need("horizontal_gain_n_m", false, 1.0, Domain::POSITIVE)?
    };
    let vertical_gain_n_m = need(
        "vertical_gain_n_m",
        variant == Electric,
        1.0,
        Domain::NON_NEGATIVE,
    )?;
    let drift_azimuth = read_drift(c, "drift_azimuth")?;
    let drift_tilt = read_drift(c, "drift_tilt")?;
    let initial_state = [InitialState::Absolute, InitialState::Settled]
        [c.choice("initial_state", &["absolute", "settled"], Some(0))?];
    let alpha0_deg = c.param(
        "alpha0_deg",
        Some(0.0),
        RAD_PER_DEG,
        Domain::open(-90.0, 90.0),
    )?;
    let beta0_arcmin = c.param(
        "beta0_arcmin",
        Some(0.0),
        RAD_PER_ARCMIN,
        Domain::open(-1800.0, 1800.0),
    )?;
    let speed_error_correction = c.opt_bool("speed_error_correction")?.unwrap_or(false);
    if speed_error_correction && variant == Electric {
        return Err(c.error(
            "speed_error_correction",
            "expected false for variant \"electric\": its torquers already remove the speed error",
        ));
    }
    let latitude_input_error_deg = c.param(
        "latitude_input_error_deg",
        Some(0.0),
        RAD_PER_DEG,
        Domain::open(-10.0, 10.0),
    )?;
    let speed_error_correction_lag_s = if c.has("speed_error_correction_lag_s") {
        if !speed_error_correction {
            return Err(c.error(
                "speed_error_correction_lag_s",
                "expected only with speed_error_correction = true (it is the corrector's lag)",
            ));
        }
        let p = c.param("speed_error_correction_lag_s", None, 1.0, Domain::POSITIVE)?;
        check_lag_resolved(
            c,
            "speed_error_correction_lag_s",
            &p,
            step_s,
            "the corrector's lag",
        )?;
        Some(p)
    } else {
        None
    };
    let acceleration_compensation = read_acceleration_compensation(c, variant, step_s)?;
    let damping_cutout = read_damping_cutout(c, variant, step_s)?;
    let element_swing = read_swing(c, grid)?;
    let twin_gyro = c.opt_bool("twin_gyro")?.unwrap_or(false);
    if variant == Electric && element_swing.is_some() {
        return Err(c.error(
            "element_swing",
            "not for variant \"electric\": its level sensor has no pendulum to swing",
        ));
    }
    c.finish()?;
    Ok(CompassConfig {
        variant,
        spin_momentum_n_m_s,
        pendulosity_n_m,
        horizontal_damping_n_m_s,
        damping_lag_s,
        vertical_damping_n_m,
        horizontal_gain_n_m,
        vertical_gain_n_m,
        drift_azimuth,
        drift_tilt,
        initial_state,
        alpha0_deg,
        beta0_arcmin,
        speed_error_correction,
        latitude_input_error_deg,
        element_swing,
        twin_gyro,
        speed_error_correction_lag_s,
        acceleration_compensation,
        damping_cutout,
    })
}

/// RK4 on a first-order lag ẏ = (u − y)/τ is accurate and stable for Δt ≤ τ: every value the
/// parameter can take must be at least the step.
fn check_lag_resolved(
    s: &Section,
    key: &str,
    p: &Param,
    step_s: f64,
    what: &str,
) -> Result<(), ConfigError> {
    if p.dist.support().0 < step_s {
        return Err(s.error(
            key,
            format!("expected every value ≥ study.step_s = {step_s} s ({what} must be resolved by the step)"),
        ));
    }
    Ok(())
}

/// `enabled` of an optional control-law section (default true): a study can keep the section
/// and switch the law off.
fn section_enabled(s: &Section) -> Result<bool, ConfigError> {
    Ok(s.opt_bool("enabled")?.unwrap_or(true))
}

/// `[compass.acceleration_compensation]`: electric variant only.
fn read_acceleration_compensation(
    c: &Section,
    variant: CompassVariant,
    step_s: f64,
) -> Result<Option<AccelCompensationConfig>, ConfigError> {
    let Some(s) = c.opt_section("acceleration_compensation")? else {
        return Ok(None);
    };
    if variant != CompassVariant::Electric {
        return Err(c.error(
            "acceleration_compensation",
            format!(
                "expected only with variant \"electric\" (it corrects the level signal the torquers use), got variant \"{}\"",
                CompassVariant::NAMES[variant as usize]
            ),
        ));
    }
    let enabled = section_enabled(&s)?;
    let filter_tau_s = s.param("filter_tau_s", None, 1.0, Domain::POSITIVE)?;
    check_lag_resolved(
        &s,
        "filter_tau_s",
        &filter_tau_s,
        step_s,
        "the differentiator's filter",
    )?;
    s.finish()?;
    Ok(enabled.then_some(AccelCompensationConfig { filter_tau_s }))
}

/// `[compass.damping_cutout]`: every damped variant.
fn read_damping_cutout(
    c: &Section,
    variant: CompassVariant,
    step_s: f64,
) -> Result<Option<CutoutConfig>, ConfigError> {
    let Some(s) = c.opt_section("damping_cutout")? else {
        return Ok(None);
    };
    if variant == CompassVariant::Undamped {
        return Err(c.error(
            "damping_cutout",
            "expected a damped variant (\"horizontal_damping\", \"vertical_damping\" or \"electric\"): variant \"undamped\" has no damping to cut out",
        ));
    }
    let enabled = section_enabled(&s)?;
    let cfg = CutoutConfig {
        acceleration_threshold_m_s2: s.param(
            "acceleration_threshold_m_s2",
            None,
            1.0,
            Domain::POSITIVE,
        )?,
        turn_rate_threshold_deg_s: s.param(
            "turn_rate_threshold_deg_s",
            None,
            RAD_PER_DEG,
            Domain::POSITIVE,
        )?,
        hold_s: s.param("hold_s", None, 1.0, Domain::NON_NEGATIVE)?,
        filter_tau_s: s.param("filter_tau_s", Some(5.0), 1.0, Domain::POSITIVE)?,
    };
    check_lag_resolved(
        &s,
        "filter_tau_s",
        &cfg.filter_tau_s,
        step_s,
        "the differentiator's filter",
    )?;
    s.finish()?;
    Ok(enabled.then_some(cfg))
}

pub(crate) fn read_log(root: &Section) -> Result<LogConfig, ConfigError> {
    let empty = toml::Table::new();
    let l = &root.section_or_empty("log", &empty)?;
    let out = LogConfig {
        scale_factor_pct: l.param(
            "scale_factor_pct",
            Some(0.0),
            0.01,
            Domain::open(-50.0, 50.0),
        )?,
        bias_kn: l.param("bias_kn", Some(0.0), M_S_PER_KN, Domain::ANY)?,
        noise_std_kn: l.param("noise_std_kn", Some(0.0), M_S_PER_KN, Domain::NON_NEGATIVE)?,
        noise_tau_s: l.param("noise_tau_s", Some(60.0), 1.0, Domain::POSITIVE)?,
    };
    l.finish()?;
    Ok(out)
}

/// `[compass.element_swing]`: the single-gyro element's swing about its spin axis.
pub(crate) fn read_swing(
    c: &Section,
    grid: &StudyGrid,
) -> Result<Option<SwingConfig>, ConfigError> {
    let Some(s) = c.opt_section("element_swing")? else {
        return Ok(None);
    };
    let period_s = s.param("period_s", None, 1.0, Domain::POSITIVE)?;
    check_period_resolved(
        &s,
        "period_s",
        period_s.dist.support().0.max(period_s.nominal_si() * 0.5),
        grid,
    )?;
    let cfg = SwingConfig {
        period_s,
        damping_ratio: s.param("damping_ratio", Some(0.1), 1.0, Domain::closed(0.0, 2.0))?,
    };
    s.finish()?;
    Ok(Some(cfg))
}
