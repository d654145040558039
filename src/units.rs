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

/// An angle held as its sine and cosine: rotations and differences of headings without
/// calling trigonometric functions in the integration hot loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dir {
    pub sin: f64,
    pub cos: f64,
}

impl Dir {
    #[inline]
    pub fn of(angle_rad: f64) -> Dir {
        let (sin, cos) = angle_rad.sin_cos();
        Dir { sin, cos }
    }

    /// The direction of the vector (x, y) = (r cos θ, r sin θ), r > 0.
    #[inline]
    pub fn from_xy(x: f64, y: f64) -> Dir {
        let inv_r = 1.0 / (x * x + y * y).sqrt();
        Dir {
            sin: y * inv_r,
            cos: x * inv_r,
        }
    }

    /// The direction of angle(self) − angle(other).
    #[inline]
    pub fn minus(self, other: Dir) -> Dir {
        Dir {
            sin: self.sin * other.cos - self.cos * other.sin,
            cos: self.cos * other.cos + self.sin * other.sin,
        }
    }

    /// The angle in (−π, π].
    #[inline]
    pub fn angle_rad(self) -> f64 {
        self.sin.atan2(self.cos)
    }
}

#[cfg(test)]
mod dir_tests {
    use super::*;

    #[test]
    fn dir_difference_and_from_xy_are_exact_to_rounding() {
        // (The near-anchor expansions are `simd::lanes`'s, tested there against libm.)
        let (a, b) = (2.9, -3.0);
        let d = Dir::of(a).minus(Dir::of(b)).angle_rad();
        assert!((d - wrap_rad_pi(a - b)).abs() < 1e-14);
        let xy = Dir::from_xy(-3.0, 4.0);
        assert!((xy.sin - 0.8).abs() < 1e-15 && (xy.cos + 0.6).abs() < 1e-15);
    }
}
