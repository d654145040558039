//! Study files (TOML) → validated [`Study`]. Unknown keys and invalid values are errors that
//! name the file, the key path and what was expected; see `configs/reference.toml`.

mod error;
pub(crate) mod reader;
mod sea;
pub use sea::STEPS_PER_SHORTEST_PERIOD;
pub mod study;

pub use error::ConfigError;
pub use study::*;

use crate::earth::Earth;
use crate::sampling::Domain;
use crate::units::*;
use reader::{ReadContext, Section};
use std::path::Path;

/// Command-line overrides applied on top of the file (validated like file values).
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub runs: Option<usize>,
    pub seed: Option<u64>,
}

/// Reads and validates a study file.
pub fn load_study(path: &Path, overrides: &Overrides) -> Result<Study, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        file: path.to_path_buf(),
        source,
    })?;
    parse_study(&text, path, overrides)
}

/// Parses and validates study text; `file` is the name errors give.
pub fn parse_study(text: &str, file: &Path, overrides: &Overrides) -> Result<Study, ConfigError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let ctx = ReadContext::new(file);
    let root = Section::root(&ctx, &table);
    let mut study = read_study(&ctx, &root, overrides)?;
    root.finish()?;
    study.params = ctx.params.into_inner();
    Ok(study)
}

pub(crate) fn required<'a>(parent: &Section<'a>, key: &str) -> Result<Section<'a>, ConfigError> {
    parent
        .opt_section(key)?
        .ok_or_else(|| parent.error(key, "missing section"))
}

fn read_study(
    ctx: &ReadContext,
    root: &Section,
    overrides: &Overrides,
) -> Result<Study, ConfigError> {
    let s = required(root, "study")?;
    let name = s
        .opt_str("name")?
        .ok_or_else(|| s.error("name", "missing; expected a study name"))?;
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        || name.starts_with('.')
    {
        return Err(s.error(
            "name",
            format!("expected a directory-safe name (letters, digits, - _ .), got \"{name}\""),
        ));
    }
    // File values are always read (and validated), then the command line overrides them.
    let file_runs = s.opt_u64("runs")?;
    let runs = match overrides.runs {
        Some(r) => r as u64,
        None => file_runs.ok_or_else(|| s.error("runs", "missing; expected a whole number ≥ 1"))?,
    };
    if runs == 0 {
        return Err(s.error("runs", "expected a whole number ≥ 1, got 0"));
    }
    let file_seed = s.opt_u64("seed")?;
    let seed = match overrides.seed {
        Some(x) => x,
        None => {
            file_seed.ok_or_else(|| s.error("seed", "missing; expected a non-negative integer"))?
        }
    };
    let duration_s = s.f64_in("duration_h", None, Domain::POSITIVE)? * S_PER_H;
    let step_s = s.f64_in("step_s", Some(5.0), Domain::POSITIVE)?;
    let output_interval_s = s.f64_in("output_interval_s", Some(60.0), Domain::POSITIVE)?;
    let settling_window_s =
        s.f64_in("settling_window_h", Some(0.0), Domain::NON_NEGATIVE)? * S_PER_H;
    let max_failed_fraction =
        s.f64_in("max_failed_fraction", Some(0.0), Domain::closed(0.0, 1.0))?;
    let system_kind = s.choice("system", &SystemConfig::NAMES, Some(0))?;
    let ratio = output_interval_s / step_s;
    if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
        return Err(s.error(
            "output_interval_s",
            format!("expected a whole multiple of step_s = {step_s} s, got {output_interval_s} s"),
        ));
    }
    let outputs = duration_s / output_interval_s;
    if (outputs - outputs.round()).abs() > 1e-9 * outputs.max(1.0) {
        return Err(s.error(
            "duration_h",
            format!("expected a whole multiple of output_interval_s = {output_interval_s} s, got {duration_s} s"),
        ));
    }
    if settling_window_s >= duration_s {
        return Err(s.error(
            "settling_window_h",
            format!("expected less than duration_h = {} h", duration_s / S_PER_H),
        ));
    }
    s.finish()?;

    let earth = match root.opt_section("earth")? {
        None => Earth::default(),
        Some(e) => {
            let d = Earth::default();
            let out = Earth {
                rate_rad_s: e.f64_in("rate_rad_s", Some(d.rate_rad_s), Domain::NON_NEGATIVE)?,
                radius_m: e.f64_in("radius_m", Some(d.radius_m), Domain::POSITIVE)?,
                gravity_m_s2: e.f64_in("gravity_m_s2", Some(d.gravity_m_s2), Domain::POSITIVE)?,
            };
            e.finish()?;
            out
        }
    };
    let checks = crate::report::checks::read_checks(root)?;
    let grid = StudyGrid {
        duration_s,
        step_s,
        output_interval_s,
        settling_window_s,
        earth,
    };
    let system = match system_kind {
        1 => SystemConfig::GyroTheodolite(crate::systems::theodolite::read_config(root, &grid)?),
        2 => SystemConfig::Ishlinsky(crate::systems::ishlinsky::read_config(root, &grid)?),
        _ => SystemConfig::MarineGyrocompass(read_marine(root, &grid)?),
    };
    Ok(Study {
        source: ctx.file.clone(),
        name: name.to_string(),
        runs: runs as usize,
        seed,
        duration_s,
        step_s,
        output_interval_s,
        settling_window_s,
        max_failed_fraction,
        earth,
        system,
        checks,
        params: Vec::new(),
    })
}

/// The marine system's sections: `[compass]`, `[vessel]`, `[log]`, `[current]`.
pub(crate) fn read_marine(
    root: &Section,
    grid: &StudyGrid,
) -> Result<crate::systems::marine::MarineConfig, ConfigError> {
    Ok(crate::systems::marine::MarineConfig {
        compass: read_compass(&required(root, "compass")?, grid.step_s)?,
        vessel: read_vessel(&required(root, "vessel")?)?,
        log: read_log(root)?,
        current: read_current(root)?,
        sea: sea::read_sea(root, grid.step_s)?,
        compliance: sea::read_compliance(root, grid.output_interval_s)?,
    })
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

fn read_compass(c: &Section, step_s: f64) -> Result<CompassConfig, ConfigError> {
    let variant = CompassVariant::ALL[c.choice("variant", &CompassVariant::NAMES, None)?];
    let need = |key: &str,
                want: bool,
                to_si: f64,
                domain: Domain|
     -> Result<Option<crate::sampling::Param>, ConfigError> {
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
    let element_swing = sea::read_swing(c, step_s)?;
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
    })
}

fn read_vessel(v: &Section) -> Result<VesselConfig, ConfigError> {
    let start_latitude_deg = v.param(
        "start_latitude_deg",
        None,
        RAD_PER_DEG,
        Domain::open(-89.0, 89.0),
    )?;
    let start_longitude_deg = v.param(
        "start_longitude_deg",
        Some(0.0),
        RAD_PER_DEG,
        Domain::closed(-180.0, 180.0),
    )?;
    let turn_rate_deg_s = v.param("turn_rate_deg_s", Some(1.0), RAD_PER_DEG, Domain::POSITIVE)?;
    let acceleration_m_s2 = v.param("acceleration_m_s2", Some(0.05), 1.0, Domain::POSITIVE)?;
    let mut legs = Vec::new();
    for leg in v.array_of_sections("legs")? {
        let turn = [
            TurnDirection::Shortest,
            TurnDirection::Starboard,
            TurnDirection::Port,
        ][leg.choice("turn", &["shortest", "starboard", "port"], Some(0))?];
        legs.push(LegConfig {
            course_deg: leg.param(
                "course_deg",
                None,
                RAD_PER_DEG,
                Domain::closed(-360.0, 360.0),
            )?,
            speed_kn: leg.param("speed_kn", None, M_S_PER_KN, Domain::closed(0.0, 100.0))?,
            duration_h: leg.param("duration_h", None, S_PER_H, Domain::POSITIVE)?,
            turn,
        });
        leg.finish()?;
    }
    let random_voyage = match v.opt_section("random_voyage")? {
        None => None,
        Some(r) => {
            let cfg = RandomVoyageConfig {
                mean_leg_h: r.f64_in("mean_leg_h", None, Domain::POSITIVE)?,
                max_course_change_deg: r.f64_in(
                    "max_course_change_deg",
                    Some(90.0),
                    Domain::closed(0.0, 180.0),
                )?,
                speed_min_kn: r.f64_in("speed_min_kn", None, Domain::closed(0.0, 100.0))?,
                speed_max_kn: r.f64_in("speed_max_kn", None, Domain::closed(0.0, 100.0))?,
            };
            if cfg.speed_max_kn < cfg.speed_min_kn {
                return Err(r.error(
                    "speed_max_kn",
                    format!("expected ≥ speed_min_kn = {}", cfg.speed_min_kn),
                ));
            }
            r.finish()?;
            Some(cfg)
        }
    };
    if legs.is_empty() && random_voyage.is_none() {
        return Err(v.error(
            "legs",
            "missing; expected at least one [[vessel.legs]] or a [vessel.random_voyage]",
        ));
    }
    v.finish()?;
    Ok(VesselConfig {
        start_latitude_deg,
        start_longitude_deg,
        turn_rate_deg_s,
        acceleration_m_s2,
        legs,
        random_voyage,
    })
}

fn read_log(root: &Section) -> Result<LogConfig, ConfigError> {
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

fn read_current(root: &Section) -> Result<CurrentConfig, ConfigError> {
    let empty = toml::Table::new();
    let c = &root.section_or_empty("current", &empty)?;
    let out = CurrentConfig {
        set_deg: c.param(
            "set_deg",
            Some(0.0),
            RAD_PER_DEG,
            Domain::closed(-360.0, 360.0),
        )?,
        drift_kn: c.param("drift_kn", Some(0.0), M_S_PER_KN, Domain::closed(0.0, 20.0))?,
    };
    c.finish()?;
    Ok(out)
}
