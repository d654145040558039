//! The rolling (intercardinal) error of Guo 1985 §6-9 comes out of the physics of the element's
//! swing about its spin axis, not from a formula. A single-gyro, liquid-damped compass at rest
//! at 45° N rolls 1° at 8 s with the compass 10 m above the roll axis (lateral acceleration
//! 0.11 m/s²); its swing period about the spin axis is 4 s. The rolling error is the mean
//! heading error over hours 7–10 (the compass starts at its calm-water settle point).

use crate::common::*;

fn rolling_study(
    heading_deg: f64,
    roll_amplitude_deg: f64,
    roll_period_s: f64,
    compass_extra: &str,
) -> String {
    format!(
        "{}[compass]\nvariant = \"horizontal_damping\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\n\
         horizontal_damping_n_m_s = 96.0\ndamping_lag_s = 300.0\ninitial_state = \"settled\"\n{compass_extra}\n\
         [compass.element_swing]\nperiod_s = 4.0\ndamping_ratio = 0.2\n{}\
         [sea]\nlever_arm_up_m = 10.0\n[[sea.roll]]\namplitude_deg = {roll_amplitude_deg}\nperiod_s = {roll_period_s}\n",
        study_section(10.0, 0.1, 60.0),
        vessel_one_leg(45.0, heading_deg, 0.0),
        k = schuler_k(45.0),
    )
}

/// Mean heading error over t ≥ 7 h.
fn rolling_error_deg(text: &str) -> f64 {
    let s = run0(&study(text));
    let tail: Vec<f64> = s.metrics[0].iter().skip(7 * 60).cloned().collect();
    tail.iter().sum::<f64>() / tail.len() as f64
}

#[test]
fn rolling_error_is_zero_on_cardinal_headings() {
    let intercardinal = rolling_error_deg(&rolling_study(45.0, 1.0, 8.0, "")).abs();
    assert!(
        intercardinal > 0.5,
        "no rolling error on 045°: {intercardinal}"
    );
    for heading in [0.0, 90.0, 180.0, 270.0] {
        let e = rolling_error_deg(&rolling_study(heading, 1.0, 8.0, ""));
        assert!(
            e.abs() < 0.005 * intercardinal,
            "heading {heading}°: {e}° (intercardinal {intercardinal}°)"
        );
    }
}

#[test]
fn rolling_error_varies_as_sin_2_psi_over_heading() {
    let amplitude = rolling_error_deg(&rolling_study(45.0, 1.0, 8.0, ""));
    for heading in [22.5_f64, 67.5, 112.5, 135.0, 225.0, 315.0] {
        let e = rolling_error_deg(&rolling_study(heading, 1.0, 8.0, ""));
        let expected = amplitude * (2.0 * heading.to_radians()).sin();
        assert!(
            (e - expected).abs() < 0.05 * amplitude.abs(),
            "heading {heading}°: {e}° vs {expected}° (A sin 2ψ)"
        );
    }
}

#[test]
fn rolling_error_grows_with_the_square_of_roll_amplitude() {
    let e1 = rolling_error_deg(&rolling_study(45.0, 0.5, 8.0, ""));
    let e2 = rolling_error_deg(&rolling_study(45.0, 1.0, 8.0, ""));
    let e4 = rolling_error_deg(&rolling_study(45.0, 2.0, 8.0, ""));
    assert!(
        (e2 / e1 - 4.0).abs() < 0.1,
        "doubling 0.5° → 1°: ratio {}",
        e2 / e1
    );
    assert!(
        (e4 / e2 - 4.0).abs() < 0.2,
        "doubling 1° → 2°: ratio {}",
        e4 / e2
    );
}

#[test]
fn rolling_error_falls_steeply_with_longer_roll_periods() {
    let e8 = rolling_error_deg(&rolling_study(45.0, 1.0, 8.0, "")).abs();
    let e12 = rolling_error_deg(&rolling_study(45.0, 1.0, 12.0, "")).abs();
    let e16 = rolling_error_deg(&rolling_study(45.0, 1.0, 16.0, "")).abs();
    // Quasi-static swing: error ∝ (lateral acceleration)² ∝ T⁻⁴, steeper near the 4-s swing resonance.
    assert!(e8 > e12 && e12 > e16);
    assert!(
        e8 / e16 > 16.0,
        "doubling the roll period only divides the error by {}",
        e8 / e16
    );
}

#[test]
fn twin_gyro_element_has_no_rolling_error() {
    let single = rolling_error_deg(&rolling_study(45.0, 1.0, 8.0, "")).abs();
    let twin = rolling_error_deg(&rolling_study(45.0, 1.0, 8.0, "twin_gyro = true")).abs();
    assert!(
        twin < 0.005 * single,
        "twin-gyro {twin}° vs single-gyro {single}°"
    );
}

/// The swinging element on a calm sea against the core closed forms.
fn calm_swinging(
    lat: f64,
    course: f64,
    speed_kn: f64,
    compass: &str,
    duration_h: f64,
    output_s: f64,
) -> gyromc::record::RunSeries {
    let text = format!(
        "{}{compass}\n[compass.element_swing]\nperiod_s = 4.0\ndamping_ratio = 0.2\n{}",
        study_section(duration_h, 0.1, output_s),
        vessel_one_leg(lat, course, speed_kn)
    );
    run0(&study(&text))
}

#[test]
fn on_a_calm_sea_the_swinging_element_keeps_the_linear_models_period_speed_error_and_decrement() {
    let e = earth();
    let k = 0.1493;
    // Undamped period 2π/√(u_N(u_N + K/H)) within 0.5 %.
    let s = calm_swinging(45.0, 0.0, 0.0, &format!("[compass]\nvariant = \"undamped\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\ninitial_state = \"settled\"\nalpha0_deg = 0.5"), 6.0, 10.0);
    let c = upward_crossings_s(&alpha_deg(&s), 10.0);
    let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
    let closed = 2.0 * std::f64::consts::PI / omega_n(45.0, k);
    assert!(
        (period / closed - 1.0).abs() < 0.005,
        "period {period} vs {closed}"
    );

    // Settled speed error tan δ = V cos C/(RΩ cos φ + V sin C) within 0.02°.
    let c_damp = 2.0 * 0.6 * omega_n(30.0, k) * H / u_north(30.0);
    let s = calm_swinging(30.0, 45.0, 20.0, &format!("[compass]\nvariant = \"horizontal_damping\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\nhorizontal_damping_n_m_s = {c_damp}\nalpha0_deg = 2.0"), 10.0, 60.0);
    let v = 20.0 * 1852.0 / 3600.0;
    let (vn, ve) = (v * 45f64.to_radians().cos(), v * 45f64.to_radians().sin());
    let lat_end = 30f64.to_radians() + vn * 36000.0 / e.radius_m;
    let closed_deg = vn
        .atan2(e.radius_m * e.rate_rad_s * lat_end.cos() + ve)
        .to_degrees();
    assert!((s.metrics[0].last().unwrap() - closed_deg).abs() < 0.02);

    // Decrement exp(πζ/√(1−ζ²)) of a vertical-damping compass within 1 %.
    let zeta = 0.15;
    let d = 2.0 * zeta * omega_n(45.0, k) * H;
    let s = calm_swinging(45.0, 0.0, 0.0, &format!("[compass]\nvariant = \"vertical_damping\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\nvertical_damping_n_m = {d}\nalpha0_deg = 1.0"), 30.0, 5.0);
    let alpha = alpha_deg(&s);
    let tail = &alpha[alpha.len() - alpha.len() / 10..];
    let settle = tail.iter().sum::<f64>() / tail.len() as f64;
    let dev: Vec<f64> = alpha.iter().map(|a| a - settle).collect();
    let ext = extremes(&dev, 5.0);
    let closed = (std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    for w in ext.windows(2).take(3) {
        let r = (w[0].1 / w[1].1).abs();
        assert!((r / closed - 1.0).abs() < 0.01, "decrement {r} vs {closed}");
    }
}
