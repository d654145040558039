//! Rates of the local East-North-Up frame and the horizontal specific force on a moving
//! vessel (Ishlinsky 1958 eqs. (4)–(6); docs/models.md), over [`Real`] so a block
//! of runs evaluates them together. The same equations as `earth::frame_motion`, with the
//! products and sums fused and 1/cos φ from the caller (who shares the division), so the two
//! agree to rounding; the parts that depend on the ground velocity only are computed once per
//! motion time ([`GroundRates::new`]) instead of once per right-hand-side evaluation.

use crate::earth::Earth;
use crate::simd::lanes::Real;

/// Ground velocity and acceleration at one instant, with the velocity's share of the frame
/// rates (u_E = −V_N/R and V_E/R), which do not depend on the state.
#[derive(Debug, Clone, Copy, Default)]
pub struct GroundRates<T> {
    pub v_north_m_s: T,
    pub v_east_m_s: T,
    pub a_north_m_s2: T,
    pub a_east_m_s2: T,
    /// u_E = −V_N/R.
    pub u_east_rad_s: T,
    /// V_E/R.
    pub v_east_over_r_rad_s: T,
}

impl<T: Real> GroundRates<T> {
    #[inline(always)]
    pub fn new(
        earth: &Earth,
        v_north_m_s: T,
        v_east_m_s: T,
        a_north_m_s2: T,
        a_east_m_s2: T,
    ) -> Self {
        let inv_r = 1.0 / earth.radius_m;
        GroundRates {
            v_north_m_s,
            v_east_m_s,
            a_north_m_s2,
            a_east_m_s2,
            u_east_rad_s: -v_north_m_s * inv_r,
            v_east_over_r_rad_s: v_east_m_s * inv_r,
        }
    }
}

/// Angular rate of the local ENU frame with respect to inertial space, and the horizontal
/// specific force.
#[derive(Debug, Clone, Copy)]
pub struct FrameMotion<T> {
    pub u_east_rad_s: T,
    pub u_north_rad_s: T,
    pub u_up_rad_s: T,
    pub f_north_m_s2: T,
    pub f_east_m_s2: T,
}

/// u_E = −V_N/R, u_N = Ω cos φ + V_E/R, u_U = Ω sin φ + (V_E/R) tan φ,
/// f_N = V̇_N + (2Ω sin φ + V_E tan φ / R) V_E, f_E = V̇_E − (2Ω sin φ + V_E tan φ / R) V_N.
#[inline(always)]
pub fn frame_motion<T: Real>(
    earth: &Earth,
    sin_lat: T,
    cos_lat: T,
    sec_lat: T,
    g: &GroundRates<T>,
) -> FrameMotion<T> {
    let inv_r = 1.0 / earth.radius_m;
    let tan_lat = sin_lat * sec_lat;
    let transport_up = g.v_east_m_s * tan_lat * inv_r;
    let omega = T::splat(earth.rate_rad_s);
    // Products and their sums in fused multiply-adds (one rounding each).
    let coriolis = sin_lat.mul_add(T::splat(2.0 * earth.rate_rad_s), transport_up);
    FrameMotion {
        u_east_rad_s: g.u_east_rad_s,
        u_north_rad_s: cos_lat.mul_add(omega, g.v_east_over_r_rad_s),
        u_up_rad_s: sin_lat.mul_add(omega, transport_up),
        f_north_m_s2: coriolis.mul_add(g.v_east_m_s, g.a_north_m_s2),
        f_east_m_s2: (-coriolis).mul_add(g.v_north_m_s, g.a_east_m_s2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_earth_frame_motion_to_rounding() {
        let e = Earth::default();
        for (lat, vn, ve, an, ae) in [
            (0.91_f64, 3.1, -7.4, 0.02, -0.05),
            (-1.2, -10.0, 0.3, -0.4, 0.0),
            (0.0, 0.0, 12.0, 0.0, 0.3),
        ] {
            let a = crate::earth::frame_motion(&e, lat.sin(), lat.cos(), vn, ve, an, ae);
            let b = frame_motion(
                &e,
                lat.sin(),
                lat.cos(),
                1.0 / lat.cos(),
                &GroundRates::new(&e, vn, ve, an, ae),
            );
            let pairs = [
                (a.u_east_rad_s, b.u_east_rad_s),
                (a.u_north_rad_s, b.u_north_rad_s),
                (a.u_up_rad_s, b.u_up_rad_s),
                (a.f_north_m_s2, b.f_north_m_s2),
                (a.f_east_m_s2, b.f_east_m_s2),
            ];
            for (x, y) in pairs {
                // A few roundings apart: 4 ulps of the larger term involved.
                let scale = x.abs().max(e.rate_rad_s).max(an.abs()).max(ae.abs());
                assert!((x - y).abs() <= 4.0 * f64::EPSILON * scale, "{x} vs {y}");
            }
        }
    }
}
