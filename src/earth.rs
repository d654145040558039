//! Earth constants, rates of the local East-North-Up frame and the specific force a pendulum
//! feels on a moving vessel (docs/models.md, vessel kinematics; Ishlinsky 1958
//! eqs. (4)–(6)).

/// Spherical-Earth constants (Ishlinsky's central field). All SI.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Earth {
    /// Earth rotation rate Ω (rad/s).
    pub rate_rad_s: f64,
    /// Sphere radius R (m).
    pub radius_m: f64,
    /// Gravity g (m/s²).
    pub gravity_m_s2: f64,
}

impl Default for Earth {
    fn default() -> Self {
        Earth {
            rate_rad_s: 7.292115e-5,
            radius_m: 6_371_000.0,
            gravity_m_s2: 9.80665,
        }
    }
}

impl Earth {
    /// Schuler rate ω_s = √(g/R) (rad/s).
    pub fn schuler_rate_rad_s(&self) -> f64 {
        (self.gravity_m_s2 / self.radius_m).sqrt()
    }

    /// Pendulosity K that Schuler-tunes a compass of spin momentum H at latitude φ:
    /// K = H g / (R Ω cos φ) (docs/models.md, ballistic deflection).
    pub fn schuler_pendulosity_n_m(&self, spin_momentum_n_m_s: f64, latitude_rad: f64) -> f64 {
        spin_momentum_n_m_s * self.gravity_m_s2
            / (self.radius_m * self.rate_rad_s * latitude_rad.cos())
    }
}

/// Angular rate of the local ENU frame with respect to inertial space, and the horizontal
/// specific force, for a vessel at latitude φ with ground velocity (V_N, V_E) and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMotion {
    pub u_east_rad_s: f64,
    pub u_north_rad_s: f64,
    pub u_up_rad_s: f64,
    pub f_north_m_s2: f64,
    pub f_east_m_s2: f64,
}

/// Frame rates and specific force (Ishlinsky 1958 eqs. (4)–(6); docs/models.md):
/// u_E = −V_N/R, u_N = Ω cos φ + V_E/R, u_U = Ω sin φ + (V_E/R) tan φ,
/// f_N = V̇_N + (2Ω sin φ + V_E tan φ / R) V_E, f_E = V̇_E − (2Ω sin φ + V_E tan φ / R) V_N.
#[inline]
pub fn frame_motion(
    earth: &Earth,
    sin_lat: f64,
    cos_lat: f64,
    v_north_m_s: f64,
    v_east_m_s: f64,
    a_north_m_s2: f64,
    a_east_m_s2: f64,
) -> FrameMotion {
    let inv_r = 1.0 / earth.radius_m;
    let tan_lat = sin_lat / cos_lat;
    let transport_up = v_east_m_s * tan_lat * inv_r;
    let coriolis = 2.0 * earth.rate_rad_s * sin_lat + transport_up;
    FrameMotion {
        u_east_rad_s: -v_north_m_s * inv_r,
        u_north_rad_s: earth.rate_rad_s * cos_lat + v_east_m_s * inv_r,
        u_up_rad_s: earth.rate_rad_s * sin_lat + transport_up,
        f_north_m_s2: a_north_m_s2 + coriolis * v_east_m_s,
        f_east_m_s2: a_east_m_s2 - coriolis * v_north_m_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schuler_period_is_84_4_min() {
        let e = Earth::default();
        let period_min = 2.0 * std::f64::consts::PI / e.schuler_rate_rad_s() / 60.0;
        assert!((period_min - 84.4).abs() < 0.05, "{period_min}");
    }

    #[test]
    fn at_rest_frame_rate_is_earth_rate() {
        let e = Earth::default();
        let lat = 0.7_f64;
        let m = frame_motion(&e, lat.sin(), lat.cos(), 0.0, 0.0, 0.0, 0.0);
        let norm = (m.u_north_rad_s.powi(2) + m.u_up_rad_s.powi(2)).sqrt();
        assert!((norm - e.rate_rad_s).abs() < 1e-18);
        assert_eq!(m.u_east_rad_s, 0.0);
        assert_eq!(m.f_north_m_s2, 0.0);
    }
}
