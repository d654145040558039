//! The marine pendulous gyrocompass against the closed forms of docs/models.md, dispersions off.

use crate::common::*;
use std::f64::consts::PI;

fn compass_undamped(k: f64, extra: &str) -> String {
    format!("[compass]\nvariant = \"undamped\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\n{extra}\n")
}

#[test]
fn undamped_period_matches_two_pi_over_sqrt_un_un_plus_k_over_h_at_three_latitudes() {
    let k = 0.1493;
    for lat in [10.0, 45.0, 70.0] {
        let text = format!(
            "{}{}{}",
            study_section(10.0, 5.0, 10.0),
            compass_undamped(k, "initial_state = \"settled\"\nalpha0_deg = 0.5"),
            vessel_one_leg(lat, 0.0, 0.0)
        );
        let s = run0(&study(&text));
        let crossings = upward_crossings_s(&alpha_deg(&s), 10.0);
        assert!(crossings.len() >= 3, "{lat}°: too few swings");
        let measured =
            (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let closed = 2.0 * PI / omega_n(lat, k);
        let rel = (measured / closed - 1.0).abs();
        assert!(
            rel < 0.005,
            "lat {lat}°: period {measured:.1} s vs closed form {closed:.1} s ({:.3} %)",
            rel * 100.0
        );
    }
}

fn compass_horizontal(lat: f64, k: f64, zeta: f64, lag_s: f64, extra: &str) -> String {
    // 2ζω_n = C u_N / H (docs/models.md)
    let c = 2.0 * zeta * omega_n(lat, k) * H / u_north(lat);
    format!(
        "[compass]\nvariant = \"horizontal_damping\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\nhorizontal_damping_n_m_s = {c}\ndamping_lag_s = {lag_s}\n{extra}\n"
    )
}

fn compass_vertical(lat: f64, k: f64, zeta: f64, extra: &str) -> String {
    // 2ζω_n = D / H (docs/models.md)
    let d = 2.0 * zeta * omega_n(lat, k) * H;
    format!("[compass]\nvariant = \"vertical_damping\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\nvertical_damping_n_m = {d}\n{extra}\n")
}

#[test]
fn settled_speed_error_matches_tan_delta_v_cos_c_over_r_omega_cos_phi_plus_v_sin_c() {
    let e = earth();
    let duration_h = 10.0;
    for lat in [0.0, 30.0, 55.0] {
        let k = 0.1493;
        for course in [0.0, 45.0, 135.0, 200.0, 300.0] {
            for speed_kn in [10.0, 25.0] {
                // Switched on 2° off the meridian: the compass must find the settle point itself.
                let text = format!(
                    "{}{}{}",
                    study_section(duration_h, 5.0, 60.0),
                    compass_horizontal(lat, k, 0.6, 30.0, "alpha0_deg = 2.0"),
                    vessel_one_leg(lat, course, speed_kn)
                );
                let s = run0(&study(&text));
                let v = speed_kn * 1852.0 / 3600.0;
                let (vn, ve) = (
                    v * f64::cos(course * PI / 180.0),
                    v * f64::sin(course * PI / 180.0),
                );
                let lat_end = lat.to_radians() + vn * duration_h * 3600.0 / e.radius_m;
                // heading error = indicated − true = δ, tan δ = V cos C / (RΩ cos φ + V sin C)
                let closed_deg = vn
                    .atan2(e.radius_m * e.rate_rad_s * lat_end.cos() + ve)
                    .to_degrees();
                let got = *s.metrics[0].last().unwrap();
                assert!(
                    (got - closed_deg).abs() < 0.02,
                    "lat {lat}° course {course}° {speed_kn} kn: {got:.4}° vs closed form {closed_deg:.4}°"
                );
            }
        }
    }
}

#[test]
fn vertical_damping_latitude_error_matches_d_over_k_tan_phi() {
    let k = 0.1493;
    for lat in [30.0, 45.0, 60.0] {
        let text = format!(
            "{}{}{}",
            study_section(14.0, 5.0, 60.0),
            compass_vertical(lat, k, 0.5, ""),
            vessel_one_leg(lat, 0.0, 0.0)
        );
        let s = run0(&study(&text));
        let alpha_final = -s.metrics[0].last().unwrap();
        let d = 2.0 * 0.5 * omega_n(lat, k) * H;
        let closed = (d / k * f64::tan(lat.to_radians())).to_degrees();
        let rel = (alpha_final / closed - 1.0).abs();
        // Easterly (α > 0) in north latitudes, within 2 %.
        assert!(
            alpha_final > 0.0 && rel < 0.02,
            "lat {lat}°: α* = {alpha_final:.4}° vs (D/K) tan φ = {closed:.4}°"
        );
    }
}

#[test]
fn horizontal_damping_has_no_latitude_error() {
    let k = 0.1493;
    for lat in [30.0, 60.0] {
        let text = format!(
            "{}{}{}",
            study_section(14.0, 5.0, 60.0),
            compass_horizontal(lat, k, 0.5, 30.0, "alpha0_deg = 1.0"),
            vessel_one_leg(lat, 0.0, 0.0)
        );
        let s = run0(&study(&text));
        let err = s.metrics[0].last().unwrap().abs();
        assert!(err < 2e-3, "lat {lat}°: settled error {err}° should be 0");
    }
}

/// Ratio of successive opposite-side swing amplitudes about the final settle value.
fn decrements(alpha: &[f64], dt_s: f64, swings: usize) -> Vec<f64> {
    let tail = &alpha[alpha.len() - alpha.len() / 10..];
    let settle = tail.iter().sum::<f64>() / tail.len() as f64;
    let dev: Vec<f64> = alpha.iter().map(|a| a - settle).collect();
    let ext = extremes(&dev, dt_s);
    ext.windows(2)
        .take(swings)
        .map(|w| (w[0].1 / w[1].1).abs())
        .collect()
}

#[test]
fn damping_decrement_matches_exp_pi_zeta_over_sqrt_one_minus_zeta_squared() {
    let (lat, k, zeta) = (45.0, 0.1493, 0.15);
    let closed = f64::exp(PI * zeta / (1.0 - zeta * zeta).sqrt());
    let cases = [
        (
            "vertical",
            compass_vertical(lat, k, zeta, "alpha0_deg = 1.0"),
            5.0,
        ),
        // A short oil-vessel lag (5 s ≪ period) so that the damper sees ṡ itself.
        (
            "horizontal",
            compass_horizontal(lat, k, zeta, 5.0, "alpha0_deg = 1.0"),
            1.0,
        ),
    ];
    for (name, compass, step) in cases {
        let text = format!(
            "{}{}{}",
            study_section(40.0, step, 5.0),
            compass,
            vessel_one_leg(lat, 0.0, 0.0)
        );
        let s = run0(&study(&text));
        let ratios = decrements(&alpha_deg(&s), 5.0, 4);
        assert_eq!(ratios.len(), 4, "{name}: too few swings");
        for r in ratios {
            assert!(
                (r / closed - 1.0).abs() < 0.01,
                "{name}: decrement {r:.4} vs closed form {closed:.4}"
            );
        }
    }
}

/// Largest |heading error − closed-form speed error| after a northward speed change 0 → 20 kn
/// at t = 1 h with a 0.05 m/s² acceleration limit, for pendulosity k at latitude 45°.
fn speed_change_transient_deg(k: f64) -> f64 {
    let e = earth();
    let lat0 = 45.0_f64.to_radians();
    let text = format!(
        "{}{}[vessel]\nstart_latitude_deg = 45.0\nacceleration_m_s2 = 0.05\n\
         [[vessel.legs]]\ncourse_deg = 0.0\nspeed_kn = 0.0\nduration_h = 1.0\n\
         [[vessel.legs]]\ncourse_deg = 0.0\nspeed_kn = 20.0\nduration_h = 6.0\n",
        study_section(7.0, 2.0, 10.0),
        compass_undamped(k, "initial_state = \"settled\"")
    );
    let s = run0(&study(&text));
    let v = 20.0 * 1852.0 / 3600.0;
    let (t1, t_acc) = (3600.0, v / 0.05);
    let mut worst: f64 = 0.0;
    for (i, err) in s.metrics[0].iter().enumerate() {
        let t = i as f64 * 10.0;
        if t < t1 + t_acc {
            continue;
        }
        let north_m = 0.5 * v * t_acc + v * (t - t1 - t_acc);
        let lat = lat0 + north_m / e.radius_m;
        let closed = v.atan2(e.radius_m * e.rate_rad_s * lat.cos()).to_degrees();
        worst = worst.max((err - closed).abs());
    }
    worst
}

#[test]
fn schuler_tuned_compass_k_eq_hg_over_r_omega_cos_phi_has_no_speed_change_transient() {
    let transient = speed_change_transient_deg(schuler_k(45.0));
    assert!(transient < 0.05, "Schuler-tuned transient {transient:.4}°");
}

#[test]
fn sixty_minute_compass_is_not_schuler_tuned_and_swings_after_a_speed_change() {
    // T = 2π √(H/(K Ω cos φ)) = 60 min
    let w = 2.0 * PI / 3600.0;
    let k = H * w * w / u_north(45.0);
    let transient = speed_change_transient_deg(k);
    // The ballistic deflection is (84.4/60)² ≈ 2 times the change of speed error (1.8°).
    assert!(
        transient > 1.0,
        "60-min compass transient only {transient:.4}°"
    );
}

#[test]
fn tilt_drift_leaves_azimuth_error_minus_d_beta_over_omega_cos_phi() {
    let e = earth();
    let k = 0.1493;
    for (lat, drift_deg_h) in [(45.0, 0.01_f64), (60.0, -0.05)] {
        let text = format!(
            "{}{}[compass.drift_tilt]\nbias_deg_h = {drift_deg_h}\n{}",
            study_section(16.0, 5.0, 60.0),
            compass_horizontal(lat, k, 0.6, 30.0, ""),
            vessel_one_leg(lat, 0.0, 0.0)
        );
        let s = run0(&study(&text));
        let d_beta = drift_deg_h.to_radians() / 3600.0;
        let alpha_closed_arcmin =
            (-d_beta / (e.rate_rad_s * f64::cos(lat.to_radians()))).to_degrees() * 60.0;
        let alpha_arcmin = -s.metrics[0].last().unwrap() * 60.0;
        assert!(
            (alpha_arcmin / alpha_closed_arcmin - 1.0).abs() < 0.01,
            "lat {lat}°: α = {alpha_arcmin:.3}′ vs −d_β/(Ω cos φ) = {alpha_closed_arcmin:.3}′"
        );
    }
    // 0.01°/h at 45° is 3.2′ (docs/models.md).
    let check =
        (0.01_f64.to_radians() / 3600.0 / (e.rate_rad_s * 0.5_f64.sqrt())).to_degrees() * 60.0;
    assert!((check - 3.24).abs() < 0.01);
}

fn electric(lat: f64, log: &str) -> String {
    // Schuler-tuned K_h from the latitude input; K_v for ζ = 0.5: 2ζω_n = K_v/H.
    let k_h = schuler_k(lat);
    let kv = 2.0 * 0.5 * omega_n(lat, k_h) * H;
    format!(
        "{}[compass]\nvariant = \"electric\"\nspin_momentum_n_m_s = {H}\nvertical_gain_n_m = {kv}\nalpha0_deg = 3.0\n{}[log]\n{log}\n",
        study_section(16.0, 5.0, 60.0),
        vessel_one_leg(lat, 0.0, 15.0)
    )
}

#[test]
fn electric_compass_with_exact_inputs_settles_to_zero_error() {
    for lat in [20.0, 50.0] {
        let s = run0(&study(&electric(lat, "")));
        let err = s.metrics[0].last().unwrap();
        assert!(err.abs() < 1e-3, "lat {lat}°: {err}°");
    }
}

#[test]
fn electric_compass_log_bias_leaves_minus_b_over_r_omega_cos_phi() {
    // Settled, β̇ = 0 gives u_N sin α + (V_N − V̂_N)/R − K_v s/H = 0 with s → 0 and
    // V̂_N = (V + b) cos(ψ − α) ≈ V + b on a northward course, so sin α* = b/(R Ω cos φ):
    // the compass reads low by δ = −asin(b/(R Ω cos φ)) (the bias is read as northward speed).
    let e = earth();
    for (lat, bias_kn) in [(20.0_f64, 0.5_f64), (50.0, -1.0)] {
        let s = run0(&study(&electric(lat, &format!("bias_kn = {bias_kn}"))));
        let b = bias_kn * 1852.0 / 3600.0;
        let lat_end = lat.to_radians() + 15.0 * 1852.0 / 3600.0 * 16.0 * 3600.0 / e.radius_m;
        let closed_deg = -(b / (e.radius_m * e.rate_rad_s * lat_end.cos()))
            .asin()
            .to_degrees();
        let got = *s.metrics[0].last().unwrap();
        assert!(
            (got / closed_deg - 1.0).abs() < 0.02,
            "lat {lat}°: {got:.5}° vs closed form {closed_deg:.5}°"
        );
    }
}

#[test]
fn speed_error_correction_removes_the_speed_error_with_exact_inputs() {
    let lat = 40.0;
    let text = format!(
        "{}{}{}",
        study_section(8.0, 5.0, 60.0),
        compass_horizontal(
            lat,
            0.1493,
            0.6,
            30.0,
            "initial_state = \"settled\"\nspeed_error_correction = true"
        ),
        vessel_one_leg(lat, 30.0, 20.0)
    );
    let s = run0(&study(&text));
    // Without correction this course shows ≈ 1.4° of speed error; the corrector, fed exact
    // speed and latitude, must remove it to within 0.005°.
    let worst = s.metrics[0].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(worst < 0.005, "residual after correction {worst}°");
}
