//! Marine pendulous gyrocompass, precession model (docs/models.md; Guo 1985
//! ch. 6; the structure of Wang 1986 eqs. (2.6)/(3.1)).
//!
//! α is the azimuth of the north end of the spin axis from the meridian, positive east; β its
//! tilt above the horizon, positive up. With the spin axis ŝ = (sin α cos β, cos α cos β, sin β)
//! in East-North-Up and the frame rate u = (u_E, u_N, u_U), the gyro keeps its direction in
//! inertial space except for the torque, so in the local frame H ṡ = M⊥ − H u × ŝ. Resolved on
//! e_α = (cos α, −sin α, 0) and e_β = ∂ŝ/∂β this is, before any small-angle step (as Wang 1986
//! writes its precession equations before linearising):
//!
//! ```text
//!   α̇ = u_U − tan β (u_E sin α + u_N cos α) + M_E / (H cos β) + d_α
//!   β̇ = u_N sin α − u_E cos α + M_U / H + d_β
//! ```
//!
//! M_E is the torque about e_α (the east axis when α = 0), M_U about e_β (the vertical). For
//! small angles this is the linear model of docs/models.md,
//! α̇ = u_U − u_N β + M_E/H + d_α, β̇ = u_N α − u_E + M_U/H + d_β.
//! The pendulum (or level) sees s = sin β + (f_N cos α + f_E sin α)/g, i.e. β + f_N/g.
//!
//! **Rolling error** (Guo 1985 §6-9; docs/models.md): a single-gyro element
//! can also swing as a pendulum about its own spin axis, where the rotor gives no gyroscopic
//! stiffness. With the swing angle γ (mass displaced towards e_α), the pendulum vector
//! d = l (sin γ e_α − cos γ e_up) and the specific force f = (f_∥ along the spin axis's
//! horizontal, f_⊥ along e_α, f_U up), the torque −m d × f on the element has, with K = m g l,
//! the components
//!
//! ```text
//!   about e_α (east):     M_E = −K (f_U sin β / g + f_∥ cos γ / g)         (the level s)
//!   about the vertical:   M_U = −K f_∥ sin γ / g                           (the rolling torque)
//!   about the spin axis:  I γ̈ = −(K/g)(f_U sin γ + f_⊥ cos γ) − c γ̇,  I = K/ω_p²
//! ```
//!
//! On an intercardinal heading a roll makes f_⊥ and f_∥ oscillate together: γ follows −f_⊥/g
//! (quasi-statically, for roll periods longer than the swing period), so M_U ∝ f_⊥ f_∥ has a
//! mean ∝ (roll acceleration)² sin 2ψ, zero on cardinal headings, steeply smaller for longer
//! roll periods (∝ T⁻⁴). A twin-gyro element is stiff about the spin axis (γ ≡ 0) and has none.
//! With γ = 0 and f_U = g the level is the linear model's s, so on a calm sea the two agree.
//!
//! **Manoeuvre control laws** (docs/models.md, "ballistic deflection"; Guo 1985
//! ch. 6, the ballistic errors of the first and second kind). Three optional laws, each off
//! unless its config section or key is given:
//!
//! * *Acceleration compensation* (electric variant). The compass differentiates the northward
//!   speed it computes from the log and its own heading, V̂_N = V̂ cos(ψ − α), through a
//!   first-order filter of time constant τ_a: the state y follows ẏ = (V̂_N − y)/τ_a and the
//!   estimate is d̂ = (V̂_N − y)/τ_a, i.e. s/(τ_a s + 1) applied to V̂_N. Since
//!   d(V̂ cos ψ̂)/dt = V̂̇ cos ψ̂ − V̂ ψ̂̇ sin ψ̂, d̂ holds both the log's acceleration and the turn
//!   rate from the heading. The control torques use the corrected level s_c = s − d̂/g instead of
//!   s. With an exact log and τ_a → 0 this is exactly the specific force the level sees along
//!   the spin axis (f_N cos α + f_E sin α = V̇ cos(ψ − α) − V ψ̇ sin(ψ − α), Coriolis aside), so
//!   neither the K_h torque (first kind) nor the K_v torque (second kind) answers a manoeuvre.
//!   The filter lag leaves a doublet: during a constant acceleration a the Schuler-tuned
//!   compass deflects by a τ_a/(R Ω cos φ) (first kind) and comes back when the acceleration
//!   ends; through K_v (second kind) the lag moves β by −(K_v/H) a τ_a/g, which turns α back at
//!   the rate a τ_a K_v/(H R Ω cos φ) while the acceleration lasts. A log scale error k leaves
//!   −k a/g in s_c: through K_h it moves a Schuler-tuned compass exactly onto its new settle
//!   point k V_N/(R Ω cos φ) (a residual, no transient); through K_v it would set off a swing,
//!   which the damping cut-out prevents.
//! * *Damping cut-out* (every damped variant). The damping term (C ṡ_f, D s or K_v s) is
//!   switched off at the instant the log-derived acceleration |dV̂/dt| (the log speed through
//!   its own first-order differentiator of time constant τ_c) or the turn rate of the raw
//!   heading |d(ψ − α)/dt| exceeds its threshold, and back on exactly the hold time after the
//!   last instant either did ([`CutoutSwitch`], [`cutout_excess`]). The kernel ends a step on
//!   every switching instant: a threshold crossing inside a step is located by re-integrating
//!   the step to the crossing (regula falsi, to 1e-7 s), a jump across a threshold (a turn's
//!   start) switches at the breakpoint, and the release is a breakpoint of its own; so RK4
//!   never integrates across a switch and keeps its order. An exceedance shorter than a step
//!   that starts and ends below the thresholds is not seen. The oil vessel of the
//!   horizontal-damping variant keeps following the level while cut out, so the damper comes
//!   back without a jolt.
//! * *Speed-error corrector lag*. The correction δ̂ of [`speed_corrected_heading`] reaches the
//!   indication through a first-order lag of time constant τ_δ: δ̇_f = (δ̂ − δ_f)/τ_δ, the
//!   indicated heading ψ − α − δ_f.

use super::config::CompassVariant;
use super::frame::FrameMotion;
use crate::earth::Earth;
use crate::simd::lanes::{Angle, Real};

/// Compass parameters of one run (`T = f64`) or of a block of runs ([`crate::simd::Lanes`]),
/// SI. Which laws are on (the `Option`s, the variant) is the study's, the same for every run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompassParams<T = f64> {
    pub variant: CompassVariant,
    /// H (N·m·s).
    pub spin_momentum_n_m_s: T,
    /// K (N·m).
    pub pendulosity_n_m: T,
    /// C (N·m·s), horizontal damping.
    pub horizontal_damping_n_m_s: T,
    /// τ (s) of the oil-vessel lag, horizontal damping.
    pub damping_lag_s: T,
    /// D (N·m), vertical damping.
    pub vertical_damping_n_m: T,
    /// K_h (N·m), electric; None = Schuler-tuned from the latitude input.
    pub horizontal_gain_n_m: Option<T>,
    /// K_v (N·m), electric.
    pub vertical_gain_n_m: T,
    pub speed_error_correction: bool,
    /// The element's pendulous swing about its spin axis; None: it does not swing (a twin-gyro
    /// element, or the linear precession model).
    pub swing: Option<SwingParams<T>>,
    /// τ_a (s) of the log differentiator of the acceleration compensation (electric);
    /// None: no compensation.
    pub accel_compensation_tau_s: Option<T>,
    /// Damping cut-out; None: the damping is always on.
    pub cutout: Option<CutoutParams<T>>,
    /// τ_δ (s) of the speed-error corrector's lag; None: the correction is instantaneous.
    pub corrector_lag_s: Option<T>,
}

/// Damping cut-out: thresholds on the log-derived acceleration and the turn rate, the hold
/// time, and the time constant of the log differentiator it watches (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutoutParams<T = f64> {
    pub acceleration_threshold_m_s2: T,
    pub turn_rate_threshold_rad_s: T,
    pub hold_s: T,
    pub filter_tau_s: T,
}

/// How far a lane is over the cut-out's thresholds: max(|dV̂/dt|/a_th, |d(ψ − α)/dt|/r_th) − 1,
/// positive while either is exceeded (strictly), from the log-derived acceleration and the
/// rate of the raw heading ψ − α at one instant.
#[inline(always)]
pub fn cutout_excess<T: Real>(
    p: &CutoutParams<T>,
    log_acceleration_m_s2: T,
    raw_heading_rate_rad_s: T,
) -> T {
    let a = log_acceleration_m_s2.abs() * (T::splat(1.0) / p.acceleration_threshold_m_s2);
    let r = raw_heading_rate_rad_s.abs() * (T::splat(1.0) / p.turn_rate_threshold_rad_s);
    a.max(r) - T::splat(1.0)
}

/// Where one run's cut-out is ([`CutoutSwitch`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum CutoutPhase {
    /// Damping on, no threshold exceeded.
    #[default]
    On,
    /// Damping off, a threshold exceeded now.
    Exceeding,
    /// Damping off, neither threshold exceeded since the given time minus the hold time: on
    /// again at `release_s`.
    Holding { release_s: f64 },
}

/// The cut-out's switch in continuous time: the damping goes off at the instant either
/// threshold is exceeded ([`cutout_excess`] > 0) and comes back on exactly `hold_s` after the
/// last instant one was. The kernel feeds it the excess at each (sub-)step's start (the limit
/// from above, where the motion or the log noise may jump) with [`CutoutSwitch::observe`], and
/// locates the crossings inside a step by re-integrating the step to them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CutoutSwitch {
    pub phase: CutoutPhase,
}

impl CutoutSwitch {
    /// True while the damping is on.
    pub fn damping_on(&self) -> bool {
        self.phase == CutoutPhase::On
    }

    /// When a holding switch turns the damping back on.
    pub fn release_s(&self) -> Option<f64> {
        match self.phase {
            CutoutPhase::Holding { release_s } => Some(release_s),
            _ => None,
        }
    }

    /// The excess at time `t_s` as the limit from above (a step's start): off when it is
    /// positive, holding from `t_s` when it is not and was, on once the hold has run out.
    /// Returns whether the damping is on from `t_s`.
    pub fn observe(&mut self, t_s: f64, excess: f64, hold_s: f64) -> bool {
        if let CutoutPhase::Holding { release_s } = self.phase {
            if t_s >= release_s {
                self.phase = CutoutPhase::On;
            }
        }
        self.phase = match (self.phase, excess > 0.0) {
            (_, true) => CutoutPhase::Exceeding,
            (CutoutPhase::Exceeding, false) => CutoutPhase::Holding {
                release_s: t_s + hold_s,
            },
            (phase, false) => phase,
        };
        self.damping_on()
    }

    /// Whether the excess at the end of a step, `end_excess`, means a crossing inside the step
    /// that changes what the switch does: on → over a threshold, or exceeding → under both
    /// (locate it, [`CutoutSwitch::crossed`]). A holding switch seeing an exceedance again
    /// just goes back to exceeding (the damping is off either way), which this does.
    pub fn crossing_inside(&mut self, end_excess: f64) -> bool {
        match (self.phase, end_excess > 0.0) {
            (CutoutPhase::On, true) | (CutoutPhase::Exceeding, false) => true,
            (CutoutPhase::Holding { .. }, true) => {
                self.phase = CutoutPhase::Exceeding;
                false
            }
            _ => false,
        }
    }

    /// The located crossing at `t_s` (the first instant found past it): on → exceeding, or
    /// exceeding → holding until `t_s + hold_s`.
    pub fn crossed(&mut self, t_s: f64, hold_s: f64) {
        self.phase = match self.phase {
            CutoutPhase::On => CutoutPhase::Exceeding,
            CutoutPhase::Exceeding => CutoutPhase::Holding {
                release_s: t_s + hold_s,
            },
            phase => phase,
        };
    }
}

/// Swing of the element about its spin axis: natural frequency ω_p and damping ratio ζ_p.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingParams<T = f64> {
    pub omega_rad_s: T,
    pub damping_ratio: T,
}

/// The sensitive element's state: α, β and the oil-vessel's filtered level s_f.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CompassState<T = f64> {
    pub alpha_rad: T,
    pub beta_rad: T,
    pub level_filtered_rad: T,
    /// Swing angle γ about the spin axis (mass displaced towards e_α, east for α = 0) and its rate.
    pub swing_rad: T,
    pub swing_rate_rad_s: T,
    /// y of the acceleration compensation's differentiator (a lagged V̂_N).
    pub comp_filter_m_s: T,
    /// y of the cut-out's differentiator (a lagged log speed V̂).
    pub cutout_filter_m_s: T,
    /// δ_f, the lagged speed-error correction.
    pub correction_filtered_rad: T,
}

/// What the compass senses and is told at one instant.
#[derive(Debug, Clone, Copy)]
pub struct CompassInputs<T = f64> {
    pub frame: FrameMotion<T>,
    /// True ship's head ψ (sin/cos).
    pub heading: Angle<T>,
    /// Speed-log reading (through the water).
    pub log_speed_m_s: T,
    /// sin and cos of the latitude set on the compass (read by the electric variant and the
    /// speed-error corrector only).
    pub sin_lat_input: T,
    pub cos_lat_input: T,
    /// Drift rates d_α, d_β.
    pub drift_alpha_rad_s: T,
    pub drift_beta_rad_s: T,
    /// Vertical specific force f_U (g in calm water; g − a_down in a seaway).
    pub f_up_m_s2: T,
    /// 1 while the damping is on, 0 while the cut-out holds it off (this step).
    pub damping_on: T,
    /// 1/cos β of the element's tilt (the caller shares one division among several secants).
    pub sec_beta: T,
}

/// Rates of the state and the heading the compass shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompassRates<T = f64> {
    pub alpha_dot: T,
    pub beta_dot: T,
    pub level_filtered_dot: T,
    /// Level s seen along the spin axis.
    pub level_rad: T,
    /// Indicated heading ψ − α, less the estimated speed error when correction is on.
    pub indicated_heading: Angle<T>,
    /// γ̇ and γ̈ of the element's swing (zero when it does not swing).
    pub swing_dot: T,
    pub swing_rate_dot: T,
    /// ẏ of the compensation's and the cut-out's differentiators, δ̇_f of the corrector lag
    /// (zero when the law is off).
    pub comp_filter_dot: T,
    pub cutout_filter_dot: T,
    pub correction_filtered_dot: T,
    /// What each filter follows at this instant: V̂_N = V̂ cos(ψ − α), the log speed V̂, and the
    /// instantaneous correction δ̂ (zero when correction is off); a filter at rest equals it.
    pub comp_filter_input_m_s: T,
    pub cutout_filter_input_m_s: T,
    pub correction_rad: T,
    /// The cut-out's log-derived acceleration (V̂ − y)/τ_c (zero without a cut-out).
    pub log_acceleration_m_s2: T,
    /// Raw heading ψ − α (before any speed-error correction).
    pub heading_raw: Angle<T>,
}

impl CompassParams<f64> {
    /// Undamped natural period 2π/√(u_N(u_N + K/H)) at rest at latitude φ
    /// (docs/models.md).
    pub fn undamped_period_s(&self, earth: &Earth, latitude_rad: f64) -> f64 {
        super::compass_figures::undamped_period_s(
            earth,
            self.spin_momentum_n_m_s,
            self.pendulosity_n_m,
            latitude_rad,
        )
    }
}

/// Heading after the automatic speed-error correction: ψ_raw − δ̂ with
/// tan δ̂ = V̂ cos ψ̂ / (RΩ cos φ̂ + V̂ sin ψ̂) (docs/models.md, speed error),
/// where ψ̂ should be the true heading. The compass only knows its own reading ψ_raw = ψ + δ, so
/// the corrector solves ψ̂ = ψ_raw − δ̂(ψ̂) by fixed-point iteration; two passes leave an error of
/// order δ·(V/RΩ)² (≈ 10⁻⁴ ° at 20 kn). Angles are kept as sin/cos: no trigonometric call.
#[inline(always)]
pub fn speed_corrected_heading<T: Real>(
    earth: &Earth,
    log_speed_m_s: T,
    heading_raw: Angle<T>,
    cos_lat_input: T,
) -> Angle<T> {
    let r_omega_cos = cos_lat_input * (earth.radius_m * earth.rate_rad_s);
    let (x1, y1) = speed_error_xy(log_speed_m_s, r_omega_cos, heading_raw);
    let inv_r1 = T::splat(1.0) / x1.mul_add(x1, y1 * y1).sqrt();
    let first_error = Angle {
        sin: y1 * inv_r1,
        cos: x1 * inv_r1,
    };
    let first_pass = heading_raw.minus(first_error);
    // The second pass's vector is within a few parts in 10³ of the first's length: its 1/r is
    // refined from the first's instead of taken afresh.
    let (x2, y2) = speed_error_xy(log_speed_m_s, r_omega_cos, first_pass);
    heading_raw.minus(Angle::from_xy_near(x2, y2, inv_r1))
}

/// (x, y) = (RΩ cos φ̂ + V̂ sin ψ̂, V̂ cos ψ̂), whose direction is δ̂ at the heading estimate ψ̂.
/// A function, not a closure, here and wherever the kernel computes: a closure is compiled on
/// its own, without the AVX-512 kernel's target features, and every vector operation in it
/// becomes a call.
#[inline(always)]
fn speed_error_xy<T: Real>(log_speed_m_s: T, r_omega_cos: T, heading: Angle<T>) -> (T, T) {
    (
        log_speed_m_s.mul_add(heading.sin, r_omega_cos),
        log_speed_m_s * heading.cos,
    )
}

/// Right-hand side of the precession equations with the variant's control torques
/// (docs/models.md, the variants table; Guo 1985 ch. 6). `alpha` and `beta`
/// are the sin/cos of `x.alpha_rad` and `x.beta_rad` (the caller may have them cheaper than a
/// trigonometric call); `swing` those of `x.swing_rad` when the element swings.
#[inline(always)]
pub fn compass_rates<T: Real>(
    p: &CompassParams<T>,
    earth: &Earth,
    x: &CompassState<T>,
    alpha: Angle<T>,
    beta: Angle<T>,
    swing: Option<Angle<T>>,
    inp: &CompassInputs<T>,
) -> CompassRates<T> {
    let h = p.spin_momentum_n_m_s;
    let fm = &inp.frame;
    let (sa, ca) = (alpha.sin, alpha.cos);
    let sb = beta.sin;
    let sec_b = inp.sec_beta;
    let g = earth.gravity_m_s2;
    // Reciprocals of what is divided by more than once or in every evaluation: the constants'
    // and the run's parameters' are loop-invariant (the compiler takes them out of the
    // integration loop); 1/cos β comes with the inputs.
    let inv_g = 1.0 / g;
    let inv_r = 1.0 / earth.radius_m;
    let inv_h = T::splat(1.0) / h;
    let zero = T::splat(0.0);
    // Specific force along the spin axis's horizontal direction and along e_α (across it).
    let f_along = fm.f_north_m_s2.mul_add(ca, fm.f_east_m_s2 * sa);
    let f_across = fm.f_east_m_s2.mul_add(ca, -(fm.f_north_m_s2 * sa));
    // The pendulum d = l (sin γ e_α − cos γ e_up) under the specific force f feels the torque
    // −m d × f; with K = m g l its components are −K (f_U sin β/g + f_∥ cos γ/g) about e_α (the
    // level s), −K f_∥ sin γ/g about the vertical, and −(K/g)(f_U sin γ + f_⊥ cos γ) about the
    // spin axis, which swings the element. With γ = 0 and f_U = g this is s = sin β + f_∥/g.
    let (level, swing_torque_up, swing_dot, swing_rate_dot) = match (p.swing, swing) {
        (Some(sw), Some(gamma)) => {
            let level = sb.mul_add(inp.f_up_m_s2, gamma.cos * f_along) * inv_g;
            // γ̈ = −(ω_p²/g)(f_U sin γ + f_⊥ cos γ) − 2ζ_p ω_p γ̇ (I = K/ω_p²).
            (
                level,
                -p.pendulosity_n_m * gamma.sin * f_along * inv_g,
                x.swing_rate_rad_s,
                -sw.omega_rad_s
                    * sw.omega_rad_s
                    * inv_g
                    * (inp.f_up_m_s2 * gamma.sin + f_across * gamma.cos)
                    - sw.damping_ratio * 2.0 * sw.omega_rad_s * x.swing_rate_rad_s,
            )
        }
        // γ ≡ 0: cos γ = 1 drops out exactly; the vertical torque is the signed zero
        // −K·0·f_∥ (kept so sums with it round as they always did).
        _ => (
            sb.mul_add(inp.f_up_m_s2, f_along) * inv_g,
            -p.pendulosity_n_m * 0.0 * f_along,
            zero,
            zero,
        ),
    };
    // ψ − α from the sin/cos already at hand.
    let heading_raw = inp.heading.minus(alpha);
    let mut level_filtered_dot = zero;
    // The damping cut-out removes the damping term only (module docs, "Manoeuvre control laws").
    let damping_on = inp.damping_on;
    let v_north_hat = inp.log_speed_m_s * heading_raw.cos;
    // Acceleration compensation: d̂ = (V̂_N − y)/τ_a, s_c = s − d̂/g (electric only).
    let (comp_filter_dot, control_level) = match p.accel_compensation_tau_s {
        Some(tau) => {
            let d_hat = (v_north_hat - x.comp_filter_m_s) * (T::splat(1.0) / tau);
            (d_hat, level - d_hat * inv_g)
        }
        None => (zero, level),
    };
    // The cut-out's own differentiator of the log speed.
    let (cutout_filter_dot, log_acceleration_m_s2) = match p.cutout {
        Some(c) => {
            let a = (inp.log_speed_m_s - x.cutout_filter_m_s) * (T::splat(1.0) / c.filter_tau_s);
            (a, a)
        }
        None => (zero, zero),
    };
    let (m_e, m_u) = match p.variant {
        // M_E = −K s
        CompassVariant::Undamped => (-p.pendulosity_n_m * level, swing_torque_up),
        // M_E = −K s − C ṡ, ṡ seen through the oil vessel's first-order lag: ṡ_f = (s − s_f)/τ.
        CompassVariant::HorizontalDamping => {
            level_filtered_dot = (level - x.level_filtered_rad) * (T::splat(1.0) / p.damping_lag_s);
            (
                (-p.pendulosity_n_m).mul_add(
                    level,
                    -(damping_on * p.horizontal_damping_n_m_s * level_filtered_dot),
                ),
                swing_torque_up,
            )
        }
        // M_E = −K s, M_U = −D s
        CompassVariant::VerticalDamping => (
            -p.pendulosity_n_m * level,
            (-damping_on * p.vertical_damping_n_m).mul_add(level, swing_torque_up),
        ),
        // M_E = −K_h s − H û_U, M_U = −K_v s − H V̂_N/R with û_U, V̂_N from the log and latitude
        // inputs; s is the compensated level s_c when acceleration compensation is on.
        CompassVariant::Electric => {
            let level = control_level;
            let v_east_hat = inp.log_speed_m_s * heading_raw.sin;
            let sec_lat_hat = T::splat(1.0) / inp.cos_lat_input;
            let tan_lat_hat = inp.sin_lat_input * sec_lat_hat;
            let u_up_hat = inp.sin_lat_input * earth.rate_rad_s + v_east_hat * tan_lat_hat * inv_r;
            let k_h = match p.horizontal_gain_n_m {
                Some(k_h) => k_h,
                // K_h = H g / (R Ω cos φ̂): Schuler tuning at the set latitude.
                None => {
                    h * sec_lat_hat * (earth.gravity_m_s2 / (earth.radius_m * earth.rate_rad_s))
                }
            };
            (
                -k_h * level - h * u_up_hat,
                -damping_on * p.vertical_gain_n_m * level - h * v_north_hat * inv_r,
            )
        }
    };
    // In fused multiply-adds: α̇ = u_U − tan β (u_E sin α + u_N cos α) + M_E/(H cos β) + d_α,
    // β̇ = u_N sin α − u_E cos α + M_U/H + d_β.
    let across_rate = fm.u_east_rad_s.mul_add(sa, fm.u_north_rad_s * ca);
    let alpha_dot = (m_e * inv_h)
        .mul_add(sec_b, (-(sb * sec_b)).mul_add(across_rate, fm.u_up_rad_s))
        + inp.drift_alpha_rad_s;
    let beta_dot = fm.u_north_rad_s.mul_add(sa, -(fm.u_east_rad_s * ca))
        + m_u.mul_add(inv_h, inp.drift_beta_rad_s);
    let (indicated_heading, correction_rad, correction_filtered_dot) = if p.speed_error_correction {
        let corrected =
            speed_corrected_heading(earth, inp.log_speed_m_s, heading_raw, inp.cos_lat_input);
        match p.corrector_lag_s {
            None => (corrected, zero, zero),
            // δ̇_f = (δ̂ − δ_f)/τ_δ; the indication is ψ − α − δ_f.
            Some(tau) => {
                let delta_hat = heading_raw.minus(corrected).angle_rad();
                (
                    heading_raw.minus(Angle::of_libm(x.correction_filtered_rad)),
                    delta_hat,
                    (delta_hat - x.correction_filtered_rad) * (T::splat(1.0) / tau),
                )
            }
        }
    } else {
        (heading_raw, zero, zero)
    };
    CompassRates {
        alpha_dot,
        beta_dot,
        level_filtered_dot,
        level_rad: level,
        indicated_heading,
        swing_dot,
        swing_rate_dot,
        comp_filter_dot,
        cutout_filter_dot,
        correction_filtered_dot,
        comp_filter_input_m_s: v_north_hat,
        cutout_filter_input_m_s: inp.log_speed_m_s,
        correction_rad,
        log_acceleration_m_s2,
        heading_raw,
    }
}
