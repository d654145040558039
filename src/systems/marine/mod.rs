//! One Monte Carlo run of the marine gyrocompass + dead-reckoning system: draw the run's inputs,
//! integrate truth, compass and DR together with RK4, and record the errors on the output grid.

use crate::earth::Earth;
use crate::grid::{StudyGrid, STEPS_PER_SHORTEST_PERIOD};
use crate::models::config::{CompassVariant, DriftConfig, InitialState};
use crate::models::frame::GroundRates;
use crate::models::gyrocompass::{CompassParams, CutoutParams, SwingParams};
use crate::models::sensors::{DriftProcess, SpeedLog};
use crate::record::{MetricId, Role, RunFailure, RunSeries, Unit};
use crate::sampling::{stream_rng, ImpossibleDraw, Param, Sampler};
use crate::simd::lanes::{Angle, LANES};
use crate::trajectory::sea_state::SeaState;
use crate::trajectory::{draw_sea, draw_voyage, ground_motion, VoyageProfile};
use crate::units::*;
use kernel::{eval_with, uses_latitude_input, Eval, Motion, Sensors, StepInputs};

pub mod compliance;
pub mod config;
mod kernel;
mod peaks;
mod system;

pub use config::{read_marine, MarineConfig};
pub use system::{MarineGyrocompass, KIND};

/// How many per-time metrics [`metrics`] names.
const N_METRICS: usize = 4;

/// Per-output-time metrics, in this order in every table: heading error (indicated − true,
/// wrapped), and the DR position error north, east and radial.
pub fn metrics() -> Vec<MetricId> {
    let position = "position_error_nmi";
    vec![
        MetricId::new("heading_error_deg", Unit::Deg, Role::AngleError),
        MetricId::new(
            "position_error_north_nmi",
            Unit::Nmi,
            Role::PositionNorth {
                position: position.into(),
            },
        ),
        MetricId::new(
            "position_error_east_nmi",
            Unit::Nmi,
            Role::PositionEast {
                position: position.into(),
            },
        ),
        MetricId::new(position, Unit::Nmi, Role::Distance),
    ]
}

/// Per-run summary columns of `runs.parquet`, in this order (then the compliance columns).
pub fn summaries(m: &MarineConfig) -> Vec<MetricId> {
    let mut v = vec![
        MetricId::new("heading_error_final_deg", Unit::Deg, Role::AngleError),
        MetricId::new("heading_error_max_abs_deg", Unit::Deg, Role::AngleMagnitude),
        MetricId::new("heading_error_mean_deg", Unit::Deg, Role::AngleError),
        MetricId::new("heading_error_rms_deg", Unit::Deg, Role::AngleMagnitude),
        MetricId::new("position_error_final_nmi", Unit::Nmi, Role::Distance),
        MetricId::new("position_error_max_nmi", Unit::Nmi, Role::Distance),
        MetricId::new("distance_run_nmi", Unit::Nmi, Role::Distance),
        MetricId::new(
            "settle_point_heading_error_t0_deg",
            Unit::Deg,
            Role::AngleError,
        ),
    ];
    if let Some(c) = &m.compliance {
        v.extend(compliance::columns(c));
    }
    v
}

/// Everything fixed for one run once its inputs are drawn (parameters, voyage, sea), SI.
#[derive(Debug, Clone)]
struct DrawnRun {
    earth: Earth,
    compass: CompassParams,
    profile: VoyageProfile,
    current_north_m_s: f64,
    current_east_m_s: f64,
    latitude_input_error_rad: f64,
    /// Ship motion in a seaway (None: calm water).
    sea: Option<SeaState>,
    /// The voyage's breakpoints in (0, duration] ([`VoyageProfile::breakpoints_s`]): every RK4
    /// step of this run ends on each of them.
    breakpoints_s: std::sync::Arc<[f64]>,
}

/// State vector: α, β, s_f, φ, λ, φ_dr, λ_dr, distance over ground, γ, γ̇ (element swing), and
/// the control laws' filters: y of the acceleration compensation's differentiator, y of the
/// cut-out's differentiator, δ_f of the speed-error corrector lag (constant when the law is off).
const N_STATE: usize = 13;

/// Where each component sits in the state vector ([`N_STATE`] of them, in this order).
mod state_index {
    /// α, the element's azimuth off the meridian (rad).
    pub const ALPHA: usize = 0;
    /// β, the spin axis's elevation (rad).
    pub const BETA: usize = 1;
    /// s_f, the level seen through the damper's lag (rad).
    pub const LEVEL_FILTERED: usize = 2;
    /// φ, the true latitude (rad).
    pub const LAT: usize = 3;
    /// λ, the true longitude (rad).
    pub const LON: usize = 4;
    /// φ_dr, the dead-reckoned latitude (rad).
    pub const DR_LAT: usize = 5;
    /// λ_dr, the dead-reckoned longitude (rad).
    pub const DR_LON: usize = 6;
    /// Distance run over ground (m).
    pub const DISTANCE: usize = 7;
    /// γ, the element's swing about its spin axis (rad); the components from here on move
    /// only under the laws that have them.
    pub const SWING: usize = 8;
    /// γ̇ (rad/s).
    pub const SWING_RATE: usize = 9;
    /// y of the acceleration compensation's differentiator (m/s).
    pub const COMP_FILTER: usize = 10;
    /// y of the damping cut-out's differentiator (m/s).
    pub const CUTOUT_FILTER: usize = 11;
    /// δ_f of the speed-error corrector's lag (rad).
    pub const CORRECTION: usize = 12;
}
use state_index::*;
type State = kernel::State<f64>;

impl DrawnRun {
    /// The time-only motion at `t_s`, and until when it stays the same (−∞ in a seaway or a
    /// manoeuvre; see `VoyageProfile::steady_until_s`). `left`: the limit from below at a
    /// breakpoint (a step's last stage there).
    #[inline]
    fn motion_steady(&self, t_s: f64, left: bool, cursor: &mut usize) -> (Motion<f64>, f64) {
        let (hull, steady_until_s) = self.hull_motion(t_s, left, cursor);
        match &self.sea {
            Some(sea) => (hull.with_sea(&sea.at(t_s)), f64::NEG_INFINITY),
            None => (hull, steady_until_s),
        }
    }

    /// The time-only motion at `t_s` in calm water (the hull's and its ground motion with the
    /// current), and until when it stays the same (see [`DrawnRun::motion_steady`]).
    #[inline]
    fn hull_motion(&self, t_s: f64, left: bool, cursor: &mut usize) -> (Motion<f64>, f64) {
        let hull = if left {
            self.profile.at_left(t_s, cursor)
        } else {
            self.profile.at(t_s, cursor)
        };
        let g = ground_motion(&hull, self.current_north_m_s, self.current_east_m_s);
        let steady_until_s = if left {
            // The limit from below at a breakpoint is not the motion that follows it.
            f64::NEG_INFINITY
        } else {
            self.profile.steady_until_s(t_s, *cursor)
        };
        let (v_n, v_e) = (g.v_north_m_s, g.v_east_m_s);
        let motion = Motion {
            speed_m_s: hull.speed_m_s,
            ground: GroundRates::new(&self.earth, v_n, v_e, g.a_north_m_s2, g.a_east_m_s2),
            f_up_m_s2: self.earth.gravity_m_s2,
            true_heading: Angle {
                sin: hull.heading.sin,
                cos: hull.heading.cos,
            },
            heading_rate_rad_s: hull.heading_rate_rad_s,
            v_north_over_r_rad_s: v_n / self.earth.radius_m,
            ground_speed_m_s: (v_n * v_n + v_e * v_e).sqrt(),
        };
        (motion, steady_until_s)
    }

    fn eval(&self, t_s: f64, x: &State, cursor: &mut usize, inputs: &StepInputs<f64>) -> Eval<f64> {
        let (mo, _) = self.motion_steady(t_s, false, cursor);
        eval_with(&self.earth, &self.compass, &mo, x, inputs)
    }

    /// Sets the control laws' filter states of `x` to rest (each equal to what it follows at
    /// t = 0, so a compass that was running shows no derivative) and evaluates there. Without
    /// any control law the filters do not feed back and this is one plain evaluation.
    fn eval_filters_at_rest(&self, x: &mut State, inputs: &StepInputs<f64>) -> Eval<f64> {
        let e = self.eval(0.0, x, &mut 0, inputs);
        let p = &self.compass;
        if p.accel_compensation_tau_s.is_none() && p.cutout.is_none() && p.corrector_lag_s.is_none()
        {
            return e;
        }
        x[COMP_FILTER] = e.rates.comp_filter_input_m_s;
        x[CUTOUT_FILTER] = e.rates.cutout_filter_input_m_s;
        x[CORRECTION] = e.rates.correction_rad;
        self.eval(0.0, x, &mut 0, inputs)
    }

    /// Settle point of the compass for the vessel state at t = 0: Newton on
    /// (α̇, β̇, s − s_f) = 0 with a central-difference Jacobian (nalgebra LU).
    fn settle_point(&self, x0: &State, inputs: &StepInputs<f64>) -> Result<[f64; 3], String> {
        let residual = |c: &[f64; 3]| -> nalgebra::Vector3<f64> {
            let mut x = *x0;
            x[..3].copy_from_slice(c);
            let e = self.eval_filters_at_rest(&mut x, inputs);
            nalgebra::Vector3::new(
                e.rates.alpha_dot,
                e.rates.beta_dot,
                e.rates.level_rad - c[2],
            )
        };
        let mut c = [0.0; 3];
        for _ in 0..50 {
            let r = residual(&c);
            let mut jac = nalgebra::Matrix3::zeros();
            for j in 0..3 {
                let h = 1e-7;
                let (mut cp, mut cm) = (c, c);
                cp[j] += h;
                cm[j] -= h;
                jac.set_column(j, &((residual(&cp) - residual(&cm)) / (2.0 * h)));
            }
            let step = jac
                .lu()
                .solve(&r)
                .ok_or("settle point: singular Jacobian")?;
            for j in 0..3 {
                c[j] -= step[j];
            }
            if step.amax() < 1e-14 {
                return Ok(c);
            }
        }
        Err("settle point: Newton iteration did not converge".into())
    }
}

/// A gyro drift process with this run's parameters, its noise from the stream `stream_key`,
/// drawn every `interval_s` (the study's noise interval).
pub(crate) fn draw_drift(
    d: &DriftConfig,
    stream_key: &str,
    interval_s: f64,
    sampler: &mut Sampler,
) -> Result<DriftProcess, RunFailure> {
    Ok(DriftProcess::new(
        sampler.draw(&d.bias_deg_h)?,
        sampler.draw(&d.random_walk_deg_h_sqrt_h)?,
        sampler.draw(&d.markov_std_deg_h)?,
        sampler.draw(&d.markov_tau_h)?,
        interval_s,
        stream_rng(sampler.study_seed(), stream_key, sampler.run()),
    ))
}

/// Everything a run needs, drawn; a draw that fails becomes the run's failure.
#[derive(Clone)]
struct RunSetup {
    system: DrawnRun,
    x0: State,
    drift_alpha: DriftProcess,
    drift_beta: DriftProcess,
    log: SpeedLog,
    settled: bool,
    alpha0_rad: f64,
    beta0_rad: f64,
}

impl RunSetup {
    /// True when none of the run's sensor processes moves from step to step (drift biases and
    /// a log without noise): the kernel then reads their values once.
    fn sensors_steady(&self) -> bool {
        self.drift_alpha.is_steady() && self.drift_beta.is_steady() && self.log.is_steady()
    }
}

fn draw_setup(
    grid: &StudyGrid,
    m: &MarineConfig,
    sampler: &mut Sampler,
) -> Result<RunSetup, RunFailure> {
    let c = &m.compass;
    let opt = |p: &Option<Param>, s: &mut Sampler| -> Result<f64, ImpossibleDraw> {
        p.as_ref()
            .map(|p| s.draw(p))
            .transpose()
            .map(|v| v.unwrap_or(0.0))
    };
    let compass = CompassParams {
        variant: c.variant,
        spin_momentum_n_m_s: sampler.draw(&c.spin_momentum_n_m_s)?,
        pendulosity_n_m: opt(&c.pendulosity_n_m, sampler)?,
        horizontal_damping_n_m_s: opt(&c.horizontal_damping_n_m_s, sampler)?,
        damping_lag_s: opt(&c.damping_lag_s, sampler)?,
        vertical_damping_n_m: opt(&c.vertical_damping_n_m, sampler)?,
        horizontal_gain_n_m: c
            .horizontal_gain_n_m
            .as_ref()
            .map(|p| sampler.draw(p))
            .transpose()?,
        vertical_gain_n_m: opt(&c.vertical_gain_n_m, sampler)?,
        speed_error_correction: c.speed_error_correction,
        swing: match (&c.element_swing, c.twin_gyro) {
            // A twin-gyro element is gyroscopically stiff about its spin axis: it cannot swing.
            (Some(_), true) | (None, _) => None,
            (Some(sw), false) => {
                let period_s = sampler.draw(&sw.period_s)?;
                let steps = grid.steps_per_period_min(STEPS_PER_SHORTEST_PERIOD);
                if period_s < steps * grid.step_s {
                    return Err(RunFailure::step_too_long(format!(
                        "sampled compass.element_swing.period_s = {period_s} s needs study.step_s ≤ {} s",
                        period_s / steps
                    )));
                }
                Some(SwingParams {
                    omega_rad_s: std::f64::consts::TAU / period_s,
                    damping_ratio: sampler.draw(&sw.damping_ratio)?,
                })
            }
        },
        accel_compensation_tau_s: c
            .acceleration_compensation
            .as_ref()
            .map(|a| sampler.draw(&a.filter_tau_s))
            .transpose()?,
        cutout: match &c.damping_cutout {
            None => None,
            Some(k) => Some(CutoutParams {
                acceleration_threshold_m_s2: sampler.draw(&k.acceleration_threshold_m_s2)?,
                turn_rate_threshold_rad_s: sampler.draw(&k.turn_rate_threshold_deg_s)?,
                hold_s: sampler.draw(&k.hold_s)?,
                filter_tau_s: sampler.draw(&k.filter_tau_s)?,
            }),
        },
        corrector_lag_s: c
            .speed_error_correction_lag_s
            .as_ref()
            .map(|p| sampler.draw(p))
            .transpose()?,
    };
    let (seed, run) = (sampler.study_seed(), sampler.run());
    let drift_alpha = draw_drift(
        &c.drift_azimuth,
        "process.drift_azimuth",
        grid.noise_interval_s,
        sampler,
    )?;
    let drift_beta = draw_drift(
        &c.drift_tilt,
        "process.drift_tilt",
        grid.noise_interval_s,
        sampler,
    )?;
    let alpha0_rad = sampler.draw(&c.alpha0_deg)?;
    let beta0_rad = sampler.draw(&c.beta0_arcmin)?;
    let latitude_input_error_rad = sampler.draw(&c.latitude_input_error_deg)?;

    let l = &m.log;
    let log = SpeedLog::new(
        sampler.draw(&l.scale_factor_pct)?,
        sampler.draw(&l.bias_kn)?,
        sampler.draw(&l.noise_std_kn)?,
        sampler.draw(&l.noise_tau_s)?,
        grid.noise_interval_s,
        stream_rng(seed, "process.log_noise", run),
    );
    let voyage = draw_voyage(&m.vessel, &m.current, grid.duration_s, sampler)?;
    let (lat0, lon0) = (voyage.start_latitude_rad, voyage.start_longitude_rad);
    let sea = m
        .sea
        .as_ref()
        .map(|cfg| draw_sea(cfg, sampler))
        .transpose()?;
    if let Some(shortest) = sea.as_ref().and_then(|s| s.shortest_period_s()) {
        let steps = grid.steps_per_period_min(STEPS_PER_SHORTEST_PERIOD);
        if shortest < steps * grid.step_s {
            return Err(RunFailure::step_too_long(format!(
                "sampled sea motion has a {shortest:.2} s period; study.step_s must be ≤ {:.4} s",
                shortest / steps
            )));
        }
    }
    check_step_resolves_period(&compass, grid, lat0)?;
    let system = DrawnRun {
        earth: grid.earth,
        compass,
        breakpoints_s: voyage.profile.breakpoints_s(grid.duration_s).into(),
        profile: voyage.profile,
        current_north_m_s: voyage.current_north_m_s,
        current_east_m_s: voyage.current_east_m_s,
        latitude_input_error_rad,
        sea,
    };
    let x0 = [
        alpha0_rad, beta0_rad, 0.0, lat0, lon0, lat0, lon0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    Ok(RunSetup {
        system,
        x0,
        drift_alpha,
        drift_beta,
        log,
        settled: c.initial_state == InitialState::Settled,
        alpha0_rad,
        beta0_rad,
    })
}

/// One run of the marine system: draw, integrate, record.
pub fn simulate(
    grid: &StudyGrid,
    m: &MarineConfig,
    sampler: &mut Sampler,
) -> Result<RunSeries, RunFailure> {
    let mut setup = draw_setup(grid, m, sampler)?;
    let (x0, settle_t0) = prepare(m, &setup)?;
    kernel::integrate_one(grid, m, &mut setup, &x0, settle_t0)
}

/// The kernel's floating-point operations over one run drawn from `sampler` and the run's
/// outcome (the same as [`simulate`]'s), or why the run did not reach the kernel.
pub fn count_flops(
    grid: &StudyGrid,
    m: &MarineConfig,
    sampler: &mut Sampler,
) -> Result<
    (
        crate::simd::flop_count::FlopCounts,
        Result<RunSeries, RunFailure>,
    ),
    RunFailure,
> {
    let mut setup = draw_setup(grid, m, sampler)?;
    let (x0, settle_t0) = prepare(m, &setup)?;
    Ok(kernel::count_flops(grid, m, &mut setup, &x0, settle_t0))
}

/// Runs of the marine system stepped together in blocks of [`LANES`] (the last filled with
/// copies of a live run, whose results are dropped): each run draws from its own streams in
/// the order [`simulate`] does, and each gets the bits it gets alone.
pub fn simulate_block(
    grid: &StudyGrid,
    m: &MarineConfig,
    samplers: &mut [Sampler],
) -> Vec<Result<RunSeries, RunFailure>> {
    let mut out = Vec::with_capacity(samplers.len());
    for group in samplers.chunks_mut(LANES) {
        // Draw and prepare every run; the ones that fail before integrating are done.
        let mut ready: Vec<(usize, RunSetup, State, f64)> = Vec::with_capacity(LANES);
        let mut results: Vec<Option<Result<RunSeries, RunFailure>>> =
            (0..group.len()).map(|_| None).collect();
        for (i, sampler) in group.iter_mut().enumerate() {
            match draw_setup(grid, m, sampler).and_then(|s| prepare(m, &s).map(|p| (s, p))) {
                Ok((s, (x0, settle))) => ready.push((i, s, x0, settle)),
                Err(e) => results[i] = Some(Err(e)),
            }
        }
        if !ready.is_empty() {
            let live = ready.len();
            let (mut setups, mut x0s, mut settles) = (Vec::new(), Vec::new(), Vec::new());
            for k in 0..LANES {
                let (_, s, x0, settle) = &ready[k.min(live - 1)];
                setups.push(s.clone());
                x0s.push(*x0);
                settles.push(*settle);
            }
            let block = kernel::integrate_lanes(grid, m, &mut setups, &x0s, &settles);
            for ((i, ..), r) in ready.iter().zip(block) {
                results[*i] = Some(r);
            }
        }
        out.extend(
            results
                .into_iter()
                .map(|r| r.expect("every run has an outcome")),
        );
    }
    out
}

/// The run's initial state (settled or switched on as configured, the control laws' filters
/// at rest) and the heading error of its t = 0 settle point.
fn prepare(m: &MarineConfig, setup: &RunSetup) -> Result<(State, f64), RunFailure> {
    let RunSetup {
        system,
        x0,
        drift_alpha,
        drift_beta,
        log,
        settled,
        alpha0_rad,
        beta0_rad,
    } = setup;
    let mut x0 = *x0;
    // The settle point at t = 0 with the drift biases a running compass would have (its
    // random parts are not known to have been anywhere in particular, so they are left out).
    let lat_err = uses_latitude_input(&system.compass).then_some(system.latitude_input_error_rad);
    let bias_inputs = StepInputs::new(
        &x0,
        Sensors {
            drift_alpha_rad_s: drift_alpha.bias_rad_s(),
            drift_beta_rad_s: drift_beta.bias_rad_s(),
            log_gain: log.gain(),
            log_bias_m_s: log.bias_m_s(),
            log_noise_m_s: log.noise_m_s(),
        },
        lat_err,
    );
    let settle0 = system.settle_point(&x0, &bias_inputs);
    // Heading error the compass would show at its t = 0 settle point: the design number of a
    // settle-point spec for the start condition.
    let settle_point_heading_error_t0_deg = match &settle0 {
        Ok(c) => {
            let mut xs = x0;
            xs[..3].copy_from_slice(c);
            system
                .eval_filters_at_rest(&mut xs, &bias_inputs)
                .heading_error_deg()
        }
        Err(_) => f64::NAN,
    };
    if *settled {
        let c = settle0.map_err(RunFailure::no_measurement)?;
        x0[ALPHA] = c[0] + alpha0_rad;
        x0[BETA] = c[1] + beta0_rad;
        x0[LEVEL_FILTERED] = c[2];
    } else if m.compass.variant == CompassVariant::HorizontalDamping {
        // The damper starts at rest with the element.
        let e = system.eval(0.0, &x0, &mut 0, &bias_inputs);
        x0[LEVEL_FILTERED] = e.rates.level_rad;
    }
    // The control laws' filters start at rest (a no-op without them).
    system.eval_filters_at_rest(&mut x0, &bias_inputs);
    Ok((x0, settle_point_heading_error_t0_deg))
}

/// RK4 needs ω_n Δt ≪ 1 to be accurate (and < 2.8 to be stable). A run whose sampled H, K make
/// the step too coarse for its natural period fails with that reason instead of giving
/// numbers that look like a compass but are integration error.
fn check_step_resolves_period(
    p: &CompassParams,
    grid: &StudyGrid,
    lat_rad: f64,
) -> Result<(), RunFailure> {
    let (earth, step_s) = (&grid.earth, grid.step_s);
    let steps = grid.steps_per_period_min(50.0);
    let k = match p.variant {
        CompassVariant::Electric => p
            .horizontal_gain_n_m
            .unwrap_or_else(|| earth.schuler_pendulosity_n_m(p.spin_momentum_n_m_s, lat_rad)),
        _ => p.pendulosity_n_m,
    };
    let probe = CompassParams {
        pendulosity_n_m: k,
        ..*p
    };
    let period_s = probe.undamped_period_s(earth, lat_rad);
    if step_s * steps > period_s {
        return Err(RunFailure::step_too_long(format!(
            "natural period {period_s:.1} s (from the sampled H and K) needs study.step_s ≤ {:.2} s, got {step_s} s",
            period_s / steps
        )));
    }
    Ok(())
}

/// Rejects states that are not finite or have left the model's domain.
fn check_state(x: &State, t_s: f64) -> Result<(), RunFailure> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        const NAMES: [&str; N_STATE] = [
            "alpha",
            "beta",
            "level_filtered",
            "latitude",
            "longitude",
            "dr_latitude",
            "dr_longitude",
            "distance",
            "swing",
            "swing_rate",
            "acceleration_compensation_filter",
            "damping_cutout_filter",
            "speed_correction_filtered",
        ];
        return Err(RunFailure::non_finite(format!(
            "state `{}` became non-finite at t = {t_s} s",
            NAMES[i]
        )));
    }
    if x[SWING].abs() > 60.0 * RAD_PER_DEG {
        return Err(RunFailure::domain_left(format!(
            "element swing γ = {:.1}° exceeds 60° at t = {t_s} s",
            x[SWING] / RAD_PER_DEG
        )));
    }
    if x[BETA].abs() > 80.0 * RAD_PER_DEG {
        return Err(RunFailure::domain_left(format!(
            "spin-axis tilt beta = {:.1}° exceeds 80° at t = {t_s} s (compass toppled)",
            x[BETA] / RAD_PER_DEG
        )));
    }
    if x[LAT].abs() > 88.0 * RAD_PER_DEG || x[DR_LAT].abs() > 88.0 * RAD_PER_DEG {
        return Err(RunFailure::domain_left(format!(
            "vessel or DR position within 2° of a pole at t = {t_s} s"
        )));
    }
    Ok(())
}

/// `step_max_abs_heading_error_deg`: the largest |heading error| at the step starts from the
/// settling window on (the solution between output times: a peak between two outputs counts).
fn summarise(
    grid: &StudyGrid,
    metrics: &[Vec<f64>],
    step_max_abs_heading_error_deg: f64,
    distance_nmi: f64,
    settle_point_heading_error_t0_deg: f64,
) -> Vec<f64> {
    let first = (grid.settling_window_s / grid.output_interval_s).ceil() as usize;
    let settled = &metrics[0][first.min(metrics[0].len() - 1)..];
    let n = settled.len() as f64;
    let mean = settled.iter().sum::<f64>() / n;
    let rms = (settled.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    let max_abs = settled
        .iter()
        .fold(step_max_abs_heading_error_deg, |m, v| m.max(v.abs()));
    let pos_max = metrics[3].iter().cloned().fold(0.0_f64, f64::max);
    vec![
        *metrics[0].last().expect("at least one output"),
        max_abs,
        mean,
        rms,
        *metrics[3].last().expect("at least one output"),
        pos_max,
        distance_nmi,
        settle_point_heading_error_t0_deg,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_and_runaway_states_are_rejected_with_their_reason() {
        let good = [
            0.0, 0.01, 0.0, 0.7, 0.1, 0.7, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        assert!(check_state(&good, 1.0).is_ok());
        let mut nan = good;
        nan[ALPHA] = f64::NAN;
        assert!(check_state(&nan, 5.0)
            .unwrap_err()
            .detail
            .contains("`alpha` became non-finite at t = 5 s"));
        let mut toppled = good;
        toppled[BETA] = 1.5;
        let e = check_state(&toppled, 5.0).unwrap_err();
        assert!(e.detail.contains("toppled") && e.kind == crate::record::FailureKind::DomainLeft);
        let mut pole = good;
        pole[LAT] = 1.56;
        assert!(check_state(&pole, 5.0).unwrap_err().detail.contains("pole"));
    }
}
