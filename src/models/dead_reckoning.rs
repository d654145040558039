//! Dead reckoning from the compass heading and the log's speed through the water, without
//! knowledge of the current (docs/models.md, dead reckoning):
//! φ̇_dr = V_log cos ψ_ind / R, λ̇_dr = V_log sin ψ_ind / (R cos φ_dr).

use crate::simd::lanes::{Angle, Real};

/// (φ̇_dr, λ̇_dr) in rad/s, from the indicated heading (as sin/cos) and 1/cos φ_dr, for one
/// run or a block of runs.
#[inline(always)]
pub fn dr_rates<T: Real>(
    radius_m: f64,
    log_speed_m_s: T,
    indicated_heading: Angle<T>,
    sec_dr_latitude: T,
) -> (T, T) {
    let v_over_r = log_speed_m_s * (1.0 / radius_m);
    (
        v_over_r * indicated_heading.cos,
        v_over_r * indicated_heading.sin * sec_dr_latitude,
    )
}
