//! One run of Ishlinsky's navigator along the run's voyage: truth from the trajectory, the
//! instruments' readings with their errors, and the integrating device solving eqs. (13) of
//! Ishlinsky 1958:
//!
//! ```text
//!   dφ/dt = (v/R) sin ϑ,   dϑ/dt = dα/dt − (v/R) cos ϑ tan φ,   dλ/dt = v cos ϑ/(R cos φ) − U
//! ```
//!
//! ϑ is the angle from east to the velocity v relative to the non-rotating sphere S, positive
//! towards north: tan ϑ = V_N/(R U cos φ + V_E) (eq. (7)). The device is fed the azimuth angle α
//! itself (not its rate), so it integrates P̂ = ∫ (v̂/R) cos ϑ̂ tan φ̂ dt and forms
//! ϑ̂ = ϑ̂₀ + (α̂(t) − α̂(0)) − P̂. That is eq. (13) exactly, and it keeps the integrand smooth:
//! α jumps in rate at every turn, which a fixed-step integrator of dα/dt would smear.
//! Truth carries A = ∫ u_ζ dt, u_ζ = (U + λ̇) sin φ, so that the ideal α(t) = ϑ(t) − ϑ(0) + A(t)
//! (eqs. (9), (12): ω_z = u_ζ + dϑ/dt = dα/dt).

use super::IshlinskyConfig;
use crate::earth::Earth;
use crate::grid::StudyGrid;
use crate::integrate::rk4_step_to;
use crate::models::sensors::{DriftProcess, GaussMarkov};
use crate::models::spatial_gyrocompass::{oscillation_rates, SensingElement};
use crate::record::{RunFailure, RunSeries};
use crate::sampling::{stream_rng, Sampler};
use crate::systems::marine::draw_drift;
use crate::trajectory::{draw_voyage, ground_motion, Voyage};
use crate::units::*;

/// State: φ, λ, A (truth); φ̂, λ̂, P̂ (device); θ₁, θ₂, θ₃, χ (element); D = ∫ drift dt.
const N: usize = 11;
type State = [f64; N];

/// The true motion that the instruments sense.
struct Truth {
    /// Speed relative to the non-rotating sphere S.
    v_m_s: f64,
    /// ϑ of eq. (7).
    theta_rad: f64,
    /// u_ζ = U sin φ + (V_E/R) tan φ.
    u_zeta_rad_s: f64,
    /// ω_z = u_ζ + dϑ/dt (eq. (9)).
    omega_z_rad_s: f64,
    v_north_m_s: f64,
    v_east_m_s: f64,
}

/// What the device computes from the readings at one instant.
struct Reading {
    v_hat_m_s: f64,
    theta_hat_rad: f64,
}

struct Navigator {
    earth: Earth,
    voyage: Voyage,
    real: SensingElement,
    nominal: SensingElement,
    gyro_scale_factor: f64,
    sigma_bias_rad: f64,
    sigma_resolution_rad: f64,
    /// ϑ(0), α̂(0) and the ϑ̂₀ set into the device.
    theta0_rad: f64,
    alpha_hat0_rad: f64,
    theta_hat0_rad: f64,
}

/// Sensor values held over one step.
#[derive(Clone, Copy)]
struct StepNoise {
    drift_rad_s: f64,
    sigma_noise_rad: f64,
}

impl Navigator {
    /// Truth at `t_s`; `left`: the limit from below at a breakpoint of the voyage.
    fn truth(&self, t_s: f64, left: bool, x: &State, cursor: &mut usize) -> Truth {
        let e = &self.earth;
        let hull = if left {
            self.voyage.profile.at_left(t_s, cursor)
        } else {
            self.voyage.profile.at(t_s, cursor)
        };
        let g = ground_motion(
            &hull,
            self.voyage.current_north_m_s,
            self.voyage.current_east_m_s,
        );
        let (s, c) = x[0].sin_cos();
        let x_east = e.radius_m * e.rate_rad_s * c + g.v_east_m_s;
        let v2 = x_east * x_east + g.v_north_m_s * g.v_north_m_s;
        let u_zeta = e.rate_rad_s * s + g.v_east_m_s * s / (c * e.radius_m);
        // dϑ/dt of ϑ = atan2(V_N, R U cos φ + V_E), with dφ/dt = V_N/R.
        let x_east_dot = -e.rate_rad_s * s * g.v_north_m_s + g.a_east_m_s2;
        let theta_dot = (x_east * g.a_north_m_s2 - g.v_north_m_s * x_east_dot) / v2;
        Truth {
            v_m_s: v2.sqrt(),
            theta_rad: g.v_north_m_s.atan2(x_east),
            u_zeta_rad_s: u_zeta,
            omega_z_rad_s: u_zeta + theta_dot,
            v_north_m_s: g.v_north_m_s,
            v_east_m_s: g.v_east_m_s,
        }
    }

    /// The device's v̂ and ϑ̂ from the element's σ and the directional gyro's α.
    fn reading(&self, truth: &Truth, x: &State, noise: StepNoise) -> Reading {
        // The element swings to the σ of the speed it indicates, v (1 − χ) (9°), by its real
        // B, m, a (eq. (1)); the pick-off adds its errors; the device converts with nominal B, m, a.
        let cos_sigma = self
            .real
            .cos_sigma(truth.v_m_s * (1.0 - x[9]))
            .unwrap_or(f64::NAN);
        let mut sigma = cos_sigma.acos() + self.sigma_bias_rad + noise.sigma_noise_rad;
        if self.sigma_resolution_rad > 0.0 {
            sigma = (sigma / self.sigma_resolution_rad).round() * self.sigma_resolution_rad;
        }
        let v_hat_m_s = self.nominal.speed_from_cos_sigma(sigma.cos());
        // Azimuth: the ideal α (eq. (12)) through the gyro's scale factor, plus its drift angle
        // and the element's rotation θ₃ about the radius (9°).
        let alpha_true = truth.theta_rad - self.theta0_rad + x[2];
        let alpha_hat = (1.0 + self.gyro_scale_factor) * alpha_true + x[10] + x[8];
        Reading {
            v_hat_m_s,
            theta_hat_rad: self.theta_hat0_rad + (alpha_hat - self.alpha_hat0_rad) - x[5],
        }
    }

    fn rates(
        &self,
        t_s: f64,
        left: bool,
        x: &State,
        cursor: &mut usize,
        noise: StepNoise,
    ) -> State {
        let e = &self.earth;
        let r = e.radius_m;
        let truth = self.truth(t_s, left, x, cursor);
        let read = self.reading(&truth, x, noise);
        let (s_th, c_th) = read.theta_hat_rad.sin_cos();
        let (s_ph, c_ph) = x[3].sin_cos();
        let v_over_r = read.v_hat_m_s / r;
        let osc = oscillation_rates(
            [x[6], x[7], x[8], x[9]],
            truth.omega_z_rad_s,
            truth.v_m_s / r,
            e.gravity_m_s2 / truth.v_m_s,
        );
        [
            truth.v_north_m_s / r,
            truth.v_east_m_s / (r * x[0].cos()),
            truth.u_zeta_rad_s,
            // Ishlinsky 1958, eqs. (13), with dϑ̂/dt through P̂:
            v_over_r * s_th,
            v_over_r * c_th / c_ph - e.rate_rad_s,
            v_over_r * c_th * s_ph / c_ph,
            osc[0],
            osc[1],
            osc[2],
            osc[3],
            noise.drift_rad_s,
        ]
    }
}

/// One run of the navigator on the run's voyage.
pub fn simulate(
    grid: &StudyGrid,
    cfg: &IshlinskyConfig,
    sampler: &mut Sampler,
) -> Result<RunSeries, RunFailure> {
    let n = &cfg.navigator;
    let voyage = draw_voyage(
        &cfg.marine.vessel,
        &cfg.marine.current,
        grid.duration_s,
        sampler,
    )?;
    let element = |b: f64, m: f64, a: f64| SensingElement {
        gyro_momentum_n_m_s: b,
        mass_kg: m,
        arm_m: a,
    };
    let real = element(
        sampler.draw(&n.gyro_momentum_n_m_s)?,
        sampler.draw(&n.element_mass_kg)?,
        sampler.draw(&n.pendulum_arm_m)?,
    );
    let nominal = element(
        n.gyro_momentum_n_m_s.nominal_si(),
        n.element_mass_kg.nominal_si(),
        n.pendulum_arm_m.nominal_si(),
    );
    let (seed, run) = (sampler.study_seed(), sampler.run());
    let mut drift = draw_drift(
        &n.directional_gyro,
        "process.ishlinsky.directional_gyro",
        grid.noise_interval_s,
        sampler,
    )?;
    let mut sigma_rng = stream_rng(seed, "process.ishlinsky.sigma_noise", run);
    let mut sigma_noise = GaussMarkov::new(
        sampler.draw(&n.sigma_noise_arcsec)?,
        sampler.draw(&n.sigma_noise_tau_s)?,
        grid.noise_interval_s,
        &mut sigma_rng,
    );
    let theta_init = [
        sampler.draw(&n.element_tilt_x_arcmin)?,
        sampler.draw(&n.element_tilt_y_arcmin)?,
        sampler.draw(&n.element_azimuth_arcmin)?,
        sampler.draw(&n.element_speed_ratio_ppm)?,
    ];
    let (lat0, lon0) = (voyage.start_latitude_rad, voyage.start_longitude_rad);
    let x0: State = [
        lat0,
        lon0,
        0.0,
        lat0 + sampler.draw(&n.latitude0_error_arcmin)?,
        lon0 + sampler.draw(&n.longitude0_error_arcmin)?,
        0.0,
        theta_init[0],
        theta_init[1],
        theta_init[2],
        theta_init[3],
        0.0,
    ];
    let mut nav = Navigator {
        earth: grid.earth,
        voyage,
        real,
        nominal,
        gyro_scale_factor: sampler.draw(&n.directional_gyro_scale_factor_ppm)?,
        sigma_bias_rad: sampler.draw(&n.sigma_bias_arcsec)?,
        sigma_resolution_rad: n.sigma_resolution_arcsec * RAD_PER_ARCMIN / 60.0,
        theta0_rad: 0.0,
        alpha_hat0_rad: x0[8],
        theta_hat0_rad: 0.0,
    };
    let meridian0_error = sampler.draw(&n.meridian0_error_arcmin)?;
    nav.theta0_rad = nav.truth(0.0, false, &x0, &mut 0).theta_rad;
    nav.theta_hat0_rad = nav.theta0_rad + meridian0_error;

    let n_out = grid.output_count();
    let mut metrics: Vec<Vec<f64>> = (0..super::NAVIGATOR_METRICS.len())
        .map(|_| Vec::with_capacity(n_out))
        .collect();
    let r_nmi = nav.earth.radius_m / M_PER_NMI;
    let record = |x: &State,
                  t_s: f64,
                  cursor: &mut usize,
                  noise: StepNoise,
                  metrics: &mut [Vec<f64>]|
     -> Result<(), RunFailure> {
        let truth = nav.truth(t_s, false, x, cursor);
        if nav.real.cos_sigma(truth.v_m_s * (1.0 - x[9])).is_none() {
            return Err(RunFailure::domain_left(format!(
                "sensing element saturated (m a v / 2B ≥ 1) at t = {t_s} s, v = {:.1} m/s",
                truth.v_m_s
            )));
        }
        let read = nav.reading(&truth, x, noise);
        let lat_err_nmi = (x[3] - x[0]) * r_nmi;
        let lon_err_nmi = wrap_rad_pi(x[4] - x[1]) * r_nmi * x[0].cos();
        metrics[0].push(lat_err_nmi);
        metrics[1].push(lon_err_nmi);
        metrics[2].push(lat_err_nmi.hypot(lon_err_nmi));
        metrics[3].push(wrap_rad_pi(read.theta_hat_rad - truth.theta_rad) / RAD_PER_ARCMIN);
        metrics[4].push(x[8] / RAD_PER_ARCMIN);
        metrics[5].push((read.v_hat_m_s / truth.v_m_s - 1.0) * 1e6);
        Ok(())
    };
    let mut x = x0;
    let mut cursor = 0usize;
    let noise_now = |drift: &DriftProcess, sigma: &GaussMarkov| StepNoise {
        drift_rad_s: drift.value_rad_s(),
        sigma_noise_rad: sigma.value,
    };
    record(
        &x,
        0.0,
        &mut cursor,
        noise_now(&drift, &sigma_noise),
        &mut metrics,
    )?;
    let h = grid.step_s;
    let mut step = 0usize;
    // Steps end on the voyage's breakpoints and on the noise knots (the processes' values are
    // held between knots, whatever the step): see `StudyGrid::substep_end`.
    let breakpoints_s = nav.voyage.profile.breakpoints_s(grid.duration_s);
    let mut next_breakpoint = 0usize;
    let noisy = !(drift.is_steady() && sigma_noise.is_steady());
    let mut knot_now = 0u64;
    let mut advance_noise_to = |t_s: f64, drift: &mut DriftProcess, sigma: &mut GaussMarkov| {
        let knot = grid.noise_knot_index(t_s);
        while knot_now < knot {
            drift.step();
            sigma.step(&mut sigma_rng);
            knot_now += 1;
        }
    };
    for _ in 1..n_out {
        for _ in 0..grid.steps_per_output() {
            let t = step as f64 * h;
            let t_end = t + h;
            let mut from_s = t;
            loop {
                let piece = grid.substep_end(
                    from_s,
                    t,
                    h,
                    t_end,
                    breakpoints_s.get(next_breakpoint).copied(),
                    noisy,
                );
                advance_noise_to(from_s, &mut drift, &mut sigma_noise);
                let noise = noise_now(&drift, &sigma_noise);
                rk4_step_to(
                    &mut x,
                    from_s,
                    piece.h_s,
                    piece.end_s,
                    piece.at_breakpoint,
                    &mut |t, left, s| nav.rates(t, left, s, &mut cursor, noise),
                );
                next_breakpoint += piece.at_breakpoint as usize;
                from_s = piece.end_s;
                if piece.end_s == t_end {
                    break;
                }
            }
            step += 1;
            advance_noise_to(step as f64 * h, &mut drift, &mut sigma_noise);
            if x.iter().any(|v| !v.is_finite()) {
                return Err(RunFailure::non_finite(format!(
                    "navigator state became non-finite at t = {} s (sensing element saturated?)",
                    step as f64 * h
                )));
            }
            if x[0].abs() > 88.0 * RAD_PER_DEG || x[3].abs() > 88.0 * RAD_PER_DEG {
                return Err(RunFailure::domain_left(format!(
                    "vessel or computed position within 2° of a pole at t = {} s",
                    step as f64 * h
                )));
            }
        }
        record(
            &x,
            step as f64 * h,
            &mut cursor,
            noise_now(&drift, &sigma_noise),
            &mut metrics,
        )?;
    }
    let last = |m: usize| *metrics[m].last().expect("at least one output");
    let summary = vec![
        last(2),
        metrics[2].iter().cloned().fold(0.0, f64::max),
        last(0),
        last(1),
        last(3),
        metrics[5].iter().sum::<f64>() / metrics[5].len() as f64,
    ];
    Ok(RunSeries { metrics, summary })
}
