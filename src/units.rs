//! Unit conversions. Everything inside the engine is SI (m, s, rad, N·m·s); configs and
//! tables carry their unit in the name (`speed_kn`, `drift_deg_h`, `heading_error_deg`).

/// Metres per international nautical mile.
pub const M_PER_NMI: f64 = 1852.0;
/// Metres per second in one knot.
pub const M_S_PER_KN: f64 = 1852.0 / 3600.0;
/// Radians per degree.
pub const RAD_PER_DEG: f64 = std::f64::consts::PI / 180.0;
/// Radians per arcminute.
pub const RAD_PER_ARCMIN: f64 = RAD_PER_DEG / 60.0;
/// Seconds per hour.
pub const S_PER_H: f64 = 3600.0;
/// rad/s in one deg/h (drift rates).
pub const RAD_S_PER_DEG_H: f64 = RAD_PER_DEG / S_PER_H;
/// rad/s/√s in one deg/h/√h (random-walk intensity of a drift rate).
pub const RAD_S_SQRT_S_PER_DEG_H_SQRT_H: f64 = RAD_S_PER_DEG_H / 60.0;

/// Wraps an angle in degrees to (−180°, 180°].
pub fn wrap_deg_180(angle_deg: f64) -> f64 {
    let mut a = angle_deg.rem_euclid(360.0);
    if a > 180.0 {
        a -= 360.0;
    }
    a
}

/// Wraps an angle in radians to (−π, π].
pub fn wrap_rad_pi(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut a = angle_rad.rem_euclid(TAU);
    if a > PI {
        a -= TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_keeps_half_open_interval() {
        assert_eq!(wrap_deg_180(180.0), 180.0);
        assert_eq!(wrap_deg_180(-180.0), 180.0);
        assert!((wrap_deg_180(359.5) + 0.5).abs() < 1e-12);
        assert!((wrap_deg_180(-190.0) - 170.0).abs() < 1e-12);
        assert!((wrap_rad_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }
}
