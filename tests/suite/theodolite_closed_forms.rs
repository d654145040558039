//! The gyro-theodolite's swing against the closed forms of Wang 1986: periods (2.10), (3.5),
//! (4.11) with their exact frequencies, the decrement exp(μT) with the exact μ, the
//! equilibrium tilt β* of (2.9), the ellipse ratio, and full vs linearised equations.

use crate::theodolite_common::*;
use std::f64::consts::PI;

/// α(t) (arcmin, every 1 s) and β(t) (arcsec) of one release, 1 h, step 0.5 s.
fn swing(model: &str, equations: &str, lat: f64, extra: &str) -> (Vec<f64>, Vec<f64>) {
    let text = format!(
        "{}{}",
        study_section(1, 1.0, 0.5, 1.0),
        theodolite(
            model,
            equations,
            lat,
            &format!("{}{extra}", model_keys(model, lat))
        )
    );
    let s = run0(&study(&text));
    (s.metrics[0].clone(), s.metrics[1].clone())
}

#[test]
fn period_of_each_model_matches_2_10_3_5_4_11_within_0_1_pct() {
    for lat in [30.0, 40.0, 60.0] {
        let d = torsion_for_lambda(0.025, lat);
        let n = damping_for_ratio(1.02, lat, d);
        let cases = [
            ("gravity", 2.0 * PI / k_gravity(lat)),     // (2.10)
            ("torsion", 2.0 * PI / k1_torsion(lat, d)), // (3.5), exact k₁
            ("damped", 2.0 * PI / damped(lat, d, n).0), // (4.11), exact ω_d
        ];
        for (model, closed_s) in cases {
            for eq in ["full", "linear"] {
                let (alpha, _) = swing(model, eq, lat, "release_offset_deg = 0.5");
                let measured = period_from_crossings_s(&alpha, 0.0, 1.0);
                let rel = measured / closed_s - 1.0;
                assert!(
                    rel.abs() < 1e-3,
                    "{model} {eq} at {lat}°: period {measured:.3} s vs {closed_s:.3} s ({:.4} %)",
                    rel * 100.0
                );
            }
        }
        // Wang's approximate (3.5), 2π√(H/(ωc(aP + D_B))), drops the (aP/H)(D_B/H) term
        // that carries the torsion: it misses the 1/√(1 + λ) shortening (1.2 % at λ = 0.025).
        let (alpha, _) = swing("torsion", "full", lat, "release_offset_deg = 0.5");
        let measured = period_from_crossings_s(&alpha, 0.0, 1.0);
        let wang_approx = 2.0 * PI * (H / (wc(lat) * (PA + d))).sqrt();
        assert!(
            wang_approx / measured - 1.0 > 0.01,
            "{lat}°: Wang's approximate (3.5) {wang_approx:.2} s vs {measured:.2} s"
        );
    }
}

#[test]
fn successive_amplitude_ratio_matches_exp_mu_t_with_the_exact_mu_not_wangs() {
    let lat = 40.0;
    let d = torsion_for_lambda(0.025, lat);
    for f_opposite in [1.02, 1.1] {
        let n = damping_for_ratio(f_opposite, lat, d);
        let (wd, mu) = damped(lat, d, n);
        let period = 2.0 * PI / wd;
        for eq in ["full", "linear"] {
            let text = format!(
                "{}{}[observation]\nsets = 5\n",
                study_section(1, 1.0, 0.5, 1.0),
                theodolite(
                    "damped",
                    eq,
                    lat,
                    &format!("tape_torsion_n_m_rad = {d:e}\nair_damping_n_m_s_rad = {n:e}\nrelease_offset_deg = 1.0")
                )
            );
            let st = study(&text);
            let u = reversals_arcmin(&st, &run0(&st)); // centre of swing is 0 (A₀ = 0)
            for w in u.windows(3) {
                // Same side, one period apart: exp(μT) (Wang: f = exp(μT)).
                let ln_same = (w[0] / w[2]).ln();
                assert!(
                    (ln_same / (mu * period) - 1.0).abs() < 1e-3,
                    "{eq} f={f_opposite}: ln(u1/u3) = {ln_same:.6} vs μT = {:.6}",
                    mu * period
                );
                // Opposite sides, half a period apart: exp(μT/2).
                let ln_opp = (-w[0] / w[1]).ln();
                assert!((ln_opp / (0.5 * mu * period) - 1.0).abs() < 1e-3);
                // Wang's μ = (n/H) ωc of (4.9) would predict a decay 10⁴ times weaker.
                assert!(ln_same > 1e4 * wang_mu(lat, n) * period);
            }
        }
    }
}

/// Schuler mean of successive extremes of y: the centre of a (slowly decaying) swing.
fn centre_and_half_range(y: &[f64]) -> (f64, f64) {
    let e = extremes(y, 1.0);
    let v: Vec<f64> = e.iter().map(|x| x.1).collect();
    let centre = 0.25 * (v[0] + 2.0 * v[1] + v[2]);
    (centre, 0.5 * (v[0] - v[1]).abs())
}

#[test]
fn equilibrium_tilt_matches_beta_star_of_2_9() {
    for lat in [20.0, 40.0, 60.0] {
        let closed_arcsec = beta_star(lat) / ARCSEC;
        for model in ["gravity", "torsion", "damped"] {
            let (_, beta) = swing(model, "full", lat, "release_offset_deg = 0.5");
            let (centre, _) = centre_and_half_range(&beta);
            assert!(
                (centre / closed_arcsec - 1.0).abs() < 2e-3,
                "{model} at {lat}°: centre of β {centre:.5}″ vs β* {closed_arcsec:.5}″"
            );
        }
    }
}

#[test]
fn ellipse_ratio_is_wc_over_k_and_with_torsion_the_corrected_j1() {
    let lat = 40.0;
    let d = torsion_for_lambda(0.025, lat);
    let (alpha, beta) = swing("gravity", "full", lat, "release_offset_deg = 0.5");
    let j = (centre_and_half_range(&beta).1 * ARCSEC) / (centre_and_half_range(&alpha).1 * ARCMIN);
    let closed = wc(lat) / k_gravity(lat); // Wang (2.9): j = ωc/k
    assert!(
        (j / closed - 1.0).abs() < 2e-3,
        "j {j:.6e} vs ωc/k {closed:.6e}"
    );

    let (alpha, beta) = swing("torsion", "full", lat, "release_offset_deg = 0.5");
    let j1 = (centre_and_half_range(&beta).1 * ARCSEC) / (centre_and_half_range(&alpha).1 * ARCMIN);
    // β̇ = (ωc + D_B/H) α, so b₁/c₁ = (ωc + D_B/H)/k₁ = √((ωc + D_B/H)/(ωc + aP/H)).
    let corrected = ((wc(lat) + d / H) / (wc(lat) + PA / H)).sqrt();
    let wang_j1 = wc(lat) / k1_torsion(lat, d); // Wang (3.4), off by 1 + λ
    assert!(
        (j1 / corrected - 1.0).abs() < 2e-3,
        "j₁ {j1:.6e} vs corrected {corrected:.6e}"
    );
    assert!(
        j1 / wang_j1 - 1.0 > 0.02,
        "j₁ {j1:.6e} vs Wang's {wang_j1:.6e}"
    );
}

#[test]
fn full_and_linear_equations_agree_for_small_releases_and_differ_for_large_ones() {
    let lat = 40.0;
    // 0.5°: the pendulum lengthening A²/16 is 5e-6; the α series agree to 1e-3 of the swing.
    let (full, _) = swing("torsion", "full", lat, "release_offset_deg = 0.5");
    let (lin, _) = swing("torsion", "linear", lat, "release_offset_deg = 0.5");
    let worst = full
        .iter()
        .zip(&lin)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-3 * 30.0,
        "0.5°: |α_full − α_linear| up to {worst:.5}′"
    );
    let (tf, tl) = (
        period_from_crossings_s(&full, 0.0, 1.0),
        period_from_crossings_s(&lin, 0.0, 1.0),
    );
    assert!((tf / tl - 1.0).abs() < 1e-4, "0.5°: {tf} s vs {tl} s");

    // 20°: the full equations swing like a pendulum, α̈ ≈ −k² sin α, whose period is
    // (4/k) K(sin²(A/2)); it is 0.77 % longer than the linear one.
    let amp = 20f64.to_radians();
    let (full, _) = swing("gravity", "full", lat, "release_offset_deg = 20.0");
    let (lin, _) = swing("gravity", "linear", lat, "release_offset_deg = 20.0");
    let (tf, tl) = (
        period_from_crossings_s(&full, 0.0, 1.0),
        period_from_crossings_s(&lin, 0.0, 1.0),
    );
    assert!(
        tf / tl - 1.0 > 0.005,
        "20°: full {tf:.2} s vs linear {tl:.2} s"
    );
    let pendulum = 4.0 / k_gravity(lat) * elliptic_k((0.5 * amp).sin().powi(2));
    assert!(
        (tf / pendulum - 1.0).abs() < 2e-4,
        "20°: full {tf:.3} s vs pendulum {pendulum:.3} s"
    );
    assert!((tl * k_gravity(lat) / (2.0 * PI) - 1.0).abs() < 1e-4);
}
