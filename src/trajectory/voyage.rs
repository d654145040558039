//! A voyage as legs (course steered, speed through the water, duration) joined by finite-rate
//! manoeuvres: at each leg start the ship turns at the turn-rate limit and changes speed at the
//! acceleration limit, both starting together. The heading and speed are piecewise linear in
//! time, so their rates (which drive the ballistic deflection) are piecewise constant.

use super::config::TurnDirection;
use crate::units::{wrap_rad_pi, Dir};
use std::f64::consts::TAU;

/// One commanded leg, in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    pub start_s: f64,
    pub course_rad: f64,
    pub speed_m_s: f64,
    pub turn: TurnDirection,
}

/// Ship's head and speed through the water at one instant, with their rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullMotion {
    pub heading_rad: f64,
    /// sin and cos of `heading_rad`.
    pub heading: Dir,
    pub heading_rate_rad_s: f64,
    pub speed_m_s: f64,
    pub accel_m_s2: f64,
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    start_s: f64,
    heading0_rad: f64,
    heading_rate_rad_s: f64,
    turn_end_s: f64,
    speed0_m_s: f64,
    accel_m_s2: f64,
    accel_end_s: f64,
    /// Heading once the turn is over, as sin/cos: no trigonometry on straight legs.
    end_heading: Dir,
}

impl Segment {
    fn new(
        start_s: f64,
        heading0_rad: f64,
        heading_rate_rad_s: f64,
        turn_end_s: f64,
        speed0_m_s: f64,
        accel_m_s2: f64,
        accel_end_s: f64,
    ) -> Self {
        let end_heading = Dir::of(heading0_rad + heading_rate_rad_s * (turn_end_s - start_s));
        Segment {
            start_s,
            heading0_rad,
            heading_rate_rad_s,
            turn_end_s,
            speed0_m_s,
            accel_m_s2,
            accel_end_s,
            end_heading,
        }
    }

    /// Motion at `t_s`; at a turn's or speed change's end, the rates after it (`left` false) or
    /// before it (`left` true: the limit from below, what a step ending there integrates).
    fn at(&self, t_s: f64, left: bool) -> HullMotion {
        let tau = t_s - self.start_s;
        let before = |end_s: f64| {
            let duration = end_s - self.start_s;
            if left {
                tau <= duration
            } else {
                tau < duration
            }
        };
        let turning = before(self.turn_end_s);
        let turn_t = tau.min(self.turn_end_s - self.start_s);
        let accel_t = tau.min(self.accel_end_s - self.start_s);
        let heading_rad = self.heading0_rad + self.heading_rate_rad_s * turn_t;
        HullMotion {
            heading_rad,
            heading: if turning {
                Dir::of(heading_rad)
            } else {
                self.end_heading
            },
            heading_rate_rad_s: if turning {
                self.heading_rate_rad_s
            } else {
                0.0
            },
            speed_m_s: self.speed0_m_s + self.accel_m_s2 * accel_t,
            accel_m_s2: if before(self.accel_end_s) {
                self.accel_m_s2
            } else {
                0.0
            },
        }
    }
}

/// The hull's motion as a function of time.
#[derive(Debug, Clone)]
pub struct VoyageProfile {
    segments: Vec<Segment>,
}

/// Signed turn from `from` to `to` in the requested direction (starboard = clockwise = +).
fn turn_angle(from_rad: f64, to_rad: f64, dir: TurnDirection) -> f64 {
    match dir {
        TurnDirection::Shortest => wrap_rad_pi(to_rad - from_rad),
        TurnDirection::Starboard => (to_rad - from_rad).rem_euclid(TAU),
        TurnDirection::Port => -(from_rad - to_rad).rem_euclid(TAU),
    }
}

impl VoyageProfile {
    /// Legs must be sorted by start time, the first starting at 0; the ship starts already on
    /// the first leg's course and speed. The last leg lasts until the end of the study.
    pub fn new(legs: &[Leg], turn_rate_rad_s: f64, accel_m_s2: f64) -> Self {
        assert!(!legs.is_empty(), "a voyage needs a leg");
        let first = legs[0];
        let mut segments = vec![Segment::new(
            first.start_s,
            first.course_rad,
            0.0,
            first.start_s,
            first.speed_m_s,
            0.0,
            first.start_s,
        )];
        for leg in &legs[1..] {
            let now = segments.last().expect("non-empty").at(leg.start_s, false);
            let dpsi = turn_angle(now.heading_rad, leg.course_rad, leg.turn);
            let dv = leg.speed_m_s - now.speed_m_s;
            segments.push(Segment::new(
                leg.start_s,
                now.heading_rad,
                turn_rate_rad_s.copysign(dpsi),
                leg.start_s + dpsi.abs() / turn_rate_rad_s,
                now.speed_m_s,
                accel_m_s2.copysign(dv),
                leg.start_s + dv.abs() / accel_m_s2,
            ));
        }
        VoyageProfile { segments }
    }

    /// The time until which the motion stays what it is at `t_s` (the segment `cursor` points
    /// at, after a call of [`VoyageProfile::at`] at `t_s`): the next leg's start once the turn
    /// and the speed change of the current one are over, −∞ while either is under way. Motion
    /// at any time in [t_s, that) is bit for bit the motion at t_s, so a kernel may reuse it.
    #[inline]
    pub fn steady_until_s(&self, t_s: f64, cursor: usize) -> f64 {
        let s = &self.segments[cursor];
        let tau = t_s - s.start_s;
        if tau >= s.turn_end_s - s.start_s && tau >= s.accel_end_s - s.start_s {
            self.segments
                .get(cursor + 1)
                .map_or(f64::INFINITY, |n| n.start_s)
        } else {
            f64::NEG_INFINITY
        }
    }

    /// Motion at `t_s`. `cursor` remembers the segment between calls; times must not decrease
    /// between calls that share a cursor (start a new cursor at 0 to go back).
    #[inline]
    pub fn at(&self, t_s: f64, cursor: &mut usize) -> HullMotion {
        while *cursor + 1 < self.segments.len() && self.segments[*cursor + 1].start_s <= t_s {
            *cursor += 1;
        }
        self.segments[*cursor].at(t_s, false)
    }

    /// Motion at `t_s` as the limit from below: at a breakpoint ([`VoyageProfile::breakpoints_s`])
    /// the rates of the manoeuvre (or leg) that ends there, which is what an RK4 step ending at
    /// the breakpoint must see in its last stage; elsewhere the same as [`VoyageProfile::at`].
    /// Shares `at`'s cursor (times must not decrease).
    #[inline]
    pub fn at_left(&self, t_s: f64, cursor: &mut usize) -> HullMotion {
        while *cursor + 1 < self.segments.len() && self.segments[*cursor + 1].start_s < t_s {
            *cursor += 1;
        }
        self.segments[*cursor].at(t_s, true)
    }

    /// Every time in (0, `until_s`] at which the heading rate or the acceleration jumps: each
    /// leg's start and the ends of its turn and speed change, sorted, each once. Between two of
    /// them the motion is smooth (heading and speed linear in time), so an RK4 step that ends on
    /// each keeps its fourth order.
    pub fn breakpoints_s(&self, until_s: f64) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .segments
            .iter()
            .flat_map(|s| [s.start_s, s.turn_end_s, s.accel_end_s])
            .filter(|&t| t > 0.0 && t <= until_s)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::RAD_PER_DEG;

    fn leg(start_s: f64, course_deg: f64, speed_m_s: f64, turn: TurnDirection) -> Leg {
        Leg {
            start_s,
            course_rad: course_deg * RAD_PER_DEG,
            speed_m_s,
            turn,
        }
    }

    #[test]
    fn turn_and_speed_change_respect_their_rate_limits() {
        let legs = [
            leg(0.0, 350.0, 5.0, TurnDirection::Shortest),
            leg(100.0, 10.0, 10.0, TurnDirection::Shortest),
        ];
        let p = VoyageProfile::new(&legs, 1.0 * RAD_PER_DEG, 0.5);
        let mut c = 0;
        let m = p.at(105.0, &mut c);
        assert!((m.heading_rate_rad_s - RAD_PER_DEG).abs() < 1e-15);
        assert!((m.accel_m_s2 - 0.5).abs() < 1e-15);
        let m = p.at(200.0, &mut c);
        // 20° shortest turn through north takes 20 s; 5 m/s at 0.5 m/s² takes 10 s.
        assert!((wrap_rad_pi(m.heading_rad - 10.0 * RAD_PER_DEG)).abs() < 1e-12);
        assert!(
            (m.heading.sin - m.heading_rad.sin()).abs() < 1e-12
                && (m.heading.cos - m.heading_rad.cos()).abs() < 1e-12
        );
        assert_eq!(m.heading_rate_rad_s, 0.0);
        assert!((m.speed_m_s - 10.0).abs() < 1e-12);
    }

    #[test]
    fn breakpoints_are_leg_starts_and_manoeuvre_ends_and_left_limits_take_the_rates_before() {
        let legs = [
            leg(0.0, 0.0, 5.0, TurnDirection::Shortest),
            leg(100.0, 20.0, 10.0, TurnDirection::Shortest),
            leg(500.0, 20.0, 10.0, TurnDirection::Shortest),
        ];
        let p = VoyageProfile::new(&legs, 1.0 * RAD_PER_DEG, 0.5);
        // Leg 2: a 20-s turn and a 10-s speed change from t = 100 s; leg 3 changes nothing.
        assert_eq!(p.breakpoints_s(1e9), vec![100.0, 110.0, 120.0, 500.0]);
        assert_eq!(p.breakpoints_s(115.0), vec![100.0, 110.0]);
        let mut c = 0;
        assert_eq!(p.at_left(100.0, &mut c).heading_rate_rad_s, 0.0);
        assert_eq!(p.at(100.0, &mut c).heading_rate_rad_s, RAD_PER_DEG);
        assert_eq!(p.at_left(110.0, &mut c).accel_m_s2, 0.5);
        assert_eq!(p.at(110.0, &mut c).accel_m_s2, 0.0);
        assert_eq!(p.at_left(120.0, &mut c).heading_rate_rad_s, RAD_PER_DEG);
        let after = p.at(120.0, &mut c);
        assert_eq!(after.heading_rate_rad_s, 0.0);
        assert!((after.heading_rad - 20.0 * RAD_PER_DEG).abs() < 1e-15);
    }

    #[test]
    fn port_and_starboard_turns_go_the_way_asked() {
        for (dir, sign) in [(TurnDirection::Starboard, 1.0), (TurnDirection::Port, -1.0)] {
            let legs = [leg(0.0, 0.0, 5.0, dir), leg(10.0, 180.0, 5.0, dir)];
            let p = VoyageProfile::new(&legs, 20.0 * RAD_PER_DEG, 0.1);
            let mut c = 0;
            assert_eq!(p.at(11.0, &mut c).heading_rate_rad_s.signum(), sign);
            assert!((p.at(19.0, &mut c).heading_rad - sign * 180.0 * RAD_PER_DEG).abs() < 1e-12);
        }
    }
}
