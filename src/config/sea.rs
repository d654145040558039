//! Readers of the sea-state, element-swing and compliance sections of the marine system.

use super::reader::Section;
use super::study::*;
use super::ConfigError;
use crate::sampling::Domain;
use crate::units::*;

/// Steps an integration step must give the shortest sea or swing period.
pub const STEPS_PER_SHORTEST_PERIOD: f64 = 40.0;

/// `[compass.element_swing]`: the single-gyro element's swing about its spin axis.
pub(crate) fn read_swing(c: &Section, step_s: f64) -> Result<Option<SwingConfig>, ConfigError> {
    let Some(s) = c.opt_section("element_swing")? else {
        return Ok(None);
    };
    let period_s = s.param("period_s", None, 1.0, Domain::POSITIVE)?;
    check_resolved(
        &s,
        "period_s",
        period_s.dist.support().0.max(period_s.nominal_si() * 0.5),
        step_s,
    )?;
    let cfg = SwingConfig {
        period_s,
        damping_ratio: s.param("damping_ratio", Some(0.1), 1.0, Domain::closed(0.0, 2.0))?,
    };
    s.finish()?;
    Ok(Some(cfg))
}

fn check_resolved(s: &Section, key: &str, period_s: f64, step_s: f64) -> Result<(), ConfigError> {
    if step_s * STEPS_PER_SHORTEST_PERIOD > period_s {
        return Err(s.error(
            key,
            format!(
                "a period of {period_s} s needs study.step_s ≤ {:.4} s ({STEPS_PER_SHORTEST_PERIOD} steps per period); got step_s = {step_s} s",
                period_s / STEPS_PER_SHORTEST_PERIOD
            ),
        ));
    }
    Ok(())
}

fn read_harmonics(
    sea: &Section,
    key: &str,
    step_s: f64,
) -> Result<Vec<HarmonicConfig>, ConfigError> {
    let mut out = Vec::new();
    for h in sea.array_of_sections(key)? {
        let period_s = h.param("period_s", None, 1.0, Domain::POSITIVE)?;
        // Sampled periods may be shorter than nominal: check the shortest a draw can be, or
        // half the nominal for unbounded distributions (a shorter draw fails its run).
        let shortest = match period_s.dist.support().0 {
            lo if lo.is_finite() && lo > 0.0 => lo,
            _ => 0.5 * period_s.nominal_si(),
        };
        check_resolved(&h, "period_s", shortest, step_s)?;
        out.push(HarmonicConfig {
            amplitude_deg: h.param(
                "amplitude_deg",
                None,
                RAD_PER_DEG,
                Domain::closed(-45.0, 45.0),
            )?,
            period_s,
            phase_deg: h.param("phase_deg", Some(0.0), RAD_PER_DEG, Domain::ANY)?,
        });
        h.finish()?;
    }
    Ok(out)
}

/// `[sea]`: harmonics `[[sea.roll]]`, `[[sea.pitch]]`, `[[sea.yaw]]`, `[sea.irregular]`, lever arm.
pub(crate) fn read_sea(root: &Section, step_s: f64) -> Result<Option<SeaConfig>, ConfigError> {
    let Some(s) = root.opt_section("sea")? else {
        return Ok(None);
    };
    let irregular = match s.opt_section("irregular")? {
        None => None,
        Some(i) => {
            let peak_period_s = i.param("peak_period_s", None, 1.0, Domain::POSITIVE)?;
            // The spectrum reaches 3 ω_p: its shortest component has a third of the peak period.
            check_resolved(
                &i,
                "peak_period_s",
                peak_period_s.nominal_si() / 3.0,
                step_s,
            )?;
            let components = i.opt_u64("components")?.unwrap_or(30) as usize;
            if !(4..=500).contains(&components) {
                return Err(i.error(
                    "components",
                    format!("expected 4 to 500 spectral components, got {components}"),
                ));
            }
            let cfg = IrregularSeaConfig {
                roll_significant_amplitude_deg: i.param(
                    "roll_significant_amplitude_deg",
                    Some(0.0),
                    RAD_PER_DEG,
                    Domain::closed(0.0, 45.0),
                )?,
                pitch_significant_amplitude_deg: i.param(
                    "pitch_significant_amplitude_deg",
                    Some(0.0),
                    RAD_PER_DEG,
                    Domain::closed(0.0, 30.0),
                )?,
                peak_period_s,
                components,
            };
            i.finish()?;
            Some(cfg)
        }
    };
    let cfg = SeaConfig {
        lever_arm_forward_m: s.param(
            "lever_arm_forward_m",
            Some(0.0),
            1.0,
            Domain::closed(-500.0, 500.0),
        )?,
        lever_arm_starboard_m: s.param(
            "lever_arm_starboard_m",
            Some(0.0),
            1.0,
            Domain::closed(-100.0, 100.0),
        )?,
        lever_arm_up_m: s.param(
            "lever_arm_up_m",
            Some(0.0),
            1.0,
            Domain::closed(-100.0, 100.0),
        )?,
        roll: read_harmonics(&s, "roll", step_s)?,
        pitch: read_harmonics(&s, "pitch", step_s)?,
        yaw: read_harmonics(&s, "yaw", step_s)?,
        irregular,
    };
    s.finish()?;
    Ok(Some(cfg))
}

/// `[compliance]`: which type-approval criteria to evaluate per run.
pub(crate) fn read_compliance(
    root: &Section,
    grid_output_interval_s: f64,
) -> Result<Option<ComplianceConfig>, ConfigError> {
    let Some(c) = root.opt_section("compliance")? else {
        return Ok(None);
    };
    let opt = |key: &str| -> Result<Option<f64>, ConfigError> {
        match c.opt_f64(key)? {
            Some(v) if v <= 0.0 => Err(c.error(key, format!("expected a limit > 0, got {v}"))),
            v => Ok(v),
        }
    };
    let cfg = ComplianceConfig {
        settle_search_start_h: c.f64_in(
            "settle_search_start_h",
            Some(0.0),
            Domain::NON_NEGATIVE,
        )?,
        settle_band_deg: c.f64_in("settle_band_deg", Some(0.7), Domain::POSITIVE)?,
        settle_reading_interval_min: c.f64_in(
            "settle_reading_interval_min",
            Some(30.0),
            Domain::POSITIVE,
        )?,
        settle_point_readings: c.opt_u64("settle_point_readings")?.unwrap_or(10) as usize,
        settle_point_interval_min: c.f64_in(
            "settle_point_interval_min",
            Some(20.0),
            Domain::POSITIVE,
        )?,
        settle_time_max_h: opt("settle_time_max_h")?,
        settle_point_error_max_deg_sec_lat: opt("settle_point_error_max_deg_sec_lat")?,
        settle_point_rms_max_deg_sec_lat: opt("settle_point_rms_max_deg_sec_lat")?,
        dynamic_window_start_h: c.f64_in(
            "dynamic_window_start_h",
            Some(0.0),
            Domain::NON_NEGATIVE,
        )?,
        dynamic_error_max_deg: opt("dynamic_error_max_deg")?,
        dynamic_error_max_deg_sec_lat: opt("dynamic_error_max_deg_sec_lat")?,
    };
    for (key, minutes) in [
        (
            "settle_reading_interval_min",
            cfg.settle_reading_interval_min,
        ),
        ("settle_point_interval_min", cfg.settle_point_interval_min),
    ] {
        let ratio = minutes * 60.0 / grid_output_interval_s;
        if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
            return Err(c.error(key, format!("expected a whole multiple of study.output_interval_s = {grid_output_interval_s} s, got {minutes} min")));
        }
    }
    if cfg.settle_point_readings < 2 {
        return Err(c.error("settle_point_readings", "expected at least 2 readings"));
    }
    c.finish()?;
    Ok(Some(cfg))
}
