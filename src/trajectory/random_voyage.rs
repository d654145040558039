//! Random voyages: after the configured legs, legs of exponentially distributed duration with
//! a uniform course change and a uniform speed, until the end of the study.

use super::config::{RandomVoyageConfig, TurnDirection};
use super::voyage::Leg;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stream_rng;
    use crate::units::wrap_rad_pi;

    #[test]
    fn random_legs_fill_the_voyage_within_their_limits() {
        let cfg = RandomVoyageConfig {
            mean_leg_h: 2.0,
            max_course_change_deg: 40.0,
            speed_min_kn: 8.0,
            speed_max_kn: 16.0,
        };
        let duration_s = 48.0 * S_PER_H;
        let mut total_legs = 0;
        for run in 0..50 {
            let mut legs = Vec::new();
            extend_with_random_legs(
                &mut legs,
                0.0,
                &cfg,
                duration_s,
                &mut stream_rng(9, "rv", run),
            );
            assert_eq!(legs[0].start_s, 0.0);
            for w in legs.windows(2) {
                assert!(w[1].start_s - w[0].start_s >= 0.1 * cfg.mean_leg_h * S_PER_H - 1e-9);
                assert!(
                    wrap_rad_pi(w[1].course_rad - w[0].course_rad).abs()
                        <= 40.0 * RAD_PER_DEG + 1e-12
                );
            }
            assert!(legs.last().unwrap().start_s < duration_s);
            for l in &legs {
                assert!((8.0 * M_S_PER_KN..=16.0 * M_S_PER_KN).contains(&l.speed_m_s));
            }
            total_legs += legs.len();
        }
        // Exponential dwell of mean 2 h (floored at 0.2 h): about 24 legs per 48 h.
        let mean_legs = total_legs as f64 / 50.0;
        assert!((20.0..28.0).contains(&mean_legs), "{mean_legs}");
    }

    #[test]
    fn random_legs_start_after_the_configured_ones() {
        let cfg = RandomVoyageConfig {
            mean_leg_h: 1.0,
            max_course_change_deg: 10.0,
            speed_min_kn: 5.0,
            speed_max_kn: 5.0,
        };
        let first = Leg {
            start_s: 0.0,
            course_rad: 1.0,
            speed_m_s: 3.0,
            turn: TurnDirection::Shortest,
        };
        let mut legs = vec![first];
        extend_with_random_legs(
            &mut legs,
            7200.0,
            &cfg,
            36_000.0,
            &mut stream_rng(1, "rv", 0),
        );
        assert_eq!(legs[0], first);
        assert_eq!(legs[1].start_s, 7200.0);
    }
}
