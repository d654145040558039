//! Dead reckoning from the compass heading and the log's speed through the water, without
//! knowledge of the current (PHYSICS.md, dead reckoning):
//! φ̇_dr = V_log cos ψ_ind / R, λ̇_dr = V_log sin ψ_ind / (R cos φ_dr).

/// (φ̇_dr, λ̇_dr) in rad/s.
#[inline]
pub fn dr_rates(
    radius_m: f64,
    log_speed_m_s: f64,
    indicated_heading_rad: f64,
    dr_latitude_rad: f64,
) -> (f64, f64) {
    let (s, c) = indicated_heading_rad.sin_cos();
    let v_over_r = log_speed_m_s / radius_m;
    (v_over_r * c, v_over_r * s / dr_latitude_rad.cos())
}
