//! One Monte Carlo run of the marine gyrocompass + dead-reckoning system: draw the run's inputs,
//! integrate truth, compass and DR together with RK4, and record the errors on the output grid.

use crate::earth::{frame_motion, Earth};
use crate::grid::{StudyGrid, STEPS_PER_SHORTEST_PERIOD};
use crate::integrate::rk4_step;
use crate::models::config::{CompassVariant, DriftConfig, InitialState};
use crate::models::dead_reckoning::dr_rates;
use crate::models::gyrocompass::{
    compass_rates, CompassInputs, CompassParams, CompassRates, CompassState, CutoutParams,
    CutoutSwitch, SwingParams,
};
use crate::models::sensors::{DriftProcess, SpeedLog};
use crate::record::{MetricId, Role, RunFailure, RunSeries, Unit};
use crate::sampling::{stream_rng, ImpossibleDraw, Param, Sampler};
use crate::trajectory::sea_state::SeaState;
use crate::trajectory::{draw_sea, draw_voyage, ground_motion, VoyageProfile};
use crate::units::*;

pub mod compliance;
pub mod config;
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

/// Everything fixed for one run, SI.
struct RunSystem {
    earth: Earth,
    compass: CompassParams,
    profile: VoyageProfile,
    current_north_m_s: f64,
    current_east_m_s: f64,
    latitude_input_error_rad: f64,
    /// Ship motion in a seaway (None: calm water).
    sea: Option<SeaState>,
}

/// State vector: α, β, s_f, φ, λ, φ_dr, λ_dr, distance over ground, γ, γ̇ (element swing), and
/// the control laws' filters: y of the acceleration compensation's differentiator, y of the
/// cut-out's differentiator, δ_f of the speed-error corrector lag (constant when the law is off).
const N_STATE: usize = 13;
type State = [f64; N_STATE];

/// Sensor values held over one step, and the latitudes' sin/cos at the step's start (the
/// stages expand about them with [`sin_cos_near`], exact to rounding).
#[derive(Clone, Copy)]
struct StepInputs<'a> {
    drift_alpha_rad_s: f64,
    drift_beta_rad_s: f64,
    log: &'a SpeedLog,
    lat0_rad: f64,
    lat0: Dir,
    lat_input0: Dir,
    dr_lat0_rad: f64,
    dr_lat0: Dir,
    alpha0_rad: f64,
    alpha0: Dir,
    beta0_rad: f64,
    beta0: Dir,
    /// The damping cut-out's switch, decided at the step's start and held over it.
    damping_cut_out: bool,
}

impl<'a> StepInputs<'a> {
    fn new(
        x: &State,
        drift_alpha_rad_s: f64,
        drift_beta_rad_s: f64,
        log: &'a SpeedLog,
        latitude_input_error_rad: Option<f64>,
    ) -> Self {
        StepInputs {
            drift_alpha_rad_s,
            drift_beta_rad_s,
            log,
            lat0_rad: x[3],
            lat0: Dir::of(x[3]),
            // Only the electric variant and the speed-error corrector read the latitude input;
            // without them its sin/cos is never used and is not computed.
            lat_input0: match latitude_input_error_rad {
                Some(e) => Dir::of(x[3] + e),
                None => Dir {
                    sin: f64::NAN,
                    cos: f64::NAN,
                },
            },
            dr_lat0_rad: x[5],
            dr_lat0: Dir::of(x[5]),
            alpha0_rad: x[0],
            alpha0: Dir::of(x[0]),
            beta0_rad: x[1],
            beta0: Dir::of(x[1]),
            damping_cut_out: false,
        }
    }
}

struct Eval {
    dx: State,
    rates: CompassRates,
    true_heading: Dir,
}

impl Eval {
    /// Indicated − true heading, wrapped to (−180°, 180°].
    fn heading_error_deg(&self) -> f64 {
        self.rates
            .indicated_heading
            .minus(self.true_heading)
            .angle_rad()
            / RAD_PER_DEG
    }
}

/// What depends on time only (not on the state or on the sensors' per-step noise): the hull's
/// motion, its ground motion with the current, and the seaway's accelerations and yaw. RK4's
/// second and third stages share their time, so [`MotionCache`] computes it once for both.
#[derive(Clone, Copy)]
struct Motion {
    speed_m_s: f64,
    v_north_m_s: f64,
    v_east_m_s: f64,
    a_north_m_s2: f64,
    a_east_m_s2: f64,
    f_up_m_s2: f64,
    true_heading: Dir,
}

/// The last [`Motion`] computed and its time: the same time gives the same motion, bit for bit.
struct MotionCache {
    t_s: f64,
    motion: Option<Motion>,
}

impl MotionCache {
    fn new() -> Self {
        MotionCache {
            t_s: f64::NAN,
            motion: None,
        }
    }

    #[inline]
    fn at(&mut self, sys: &RunSystem, t_s: f64, cursor: &mut usize) -> Motion {
        match self.motion {
            Some(m) if t_s == self.t_s => m,
            _ => {
                let m = sys.motion(t_s, cursor);
                self.t_s = t_s;
                self.motion = Some(m);
                m
            }
        }
    }
}

impl RunSystem {
    #[inline]
    fn motion(&self, t_s: f64, cursor: &mut usize) -> Motion {
        let hull = self.profile.at(t_s, cursor);
        let g = ground_motion(&hull, self.current_north_m_s, self.current_east_m_s);
        // A seaway adds the lever-arm acceleration (resolved from the course frame into north
        // and east through the course) and yaws the hull about its course.
        let (mut a_north, mut a_east, mut f_up, mut true_heading) = (
            g.a_north_m_s2,
            g.a_east_m_s2,
            self.earth.gravity_m_s2,
            hull.heading,
        );
        if let Some(sea) = &self.sea {
            let m = sea.at(t_s);
            let c = hull.heading;
            a_north += m.accel_forward_m_s2 * c.cos - m.accel_starboard_m_s2 * c.sin;
            a_east += m.accel_forward_m_s2 * c.sin + m.accel_starboard_m_s2 * c.cos;
            f_up -= m.accel_down_m_s2;
            true_heading = Dir::of(hull.heading_rad + m.yaw_rad);
        }
        Motion {
            speed_m_s: hull.speed_m_s,
            v_north_m_s: g.v_north_m_s,
            v_east_m_s: g.v_east_m_s,
            a_north_m_s2: a_north,
            a_east_m_s2: a_east,
            f_up_m_s2: f_up,
            true_heading,
        }
    }

    #[inline]
    fn eval(&self, t_s: f64, x: &State, cursor: &mut usize, inputs: StepInputs) -> Eval {
        self.eval_with(&self.motion(t_s, cursor), x, inputs)
    }

    #[inline]
    fn eval_with(&self, mo: &Motion, x: &State, inputs: StepInputs) -> Eval {
        let (a_north, a_east, f_up, true_heading) = (
            mo.a_north_m_s2,
            mo.a_east_m_s2,
            mo.f_up_m_s2,
            mo.true_heading,
        );
        let d_lat = x[3] - inputs.lat0_rad;
        let (sin_lat, cos_lat) = sin_cos_near(inputs.lat0.sin, inputs.lat0.cos, d_lat);
        let frame = frame_motion(
            &self.earth,
            sin_lat,
            cos_lat,
            mo.v_north_m_s,
            mo.v_east_m_s,
            a_north,
            a_east,
        );
        let (sin_lat_in, cos_lat_in) =
            sin_cos_near(inputs.lat_input0.sin, inputs.lat_input0.cos, d_lat);
        let (_, cos_dr_lat) = sin_cos_near(
            inputs.dr_lat0.sin,
            inputs.dr_lat0.cos,
            x[5] - inputs.dr_lat0_rad,
        );
        let log_speed_m_s = inputs.log.reading_m_s(mo.speed_m_s);
        let cin = CompassInputs {
            frame,
            heading: true_heading,
            log_speed_m_s,
            sin_lat_input: sin_lat_in,
            cos_lat_input: cos_lat_in,
            drift_alpha_rad_s: inputs.drift_alpha_rad_s,
            drift_beta_rad_s: inputs.drift_beta_rad_s,
            f_up_m_s2: f_up,
            damping_cut_out: inputs.damping_cut_out,
        };
        let cs = CompassState {
            alpha_rad: x[0],
            beta_rad: x[1],
            level_filtered_rad: x[2],
            swing_rad: x[8],
            swing_rate_rad_s: x[9],
            comp_filter_m_s: x[10],
            cutout_filter_m_s: x[11],
            correction_filtered_rad: x[12],
        };
        let alpha = dir_near(inputs.alpha0_rad, inputs.alpha0, x[0]);
        let beta = dir_near(inputs.beta0_rad, inputs.beta0, x[1]);
        let rates = compass_rates(&self.compass, &self.earth, &cs, alpha, beta, &cin);
        let r = self.earth.radius_m;
        let (dr_lat_dot, dr_lon_dot) =
            dr_rates(r, log_speed_m_s, rates.indicated_heading, cos_dr_lat);
        let dx = [
            rates.alpha_dot,
            rates.beta_dot,
            rates.level_filtered_dot,
            mo.v_north_m_s / r,
            mo.v_east_m_s / (r * cos_lat),
            dr_lat_dot,
            dr_lon_dot,
            (mo.v_north_m_s * mo.v_north_m_s + mo.v_east_m_s * mo.v_east_m_s).sqrt(),
            rates.swing_dot,
            rates.swing_rate_dot,
            rates.comp_filter_dot,
            rates.cutout_filter_dot,
            rates.correction_filtered_dot,
        ];
        Eval {
            dx,
            rates,
            true_heading,
        }
    }

    /// Sets the control laws' filter states of `x` to rest (each equal to what it follows at
    /// t = 0, so a compass that was running shows no derivative) and evaluates there. Without
    /// any control law the filters do not feed back and this is one plain evaluation.
    fn eval_filters_at_rest(&self, x: &mut State, inputs: StepInputs) -> Eval {
        let e = self.eval(0.0, x, &mut 0, inputs);
        let p = &self.compass;
        if p.accel_compensation_tau_s.is_none() && p.cutout.is_none() && p.corrector_lag_s.is_none()
        {
            return e;
        }
        x[10] = e.rates.comp_filter_input_m_s;
        x[11] = e.rates.cutout_filter_input_m_s;
        x[12] = e.rates.correction_rad;
        self.eval(0.0, x, &mut 0, inputs)
    }

    /// Settle point of the compass for the vessel state at t = 0: Newton on
    /// (α̇, β̇, s − s_f) = 0 with a central-difference Jacobian (nalgebra LU).
    fn settle_point(&self, x0: &State, inputs: StepInputs) -> Result<[f64; 3], String> {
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

/// A gyro drift process with this run's parameters, its noise from the stream `stream_key`.
pub(crate) fn draw_drift(
    d: &DriftConfig,
    stream_key: &str,
    step_s: f64,
    sampler: &mut Sampler,
) -> Result<DriftProcess, RunFailure> {
    Ok(DriftProcess::new(
        sampler.draw(&d.bias_deg_h)?,
        sampler.draw(&d.random_walk_deg_h_sqrt_h)?,
        sampler.draw(&d.markov_std_deg_h)?,
        sampler.draw(&d.markov_tau_h)?,
        step_s,
        stream_rng(sampler.study_seed(), stream_key, sampler.run()),
    ))
}

/// Everything a run needs, drawn; a draw that fails becomes the run's failure.
struct RunSetup {
    system: RunSystem,
    x0: State,
    drift_alpha: DriftProcess,
    drift_beta: DriftProcess,
    log: SpeedLog,
    settled: bool,
    alpha0_rad: f64,
    beta0_rad: f64,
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
                if period_s < STEPS_PER_SHORTEST_PERIOD * grid.step_s {
                    return Err(RunFailure::step_too_long(format!(
                        "sampled compass.element_swing.period_s = {period_s} s needs study.step_s ≤ {} s",
                        period_s / STEPS_PER_SHORTEST_PERIOD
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
        grid.step_s,
        sampler,
    )?;
    let drift_beta = draw_drift(&c.drift_tilt, "process.drift_tilt", grid.step_s, sampler)?;
    let alpha0_rad = sampler.draw(&c.alpha0_deg)?;
    let beta0_rad = sampler.draw(&c.beta0_arcmin)?;
    let latitude_input_error_rad = sampler.draw(&c.latitude_input_error_deg)?;

    let l = &m.log;
    let log = SpeedLog::new(
        sampler.draw(&l.scale_factor_pct)?,
        sampler.draw(&l.bias_kn)?,
        sampler.draw(&l.noise_std_kn)?,
        sampler.draw(&l.noise_tau_s)?,
        grid.step_s,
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
        if shortest < STEPS_PER_SHORTEST_PERIOD * grid.step_s {
            return Err(RunFailure::step_too_long(format!(
                "sampled sea motion has a {shortest:.2} s period; study.step_s must be ≤ {:.4} s",
                shortest / STEPS_PER_SHORTEST_PERIOD
            )));
        }
    }
    check_step_resolves_period(&compass, &grid.earth, lat0, grid.step_s)?;
    let system = RunSystem {
        earth: grid.earth,
        compass,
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
    let setup = draw_setup(grid, m, sampler)?;
    integrate_run(grid, m, setup)
}

fn integrate_run(
    grid: &StudyGrid,
    m: &MarineConfig,
    setup: RunSetup,
) -> Result<RunSeries, RunFailure> {
    let RunSetup {
        system,
        mut x0,
        mut drift_alpha,
        mut drift_beta,
        mut log,
        settled,
        alpha0_rad,
        beta0_rad,
    } = setup;
    // The settle point at t = 0 with the drift biases a running compass would have (its
    // random parts are not known to have been anywhere in particular, so they are left out).
    let lat_err = (system.compass.variant == CompassVariant::Electric
        || system.compass.speed_error_correction)
        .then_some(system.latitude_input_error_rad);
    let bias_inputs = StepInputs::new(
        &x0,
        drift_alpha.bias_rad_s(),
        drift_beta.bias_rad_s(),
        &log,
        lat_err,
    );
    let settle0 = system.settle_point(&x0, bias_inputs);
    // Heading error the compass would show at its t = 0 settle point: the design number of a
    // settle-point spec for the start condition.
    let settle_point_heading_error_t0_deg = match &settle0 {
        Ok(c) => {
            let mut xs = x0;
            xs[..3].copy_from_slice(c);
            system
                .eval_filters_at_rest(&mut xs, bias_inputs)
                .heading_error_deg()
        }
        Err(_) => f64::NAN,
    };
    if settled {
        let c = settle0.map_err(RunFailure::no_measurement)?;
        x0[0] = c[0] + alpha0_rad;
        x0[1] = c[1] + beta0_rad;
        x0[2] = c[2];
    } else if m.compass.variant == CompassVariant::HorizontalDamping {
        // The damper starts at rest with the element.
        let e = system.eval(0.0, &x0, &mut 0, bias_inputs);
        x0[2] = e.rates.level_rad;
    }
    // The control laws' filters start at rest (a no-op without them).
    system.eval_filters_at_rest(&mut x0, bias_inputs);

    let n_out = grid.output_count();
    let steps_per_out = grid.steps_per_output();
    let h = grid.step_s;
    let mut metrics: Vec<Vec<f64>> = (0..N_METRICS).map(|_| Vec::with_capacity(n_out)).collect();
    let r_nmi = system.earth.radius_m / M_PER_NMI;
    let mut x = x0;
    let mut cursor = 0usize;
    let mut cache = MotionCache::new();
    let record = |x: &State,
                  t_s: f64,
                  cursor: &mut usize,
                  cache: &mut MotionCache,
                  si: StepInputs,
                  metrics: &mut [Vec<f64>]| {
        let mo = cache.at(&system, t_s, cursor);
        let heading_error_deg = system.eval_with(&mo, x, si).heading_error_deg();
        let north_nmi = (x[5] - x[3]) * r_nmi;
        let east_nmi = wrap_rad_pi(x[6] - x[4]) * r_nmi * x[3].cos();
        metrics[0].push(heading_error_deg);
        metrics[1].push(north_nmi);
        metrics[2].push(east_nmi);
        metrics[3].push(north_nmi.hypot(east_nmi));
    };
    // Sensor values and trig anchors held over the next step.
    fn inputs_now<'a>(
        x: &State,
        da: &DriftProcess,
        db: &DriftProcess,
        log: &'a SpeedLog,
        lat_err: Option<f64>,
    ) -> StepInputs<'a> {
        StepInputs::new(x, da.value_rad_s(), db.value_rad_s(), log, lat_err)
    }
    let si = inputs_now(&x, &drift_alpha, &drift_beta, &log, lat_err);
    record(&x, 0.0, &mut cursor, &mut cache, si, &mut metrics);
    // Damping cut-out: decided at each step's start from the log-derived acceleration and the
    // turn rate of the raw heading ψ − α differenced over the last step, held over the step.
    let mut cutout_switch = CutoutSwitch::default();
    let mut previous_heading: Option<Dir> = None;
    let mut step = 0usize;
    for _ in 1..n_out {
        for _ in 0..steps_per_out {
            let t = step as f64 * h;
            let mut si = inputs_now(&x, &drift_alpha, &drift_beta, &log, lat_err);
            if let Some(cp) = &system.compass.cutout {
                let mo = cache.at(&system, t, &mut cursor);
                let e = system.eval_with(&mo, &x, si);
                let heading = e.rates.heading_raw;
                let turn_rate =
                    previous_heading.map_or(0.0, |prev| heading.minus(prev).angle_rad() / h);
                previous_heading = Some(heading);
                si.damping_cut_out =
                    cutout_switch.update(cp, t, e.rates.log_acceleration_m_s2, turn_rate);
            }
            rk4_step(&mut x, t, h, &mut |tt, xx| {
                let mo = cache.at(&system, tt, &mut cursor);
                system.eval_with(&mo, xx, si).dx
            });
            step += 1;
            drift_alpha.step();
            drift_beta.step();
            log.step();
            check_state(&x, step as f64 * h)?;
        }
        let si = inputs_now(&x, &drift_alpha, &drift_beta, &log, lat_err);
        record(
            &x,
            step as f64 * h,
            &mut cursor,
            &mut cache,
            si,
            &mut metrics,
        );
    }

    let mut summary = summarise(
        grid,
        &metrics,
        x[7] / M_PER_NMI,
        settle_point_heading_error_t0_deg,
    );
    if let Some(c) = &m.compliance {
        summary.extend(compliance::evaluate(
            c,
            &metrics[0],
            grid.output_interval_s,
            x0[3],
        ));
    }
    Ok(RunSeries { metrics, summary })
}

/// RK4 needs ω_n Δt ≪ 1 to be accurate (and < 2.8 to be stable). A run whose sampled H, K make
/// the step too coarse for its natural period fails with that reason instead of giving
/// numbers that look like a compass but are integration error.
fn check_step_resolves_period(
    p: &CompassParams,
    earth: &Earth,
    lat_rad: f64,
    step_s: f64,
) -> Result<(), RunFailure> {
    const STEPS_PER_PERIOD_MIN: f64 = 50.0;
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
    if step_s * STEPS_PER_PERIOD_MIN > period_s {
        return Err(RunFailure::step_too_long(format!(
            "natural period {period_s:.1} s (from the sampled H and K) needs study.step_s ≤ {:.2} s, got {step_s} s",
            period_s / STEPS_PER_PERIOD_MIN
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
    if x[8].abs() > 60.0 * RAD_PER_DEG {
        return Err(RunFailure::domain_left(format!(
            "element swing γ = {:.1}° exceeds 60° at t = {t_s} s",
            x[8] / RAD_PER_DEG
        )));
    }
    if x[1].abs() > 80.0 * RAD_PER_DEG {
        return Err(RunFailure::domain_left(format!(
            "spin-axis tilt beta = {:.1}° exceeds 80° at t = {t_s} s (compass toppled)",
            x[1] / RAD_PER_DEG
        )));
    }
    if x[3].abs() > 88.0 * RAD_PER_DEG || x[5].abs() > 88.0 * RAD_PER_DEG {
        return Err(RunFailure::domain_left(format!(
            "vessel or DR position within 2° of a pole at t = {t_s} s"
        )));
    }
    Ok(())
}

fn summarise(
    grid: &StudyGrid,
    metrics: &[Vec<f64>],
    distance_nmi: f64,
    settle_point_heading_error_t0_deg: f64,
) -> Vec<f64> {
    let first = (grid.settling_window_s / grid.output_interval_s).ceil() as usize;
    let settled = &metrics[0][first.min(metrics[0].len() - 1)..];
    let n = settled.len() as f64;
    let mean = settled.iter().sum::<f64>() / n;
    let rms = (settled.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    let max_abs = settled.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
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
        nan[0] = f64::NAN;
        assert!(check_state(&nan, 5.0)
            .unwrap_err()
            .detail
            .contains("`alpha` became non-finite at t = 5 s"));
        let mut toppled = good;
        toppled[1] = 1.5;
        let e = check_state(&toppled, 5.0).unwrap_err();
        assert!(e.detail.contains("toppled") && e.kind == crate::record::FailureKind::DomainLeft);
        let mut pole = good;
        pole[3] = 1.56;
        assert!(check_state(&pole, 5.0).unwrap_err().detail.contains("pole"));
    }
}
