//! Dead reckoning against docs/models.md: a constant heading error δ gives a cross-track error of
//! distance × sin δ; a log scale-factor error k gives an along-track error of k × distance.

use crate::common::*;

fn compass_settled(lat: f64, extra_sections: &str) -> String {
    let k = 0.1493;
    let c = 2.0 * 0.6 * omega_n(lat, k) * H / u_north(lat);
    format!(
        "[compass]\nvariant = \"horizontal_damping\"\nspin_momentum_n_m_s = {H}\npendulosity_n_m = {k}\n\
         horizontal_damping_n_m_s = {c}\ninitial_state = \"settled\"\n{extra_sections}\n"
    )
}

#[test]
fn constant_heading_error_gives_cross_track_error_distance_times_sin_delta() {
    let e = earth();
    let lat = 45.0_f64;
    let speed_kn = 15.0;
    // Eastward, so there is no speed error; a tilt drift d_β holds the heading error at
    // δ = asin(d_β / u_N), u_N = Ω cos φ + V_E/R (the settle point includes the drift).
    let drift_deg_h = 0.3_f64;
    let text = format!(
        "{}{}{}",
        study_section(24.0, 5.0, 60.0),
        compass_settled(
            lat,
            &format!("[compass.drift_tilt]\nbias_deg_h = {drift_deg_h}")
        ),
        vessel_one_leg(lat, 90.0, speed_kn)
    );
    let s = run0(&study(&text));
    let u_n = e.rate_rad_s * lat.to_radians().cos() + speed_kn * 1852.0 / 3600.0 / e.radius_m;
    let delta = (drift_deg_h.to_radians() / 3600.0 / u_n).asin();
    assert!(
        (s.metrics[0].last().unwrap() - delta.to_degrees()).abs() < 1e-3,
        "heading error not constant"
    );
    let distance_nmi = s.summary[6];
    assert!(
        (distance_nmi - speed_kn * 24.0).abs() < 1e-6,
        "distance run {distance_nmi}"
    );
    // Indicated heading east of true east: the DR track lies to starboard, i.e. south.
    let cross_track_nmi = -s.metrics[1].last().unwrap();
    let closed = distance_nmi * delta.sin();
    assert!(
        (cross_track_nmi / closed - 1.0).abs() < 0.01,
        "cross-track {cross_track_nmi:.4} nmi vs D sin δ = {closed:.4} nmi"
    );
}

#[test]
fn log_scale_factor_k_gives_along_track_error_k_times_distance() {
    let lat = 30.0;
    for (course, k_pct) in [(90.0_f64, 1.0_f64), (270.0, -2.0)] {
        let text = format!(
            "{}{}{}[log]\nscale_factor_pct = {k_pct}\n",
            study_section(24.0, 5.0, 60.0),
            compass_settled(lat, ""),
            vessel_one_leg(lat, course, 12.0)
        );
        let s = run0(&study(&text));
        let distance_nmi = s.summary[6];
        let along_nmi = s.metrics[2].last().unwrap() * f64::sin(f64::to_radians(course));
        let closed = k_pct / 100.0 * distance_nmi;
        assert!(
            (along_nmi / closed - 1.0).abs() < 0.01,
            "course {course}: along-track {along_nmi:.4} vs k·D = {closed:.4} nmi"
        );
        assert!(
            s.metrics[1].last().unwrap().abs() < 0.01 * closed.abs(),
            "no cross-track error expected"
        );
    }
}

#[test]
fn unknown_current_gives_dr_error_drift_times_time() {
    // A current the DR does not know displaces the ship by drift × t in the set direction.
    let lat = 10.0;
    let text = format!(
        "{}{}{}[current]\nset_deg = 180.0\ndrift_kn = 0.8\n",
        study_section(10.0, 5.0, 60.0),
        compass_settled(lat, ""),
        vessel_one_leg(lat, 90.0, 10.0)
    );
    let s = run0(&study(&text));
    // DR − truth: the truth went 8 nmi south that the DR does not know of.
    let north = *s.metrics[1].last().unwrap();
    assert!(
        (north - 8.0).abs() < 0.02 * 8.0,
        "north DR error {north} nmi vs 8 nmi"
    );
}
