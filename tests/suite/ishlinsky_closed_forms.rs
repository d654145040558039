//! Ishlinsky's navigator (Ishlinsky 1958, eqs. (1), (13), 9°) against first-order closed forms.
//! At rest the velocity relative to the non-rotating sphere is R U cos φ due east (ϑ = 0,
//! v/R = U cos φ); the linearised (13) then has exact solutions, and the short-horizon forms
//! of docs/models.md are their first terms (valid while U t ≪ 1: within 1 % up to 50 min, the
//! horizon these tests use; sin(Ut)/(Ut) is 1.1 % off at 1 h).

use crate::common::*;

const B: f64 = 7.0;
const M: f64 = 5.0;
const A: f64 = 0.005;

fn study_text(duration_h: f64, output_s: f64, vessel: &str, ishlinsky_extra: &str) -> String {
    format!(
        "{}system = \"ishlinsky\"\n[compass]\nvariant = \"horizontal_damping\"\nspin_momentum_n_m_s = 5.0\n\
         pendulosity_n_m = 0.1493\nhorizontal_damping_n_m_s = 96.0\ninitial_state = \"settled\"\n{vessel}\
         [ishlinsky]\ngyro_momentum_n_m_s = {B}\nelement_mass_kg = {M}\npendulum_arm_m = {A}\n{ishlinsky_extra}\n",
        study_section(duration_h, 5.0, output_s)
    )
}

/// Index of a metric in the Ishlinsky study's series.
fn metric(name: &str) -> usize {
    gyromc::systems::ishlinsky::metric_names()
        .iter()
        .position(|m| *m == name)
        .unwrap()
}

fn u() -> f64 {
    earth().rate_rad_s
}

const AT_REST_45: &str = "[vessel]\nstart_latitude_deg = 45.0\n[[vessel.legs]]\ncourse_deg = 0.0\nspeed_kn = 0.0\nduration_h = 100.0\n";

#[test]
fn perfect_instruments_and_initial_conditions_leave_errors_below_1e_minus_6_of_distance_run() {
    let vessel = "[vessel]\nstart_latitude_deg = 40.0\nturn_rate_deg_s = 1.0\n\
        [[vessel.legs]]\ncourse_deg = 30.0\nspeed_kn = 15.0\nduration_h = 6.0\n\
        [[vessel.legs]]\ncourse_deg = 120.0\nspeed_kn = 22.0\nduration_h = 6.0\n\
        [[vessel.legs]]\ncourse_deg = 250.0\nspeed_kn = 8.0\nduration_h = 6.0\n\
        [[vessel.legs]]\ncourse_deg = 340.0\nspeed_kn = 18.0\nduration_h = 6.0\n";
    let s = run0(&study(&study_text(24.0, 600.0, vessel, "")));
    let distance_nmi = s.summary[6];
    assert!(distance_nmi > 300.0);
    let worst = s.metrics[metric("ishlinsky_position_error_nmi")]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(
        worst < 1e-6 * distance_nmi,
        "worst position error {worst:e} nmi over {distance_nmi} nmi"
    );
    let worst_theta = s.metrics[metric("ishlinsky_meridian_error_arcmin")]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(worst_theta < 1e-6, "meridian error {worst_theta} arcmin");
}

#[test]
fn at_rest_initial_meridian_error_makes_latitude_error_grow_as_v_over_r_dtheta0_t() {
    let lat = 45.0_f64.to_radians();
    let dtheta0_arcmin = 2.0;
    let s = run0(&study(&study_text(
        12.0,
        600.0,
        AT_REST_45,
        &format!("meridian0_error_arcmin = {dtheta0_arcmin}"),
    )));
    let dtheta0 = dtheta0_arcmin * std::f64::consts::PI / (180.0 * 60.0);
    let lat_err = &s.metrics[metric("ishlinsky_latitude_error_nmi")];
    let r_nmi = earth().radius_m / 1852.0;
    for (k, &got_nmi) in lat_err.iter().enumerate().skip(1) {
        let t = k as f64 * 600.0;
        // Linearised (13) at rest: δφ = δϑ₀ cos φ sin(U t)  (first term: (v/R) δϑ₀ t).
        let exact = dtheta0 * lat.cos() * (u() * t).sin() * r_nmi;
        // Within 1 % of the oscillation's amplitude δϑ₀ cos φ.
        let amplitude = dtheta0 * lat.cos() * r_nmi;
        assert!(
            (got_nmi - exact).abs() < 0.01 * amplitude,
            "t = {t} s: {got_nmi} vs {exact} nmi"
        );
        if t <= 3000.0 {
            let linear = u() * lat.cos() * dtheta0 * t * r_nmi;
            assert!(
                (got_nmi / linear - 1.0).abs() < 0.01,
                "t = {t} s: {got_nmi} vs (v/R)δϑ₀t = {linear} nmi"
            );
        }
    }
}

#[test]
fn constant_gyro_drift_gives_meridian_error_eps_t_and_latitude_error_v_over_r_eps_t2_over_2() {
    let lat = 45.0_f64.to_radians();
    let eps_deg_h = 0.05_f64;
    let extra = format!("[ishlinsky.directional_gyro]\nbias_deg_h = {eps_deg_h}\n");
    let s = run0(&study(&study_text(12.0, 600.0, AT_REST_45, &extra)));
    let eps = eps_deg_h.to_radians() / 3600.0;
    let r_nmi = earth().radius_m / 1852.0;
    let theta = &s.metrics[metric("ishlinsky_meridian_error_arcmin")];
    let dphi = &s.metrics[metric("ishlinsky_latitude_error_nmi")];
    for k in 1..theta.len() {
        let t = k as f64 * 600.0;
        let ut = u() * t;
        // Exact solutions of the linearised (13) at rest: δϑ = (ε/U) sin Ut, δφ = ε cos φ (1 − cos Ut)/U.
        let theta_exact = (eps / u() * ut.sin()).to_degrees() * 60.0;
        let dphi_exact = eps * lat.cos() * (1.0 - ut.cos()) / u() * r_nmi;
        // Within 1 % of the amplitudes ε/U and 2ε cos φ/U.
        let (theta_amp, dphi_amp) = (
            (eps / u()).to_degrees() * 60.0,
            2.0 * eps * lat.cos() / u() * r_nmi,
        );
        assert!(
            (theta[k] - theta_exact).abs() < 0.01 * theta_amp,
            "t = {t}: δϑ {} vs {theta_exact} arcmin",
            theta[k]
        );
        assert!(
            (dphi[k] - dphi_exact).abs() < 0.01 * dphi_amp,
            "t = {t}: δφ {} vs {dphi_exact} nmi",
            dphi[k]
        );
        if t <= 3000.0 {
            // docs/models.md's short-horizon forms δϑ = ε t, δφ = (v/R) ε t²/2.
            let theta_lin = (eps * t).to_degrees() * 60.0;
            let dphi_lin = u() * lat.cos() * eps * t * t / 2.0 * r_nmi;
            assert!(
                (theta[k] / theta_lin - 1.0).abs() < 0.01
                    && (dphi[k] / dphi_lin - 1.0).abs() < 0.02
            );
        }
    }
}

#[test]
fn sigma_bias_speed_error_gives_the_first_order_latitude_and_longitude_errors_of_eq_13() {
    let lat = 45.0_f64.to_radians();
    let bias_arcsec = 10.0_f64;
    let st = study(&study_text(
        12.0,
        600.0,
        AT_REST_45,
        &format!("sigma_bias_arcsec = {bias_arcsec}"),
    ));
    let s = run0(&st);
    // v ∝ cos σ (eq. (1)): k = δv/v = −tan σ δσ.
    let v = earth().radius_m * u() * lat.cos();
    let sigma = (M * A * v / (2.0 * B)).acos();
    let k = -sigma.tan() * (bias_arcsec / 3600.0).to_radians();
    let mean_ppm = s.summary[st
        .system
        .summary_names()
        .iter()
        .position(|n| n == "ishlinsky_speed_error_mean_ppm")
        .unwrap()];
    assert!(
        (mean_ppm / (k * 1e6) - 1.0).abs() < 1e-3,
        "speed error {mean_ppm} vs {} ppm",
        k * 1e6
    );
    let r_nmi = earth().radius_m / 1852.0;
    let dphi = &s.metrics[metric("ishlinsky_latitude_error_nmi")];
    let dlon = &s.metrics[metric("ishlinsky_longitude_error_nmi")];
    for k_out in 1..dphi.len() {
        let t = k_out as f64 * 600.0;
        let ut = u() * t;
        // Linearised (13) at rest with v̂ = v (1 + k):
        // δφ = −k sin φ cos φ (1 − cos Ut), δλ = k U cos²φ t + k sin²φ sin Ut.
        let dphi_exact = -k * lat.sin() * lat.cos() * (1.0 - ut.cos()) * r_nmi;
        let dlon_exact =
            (k * lat.cos().powi(2) * ut + k * lat.sin().powi(2) * ut.sin()) * r_nmi * lat.cos();
        // Within 1 % of the amplitudes 2k sin φ cos φ and k (U t cos²φ + sin²φ) (× R, × R cos φ).
        let dphi_amp = 2.0 * k * lat.sin() * lat.cos() * r_nmi;
        let dlon_amp = k * (ut * lat.cos().powi(2) + lat.sin().powi(2)) * r_nmi * lat.cos();
        assert!(
            (dphi[k_out] - dphi_exact).abs() < 0.01 * dphi_amp.abs(),
            "t = {t}: δφ {} vs {dphi_exact}",
            dphi[k_out]
        );
        assert!(
            (dlon[k_out] - dlon_exact).abs() < 0.01 * dlon_amp.abs(),
            "t = {t}: δλ {} vs {dlon_exact}",
            dlon[k_out]
        );
    }
}

/// |DFT| of `y` at angular frequency `w` (rad/s), samples every `dt` seconds.
fn dft_magnitude(y: &[f64], dt: f64, w: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate() {
        let ph = w * i as f64 * dt;
        re += v * ph.cos();
        im -= v * ph.sin();
    }
    (re * re + im * im).sqrt()
}

/// Frequency of the largest |DFT| peak in [lo, hi], refined by golden-section search.
fn peak(y: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
    let n = 400;
    let grid: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let best = grid.iter().cloned().fold((lo, 0.0), |b, w| {
        let m = dft_magnitude(y, dt, w);
        if m > b.1 {
            (w, m)
        } else {
            b
        }
    });
    let step = (hi - lo) / n as f64;
    let (mut a, mut b) = (best.0 - step, best.0 + step);
    let g = 0.618_033_988_75;
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if dft_magnitude(y, dt, c) > dft_magnitude(y, dt, d) {
            b = d
        } else {
            a = c
        }
    }
    0.5 * (a + b)
}

#[test]
fn element_oscillation_modes_appear_at_omega_s_plus_and_minus_u_sin_phi_in_the_azimuth_input() {
    let lat = 45.0_f64.to_radians();
    let extra = "element_tilt_x_arcmin = 1.0\nelement_azimuth_arcmin = 0.5\n";
    let s = run0(&study(&study_text(72.0, 60.0, AT_REST_45, extra)));
    let theta3 = &s.metrics[metric("ishlinsky_element_azimuth_arcmin")];
    let ws = earth().schuler_rate_rad_s();
    let split = u() * lat.sin();
    let low = peak(theta3, 60.0, ws - 2.0 * split, ws);
    let high = peak(theta3, 60.0, ws, ws + 2.0 * split);
    assert!(
        (low / (ws - split) - 1.0).abs() < 0.01,
        "low mode {low} vs ω_s − U sin φ = {}",
        ws - split
    );
    assert!(
        (high / (ws + split) - 1.0).abs() < 0.01,
        "high mode {high} vs ω_s + U sin φ = {}",
        ws + split
    );
    // The speed input carries the same two modes.
    let speed = &s.metrics[metric("ishlinsky_speed_error_ppm")];
    let low_v = peak(speed, 60.0, ws - 2.0 * split, ws);
    assert!(
        (low_v / (ws - split) - 1.0).abs() < 0.01,
        "speed input low mode {low_v}"
    );
}

#[test]
fn a_saturating_sensing_element_is_a_config_error_naming_the_key() {
    let text = study_text(1.0, 600.0, AT_REST_45, "").replace(
        &format!("gyro_momentum_n_m_s = {B}"),
        "gyro_momentum_n_m_s = 1.0",
    );
    let err =
        gyromc::study::parse_study(&text, std::path::Path::new("i.toml"), &Default::default())
            .unwrap_err();
    assert_eq!(err.key(), Some("ishlinsky.gyro_momentum_n_m_s"), "{err}");
    assert!(err.to_string().contains("saturates"));
}
