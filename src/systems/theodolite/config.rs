//! `[theodolite]` and `[observation]` of a `gyro_theodolite` study → validated config. Every
//! numeric key with a unit is a [`Param`] (a number or a distribution); keys a model or
//! method does not use are errors, as are unknown keys. The nominal instrument must be
//! resolvable by the study's time grid (50 steps per swing period, enough swings in the
//! duration), else the error names the key to change.

use super::dynamics::{Equations, Gyro};
use super::observation::{Method, SetLayout, TransitFormula};
use crate::config::ConfigError;
use crate::config::Section;
use crate::grid::StudyGrid;
use crate::sampling::{Domain, Param};
use crate::units::{RAD_PER_ARCMIN, RAD_PER_DEG};
use serde::Serialize;

/// Radians per arcsecond.
pub const RAD_PER_ARCSEC: f64 = RAD_PER_ARCMIN / 60.0;

/// RK4 needs the swing resolved: at least this many steps per period.
pub const STEPS_PER_PERIOD_MIN: f64 = 50.0;

/// Which torques act (Wang 1986 sections 2, 3, 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// Gravity torque only, Wang (2.6).
    Gravity,
    /// Gravity and tape torsion, Wang (3.1).
    Torsion,
    /// Gravity, tape torsion and air damping, Wang (4.3).
    Damped,
}

impl Model {
    pub const NAMES: [&'static str; 3] = ["gravity", "torsion", "damped"];
    const ALL: [Model; 3] = [Model::Gravity, Model::Torsion, Model::Damped];
}

/// `[theodolite]`: the instrument at its site and how it is released.
#[derive(Debug, Clone, Serialize)]
pub struct InstrumentConfig {
    pub model: Model,
    pub equations: Equations,
    /// H (N·m·s).
    pub spin_momentum_n_m_s: Param,
    /// P·a: weight × depth of the centre of gravity below the suspension point (N·m).
    pub pendulous_moment_n_m: Param,
    /// D_B (torsion, damped).
    pub tape_torsion_n_m_rad: Option<Param>,
    /// n (damped).
    pub air_damping_n_m_s_rad: Option<Param>,
    /// A₀, azimuth of the tape's untwisted position, east of north (torsion, damped).
    pub tape_zero_arcmin: Option<Param>,
    pub latitude_deg: Param,
    /// α at release, east of north.
    pub release_offset_deg: Param,
    /// β at release minus the equilibrium tilt β* of (2.9); 0 releases the swing at rest.
    pub release_tilt_arcsec: Param,
}

/// `[observation]`: how north is read off the swing, and the observer's errors.
#[derive(Debug, Clone, Serialize)]
pub struct ObservationConfig {
    pub method: Method,
    pub sets: usize,
    pub set_layout: SetLayout,
    /// Transit method only.
    pub transit_formula: Option<TransitFormula>,
    /// σ of each scale reading of a turning point (normal, independent).
    pub reading_error_arcsec: Param,
    /// σ of each timed transit (transit).
    pub timing_error_s: Option<Param>,
    /// Azimuth of the scale zero, east of north (transit).
    pub scale_zero_arcmin: Option<Param>,
    /// Relative error of the observer's λ (torsion, damped); 0: λ known exactly.
    pub lambda_error_pct: Option<Param>,
    /// Error of the observer's tape-zero determination (torsion, damped).
    pub tape_zero_error_arcsec: Option<Param>,
    /// Error of the instrument (calibration) constant the observer applies; adds to the result.
    pub calibration_error_arcsec: Param,
}

impl ObservationConfig {
    /// Turning points (reversal) or transits (transit) the observation needs.
    pub fn events(&self) -> usize {
        self.set_layout.events(self.sets)
    }

    /// Turning points read: all of them (reversal), one between each pair of transits.
    pub fn readings(&self) -> usize {
        match self.method {
            Method::Reversal => self.events(),
            Method::Transit => self.events() - 1,
        }
    }
}

/// `key` as a parameter when `used`, an error naming it when present but unused.
fn used_param(
    s: &Section,
    key: &str,
    used: bool,
    why: &str,
    default: Option<f64>,
    to_si: f64,
    domain: Domain,
) -> Result<Option<Param>, ConfigError> {
    if used {
        Ok(Some(s.param(key, default, to_si, domain)?))
    } else if s.has(key) {
        Err(s.error(key, format!("not used {why}; remove it")))
    } else {
        Ok(None)
    }
}

fn read_instrument(t: &Section) -> Result<InstrumentConfig, ConfigError> {
    let model = Model::ALL[t.choice("model", &Model::NAMES, None)?];
    let equations = [Equations::Full, Equations::Linear]
        [t.choice("equations", &["full", "linear"], Some(0))?];
    let why = format!("by model \"{}\"", Model::NAMES[model as usize]);
    let torsion = model != Model::Gravity;
    let out = InstrumentConfig {
        model,
        equations,
        spin_momentum_n_m_s: t.param("spin_momentum_n_m_s", None, 1.0, Domain::POSITIVE)?,
        pendulous_moment_n_m: t.param("pendulous_moment_n_m", None, 1.0, Domain::POSITIVE)?,
        tape_torsion_n_m_rad: used_param(
            t,
            "tape_torsion_n_m_rad",
            torsion,
            &why,
            None,
            1.0,
            Domain::NON_NEGATIVE,
        )?,
        air_damping_n_m_s_rad: used_param(
            t,
            "air_damping_n_m_s_rad",
            model == Model::Damped,
            &why,
            None,
            1.0,
            Domain::NON_NEGATIVE,
        )?,
        tape_zero_arcmin: used_param(
            t,
            "tape_zero_arcmin",
            torsion,
            &why,
            Some(0.0),
            RAD_PER_ARCMIN,
            Domain::open(-600.0, 600.0),
        )?,
        latitude_deg: t.param("latitude_deg", None, RAD_PER_DEG, Domain::open(-89.0, 89.0))?,
        release_offset_deg: t.param(
            "release_offset_deg",
            None,
            RAD_PER_DEG,
            Domain::open(-90.0, 90.0),
        )?,
        release_tilt_arcsec: t.param(
            "release_tilt_arcsec",
            Some(0.0),
            RAD_PER_ARCSEC,
            Domain::open(-3600.0, 3600.0),
        )?,
    };
    t.finish()?;
    Ok(out)
}

fn read_observation(o: &Section, model: Model) -> Result<ObservationConfig, ConfigError> {
    let method = [Method::Reversal, Method::Transit]
        [o.choice("method", &["reversal", "transit"], Some(0))?];
    let sets = o.opt_u64("sets")?.unwrap_or(3);
    if !(1..=100).contains(&sets) {
        return Err(o.error("sets", format!("expected 1 to 100 sets, got {sets}")));
    }
    let set_layout = [SetLayout::Overlapping, SetLayout::Disjoint]
        [o.choice("set_layout", &["overlapping", "disjoint"], Some(0))?];
    let transit = method == Method::Transit;
    let transit_formula = if transit {
        Some(
            [TransitFormula::Sine, TransitFormula::Linear]
                [o.choice("transit_formula", &["sine", "linear"], Some(0))?],
        )
    } else if o.has("transit_formula") {
        return Err(o.error(
            "transit_formula",
            "not used by method \"reversal\"; remove it",
        ));
    } else {
        None
    };
    let by_method = "by method \"reversal\"";
    let by_model = "by model \"gravity\" (no tape torsion to correct)";
    let torsion = model != Model::Gravity;
    let out = ObservationConfig {
        method,
        sets: sets as usize,
        set_layout,
        transit_formula,
        reading_error_arcsec: o.param(
            "reading_error_arcsec",
            Some(0.0),
            RAD_PER_ARCSEC,
            Domain::NON_NEGATIVE,
        )?,
        timing_error_s: used_param(
            o,
            "timing_error_s",
            transit,
            by_method,
            Some(0.0),
            1.0,
            Domain::NON_NEGATIVE,
        )?,
        scale_zero_arcmin: used_param(
            o,
            "scale_zero_arcmin",
            transit,
            by_method,
            Some(0.0),
            RAD_PER_ARCMIN,
            Domain::open(-600.0, 600.0),
        )?,
        lambda_error_pct: used_param(
            o,
            "lambda_error_pct",
            torsion,
            by_model,
            Some(0.0),
            0.01,
            Domain::open(-100.0, 100.0),
        )?,
        tape_zero_error_arcsec: used_param(
            o,
            "tape_zero_error_arcsec",
            torsion,
            by_model,
            Some(0.0),
            RAD_PER_ARCSEC,
            Domain::ANY,
        )?,
        calibration_error_arcsec: o.param(
            "calibration_error_arcsec",
            Some(0.0),
            RAD_PER_ARCSEC,
            Domain::ANY,
        )?,
    };
    o.finish()?;
    Ok(out)
}

/// The instrument with every parameter at its nominal value.
pub fn nominal_gyro(t: &InstrumentConfig, earth_rate_rad_s: f64) -> Gyro {
    let nominal = |p: &Option<Param>| p.as_ref().map_or(0.0, Param::nominal_si);
    Gyro::new(
        t.spin_momentum_n_m_s.nominal_si(),
        t.pendulous_moment_n_m.nominal_si(),
        nominal(&t.tape_torsion_n_m_rad),
        nominal(&t.air_damping_n_m_s_rad),
        nominal(&t.tape_zero_arcmin),
        earth_rate_rad_s,
        t.latitude_deg.nominal_si(),
    )
}

/// The nominal instrument must be observable on the study's grid.
fn check_nominal(
    root: &Section,
    t: &InstrumentConfig,
    o: &ObservationConfig,
    grid: &StudyGrid,
    earth_rate_rad_s: f64,
) -> Result<(), ConfigError> {
    let g = nominal_gyro(t, earth_rate_rad_s);
    let swing = g.linear_swing();
    if !swing.damped_rad_s.is_finite() {
        return Err(root.error(
            "theodolite.air_damping_n_m_s_rad",
            "the nominal instrument is overdamped (no swing to observe): expected n/H small against 2√((ωc + D_B/H)(ωc + Pa/H))/(2ωc + D_B/H + Pa/H)",
        ));
    }
    let period_s = swing.period_s();
    let steps = grid.steps_per_period_min(STEPS_PER_PERIOD_MIN);
    if grid.step_s * steps > period_s {
        return Err(root.error(
            "study.step_s",
            format!(
                "the nominal swing period {period_s:.1} s (from theodolite.*) needs study.step_s ≤ {:.2} s ({steps} steps per period), got {} s",
                period_s / steps,
                grid.step_s
            ),
        ));
    }
    // Turning points and transits come every T/2; up to half a period may pass before the first.
    let events = o.events();
    let needed_s = (events as f64 + 1.0) * 0.5 * period_s;
    let what = match o.method {
        Method::Reversal => "reversal points",
        Method::Transit => "transits",
    };
    if grid.duration_s < needed_s {
        return Err(root.error(
            "study.duration_h",
            format!(
                "{events} {what} of a swing with nominal period {:.2} min need about {:.3} h; got {} h",
                period_s / 60.0,
                needed_s / 3600.0,
                grid.duration_s / 3600.0
            ),
        ));
    }
    if let Some(zero) = &o.scale_zero_arcmin {
        let alpha0 = t.release_offset_deg.nominal_si();
        let beta0 = swing.beta_star_rad + t.release_tilt_arcsec.nominal_si();
        let amplitude =
            swing.release_amplitude_rad(&g, alpha0, beta0) * (-swing.mu_per_s * needed_s).exp();
        let offset = (zero.nominal_si() - swing.alpha_star_rad).abs();
        if offset >= amplitude {
            return Err(root.error(
                "observation.scale_zero_arcmin",
                format!(
                    "the scale zero is {:.2}′ from the centre of swing but the nominal swing is only {:.2}′ wide there: the mark would not cross it {events} times",
                    offset / RAD_PER_ARCMIN,
                    amplitude / RAD_PER_ARCMIN
                ),
            ));
        }
    }
    Ok(())
}

/// Reads `[theodolite]` and `[observation]` (`[study] system = "gyro_theodolite"`).
pub fn read_config(
    root: &Section,
    grid: &StudyGrid,
) -> Result<super::TheodoliteConfig, ConfigError> {
    let t = root.opt_section("theodolite")?.ok_or_else(|| {
        root.error(
            "theodolite",
            "missing section; system \"gyro_theodolite\" needs [theodolite]",
        )
    })?;
    let theodolite = read_instrument(&t)?;
    let empty = toml::Table::new();
    let o = root.section_or_empty("observation", &empty)?;
    let observation = read_observation(&o, theodolite.model)?;
    check_nominal(root, &theodolite, &observation, grid, grid.earth.rate_rad_s)?;
    Ok(super::TheodoliteConfig {
        theodolite,
        observation,
    })
}
