//! Config schemas of the vessel's motion and their readers: the voyage (`[vessel]`, its legs
//! and random voyage), the current (`[current]`) and the sea state (`[sea]`).

use crate::config::{ConfigError, Section};
use crate::grid::{check_period_resolved, StudyGrid};
use crate::sampling::{Domain, Param};
use crate::units::*;
use serde::Serialize;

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
pub struct CurrentConfig {
    /// Direction the current sets towards, true.
    pub set_deg: Param,
    /// Current speed.
    pub drift_kn: Param,
}

/// Shortest random leg, s: a leg (at least a tenth of `mean_leg_h`) must last a minute and
/// outlast the largest manoeuvre it starts with.
pub const MIN_RANDOM_LEG_S: f64 = 60.0;
/// Most random legs a run may hold (the voyage is drawn before the run starts, in memory).
pub const MAX_RANDOM_LEGS: f64 = 1e6;

/// Refuses a `mean_leg_h` whose shortest legs (a tenth of the mean) are shorter than a minute
/// or than the largest manoeuvre at the nominal turn rate and acceleration, or that would give
/// a run of `duration_s` more than [`MAX_RANDOM_LEGS`] legs.
fn check_random_legs(
    r: &Section,
    cfg: &RandomVoyageConfig,
    turn_rate_rad_s: f64,
    acceleration_m_s2: f64,
    duration_s: f64,
) -> Result<(), ConfigError> {
    let turn_s = cfg.max_course_change_deg * RAD_PER_DEG / turn_rate_rad_s;
    let speed_s = (cfg.speed_max_kn - cfg.speed_min_kn) * M_S_PER_KN / acceleration_m_s2;
    let shortest_s = MIN_RANDOM_LEG_S.max(turn_s).max(speed_s);
    let min_mean_h = 10.0 * shortest_s.max(duration_s / MAX_RANDOM_LEGS) / S_PER_H;
    let long_enough = cfg.mean_leg_h >= min_mean_h; // false for NaN: refused too
    if !long_enough {
        return Err(r.error(
            "mean_leg_h",
            format!(
                "expected at least {min_mean_h:.4} h, got {}: the shortest random leg (a tenth of the mean) must last {shortest_s:.0} s — a minute, a {:.0}° turn at vessel.turn_rate_deg_s and a {:.1} kn speed change at vessel.acceleration_m_s2 — and a run may have at most {MAX_RANDOM_LEGS:.0} legs",
                cfg.mean_leg_h,
                cfg.max_course_change_deg,
                cfg.speed_max_kn - cfg.speed_min_kn
            ),
        ));
    }
    Ok(())
}

/// Reads `[vessel]` of a study lasting `duration_s`.
pub(crate) fn read_vessel(v: &Section, duration_s: f64) -> Result<VesselConfig, ConfigError> {
    let start_latitude_deg = v.param(
        "start_latitude_deg",
        None,
        RAD_PER_DEG,
        // The same limit the runs apply: a vessel within 2° of a pole fails its run.
        Domain::open(-88.0, 88.0),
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
            check_random_legs(
                &r,
                &cfg,
                turn_rate_deg_s.nominal_si(),
                acceleration_m_s2.nominal_si(),
                duration_s,
            )?;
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

pub(crate) fn read_current(root: &Section) -> Result<CurrentConfig, ConfigError> {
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

fn read_harmonics(
    sea: &Section,
    key: &str,
    grid: &StudyGrid,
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
        check_period_resolved(&h, "period_s", shortest, grid)?;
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
pub(crate) fn read_sea(root: &Section, grid: &StudyGrid) -> Result<Option<SeaConfig>, ConfigError> {
    let Some(s) = root.opt_section("sea")? else {
        return Ok(None);
    };
    let irregular = match s.opt_section("irregular")? {
        None => None,
        Some(i) => {
            let peak_period_s = i.param("peak_period_s", None, 1.0, Domain::POSITIVE)?;
            // The spectrum reaches 3 ω_p: its shortest component has a third of the peak period.
            check_period_resolved(&i, "peak_period_s", peak_period_s.nominal_si() / 3.0, grid)?;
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
        roll: read_harmonics(&s, "roll", grid)?,
        pitch: read_harmonics(&s, "pitch", grid)?,
        yaw: read_harmonics(&s, "yaw", grid)?,
        irregular,
    };
    s.finish()?;
    Ok(Some(cfg))
}
