//! The marine system's integration kernel, written once over [`Real`]: `T = f64` steps one run,
//! `T = Lanes` a block of runs side by side (each state component one array across the
//! block). What differs between runs (parameters, voyages, seaways, noise, the cut-out's
//! switch, failures) is per lane; which laws are on is the study's and the same for all. A
//! lane does exactly the operations a lone run does, so a block gives every run its own bits.
//!
//! Per step: the time-only motion (hull, ground, seaway) at t, t + h/2, t + h, each once for
//! the block and reused over a steady leg (`VoyageProfile::steady_until_s`); the sensor values
//! (drawn per noise knot an output interval ahead, [`draw_sensors_ahead`]) and the sin/cos
//! anchors of the slowly moving angles at the step start (rotated on from the last step's,
//! [`StepInputs::advanced`]); four right-hand sides ([`eval_angles`]: the first with the
//! anchors themselves, the others expanding about them); then the state check.
//! A step that holds a lane's voyage breakpoint or a noise knot is split there, each lane into
//! its own sub-steps ([`rk4_substep`], the motion's limit from below at a breakpoint), so the
//! inputs are smooth inside every (sub-)step and RK4 keeps its fourth order; the step starts'
//! heading errors feed the largest |error| ([`PeakTracker`], with the left-hand limits where the
//! reading jumps at a noise knot).
//! Compiled per vector unit and per set of moving states (`integrate_lanes`).

use super::peaks::{versine_of, versine_to_deg, versine_under, PeakTracker, ReadingParts};
use super::state_index::*;
use super::{check_state, summarise, DrawnRun, RunSetup, N_METRICS, N_STATE};
use crate::grid::StudyGrid;
use crate::integrate::{rk4_step_rhs, Rhs};
use crate::models::config::CompassVariant;
use crate::models::dead_reckoning::dr_rates;
use crate::models::frame::{frame_motion, GroundRates};
use crate::models::gyrocompass::{
    compass_rates, cutout_excess, CompassInputs, CompassParams, CompassRates, CompassState,
    CutoutParams, CutoutSwitch, SwingParams,
};
use crate::record::{RunFailure, RunSeries};
use crate::simd::fast_trig::sin_cos;
use crate::simd::lanes::{advance_angle, angle_near, cos_near, sin_cos_near, Angle, Real, LANES};
use crate::systems::marine::{compliance, MarineConfig};
use crate::trajectory::sea_state::{axis_at, sea_motion_at, AxisMotion, SeaMotion, SeaState};
use crate::units::{wrap_rad_pi, M_PER_NMI, RAD_PER_DEG};

/// Steps between exact anchors (sin/cos of the slow angles by polynomial); in between, each
/// step rotates the last step's anchors ([`StepInputs::advanced`]). Every output time is
/// anchored afresh as well.
const REANCHOR_STEPS: usize = 64;

/// State vector of one run or a block.
pub(super) type State<T> = [T; N_STATE];

/// What depends on time only (not on the state or on the sensors' per-step noise): the hull's
/// motion, its ground motion with the current, and the seaway's accelerations and yaw.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Motion<T> {
    pub speed_m_s: T,
    pub ground: GroundRates<T>,
    pub f_up_m_s2: T,
    pub true_heading: Angle<T>,
    /// ψ̇: the hull's turn rate plus the seaway's yaw rate.
    pub heading_rate_rad_s: T,
    /// V_N/R (φ̇) and |V| (the distance run's rate).
    pub v_north_over_r_rad_s: T,
    pub ground_speed_m_s: T,
}

/// Sensor values held over one step, and the sin/cos anchors of the slowly moving angles at
/// the step's start (the stages expand about them: `sin_cos_near` for the latitudes,
/// `angle_near` for α and β, both exact to rounding for the changes within a step).
#[derive(Debug, Clone, Copy)]
pub(super) struct StepInputs<T> {
    pub drift_alpha_rad_s: T,
    pub drift_beta_rad_s: T,
    /// The log reads gain·V + bias + noise.
    pub log_gain: T,
    pub log_bias_m_s: T,
    pub log_noise_m_s: T,
    pub lat0_rad: T,
    pub lat0: Angle<T>,
    /// The latitude input's anchor; None when no law reads it (its sin/cos is not computed).
    pub lat_input0: Option<Angle<T>>,
    pub dr_lat0_rad: T,
    pub dr_lat0: Angle<T>,
    pub alpha0_rad: T,
    pub alpha0: Angle<T>,
    pub beta0_rad: T,
    pub beta0: Angle<T>,
    /// 1 while the damping is on, 0 while the cut-out holds it off over this step.
    pub damping_on: T,
}

/// Per-lane sensor values the step inputs are made of.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sensors<T> {
    pub drift_alpha_rad_s: T,
    pub drift_beta_rad_s: T,
    pub log_gain: T,
    pub log_bias_m_s: T,
    pub log_noise_m_s: T,
}

impl<T: Real> StepInputs<T> {
    /// Anchors at `x`; `latitude_input_error_rad` only when a law reads the latitude input.
    #[inline(always)]
    pub fn new(x: &State<T>, s: Sensors<T>, latitude_input_error_rad: Option<T>) -> Self {
        Self::with_anchors(
            x,
            s,
            [
                sin_cos(x[LAT]),
                sin_cos(x[DR_LAT]),
                sin_cos(x[ALPHA]),
                sin_cos(x[BETA]),
            ],
            // A match, not Option::map's closure: see `speed_error_xy` in models::gyrocompass.
            #[allow(clippy::manual_map)]
            match latitude_input_error_rad {
                Some(e) => Some(sin_cos(x[LAT] + e)),
                None => None,
            },
        )
    }

    /// The next step's inputs at `x`, the anchors carried over from `prev`'s by rotating each
    /// through its angle's change over the step ([`advance_angle`]) instead of taking a sin/cos
    /// of its own (the polynomial's ~60 operations per angle become ~17). The caller re-anchors
    /// with [`StepInputs::new`] every few steps, so rounding cannot accumulate.
    #[inline(always)]
    pub fn advanced(
        prev: &Self,
        x: &State<T>,
        s: Sensors<T>,
        latitude_input_error_rad: Option<T>,
    ) -> Self {
        let d_lat = x[LAT] - prev.lat0_rad;
        Self::with_anchors(
            x,
            s,
            [
                advance_angle(prev.lat0, d_lat, || sin_cos(x[LAT])),
                advance_angle(prev.dr_lat0, x[DR_LAT] - prev.dr_lat0_rad, || {
                    sin_cos(x[DR_LAT])
                }),
                advance_angle(prev.alpha0, x[ALPHA] - prev.alpha0_rad, || {
                    sin_cos(x[ALPHA])
                }),
                advance_angle(prev.beta0, x[BETA] - prev.beta0_rad, || sin_cos(x[BETA])),
            ],
            // The latitude input moves with the latitude: the same change. (Matches, not
            // closures, on the kernel's path: see `speed_error_xy` in models::gyrocompass.)
            match (latitude_input_error_rad, prev.lat_input0) {
                (Some(e), Some(a)) => Some(advance_angle(a, d_lat, || sin_cos(x[LAT] + e))),
                (Some(_), None) => unreachable!("anchored when a law reads it"),
                (None, _) => None,
            },
        )
    }

    /// The inputs from the sensors and the sin/cos of latitude, DR latitude, α and β at `x`.
    #[inline(always)]
    fn with_anchors(
        x: &State<T>,
        s: Sensors<T>,
        [lat0, dr_lat0, alpha0, beta0]: [Angle<T>; 4],
        lat_input0: Option<Angle<T>>,
    ) -> Self {
        StepInputs {
            drift_alpha_rad_s: s.drift_alpha_rad_s,
            drift_beta_rad_s: s.drift_beta_rad_s,
            log_gain: s.log_gain,
            log_bias_m_s: s.log_bias_m_s,
            log_noise_m_s: s.log_noise_m_s,
            lat0_rad: x[LAT],
            lat0,
            lat_input0,
            dr_lat0_rad: x[DR_LAT],
            dr_lat0,
            alpha0_rad: x[ALPHA],
            alpha0,
            beta0_rad: x[BETA],
            beta0,
            damping_on: T::splat(1.0),
        }
    }
}

pub(super) struct Eval<T> {
    pub dx: State<T>,
    pub rates: CompassRates<T>,
    pub true_heading: Angle<T>,
    /// The log's reading less its noise (gain·V + bias) and the latitude input's cosine: with
    /// the rates' raw heading, what the indicated heading is made of ([`Eval::reading_parts`]).
    pub log_speed_less_noise_m_s: T,
    pub cos_lat_input: T,
}

impl<T: Real> Eval<T> {
    /// The indicated heading's parts at this evaluation, whose log noise is `inputs`'.
    #[inline(always)]
    fn reading_parts(&self, inputs: &StepInputs<T>) -> ReadingParts<T> {
        ReadingParts {
            heading_raw: self.rates.heading_raw,
            true_heading: self.true_heading,
            log_speed_less_noise_m_s: self.log_speed_less_noise_m_s,
            cos_lat_input: self.cos_lat_input,
            log_noise_m_s: inputs.log_noise_m_s,
        }
    }
}

impl Eval<f64> {
    /// Indicated − true heading, wrapped to (−180°, 180°].
    pub fn heading_error_deg(&self) -> f64 {
        heading_error_deg(self, 0)
    }
}

/// Run `i`'s indicated − true heading, wrapped to (−180°, 180°].
fn heading_error_deg<T: Real>(e: &Eval<T>, i: usize) -> f64 {
    e.rates
        .indicated_heading
        .dir(i)
        .minus(e.true_heading.dir(i))
        .angle_rad()
        / RAD_PER_DEG
}

/// 1 − cos of each run's heading error (indicated − true): rises with |error| up to 180°, so
/// its largest value over the steps gives the largest |error| ([`versine_to_deg`]) with a few
/// vector operations per step instead of an atan2 per run.
#[inline(always)]
fn heading_error_versine<T: Real>(e: &Eval<T>) -> T {
    versine_of(e.rates.indicated_heading, e.true_heading)
}

/// The sin/cos of the slowly moving angles at one evaluation's state.
#[derive(Clone, Copy)]
struct StageAngles<T> {
    lat: Angle<T>,
    cos_dr_lat: T,
    alpha: Angle<T>,
    beta: Angle<T>,
    /// The latitude input's; NaN when no law reads it.
    lat_in: Angle<T>,
}

impl<T: Real> StageAngles<T> {
    /// At `x`, expanded about the step's anchors (exact to rounding for the changes within a
    /// step; `angle_near` falls back to libm beyond).
    #[inline(always)]
    fn near(x: &State<T>, inputs: &StepInputs<T>) -> Self {
        let d_lat = x[LAT] - inputs.lat0_rad;
        StageAngles {
            lat: sin_cos_near(inputs.lat0, d_lat),
            cos_dr_lat: cos_near(inputs.dr_lat0, x[DR_LAT] - inputs.dr_lat0_rad),
            alpha: angle_near(inputs.alpha0_rad, inputs.alpha0, x[ALPHA]),
            beta: angle_near(inputs.beta0_rad, inputs.beta0, x[BETA]),
            lat_in: match inputs.lat_input0 {
                Some(a) => sin_cos_near(a, d_lat),
                None => Self::no_latitude_input(),
            },
        }
    }

    /// At the state the anchors were taken at: the anchors themselves, which is what the
    /// expansions give for a zero change (sin d = 0, cos d = 1: the same numbers), without the
    /// ~50 operations of expanding by zero in each step's first stage.
    #[inline(always)]
    fn at_anchors(inputs: &StepInputs<T>) -> Self {
        StageAngles {
            lat: inputs.lat0,
            cos_dr_lat: inputs.dr_lat0.cos,
            alpha: inputs.alpha0,
            beta: inputs.beta0,
            lat_in: match inputs.lat_input0 {
                Some(a) => a,
                None => Self::no_latitude_input(),
            },
        }
    }

    #[inline(always)]
    fn no_latitude_input() -> Angle<T> {
        Angle {
            sin: T::splat(f64::NAN),
            cos: T::splat(f64::NAN),
        }
    }
}

/// The right-hand side of truth, compass and DR at the motion `mo` and state `x`.
#[inline(always)]
pub(super) fn eval_with<T: Real>(
    earth: &crate::earth::Earth,
    compass: &CompassParams<T>,
    mo: &Motion<T>,
    x: &State<T>,
    inputs: &StepInputs<T>,
) -> Eval<T> {
    eval_angles(earth, compass, mo, x, inputs, StageAngles::near(x, inputs))
}

/// The right-hand side with the stage's sin/cos given: [`StageAngles::near`] for any state,
/// [`StageAngles::at_anchors`] at the state `inputs` was anchored at (a step's start, an output
/// time).
#[inline(always)]
fn eval_angles<T: Real>(
    earth: &crate::earth::Earth,
    compass: &CompassParams<T>,
    mo: &Motion<T>,
    x: &State<T>,
    inputs: &StepInputs<T>,
    angles: StageAngles<T>,
) -> Eval<T> {
    let StageAngles {
        lat,
        cos_dr_lat,
        alpha,
        beta,
        lat_in,
    } = angles;
    // One division for the two latitudes' secants (1/cos φ for tan φ and λ̇, 1/cos φ_dr for
    // λ̇_dr; both cosines are ≥ cos 88°): a division costs as much as ~10 multiplications.
    // 1/cos β has its own: it is on each stage's critical path (β → M_E/(H cos β) → α̇), which
    // waiting for the latitudes would lengthen.
    let inv_both = T::splat(1.0) / (lat.cos * cos_dr_lat);
    let sec_lat = inv_both * cos_dr_lat;
    let sec_dr_lat = inv_both * lat.cos;
    let sec_beta = T::splat(1.0) / beta.cos;
    let frame = frame_motion(earth, lat.sin, lat.cos, sec_lat, &mo.ground);
    let log_speed_less_noise_m_s = inputs.log_gain * mo.speed_m_s + inputs.log_bias_m_s;
    let log_speed_m_s = log_speed_less_noise_m_s + inputs.log_noise_m_s;
    let cin = CompassInputs {
        frame,
        heading: mo.true_heading,
        log_speed_m_s,
        sin_lat_input: lat_in.sin,
        cos_lat_input: lat_in.cos,
        drift_alpha_rad_s: inputs.drift_alpha_rad_s,
        drift_beta_rad_s: inputs.drift_beta_rad_s,
        f_up_m_s2: mo.f_up_m_s2,
        damping_on: inputs.damping_on,
        sec_beta,
    };
    let cs = CompassState {
        alpha_rad: x[ALPHA],
        beta_rad: x[BETA],
        level_filtered_rad: x[LEVEL_FILTERED],
        swing_rad: x[SWING],
        swing_rate_rad_s: x[SWING_RATE],
        comp_filter_m_s: x[COMP_FILTER],
        cutout_filter_m_s: x[CUTOUT_FILTER],
        correction_filtered_rad: x[CORRECTION],
    };
    // A match, not Option::map's closure (as above).
    #[allow(clippy::manual_map)]
    let swing = match compass.swing {
        Some(_) => Some(sin_cos(x[SWING])),
        None => None,
    };
    let rates = compass_rates(compass, earth, &cs, alpha, beta, swing, &cin);
    let r = earth.radius_m;
    let (dr_lat_dot, dr_lon_dot) = dr_rates(r, log_speed_m_s, rates.indicated_heading, sec_dr_lat);
    let dx = [
        rates.alpha_dot,
        rates.beta_dot,
        rates.level_filtered_dot,
        mo.v_north_over_r_rad_s,
        mo.ground.v_east_over_r_rad_s * sec_lat,
        dr_lat_dot,
        dr_lon_dot,
        mo.ground_speed_m_s,
        rates.swing_dot,
        rates.swing_rate_dot,
        rates.comp_filter_dot,
        rates.cutout_filter_dot,
        rates.correction_filtered_dot,
    ];
    Eval {
        dx,
        rates,
        true_heading: mo.true_heading,
        log_speed_less_noise_m_s,
        cos_lat_input: lat_in.cos,
    }
}

/// Each live run's metrics at the output time `t_s` (a function the kernel inlines, not a
/// closure of its: see `speed_error_xy` in models::gyrocompass).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn record_outputs<T: Real>(
    systems: &[DrawnRun],
    earth: &crate::earth::Earth,
    compass: &CompassParams<T>,
    r_nmi: f64,
    x: &State<T>,
    t_s: f64,
    cursors: &mut [usize],
    cache: &mut MotionCache<'_, T>,
    si: &StepInputs<T>,
    failed: &[Option<RunFailure>],
    metrics: &mut [Vec<Vec<f64>>],
) {
    let mo = *cache.at(systems, t_s, cursors);
    let e = eval_angles(earth, compass, &mo, x, si, StageAngles::at_anchors(si));
    for i in (0..T::N).filter(|&i| failed[i].is_none()) {
        let north_nmi = (x[DR_LAT].lane(i) - x[LAT].lane(i)) * r_nmi;
        let east_nmi =
            wrap_rad_pi(x[DR_LON].lane(i) - x[LON].lane(i)) * r_nmi * x[LAT].lane(i).cos();
        let out = &mut metrics[i];
        out[0].push(heading_error_deg(&e, i));
        out[1].push(north_nmi);
        out[2].push(east_nmi);
        out[3].push(north_nmi.hypot(east_nmi));
    }
}

/// A block's seaways side by side: each harmonic's amplitude, ω and phase and the lever arm
/// as one value per lane, so the seaway's motion (the only part of the time-only motion that
/// changes at every stage in a seaway) is computed for the whole block in vector registers by
/// the same operations [`SeaState::at`](crate::trajectory::sea_state::SeaState::at) does for
/// one run, giving each lane the bits of a lone run.
struct SeaLanes<T> {
    roll: Vec<(T, T, T)>,
    pitch: Vec<(T, T, T)>,
    yaw: Vec<(T, T, T)>,
    lever_arm_frd_m: [T; 3],
}

impl<T: Real> SeaLanes<T> {
    /// The block's seaways, when every lane has one with the same number of harmonics per axis
    /// (one config: every lane has one, or none).
    fn of(systems: &[DrawnRun]) -> Option<Self> {
        systems[0].sea.as_ref()?;
        let seas: Vec<&SeaState> = systems[..T::N]
            .iter()
            .map(|s| s.sea.as_ref().expect("one config: every lane in a seaway"))
            .collect();
        let axis = |pick: fn(&SeaState) -> &AxisMotion| -> Option<Vec<(T, T, T)>> {
            let n = pick(seas[0]).harmonics.len();
            assert!(
                seas.iter().all(|s| pick(s).harmonics.len() == n),
                "one config: the same harmonics in every lane"
            );
            Some(
                (0..n)
                    .map(|j| {
                        let h = |i: usize| pick(seas[i]).harmonics[j];
                        (
                            T::from_fn(|i| h(i).amplitude_rad),
                            T::from_fn(|i| h(i).omega_rad_s),
                            T::from_fn(|i| h(i).phase_rad),
                        )
                    })
                    .collect(),
            )
        };
        Some(SeaLanes {
            roll: axis(|s| &s.roll)?,
            pitch: axis(|s| &s.pitch)?,
            yaw: axis(|s| &s.yaw)?,
            lever_arm_frd_m: std::array::from_fn(|k| T::from_fn(|i| seas[i].lever_arm_frd_m[k])),
        })
    }

    /// Every lane's seaway motion at its time `t_s`.
    #[inline(always)]
    fn at(&self, t_s: T) -> SeaMotion<T> {
        let axis = |h: &[(T, T, T)]| axis_at(h.iter().copied(), t_s);
        sea_motion_at(
            &axis(&self.roll),
            &axis(&self.pitch),
            (!self.yaw.is_empty()).then(|| axis(&self.yaw)).as_ref(),
            &self.lever_arm_frd_m,
        )
    }
}

/// Every lane's seaway motion at `t_s`, as out-of-line work compiled for the kernel path.
struct SeaAt<'a, T> {
    sea: &'a SeaLanes<T>,
    t_s: T,
}

impl<T: Real> crate::simd::dispatch::AtWidth for SeaAt<'_, T> {
    type Output = SeaMotion<T>;
    #[inline(always)]
    fn run(self) -> SeaMotion<T> {
        self.sea.at(self.t_s)
    }
}

impl<T: Real> Motion<T> {
    /// The hull's motion (`self`, calm water) with the seaway's added: the lever-arm
    /// acceleration resolved from the course frame into north and east through the course, the
    /// vertical one taken from the specific force, and the hull yawed about its course. The
    /// same operations for one run (`T = f64`) and a block.
    #[inline(always)]
    pub(super) fn with_sea(self, sea: &SeaMotion<T>) -> Motion<T> {
        let mut m = self;
        self.with_sea_into(sea, &mut m);
        m
    }

    /// [`Motion::with_sea`] written into `m` (the same operations, no copy of the motion).
    #[inline(always)]
    pub(super) fn with_sea_into(&self, sea: &SeaMotion<T>, m: &mut Motion<T>) {
        let c = self.true_heading;
        *m = *self;
        m.ground.a_north_m_s2 = m.ground.a_north_m_s2
            + (sea.accel_forward_m_s2 * c.cos - sea.accel_starboard_m_s2 * c.sin);
        m.ground.a_east_m_s2 = m.ground.a_east_m_s2
            + (sea.accel_forward_m_s2 * c.sin + sea.accel_starboard_m_s2 * c.cos);
        m.f_up_m_s2 = m.f_up_m_s2 - sea.accel_down_m_s2;
        // sin and cos of course + yaw by the angle-sum rule (exactly the course's when the
        // seaway has no yaw: sin 0 = 0, cos 0 = 1).
        m.true_heading = Angle {
            sin: c.sin * sea.yaw.cos + c.cos * sea.yaw.sin,
            cos: c.cos * sea.yaw.cos - c.sin * sea.yaw.sin,
        };
        m.heading_rate_rad_s = m.heading_rate_rad_s + sea.yaw_rate_rad_s;
    }
}

/// The block's motion at the last time asked, and until when it stays the same. In a seaway
/// the hull's part is kept while it is steady and only the seaway's is computed per stage.
struct MotionCache<'a, T> {
    t_s: f64,
    /// Every lane's motion is the same from `t_s` until this time (exclusive): −∞ when some
    /// lane is manoeuvring or in a seaway.
    steady_until_s: f64,
    motion: Option<Motion<T>>,
    sea: Option<&'a SeaLanes<T>>,
    /// The hull's calm-water motion at `hull_t_s`, the same until `hull_steady_until_s`.
    hull: Option<Motion<T>>,
    hull_t_s: f64,
    hull_steady_until_s: f64,
}

impl<'a, T: Real> MotionCache<'a, T> {
    fn new(sea: Option<&'a SeaLanes<T>>) -> Self {
        MotionCache {
            t_s: f64::NAN,
            steady_until_s: f64::NEG_INFINITY,
            motion: None,
            sea,
            hull: None,
            hull_t_s: f64::NAN,
            hull_steady_until_s: f64::NEG_INFINITY,
        }
    }

    #[inline(always)]
    fn at(&mut self, systems: &[DrawnRun], t_s: f64, cursors: &mut [usize]) -> &Motion<T> {
        let fresh = t_s == self.t_s || (t_s > self.t_s && t_s < self.steady_until_s);
        if !fresh || self.motion.is_none() {
            self.refresh(systems, t_s, cursors);
        }
        self.motion.as_ref().expect("just computed")
    }

    /// Every lane's motion at `t_s`, kept. Written in place and returned by nothing: a block's
    /// motion is hundreds of bytes, and in a seaway this runs twice a step, where copies of it
    /// took about 5 % of the study's time.
    #[inline(never)]
    fn refresh(&mut self, systems: &[DrawnRun], t_s: f64, cursors: &mut [usize]) {
        match self.sea {
            None => {
                let (m, steady) = hull_per_lane(systems, &[t_s; LANES], &[false; LANES], cursors);
                self.steady_until_s = steady;
                self.motion = Some(m);
            }
            Some(sea) => {
                let hull_fresh =
                    t_s == self.hull_t_s || (t_s > self.hull_t_s && t_s < self.hull_steady_until_s);
                if !hull_fresh || self.hull.is_none() {
                    let (h, steady) =
                        hull_per_lane(systems, &[t_s; LANES], &[false; LANES], cursors);
                    (self.hull, self.hull_t_s, self.hull_steady_until_s) = (Some(h), t_s, steady);
                }
                self.steady_until_s = f64::NEG_INFINITY;
                // The seaway's part at the kernel path's width: this function is out of the
                // kernel's loop, so it would otherwise run at the baseline's.
                let t = T::splat(t_s);
                let sea_now = crate::simd::dispatch::at_path_width(SeaAt { sea, t_s: t });
                let hull = self.hull.as_ref().expect("just computed");
                hull.with_sea_into(&sea_now, self.motion.get_or_insert(*hull));
            }
        }
        self.t_s = t_s;
    }
}

/// Every lane's calm-water motion at its own time (`left`: the limit from below, at a
/// breakpoint the step ends on), and until when all of them stay the same.
#[inline(always)]
fn hull_per_lane<T: Real>(
    systems: &[DrawnRun],
    times_s: &[f64; LANES],
    left: &[bool; LANES],
    cursors: &mut [usize],
) -> (Motion<T>, f64) {
    let mut steady = f64::INFINITY;
    let per: [Motion<f64>; LANES] = std::array::from_fn(|i| {
        if i < T::N {
            let (m, until) = systems[i].hull_motion(times_s[i], left[i], &mut cursors[i]);
            steady = steady.min(until);
            m
        } else {
            Motion::default()
        }
    });
    (gather_motion(&per), steady)
}

/// The block's right-hand side over one step (its inputs held).
struct BlockRhs<'a, 'c, T> {
    systems: &'a [DrawnRun],
    earth: &'a crate::earth::Earth,
    compass: &'a CompassParams<T>,
    cache: &'a mut MotionCache<'c, T>,
    cursors: &'a mut [usize],
    inputs: &'a StepInputs<T>,
    /// [`heading_error_versine`] at the step's start and the reading's parts there, set by the
    /// first stage.
    start_versine: T,
    start_parts: ReadingParts<T>,
}

impl<T: Real> Rhs<T, N_STATE> for BlockRhs<'_, '_, T> {
    #[inline(always)]
    fn rhs(&mut self, t: f64, x: &State<T>) -> State<T> {
        let mo = self.cache.at(self.systems, t, self.cursors);
        eval_with(self.earth, self.compass, mo, x, self.inputs).dx
    }

    /// The step's first stage is at the state its inputs were anchored at.
    #[inline(always)]
    fn rhs_at_step_start(&mut self, t: f64, x: &State<T>) -> State<T> {
        let mo = self.cache.at(self.systems, t, self.cursors);
        let at = StageAngles::at_anchors(self.inputs);
        let e = eval_angles(self.earth, self.compass, mo, x, self.inputs, at);
        self.start_versine = heading_error_versine(&e);
        self.start_parts = e.reading_parts(self.inputs);
        e.dx
    }
}

/// Every lane's motion at its own time (`left`: the limit from below, at a breakpoint the step
/// ends on), the seaway's added. Not cached: only the steps split at a breakpoint ask for it.
#[inline(always)]
fn motion_per_lane<T: Real>(
    systems: &[DrawnRun],
    sea: Option<&SeaLanes<T>>,
    times_s: &[f64; LANES],
    left: &[bool; LANES],
    cursors: &mut [usize],
) -> Motion<T> {
    let (hull, _) = hull_per_lane(systems, times_s, left, cursors);
    match sea {
        None => hull,
        Some(sea) => hull.with_sea(&sea.at(T::from_fn(|i| times_s[i]))),
    }
}

/// One sub-step of a step split at breakpoints: RK4 in each lane from `t0_s[i]` over `h_s[i]`
/// (0: the lane has reached the step's end and stays as it is, x + k·0 = x), the last stage at
/// `t1_s[i]` as the limit from below where `left[i]` (a turn's or speed change's start or end:
/// the motion's rates jump there, and the step must integrate the rates before the jump). The
/// same operations, in the same order, as [`rk4_step_rhs`] with [`BlockRhs`], so a lane whose
/// sub-step is the whole step gets the bits of an unsplit step. Returns
/// [`heading_error_versine`] at the sub-step's start and the reading's parts there.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn rk4_substep<T: Real, const ACTIVE: u32>(
    x: &mut State<T>,
    t0_s: &[f64; LANES],
    h_s: &[f64; LANES],
    t1_s: &[f64; LANES],
    left: &[bool; LANES],
    systems: &[DrawnRun],
    sea: Option<&SeaLanes<T>>,
    earth: &crate::earth::Earth,
    compass: &CompassParams<T>,
    cursors: &mut [usize],
    inputs: &StepInputs<T>,
) -> (T, ReadingParts<T>) {
    let on = |i: usize| ACTIVE & (1 << i) != 0;
    let half = T::from_fn(|i| 0.5 * h_s[i]);
    let full = T::from_fn(|i| h_s[i]);
    let sixth = T::from_fn(|i| h_s[i] / 6.0);
    let right = [false; LANES];
    let mid_s: [f64; LANES] = std::array::from_fn(|i| t0_s[i] + 0.5 * h_s[i]);
    let mo = motion_per_lane::<T>(systems, sea, t0_s, &right, cursors);
    let e = eval_angles(
        earth,
        compass,
        &mo,
        x,
        inputs,
        StageAngles::at_anchors(inputs),
    );
    let start_versine = heading_error_versine(&e);
    let start_parts = e.reading_parts(inputs);
    let k1 = e.dx;
    let mut y = *x;
    for i in (0..N_STATE).filter(|&i| on(i)) {
        y[i] = k1[i].mul_add(half, x[i]);
    }
    let mo = motion_per_lane::<T>(systems, sea, &mid_s, &right, cursors);
    let k2 = eval_with(earth, compass, &mo, &y, inputs).dx;
    for i in (0..N_STATE).filter(|&i| on(i)) {
        y[i] = k2[i].mul_add(half, x[i]);
    }
    let k3 = eval_with(earth, compass, &mo, &y, inputs).dx;
    for i in (0..N_STATE).filter(|&i| on(i)) {
        y[i] = k3[i].mul_add(full, x[i]);
    }
    let mo = motion_per_lane::<T>(systems, sea, t1_s, left, cursors);
    let k4 = eval_with(earth, compass, &mo, &y, inputs).dx;
    for i in (0..N_STATE).filter(|&i| on(i)) {
        let slope = (k2[i] + k3[i]).mul_add(T::splat(2.0), k1[i] + k4[i]);
        x[i] = slope.mul_add(sixth, x[i]);
    }
    (start_versine, start_parts)
}

/// Switchings of one lane's cut-out located inside one step at most; past them the switch
/// keeps its state to the step's end (a guard against a threshold the damping's own switching
/// crosses back and forth, as with a zero hold time).
const MAX_SWITCHINGS_PER_STEP: u32 = 8;

/// A located switching instant is within this of the true one (s).
const CROSSING_TOLERANCE_S: f64 = 1e-7;

/// [`cutout_excess`] at one evaluation: the log-derived acceleration and the rate of the raw
/// heading, ψ̇ − α̇.
#[inline(always)]
fn excess_at<T: Real>(cp: &CutoutParams<T>, e: &Eval<T>, mo: &Motion<T>) -> T {
    cutout_excess(
        cp,
        e.rates.log_acceleration_m_s2,
        mo.heading_rate_rad_s - e.dx[ALPHA],
    )
}

/// 1 where a lane's damping is on, 0 where its cut-out holds it off.
#[inline]
fn damping_of<T: Real>(switches: &[CutoutSwitch]) -> T {
    T::from_fn(|i| if switches[i].damping_on() { 1.0 } else { 0.0 })
}

/// After a (sub-)step from `x_before` at `t0_s` over `h_s` (lanes in `moved`), with the cut-out's
/// excess `start_excess` at its start and `end_excess` at its end: the lanes whose switch a
/// crossing inside the step changes ([`CutoutSwitch::crossing_inside`]) have it located by
/// regula falsi (Illinois), each trial a sub-step of its own from `x_before` with the same
/// inputs, to [`CROSSING_TOLERANCE_S`], the bracket's end past the crossing taken. A switch
/// going off, or coming back on before the step's end (a hold shorter than the rest of the
/// step), puts the lane back to that instant: `x` holds the lane's state there and the result
/// names the time, from which the caller steps on. A release after the step's end is the
/// switch's own ([`CutoutSwitch::release_s`]), a breakpoint of a later step.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn cutout_crossings<T: Real, const ACTIVE: u32>(
    x: &mut State<T>,
    x_before: &State<T>,
    t0_s: &[f64; LANES],
    h_s: &[f64; LANES],
    start_excess: &[f64; LANES],
    end_excess: &T,
    moved: &[bool; LANES],
    switches: &mut [CutoutSwitch],
    hold_s: &[f64],
    systems: &[DrawnRun],
    sea: Option<&SeaLanes<T>>,
    earth: &crate::earth::Earth,
    compass: &CompassParams<T>,
    cursors: &mut [usize],
    inputs: &StepInputs<T>,
) -> [Option<f64>; LANES] {
    let mut back = [None; LANES];
    let n = T::N;
    let mut locate = [false; LANES];
    for i in (0..n).filter(|&i| moved[i]) {
        locate[i] = switches[i].crossing_inside(end_excess.lane(i));
    }
    if !locate.iter().any(|&l| l) {
        return back;
    }
    let cp = compass.cutout.as_ref().expect("called with a cut-out");
    let right = [false; LANES];
    // The state after a sub-step of `tau[i]` from each lane's start (0: where it was).
    let trial = |tau: &[f64; LANES], cursors: &mut [usize]| {
        let mut y = *x_before;
        let t1: [f64; LANES] = std::array::from_fn(|i| t0_s[i] + tau[i]);
        rk4_substep::<T, ACTIVE>(
            &mut y, t0_s, tau, &t1, &right, systems, sea, earth, compass, cursors, inputs,
        );
        (y, t1)
    };
    // Bracket [a, b] of the crossing in each lane: a before it, b past it (excess > 0 when the
    // switch was on, ≤ 0 when it was exceeding); `side` for Illinois' halving.
    let mut a = [0.0; LANES];
    let mut b = *h_s;
    let mut ga = *start_excess;
    let mut gb: [f64; LANES] = std::array::from_fn(|i| end_excess.lane(i));
    let up: [bool; LANES] = std::array::from_fn(|i| i < n && switches[i].damping_on());
    let mut side = [0i8; LANES];
    for _ in 0..64 {
        let open: [bool; LANES] =
            std::array::from_fn(|i| locate[i] && b[i] - a[i] > CROSSING_TOLERANCE_S);
        if !open.iter().any(|&o| o) {
            break;
        }
        let tau: [f64; LANES] = std::array::from_fn(|i| {
            if !open[i] {
                return 0.0;
            }
            let c = b[i] - gb[i] * (b[i] - a[i]) / (gb[i] - ga[i]);
            if c > a[i] && c < b[i] {
                c
            } else {
                0.5 * (a[i] + b[i])
            }
        });
        let (y, t1) = trial(&tau, cursors);
        let mo = motion_per_lane::<T>(systems, sea, &t1, &right, cursors);
        let g = excess_at(cp, &eval_with(earth, compass, &mo, &y, inputs), &mo);
        for i in (0..n).filter(|&i| open[i]) {
            let gc = g.lane(i);
            let past = if up[i] { gc > 0.0 } else { gc <= 0.0 };
            if past {
                (b[i], gb[i]) = (tau[i], gc);
                if side[i] == 1 {
                    ga[i] *= 0.5;
                }
                side[i] = 1;
            } else {
                (a[i], ga[i]) = (tau[i], gc);
                if side[i] == -1 {
                    gb[i] *= 0.5;
                }
                side[i] = -1;
            }
        }
    }
    // Each lane's switching instant, and how far into the step it is put back (0: not).
    let mut tau = [0.0; LANES];
    for i in (0..n).filter(|&i| locate[i]) {
        let t_cross = t0_s[i] + b[i];
        let was_on = up[i];
        switches[i].crossed(t_cross, hold_s[i]);
        if was_on {
            // A crossing at the sub-step's very end needs no put-back: the sub-step already
            // ends there, with the motion's limit from below a re-integration would not take.
            if b[i] < h_s[i] {
                tau[i] = b[i];
            }
        } else if t_cross + hold_s[i] < t0_s[i] + h_s[i] {
            tau[i] = t_cross + hold_s[i] - t0_s[i];
        }
    }
    if tau.iter().all(|&v| v == 0.0) {
        return back;
    }
    let (y, t1) = trial(&tau, cursors);
    for i in (0..n).filter(|&i| tau[i] > 0.0) {
        for k in 0..N_STATE {
            x[k].set_lane(i, y[k].lane(i));
        }
        back[i] = Some(t1[i]);
    }
    back
}

/// A block's motion from each lane's.
#[inline]
fn gather_motion<T: Real>(per: &[Motion<f64>; LANES]) -> Motion<T> {
    let f = |g: fn(&Motion<f64>) -> f64| T::from_fn(|i| g(&per[i]));
    Motion {
        speed_m_s: f(|m| m.speed_m_s),
        ground: GroundRates {
            v_north_m_s: f(|m| m.ground.v_north_m_s),
            v_east_m_s: f(|m| m.ground.v_east_m_s),
            a_north_m_s2: f(|m| m.ground.a_north_m_s2),
            a_east_m_s2: f(|m| m.ground.a_east_m_s2),
            u_east_rad_s: f(|m| m.ground.u_east_rad_s),
            v_east_over_r_rad_s: f(|m| m.ground.v_east_over_r_rad_s),
        },
        f_up_m_s2: f(|m| m.f_up_m_s2),
        true_heading: Angle {
            sin: f(|m| m.true_heading.sin),
            cos: f(|m| m.true_heading.cos),
        },
        heading_rate_rad_s: f(|m| m.heading_rate_rad_s),
        v_north_over_r_rad_s: f(|m| m.v_north_over_r_rad_s),
        ground_speed_m_s: f(|m| m.ground_speed_m_s),
    }
}

/// A block's compass parameters from each lane's (the laws switched on are the study's, the
/// same in every lane).
fn gather_compass<T: Real>(p: &[CompassParams]) -> CompassParams<T> {
    let f = |g: &dyn Fn(&CompassParams) -> f64| T::from_fn(|i| g(&p[i]));
    let p0 = &p[0];
    CompassParams {
        variant: p0.variant,
        spin_momentum_n_m_s: f(&|c| c.spin_momentum_n_m_s),
        pendulosity_n_m: f(&|c| c.pendulosity_n_m),
        horizontal_damping_n_m_s: f(&|c| c.horizontal_damping_n_m_s),
        damping_lag_s: f(&|c| c.damping_lag_s),
        vertical_damping_n_m: f(&|c| c.vertical_damping_n_m),
        horizontal_gain_n_m: p0
            .horizontal_gain_n_m
            .map(|_| f(&|c| c.horizontal_gain_n_m.expect("same laws in every lane"))),
        vertical_gain_n_m: f(&|c| c.vertical_gain_n_m),
        speed_error_correction: p0.speed_error_correction,
        swing: p0.swing.map(|_| SwingParams {
            omega_rad_s: f(&|c| c.swing.expect("same laws").omega_rad_s),
            damping_ratio: f(&|c| c.swing.expect("same laws").damping_ratio),
        }),
        accel_compensation_tau_s: p0
            .accel_compensation_tau_s
            .map(|_| f(&|c| c.accel_compensation_tau_s.expect("same laws"))),
        cutout: p0.cutout.map(|_| CutoutParams {
            acceleration_threshold_m_s2: f(&|c| {
                c.cutout.expect("same laws").acceleration_threshold_m_s2
            }),
            turn_rate_threshold_rad_s: f(&|c| {
                c.cutout.expect("same laws").turn_rate_threshold_rad_s
            }),
            hold_s: f(&|c| c.cutout.expect("same laws").hold_s),
            filter_tau_s: f(&|c| c.cutout.expect("same laws").filter_tau_s),
        }),
        corrector_lag_s: p0
            .corrector_lag_s
            .map(|_| f(&|c| c.corrector_lag_s.expect("same laws"))),
    }
}

/// True when every lane's state passes `check_state` (finite, inside the model's domain):
/// arithmetic over the block, so the lanes are looked at one by one only when one fails.
/// Only the components in `ACTIVE` are looked at: the others keep the values they started with,
/// which passed.
#[inline(always)]
fn state_in_domain<T: Real, const ACTIVE: u32>(x: &State<T>) -> bool {
    // v·0 is ±0 for a finite v and NaN for an infinite or NaN one.
    let mut finite = T::splat(0.0);
    for (i, v) in x.iter().enumerate() {
        if ACTIVE & (1 << i) != 0 {
            finite = finite + *v * 0.0;
        }
    }
    #[inline(always)]
    fn margin<T: Real>(v: T, limit_deg: f64) -> T {
        v.abs() - limit_deg * RAD_PER_DEG
    }
    finite.all(|v| v == 0.0)
        && (ACTIVE & (1 << SWING) == 0 || margin(x[SWING], 60.0).all(|v| v <= 0.0))
        && margin(x[BETA], 80.0).all(|v| v <= 0.0)
        && margin(x[LAT], 88.0).all(|v| v <= 0.0)
        && margin(x[DR_LAT], 88.0).all(|v| v <= 0.0)
}

/// Each lane's sensor values over the coming step (at t = 0; the steps take theirs from
/// [`draw_sensors_ahead`], which gathers the same five values; not a call of it, since a second
/// call site changes how the compiler inlines it into the kernel).
#[inline(always)]
fn sensors_now<T: Real>(setups: &[RunSetup]) -> Sensors<T> {
    Sensors {
        drift_alpha_rad_s: T::from_fn(|i| setups[i].drift_alpha.value_rad_s()),
        drift_beta_rad_s: T::from_fn(|i| setups[i].drift_beta.value_rad_s()),
        log_gain: T::from_fn(|i| setups[i].log.gain()),
        log_bias_m_s: T::from_fn(|i| setups[i].log.bias_m_s()),
        log_noise_m_s: T::from_fn(|i| setups[i].log.noise_m_s()),
    }
}

/// Each lane's sensor values over the noise intervals `first_knot..=last_knot` (`out[j −
/// first_knot]` over [j·Δn, (j+1)·Δn), Δn the study's noise interval), drawn ahead from each
/// run's own streams; `knot_now` is the interval the processes are at, and is left at
/// `last_knot`. Every process draws once per knot in knot order, so its path does not depend on
/// the step, and one lane's processes are advanced in one tight loop instead of inside the
/// kernel (per-step draws and their gathering would be paid at every step of every lane).
fn draw_sensors_ahead<T: Real>(
    setups: &mut [RunSetup],
    knot_now: &mut u64,
    first_knot: u64,
    last_knot: u64,
    out: &mut Vec<Sensors<T>>,
) {
    debug_assert!(*knot_now <= first_knot && first_knot <= last_knot);
    let skip = first_knot - *knot_now;
    let knots = (last_knot - first_knot) as usize;
    *knot_now = last_knot;
    let zero = T::splat(0.0);
    out.clear();
    out.resize(
        knots + 1,
        Sensors {
            drift_alpha_rad_s: zero,
            drift_beta_rad_s: zero,
            log_gain: zero,
            log_bias_m_s: zero,
            log_noise_m_s: zero,
        },
    );
    for (i, s) in setups.iter_mut().enumerate() {
        for _ in 0..skip {
            s.drift_alpha.step();
            s.drift_beta.step();
            s.log.step();
        }
        let (gain, bias) = (s.log.gain(), s.log.bias_m_s());
        for (k, o) in out.iter_mut().enumerate() {
            o.drift_alpha_rad_s.set_lane(i, s.drift_alpha.value_rad_s());
            o.drift_beta_rad_s.set_lane(i, s.drift_beta.value_rad_s());
            o.log_gain.set_lane(i, gain);
            o.log_bias_m_s.set_lane(i, bias);
            o.log_noise_m_s.set_lane(i, s.log.noise_m_s());
            if k < knots {
                s.drift_alpha.step();
                s.drift_beta.step();
                s.log.step();
            }
        }
    }
}

/// [`integrate_block`] with the moving state components `ACTIVE` (a bit each): the kernel's
/// body, inlined into each kernel path's copy ([`crate::simd::dispatch`]), so it is compiled
/// with that path's instructions. Its closures hold no arithmetic on `T` (they would be
/// compiled apart, without them).
#[inline(always)]
fn integrate_states<const ACTIVE: u32, T: Real>(
    grid: &StudyGrid,
    m: &MarineConfig,
    setups: &mut [RunSetup],
    x0: &[State<f64>],
    settle_t0_deg: &[f64],
) -> Vec<Result<RunSeries, RunFailure>> {
    let n = T::N;
    assert!(setups.len() == n && x0.len() == n);
    let systems: Vec<DrawnRun> = setups.iter().map(|s| s.system.clone()).collect();
    let earth = systems[0].earth;
    let compass: CompassParams<T> =
        gather_compass(&systems.iter().map(|s| s.compass).collect::<Vec<_>>());
    let lat_err: Option<T> = uses_latitude_input(&systems[0].compass)
        .then(|| T::from_fn(|i| systems[i].latitude_input_error_rad));
    let n_out = grid.output_count();
    let steps_per_out = grid.steps_per_output();
    let h = grid.step_s;
    let mut metrics: Vec<Vec<Vec<f64>>> = (0..n)
        .map(|_| (0..N_METRICS).map(|_| Vec::with_capacity(n_out)).collect())
        .collect();
    let r_nmi = earth.radius_m / M_PER_NMI;
    let mut x: State<T> = std::array::from_fn(|k| T::from_fn(|i| x0[i][k]));
    let mut cursors = vec![0usize; n];
    let sea = SeaLanes::<T>::of(&systems);
    let mut cache = MotionCache::<T>::new(sea.as_ref());
    let mut failed: Vec<Option<RunFailure>> = (0..n).map(|_| None).collect();
    let mut si = StepInputs::new(&x, sensors_now(setups), lat_err);
    // (A function call, not a closure: see `speed_error_xy` in models::gyrocompass.)
    record_outputs(
        &systems,
        &earth,
        &compass,
        r_nmi,
        &x,
        0.0,
        &mut cursors,
        &mut cache,
        &si,
        &failed,
        &mut metrics,
    );
    // Damping cut-out: each lane's switch, and its hold time (module docs of
    // models::gyrocompass, "Damping cut-out").
    let hold_s: Vec<f64> = systems
        .iter()
        .map(|s| s.compass.cutout.map_or(0.0, |c| c.hold_s))
        .collect();
    let mut switches = vec![CutoutSwitch::default(); n];
    let mut step = 0usize;
    let mut n_failed = 0usize;
    // With every lane's sensors steady (biases only, no noise: each process's step changes
    // nothing and draws nothing) their values are gathered once, not once per step.
    let steady = setups.iter().all(RunSetup::sensors_steady);
    // Which lanes' steps end on the noise knots: a run without noise steps as it does alone.
    let lane_noisy: Vec<bool> = setups.iter().map(|s| !s.sensors_steady()).collect();
    let mut sensors_ahead: Vec<Sensors<T>> = Vec::with_capacity(steps_per_out + 1);
    if steady {
        sensors_ahead.push(sensors_now(setups));
    }
    // The noise interval the sensor processes are at, and each lane's next breakpoint.
    let mut knot_now = 0u64;
    let mut next_breakpoint = vec![0usize; n];
    // Largest |heading error| over the steps from the settling window on. An instantaneous
    // speed-error corrector reading a noisy log makes the reading jump at the knots: then the
    // left-hand limit at each (sub-)step start is a sample too, the reading's parts under the
    // noise the last (sub-)step held (`noise_before`, per lane).
    let jumps = !steady && compass.speed_error_correction && compass.corrector_lag_s.is_none();
    let mut peaks = PeakTracker::<T>::new(jumps);
    let mut noise_before = si.log_noise_m_s;
    // The earliest next breakpoint of any lane, and the next noise knot after the step start.
    let earliest_breakpoint = |next: &[usize], switches: &[CutoutSwitch]| {
        (0..n)
            .filter_map(|i| systems[i].breakpoints_s.get(next[i]).copied())
            .chain(switches.iter().filter_map(CutoutSwitch::release_s))
            .fold(f64::INFINITY, f64::min)
    };
    let mut block_breakpoint_s = earliest_breakpoint(&next_breakpoint, &switches);
    let mut next_knot_s = f64::NEG_INFINITY;
    'outputs: for _ in 1..n_out {
        let first_knot = grid.noise_knot_index(step as f64 * h);
        if !steady {
            let last_knot = grid.noise_knot_index((step + steps_per_out) as f64 * h);
            draw_sensors_ahead(
                setups,
                &mut knot_now,
                first_knot,
                last_knot,
                &mut sensors_ahead,
            );
        }
        // Index into `sensors_ahead` at time t: its noise interval's, or the one steady value.
        let ahead = |t: f64| {
            if steady {
                0
            } else {
                (grid.noise_knot_index(t) - first_knot) as usize
            }
        };
        for k in 0..steps_per_out {
            let t = step as f64 * h;
            // The first step of an output interval has the record's inputs (same state, same
            // sensors); the others carry the anchors over, re-anchored every few steps.
            if k > 0 {
                let sensors = sensors_ahead[ahead(t)];
                si = if k % REANCHOR_STEPS == 0 {
                    StepInputs::new(&x, sensors, lat_err)
                } else {
                    StepInputs::advanced(&si, &x, sensors, lat_err)
                };
            }
            // The cut-out at the step's start (the limit from above: a turn's start switches
            // here), and how far each lane is over its thresholds (a crossing's bracket).
            let mut start_excess = [0.0; LANES];
            if let Some(cp) = &compass.cutout {
                let mo = *cache.at(&systems, t, &mut cursors);
                let e = eval_angles(&earth, &compass, &mo, &x, &si, StageAngles::at_anchors(&si));
                let g = excess_at(cp, &e, &mo);
                for i in 0..n {
                    start_excess[i] = g.lane(i);
                    switches[i].observe(t, g.lane(i), hold_s[i]);
                }
                si.damping_on = damping_of(&switches);
            }
            // The step ends on every breakpoint of a lane's voyage, every noise knot and every
            // switching of its cut-out inside it: split into sub-steps there (each lane its
            // own), else one step for the block.
            let t_end = t + h;
            if !steady && next_knot_s <= t {
                next_knot_s = (grid.noise_knot_index(t) + 1) as f64 * grid.noise_interval_s;
            }
            let split = block_breakpoint_s <= t_end
                || (!steady && next_knot_s < t_end && grid.noise_knot_between(t, t_end).is_some());
            let mut lane_t = [t; LANES];
            let mut done = [true; LANES];
            let mut put_backs = [0u32; LANES];
            let mut start_versine = T::splat(0.0);
            let mut start_parts = ReadingParts::zero();
            let step_noise_before = noise_before;
            // Each lane's last sub-step start in this step where it is at a voyage's breakpoint.
            let mut last_corner: [Option<(f64, f64, ReadingParts<f64>)>; LANES] = [None; LANES];
            let mut split_lanes = [false; LANES];
            if split {
                done[..n].fill(false);
            } else {
                let x_start = x;
                let mut rhs = BlockRhs {
                    systems: &systems,
                    earth: &earth,
                    compass: &compass,
                    cache: &mut cache,
                    cursors: &mut cursors,
                    inputs: &si,
                    start_versine: T::splat(0.0),
                    start_parts: ReadingParts::zero(),
                };
                rk4_step_rhs::<_, N_STATE, ACTIVE>(&mut x, t, h, &mut rhs);
                start_versine = rhs.start_versine;
                start_parts = rhs.start_parts;
                noise_before = si.log_noise_m_s;
                if let Some(cp) = &compass.cutout {
                    // A threshold crossed inside the step: the lane goes back to the crossing
                    // and takes the rest of the step as sub-steps.
                    let mo = *cache.at(&systems, t_end, &mut cursors);
                    let g = excess_at(cp, &eval_with(&earth, &compass, &mo, &x, &si), &mo);
                    let moved = [true; LANES];
                    let back = cutout_crossings::<T, ACTIVE>(
                        &mut x,
                        &x_start,
                        &[t; LANES],
                        &[h; LANES],
                        &start_excess,
                        &g,
                        &moved,
                        &mut switches,
                        &hold_s,
                        &systems,
                        sea.as_ref(),
                        &earth,
                        &compass,
                        &mut cursors,
                        &si,
                    );
                    for i in 0..n {
                        if let Some(t_back) = back[i] {
                            lane_t[i] = t_back;
                            done[i] = false;
                            split_lanes[i] = true;
                        }
                    }
                }
            }
            if done.iter().any(|d| !d) {
                // Each round moves every lane not yet at the step's end by one sub-step.
                let mut first_round = split;
                // Lanes whose last sub-step ended on a voyage's breakpoint (the next round's
                // start is a corner), and whether that was their first: a peak before the corner
                // is refined from the step starts before it, one after the last corner of the
                // step from the step starts after it.
                let mut corner_next = [false; LANES];
                let mut first_corner_next = [false; LANES];
                loop {
                    let (mut t0, mut h_l, mut t1) = ([t_end; LANES], [0.0; LANES], [t_end; LANES]);
                    let mut left = [false; LANES];
                    let mut any = false;
                    for i in (0..n).filter(|&i| !done[i]) {
                        let voyage_breakpoint =
                            systems[i].breakpoints_s.get(next_breakpoint[i]).copied();
                        let release = switches[i].release_s().filter(|&r| r > lane_t[i]);
                        let ends = match (voyage_breakpoint, release) {
                            (Some(b), Some(r)) => Some(b.min(r)),
                            (b, r) => b.or(r),
                        };
                        let piece = grid.substep_end(lane_t[i], t, h, t_end, ends, lane_noisy[i]);
                        t0[i] = lane_t[i];
                        h_l[i] = piece.h_s;
                        t1[i] = piece.end_s;
                        // The motion's limit from below only at the voyage's own breakpoints.
                        left[i] = piece.at_breakpoint && voyage_breakpoint == Some(piece.end_s);
                        any = true;
                    }
                    if !any {
                        break;
                    }
                    let mut inputs = if first_round {
                        si
                    } else {
                        let mut sensors = sensors_ahead[0];
                        if !steady {
                            for i in 0..n {
                                let a = &sensors_ahead[ahead(t0[i])];
                                sensors
                                    .drift_alpha_rad_s
                                    .set_lane(i, a.drift_alpha_rad_s.lane(i));
                                sensors
                                    .drift_beta_rad_s
                                    .set_lane(i, a.drift_beta_rad_s.lane(i));
                                sensors.log_gain.set_lane(i, a.log_gain.lane(i));
                                sensors.log_bias_m_s.set_lane(i, a.log_bias_m_s.lane(i));
                                sensors.log_noise_m_s.set_lane(i, a.log_noise_m_s.lane(i));
                            }
                        }
                        let mut fresh = StepInputs::new(&x, sensors, lat_err);
                        fresh.damping_on = si.damping_on;
                        fresh
                    };
                    // The cut-out at each sub-step's start inside the step (a breakpoint, a knot,
                    // a located crossing or a release: the limit from above).
                    let mut round_excess = start_excess;
                    if let (Some(cp), false) = (&compass.cutout, first_round) {
                        let right = [false; LANES];
                        let mo =
                            motion_per_lane::<T>(&systems, sea.as_ref(), &t0, &right, &mut cursors);
                        let at = StageAngles::at_anchors(&inputs);
                        let g = excess_at(
                            cp,
                            &eval_angles(&earth, &compass, &mo, &x, &inputs, at),
                            &mo,
                        );
                        for i in (0..n).filter(|&i| h_l[i] > 0.0) {
                            round_excess[i] = g.lane(i);
                            switches[i].observe(t0[i], g.lane(i), hold_s[i]);
                        }
                        inputs.damping_on = damping_of(&switches);
                    }
                    let x_before = x;
                    let (v, parts) = rk4_substep::<T, ACTIVE>(
                        &mut x,
                        &t0,
                        &h_l,
                        &t1,
                        &left,
                        &systems,
                        sea.as_ref(),
                        &earth,
                        &compass,
                        &mut cursors,
                        &inputs,
                    );
                    if first_round {
                        start_versine = v;
                        start_parts = parts;
                    } else {
                        // Each sub-step start inside the step is a sample of its own (where the
                        // lane moved: a finished lane's value is the next step's), and so is
                        // its left-hand limit where the reading jumps there.
                        let v_left = if jumps {
                            versine_under(&earth, &parts, noise_before)
                        } else {
                            v
                        };
                        for i in (0..n).filter(|&i| h_l[i] > 0.0) {
                            split_lanes[i] = true;
                            if t >= grid.settling_window_s {
                                peaks.sample(i, v.lane(i).max(v_left.lane(i)));
                                if first_corner_next[i] {
                                    let start = (start_versine.lane(i), &start_parts.lane(i));
                                    let corner = (v.lane(i), &parts.lane(i));
                                    let s = (t0[i] - t) / h;
                                    peaks.before_corner(&earth, i, start, s, corner);
                                    peaks.between_corners(&earth, i, start, s, corner);
                                } else if !corner_next[i] {
                                    peaks.inside_piece(i);
                                }
                                last_corner[i] =
                                    corner_next[i].then(|| (t0[i], v.lane(i), parts.lane(i)));
                            }
                            corner_next[i] = false;
                            first_corner_next[i] = false;
                        }
                    }
                    for i in (0..n).filter(|&i| h_l[i] > 0.0) {
                        noise_before.set_lane(i, inputs.log_noise_m_s.lane(i));
                    }
                    let mut back = [None; LANES];
                    if let Some(cp) = &compass.cutout {
                        let mo =
                            motion_per_lane::<T>(&systems, sea.as_ref(), &t1, &left, &mut cursors);
                        let g = excess_at(cp, &eval_with(&earth, &compass, &mo, &x, &inputs), &mo);
                        let moved: [bool; LANES] = std::array::from_fn(|i| {
                            h_l[i] > 0.0 && put_backs[i] < MAX_SWITCHINGS_PER_STEP
                        });
                        back = cutout_crossings::<T, ACTIVE>(
                            &mut x,
                            &x_before,
                            &t0,
                            &h_l,
                            &round_excess,
                            &g,
                            &moved,
                            &mut switches,
                            &hold_s,
                            &systems,
                            sea.as_ref(),
                            &earth,
                            &compass,
                            &mut cursors,
                            &inputs,
                        );
                    }
                    for i in 0..n {
                        if let Some(t_back) = back[i] {
                            // Put back to a switching instant inside this sub-step.
                            put_backs[i] += 1;
                            lane_t[i] = t_back;
                            split_lanes[i] = true;
                            continue;
                        }
                        if left[i] {
                            corner_next[i] = true;
                            first_corner_next[i] = first_round;
                            next_breakpoint[i] += 1;
                            // A corner of the error at the step's end too: no parabola there.
                            split_lanes[i] = true;
                        }
                        if h_l[i] > 0.0 || t1[i] == t_end {
                            lane_t[i] = t1[i];
                            done[i] |= t1[i] == t_end;
                        }
                    }
                    first_round = false;
                }
            }
            if split || compass.cutout.is_some() {
                block_breakpoint_s = earliest_breakpoint(&next_breakpoint, &switches);
            }
            if t >= grid.settling_window_s {
                let start_left = if jumps {
                    versine_under(&earth, &start_parts, step_noise_before)
                } else {
                    start_versine
                };
                peaks.step_start(
                    &earth,
                    &start_versine,
                    &start_left,
                    &start_parts,
                    &split_lanes,
                );
                for (i, corner) in last_corner.iter().enumerate().take(n) {
                    if let Some((t_corner, v, parts)) = *corner {
                        peaks.after_corner(i, (t_end - t_corner) / h, v, parts);
                    }
                }
            }
            step += 1;
            let all_ok = state_in_domain::<T, ACTIVE>(&x);
            if !all_ok {
                for (i, failure) in failed.iter_mut().enumerate() {
                    if failure.is_some() {
                        continue;
                    }
                    let xi: State<f64> = std::array::from_fn(|k| x[k].lane(i));
                    if let Err(e) = check_state(&xi, step as f64 * h) {
                        *failure = Some(e);
                        n_failed += 1;
                    }
                }
            }
            if n_failed == n {
                break 'outputs;
            }
        }
        si = StepInputs::new(&x, sensors_ahead[ahead(step as f64 * h)], lat_err);
        record_outputs(
            &systems,
            &earth,
            &compass,
            r_nmi,
            &x,
            step as f64 * h,
            &mut cursors,
            &mut cache,
            &si,
            &failed,
            &mut metrics,
        );
    }

    metrics
        .into_iter()
        .zip(failed)
        .enumerate()
        .map(|(i, (metrics, failed))| {
            if let Some(e) = failed {
                return Err(e);
            }
            let mut summary = summarise(
                grid,
                &metrics,
                versine_to_deg(peaks.largest.lane(i)),
                x[DISTANCE].lane(i) / M_PER_NMI,
                settle_t0_deg[i],
            );
            if let Some(c) = &m.compliance {
                summary.extend(compliance::evaluate(
                    c,
                    &metrics[0],
                    grid.output_interval_s,
                    x0[i][LAT],
                ));
            }
            Ok(RunSeries { metrics, summary })
        })
        .collect()
}

/// Every state component integrated (the general kernel).
const ALL_STATES: u32 = (1 << N_STATE) - 1;
/// α, β, s_f, the truth and DR positions and the distance run: the states that move when
/// none of the element's swing, the acceleration compensation, the damping cut-out and the
/// corrector lag is on ([`moving_states`]); the others keep their (rest) values.
const PLAIN_STATES: u32 = (1 << SWING) - 1;

/// Which state components move under the study's laws: a kernel is compiled for each set
/// ([`PLAIN_STATES`], [`ALL_STATES`]), the plain one skipping the idle components' stage sums.
fn moving_states(p: &CompassParams) -> u32 {
    let idle = p.swing.is_none()
        && p.accel_compensation_tau_s.is_none()
        && p.cutout.is_none()
        && p.corrector_lag_s.is_none();
    if idle {
        PLAIN_STATES
    } else {
        ALL_STATES
    }
}

/// `$f::<PLAIN_STATES>(args)` when `$plain`, else `$f::<ALL_STATES>(args)`: the kernel copy for
/// the study's moving state set (extra generic arguments follow the state set).
macro_rules! for_state_set {
    ($plain:expr, $f:ident $(<$t:ty>)? ($($arg:expr),*)) => {
        if $plain {
            $f::<PLAIN_STATES $(, $t)?>($($arg),*)
        } else {
            $f::<ALL_STATES $(, $t)?>($($arg),*)
        }
    };
}

/// Integrates `T::N` runs (the caller fills a short block with copies of a live run) from
/// their drawn setups and prepared initial states `x0`: the metric series on the output grid
/// and the summaries of each, or why it failed.
pub(super) fn integrate_block<T: Real>(
    grid: &StudyGrid,
    m: &MarineConfig,
    setups: &mut [RunSetup],
    x0: &[State<f64>],
    settle_t0_deg: &[f64],
) -> Vec<Result<RunSeries, RunFailure>> {
    let plain = moving_states(&setups[0].system.compass) == PLAIN_STATES;
    for_state_set!(plain, integrate_states<T>(grid, m, setups, x0, settle_t0_deg))
}

/// [`integrate_block`] for a block of [`LANES`] runs on the process's kernel path
/// ([`crate::simd::dispatch`]: AVX-512, AVX2 or the portable baseline, chosen at run time, so a
/// portable build still uses the wide units). Element-wise IEEE operations round the same on
/// every unit: the bits do not depend on the path. With 8 lanes, AVX-512 holds a lane block in
/// one register and has 32 of them, so a block's state and the right-hand side's temporaries
/// stay in registers; its block type issues the instructions themselves instead of relying on
/// the autovectoriser. A wider block (two registers a value) does not fit the register file
/// and spills.
pub(super) fn integrate_lanes(
    grid: &StudyGrid,
    m: &MarineConfig,
    setups: &mut [RunSetup],
    x0: &[State<f64>],
    settle_t0_deg: &[f64],
) -> Vec<Result<RunSeries, RunFailure>> {
    crate::simd::dispatch(LaneBlock {
        grid,
        m,
        setups,
        x0,
        settle_t0_deg,
        one_run: false,
    })
}

/// One run through the kernel (`T = f64`), compiled for the process's kernel path: with FMA
/// the kernel's fused multiply-adds are one instruction each instead of a call of libm's `fma`
/// (the same bits either way).
pub(super) fn integrate_one(
    grid: &StudyGrid,
    m: &MarineConfig,
    setup: &mut RunSetup,
    x0: &State<f64>,
    settle_t0_deg: f64,
) -> Result<RunSeries, RunFailure> {
    let setups = std::slice::from_mut(setup);
    let (x0, settle) = (std::slice::from_ref(x0), &[settle_t0_deg][..]);
    let block = LaneBlock {
        grid,
        m,
        setups,
        x0,
        settle_t0_deg: settle,
        one_run: true,
    };
    crate::simd::dispatch(block).pop().expect("one run")
}

/// The kernel's arguments, run on a kernel path: a block on the path's block type, or one run
/// on `f64` (`one_run`).
struct LaneBlock<'a> {
    grid: &'a StudyGrid,
    m: &'a MarineConfig,
    setups: &'a mut [RunSetup],
    x0: &'a [State<f64>],
    settle_t0_deg: &'a [f64],
    one_run: bool,
}

impl crate::simd::PerPath for LaneBlock<'_> {
    type Output = Vec<Result<RunSeries, RunFailure>>;
    #[inline(always)]
    fn run<T: Real>(self) -> Self::Output {
        let Self {
            grid,
            m,
            setups,
            x0,
            settle_t0_deg,
            one_run,
        } = self;
        let plain = moving_states(&setups[0].system.compass) == PLAIN_STATES;
        if one_run {
            for_state_set!(plain, integrate_states<f64>(grid, m, setups, x0, settle_t0_deg))
        } else {
            for_state_set!(plain, integrate_states<T>(grid, m, setups, x0, settle_t0_deg))
        }
    }
}

/// One run through the kernel on [`Counted`](crate::simd::flop_count::Counted) numbers: the
/// floating-point operations the kernel does per run-step, averaged over the whole run (stages,
/// anchors and their periodic re-anchoring, state checks, records), the same arithmetic as
/// [`integrate_one`], so the run's results are its results (a test checks the bits).
pub(super) fn count_flops(
    grid: &StudyGrid,
    m: &MarineConfig,
    setup: &mut RunSetup,
    x0: &State<f64>,
    settle_t0_deg: f64,
) -> (
    crate::simd::flop_count::FlopCounts,
    Result<RunSeries, RunFailure>,
) {
    use crate::simd::flop_count::{take_counts, Counted};
    let setups = std::slice::from_mut(setup);
    take_counts();
    let run =
        integrate_block::<Counted>(grid, m, setups, std::slice::from_ref(x0), &[settle_t0_deg])
            .pop()
            .expect("one run");
    (take_counts(), run)
}

/// Whether a law reads the latitude set on the compass (the electric variant, the speed-error
/// corrector); without one its sin/cos is never computed.
pub(super) fn uses_latitude_input(p: &CompassParams) -> bool {
    p.variant == CompassVariant::Electric || p.speed_error_correction
}
