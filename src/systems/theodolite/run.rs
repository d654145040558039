//! One Monte Carlo run of the gyro-theodolite: draw the instrument, the release and the
//! observer's errors; integrate α, β with RK4 over the study's grid, recording α(t), β(t) and
//! the events the observer needs; reduce the readings to a computed north.

use super::config::{Model, RAD_PER_ARCSEC, STEPS_PER_PERIOD_MIN};
use super::dynamics::{Equations, Gyro};
use super::events::{EventLog, StepSpan};
use super::observation::{
    reversal_centre, torsion_corrected, transit_estimate, Method, TransitReadings,
};
use super::TheodoliteConfig;
use crate::grid::StudyGrid;
use crate::integrate::rk4_step;
use crate::record::{RunFailure, RunSeries};
use crate::sampling::{stream_rng, ImpossibleDraw, Param, Sampler};
use crate::units::RAD_PER_ARCMIN;
use rand_distr::{Distribution, StandardNormal};

/// Everything one run needs, SI, engine frame.
struct RunSetup {
    gyro: Gyro,
    alpha0_rad: f64,
    beta0_rad: f64,
    reading_sigma_rad: f64,
    timing_sigma_s: f64,
    scale_zero_rad: f64,
    /// The observer's λ and tape zero (0 and unused for the gravity-only model).
    lambda_observer: f64,
    tape_zero_observer_rad: f64,
    calibration_error_rad: f64,
}

fn draw_setup(
    grid: &StudyGrid,
    cfg: &TheodoliteConfig,
    sampler: &mut Sampler,
) -> Result<RunSetup, RunFailure> {
    let t = &cfg.theodolite;
    let o = &cfg.observation;
    let opt = |p: &Option<Param>, s: &mut Sampler| -> Result<f64, ImpossibleDraw> {
        p.as_ref().map_or(Ok(0.0), |p| s.draw(p))
    };
    let h = sampler.draw(&t.spin_momentum_n_m_s)?;
    let pa = sampler.draw(&t.pendulous_moment_n_m)?;
    let d = opt(&t.tape_torsion_n_m_rad, sampler)?;
    let n = opt(&t.air_damping_n_m_s_rad, sampler)?;
    let tape_zero_rad = opt(&t.tape_zero_arcmin, sampler)?;
    let lat_rad = sampler.draw(&t.latitude_deg)?;
    let alpha0_rad = sampler.draw(&t.release_offset_deg)?;
    let release_tilt_rad = sampler.draw(&t.release_tilt_arcsec)?;
    let reading_sigma_rad = sampler.draw(&o.reading_error_arcsec)?;
    let timing_sigma_s = opt(&o.timing_error_s, sampler)?;
    let scale_zero_rad = opt(&o.scale_zero_arcmin, sampler)?;
    let lambda_error = opt(&o.lambda_error_pct, sampler)?;
    let tape_zero_error_rad = opt(&o.tape_zero_error_arcsec, sampler)?;
    let calibration_error_rad = sampler.draw(&o.calibration_error_arcsec)?;

    let gyro = Gyro::new(h, pa, d, n, tape_zero_rad, grid.earth.rate_rad_s, lat_rad);
    let swing = gyro.linear_swing();
    if !swing.damped_rad_s.is_finite() {
        return Err(RunFailure::no_measurement(
            "the sampled instrument is overdamped: no swing to observe",
        ));
    }
    let period_s = swing.period_s();
    let steps = grid.steps_per_period_min(STEPS_PER_PERIOD_MIN);
    if grid.step_s * steps > period_s {
        return Err(RunFailure::step_too_long(format!(
            "swing period {period_s:.1} s (from the sampled H, P·a, D_B, n and latitude) needs study.step_s ≤ {:.2} s, got {} s",
            period_s / steps,
            grid.step_s
        )));
    }
    let torsion = t.model != Model::Gravity;
    Ok(RunSetup {
        gyro,
        alpha0_rad,
        beta0_rad: swing.beta_star_rad + release_tilt_rad,
        reading_sigma_rad,
        timing_sigma_s,
        scale_zero_rad,
        lambda_observer: if torsion {
            gyro.lambda() * (1.0 + lambda_error)
        } else {
            0.0
        },
        tape_zero_observer_rad: tape_zero_rad + tape_zero_error_rad,
        calibration_error_rad,
    })
}

/// One run of the gyro-theodolite: draw, integrate, observe, reduce.
pub fn simulate(
    grid: &StudyGrid,
    cfg: &TheodoliteConfig,
    sampler: &mut Sampler,
) -> Result<RunSeries, RunFailure> {
    let setup = draw_setup(grid, cfg, sampler)?;
    let o = &cfg.observation;
    let mut log = match o.method {
        Method::Reversal => EventLog::reversal(o.events()),
        Method::Transit => EventLog::transit(setup.scale_zero_rad, o.events()),
    };
    let metrics = integrate(grid, cfg.theodolite.equations, &setup, &mut log)?;
    let summary = reduce(grid, cfg, &setup, &log, sampler)?;
    Ok(RunSeries { metrics, summary })
}

/// Tilt beyond which the element would hit its stops (and cos β → 0 in the equations).
const TILT_LIMIT_RAD: f64 = 0.5;

fn integrate(
    grid: &StudyGrid,
    eq: Equations,
    setup: &RunSetup,
    log: &mut EventLog,
) -> Result<Vec<Vec<f64>>, RunFailure> {
    let g = setup.gyro;
    let h = grid.step_s;
    let steps_per_out = grid.steps_per_output();
    let n_out = grid.output_count();
    let mut alpha_out = Vec::with_capacity(n_out);
    let mut beta_out = Vec::with_capacity(n_out);
    let mut record = |x: &[f64; 2]| {
        alpha_out.push(x[0] / RAD_PER_ARCMIN);
        beta_out.push(x[1] / RAD_PER_ARCSEC);
    };
    let mut x = [setup.alpha0_rad, setup.beta0_rad];
    let mut rates = g.rates(eq, x[0], x[1]);
    record(&x);
    for step in 0..grid.total_steps() {
        let t0_s = step as f64 * h;
        let (y0, d0) = (x[0], rates[0]);
        rk4_step(&mut x, t0_s, h, &mut |_, s| g.rates(eq, s[0], s[1]));
        rates = g.rates(eq, x[0], x[1]);
        if !(x[0].is_finite() && x[1].is_finite()) {
            return Err(RunFailure::non_finite(format!(
                "state became non-finite at t = {} s",
                t0_s + h
            )));
        }
        if x[1].abs() > TILT_LIMIT_RAD {
            return Err(RunFailure::domain_left(format!(
                "spin-axis tilt {:.1}° exceeds {:.1}° at t = {} s (element on its stops)",
                x[1].to_degrees(),
                TILT_LIMIT_RAD.to_degrees(),
                t0_s + h
            )));
        }
        log.observe(&StepSpan {
            t0_s,
            h_s: h,
            y0,
            d0,
            y1: x[0],
            d1: rates[0],
        });
        if (step + 1) % steps_per_out == 0 {
            record(&x);
        }
    }
    Ok(vec![alpha_out, beta_out])
}

/// `count` independent N(0, σ²) errors from the run's stream `key`.
fn errors(sampler: &Sampler, key: &str, sigma: f64, count: usize) -> Vec<f64> {
    let mut rng = stream_rng(sampler.study_seed(), key, sampler.run());
    (0..count)
        .map(|_| {
            let z: f64 = StandardNormal.sample(&mut rng);
            sigma * z
        })
        .collect()
}

fn reduce(
    grid: &StudyGrid,
    cfg: &TheodoliteConfig,
    setup: &RunSetup,
    log: &EventLog,
    sampler: &Sampler,
) -> Result<Vec<f64>, RunFailure> {
    let o = &cfg.observation;
    let within = format!("within study.duration_h = {} h", grid.duration_s / 3600.0);
    let reading_errors = errors(
        sampler,
        "theodolite.reading_error",
        setup.reading_sigma_rad,
        o.readings(),
    );
    let mut timed = Vec::new();
    let (centre, period_s) = match o.method {
        Method::Reversal => {
            let tp = &log.turning;
            if tp.len() < o.events() {
                return Err(RunFailure::no_measurement(format!(
                    "only {} of the {} reversal points needed {within}",
                    tp.len(),
                    o.events()
                )));
            }
            let readings: Vec<f64> = tp
                .iter()
                .zip(&reading_errors)
                .map(|(p, e)| p.alpha_rad + e)
                .collect();
            let centre = reversal_centre(&readings, o.set_layout, o.sets);
            let half_periods = (tp.len() - 1) as f64;
            (
                centre,
                2.0 * (tp[tp.len() - 1].t_s - tp[0].t_s) / half_periods,
            )
        }
        Method::Transit => {
            if log.transits.len() < o.events() {
                return Err(RunFailure::no_measurement(format!(
                    "only {} of the {} scale-zero transits needed {within} (scale zero outside the swing?)",
                    log.transits.len(),
                    o.events()
                )));
            }
            if log.extra_turns > 0 || log.turning.len() < o.readings() {
                return Err(RunFailure::no_measurement(
                    "the swing turned without crossing the scale zero between timed transits",
                ));
            }
            let timing_errors = errors(
                sampler,
                "theodolite.timing_error",
                setup.timing_sigma_s,
                o.events(),
            );
            timed = log
                .transits
                .iter()
                .zip(&timing_errors)
                .map(|(t, e)| t.t_s + e)
                .collect();
            transit_estimate(
                &TransitReadings {
                    transits: &log.transits,
                    timing_errors_s: &timing_errors,
                    turning: &log.turning,
                    reading_errors_rad: &reading_errors,
                },
                o.set_layout,
                o.sets,
                setup.scale_zero_rad,
                o.transit_formula.expect("transit method has a formula"),
            )
        }
    };
    let north = torsion_corrected(centre, setup.lambda_observer, setup.tape_zero_observer_rad);
    let equilibrium = setup.gyro.equilibrium(cfg.theodolite.equations)[0];
    let amplitude = 0.5 * (log.turning[0].alpha_rad - log.turning[1].alpha_rad).abs();
    let mut summary = vec![
        (north + setup.calibration_error_rad) / RAD_PER_ARCSEC,
        north / RAD_PER_ARCSEC,
        centre / RAD_PER_ARCSEC,
        (north - centre) / RAD_PER_ARCSEC,
        equilibrium / RAD_PER_ARCSEC,
        period_s,
        amplitude / RAD_PER_ARCMIN,
    ];
    summary.extend(
        log.turning
            .iter()
            .take(o.readings())
            .zip(&reading_errors)
            .map(|(p, e)| (p.alpha_rad + e) / RAD_PER_ARCMIN),
    );
    summary.extend(timed);
    Ok(summary)
}
