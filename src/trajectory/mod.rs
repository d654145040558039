//! Vessel trajectories: commanded legs, finite-rate manoeuvres, random voyages, and the
//! current that the dead reckoning does not know.
pub mod config;
pub mod draw;
pub mod random_voyage;
pub mod voyage;

pub use draw::{draw_sea, draw_voyage, Voyage};
pub use voyage::{HullMotion, Leg, VoyageProfile};

/// Ground velocity and its rate from the hull motion and a constant current (north, east).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundMotion {
    pub v_north_m_s: f64,
    pub v_east_m_s: f64,
    pub a_north_m_s2: f64,
    pub a_east_m_s2: f64,
}

#[inline]
pub fn ground_motion(
    hull: &HullMotion,
    current_north_m_s: f64,
    current_east_m_s: f64,
) -> GroundMotion {
    let (s, c) = (hull.heading.sin, hull.heading.cos);
    let v = hull.speed_m_s;
    GroundMotion {
        v_north_m_s: v * c + current_north_m_s,
        v_east_m_s: v * s + current_east_m_s,
        a_north_m_s2: hull.accel_m_s2 * c - v * s * hull.heading_rate_rad_s,
        a_east_m_s2: hull.accel_m_s2 * s + v * c * hull.heading_rate_rad_s,
    }
}
pub mod sea_state;
