//! Random voyages: after the configured legs, legs of exponentially distributed duration with
//! a uniform course change and a uniform speed, until the end of the study.

use super::voyage::Leg;
use crate::config::{RandomVoyageConfig, TurnDirection};
use crate::units::*;
use rand::Rng;
use rand_distr::{Distribution, Exp};

/// Appends random legs to `legs` up to `duration_s`. The first random leg starts at
/// `configured_end_s` (the end of the configured legs); with no configured legs the ship starts
/// on a random course at a random speed.
pub fn extend_with_random_legs<R: Rng>(
    legs: &mut Vec<Leg>,
    configured_end_s: f64,
    cfg: &RandomVoyageConfig,
    duration_s: f64,
    rng: &mut R,
) {
    let mean_s = cfg.mean_leg_h * S_PER_H;
    let exp = Exp::new(1.0 / mean_s).expect("mean_leg_h > 0 is validated");
    let speed = |rng: &mut R| {
        (cfg.speed_min_kn + (cfg.speed_max_kn - cfg.speed_min_kn) * rng.random::<f64>())
            * M_S_PER_KN
    };
    let mut next_start_s = configured_end_s;
    if legs.is_empty() {
        let course_rad = rng.random::<f64>() * std::f64::consts::TAU;
        let speed_m_s = speed(rng);
        legs.push(Leg {
            start_s: 0.0,
            course_rad,
            speed_m_s,
            turn: TurnDirection::Shortest,
        });
        next_start_s = dwell_s(&exp, mean_s, rng);
    }
    while next_start_s < duration_s {
        let last_course_rad = legs.last().expect("non-empty").course_rad;
        let change_rad =
            (2.0 * rng.random::<f64>() - 1.0) * cfg.max_course_change_deg * RAD_PER_DEG;
        let speed_m_s = speed(rng);
        legs.push(Leg {
            start_s: next_start_s,
            course_rad: last_course_rad + change_rad,
            speed_m_s,
            turn: TurnDirection::Shortest,
        });
        next_start_s += dwell_s(&exp, mean_s, rng);
    }
}

/// Time on one random leg: exponential, but a tenth of the mean at least (back-to-back
/// manoeuvres seconds apart are not a voyage).
fn dwell_s<R: Rng>(exp: &Exp<f64>, mean_s: f64, rng: &mut R) -> f64 {
    exp.sample(rng).max(0.1 * mean_s)
}
