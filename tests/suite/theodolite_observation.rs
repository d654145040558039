//! The observer's reduction against its closed forms: the Schuler mean (unbiased without
//! damping, biased by (A/4)(1 − 1/f)² with it), the torsion correction N = N′ + λ(N′ − A₀),
//! the propagated spread of reading and timing errors, and the transit formula.

use crate::theodolite_common::*;
use std::f64::consts::PI;

const LAT: f64 = 40.0;

fn one_run(
    model_extra: &str,
    model: &str,
    equations: &str,
    observation: &str,
) -> (f64, f64, f64, Vec<f64>) {
    let text = format!(
        "{}{}[observation]\n{observation}\n",
        study_section(1, 1.0, 0.5, 1.0),
        theodolite(model, equations, LAT, model_extra)
    );
    let st = study(&text);
    let s = run0(&st);
    (
        summary(&st, &s, "north_computed_arcsec"),
        summary(&st, &s, "swing_centre_arcsec"),
        summary(&st, &s, "azimuth_error_arcsec"),
        reversals_arcmin(&st, &s),
    )
}

#[test]
fn schuler_mean_is_unbiased_without_damping_and_tape_zero_on_north() {
    let d = torsion_for_lambda(0.025, LAT);
    for (model, keys) in [
        ("gravity", String::new()),
        ("torsion", format!("tape_torsion_n_m_rad = {d:e}\n")),
    ] {
        for eq in ["full", "linear"] {
            for release in [0.5, 2.0, 10.0] {
                for layout in ["overlapping", "disjoint"] {
                    let (north, centre, _, _) = one_run(
                        &format!("{keys}release_offset_deg = {release}\nrelease_tilt_arcsec = 2.0"),
                        model,
                        eq,
                        &format!("sets = 2\nset_layout = \"{layout}\""),
                    );
                    assert!(
                        north.abs() < 1e-3 && centre.abs() < 1e-3,
                        "{model} {eq} {release}° {layout}: N = {north:.2e}″, N′ = {centre:.2e}″"
                    );
                }
            }
        }
    }
}

#[test]
fn schuler_mean_bias_under_damping_matches_a_over_4_one_minus_one_over_f_squared() {
    let d = torsion_for_lambda(0.025, LAT);
    for f_opposite in [1.02, 1.2] {
        let n = damping_for_ratio(f_opposite, LAT, d);
        let (wd, mu) = damped(LAT, d, n);
        let f = (mu * PI / wd).exp(); // exact opposite-side ratio exp(μT/2)
        for (eq, tol) in [("linear", 1e-6), ("full", 2e-3)] {
            let (north, centre, _, u) = one_run(
                &format!("tape_torsion_n_m_rad = {d:e}\nair_damping_n_m_s_rad = {n:e}\nrelease_offset_deg = 1.0"),
                "damped",
                eq,
                "sets = 1",
            );
            let a = u[0] * 60.0; // first amplitude about the centre (0), arcsec
            let closed = 0.25 * a * (1.0 - 1.0 / f).powi(2);
            assert!(
                (centre / closed - 1.0).abs() < tol,
                "{eq} f = {f_opposite}: N′ = {centre:.6}″ vs (A/4)(1 − 1/f)² = {closed:.6}″"
            );
            // A₀ = 0: the torsion correction scales it by 1 + λ.
            assert!((north / (1.025 * centre) - 1.0).abs() < 1e-3 * 1.0f64.max(tol * 1e3));
        }
    }
}

#[test]
fn torsion_correction_removes_the_bias_of_a_known_tape_zero() {
    let lambda = 0.025;
    let d = torsion_for_lambda(lambda, LAT);
    let n = damping_for_ratio(1.02, LAT, d);
    let (wd, mu) = damped(LAT, d, n);
    for (model, keys, f) in [
        ("torsion", format!("tape_torsion_n_m_rad = {d:e}\n"), 1.0),
        (
            "damped",
            format!("tape_torsion_n_m_rad = {d:e}\nair_damping_n_m_s_rad = {n:e}\n"),
            (mu * PI / wd).exp(),
        ),
    ] {
        // Linear equations: exact to integration error. Full: the sin α of the gyroscopic
        // torque skews the swing about α*, shifting the turning points' mean by α*A²/6, and
        // makes the decay slightly amplitude-dependent.
        for (eq, tol) in [("linear", 1e-6), ("full", 2e-3)] {
            for a0_arcmin in [-30.0, 30.0, 300.0] {
                for sets in [1, 3] {
                    let (north, centre, _, u) = one_run(
                        &format!("{keys}tape_zero_arcmin = {a0_arcmin}\nrelease_offset_deg = 1.0"),
                        model,
                        eq,
                        &format!("sets = {sets}"),
                    );
                    // The swing centres on α* = λA₀/(1 + λ) (43.9″ for A₀ = 30′) ...
                    let alpha_star = lambda * a0_arcmin * 60.0 / (1.0 + lambda);
                    let a = u[0] * 60.0 - alpha_star;
                    let damping_bias = (0..sets)
                        .map(|j| 0.25 * a * (-1.0 / f).powi(j) * (1.0 - 1.0 / f).powi(2))
                        .sum::<f64>()
                        / sets as f64;
                    let skew = if eq == "full" {
                        alpha_star * (a * ARCSEC).powi(2) / 6.0
                    } else {
                        0.0
                    };
                    let expected = alpha_star + damping_bias + skew;
                    assert!(
                        (centre - expected).abs() < tol,
                        "{model} {eq} A₀ {a0_arcmin}′ × {sets}: N′ = {centre:.6}″ vs {expected:.6}″"
                    );
                    // ... and N = N′ + λ(N′ − A₀) removes all of α*: what is left is the
                    // damping bias (and the skew), scaled by 1 + λ.
                    let left = (1.0 + lambda) * (damping_bias + skew);
                    assert!(
                        (north - left).abs() < tol,
                        "{model} {eq} A₀ {a0_arcmin}′ × {sets}: N = {north:.6}″ vs {left:.6}″"
                    );
                    if model == "torsion" {
                        assert!(north.abs() < 0.02, "{eq} A₀ {a0_arcmin}′: N = {north}″");
                    }
                }
            }
        }
    }
    // An observer's λ 10 % high leaves 0.1 λ (N′ − A₀); a tape zero read 60″ west leaves −λ·60″;
    // the calibration error adds as it is.
    let (north, centre, az, _) = one_run(
        &format!("tape_torsion_n_m_rad = {d:e}\ntape_zero_arcmin = 30.0\nrelease_offset_deg = 1.0"),
        "torsion",
        "linear",
        "lambda_error_pct = 10.0\ntape_zero_error_arcsec = -60.0\ncalibration_error_arcsec = 4.0",
    );
    let expected = 0.1 * lambda * (centre - 1800.0) + 1.1 * lambda * 60.0;
    assert!(
        (north - expected).abs() < 1e-3,
        "N = {north:.4}″ vs {expected:.4}″"
    );
    assert!((az - north - 4.0).abs() < 1e-9);
}

/// Sum of squared weights of the readings in the mean of the sets' Schuler means.
fn weight_norm(layout: &str, sets: usize) -> f64 {
    let start = |j: usize| if layout == "overlapping" { j } else { 3 * j };
    let mut w = vec![0.0; start(sets - 1) + 3];
    for j in 0..sets {
        for (k, c) in [0.25, 0.5, 0.25].iter().enumerate() {
            w[start(j) + k] += c / sets as f64;
        }
    }
    w.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn reading_error_spread_matches_the_propagated_sigma_of_the_schuler_mean() {
    let sigma = 10.0;
    let runs = 2000;
    let d = torsion_for_lambda(0.025, LAT);
    // One set: σ√6/4; disjoint sets: σ√6/4/√sets; overlapping: √Σw² (σ/2 for 3 sets of 5).
    assert!((weight_norm("overlapping", 1) - 6f64.sqrt() / 4.0).abs() < 1e-12);
    assert!((weight_norm("disjoint", 3) - 6f64.sqrt() / 4.0 / 3f64.sqrt()).abs() < 1e-12);
    assert!((weight_norm("overlapping", 3) - 0.5).abs() < 1e-12);
    for (model, keys, gain) in [
        ("gravity", String::new(), 1.0),
        ("torsion", format!("tape_torsion_n_m_rad = {d:e}\n"), 1.025), // N = (1 + λ)N′ − λA₀
    ] {
        for (layout, sets) in [("overlapping", 1), ("overlapping", 3), ("disjoint", 3)] {
            let text = format!(
                "{}{}[observation]\nsets = {sets}\nset_layout = \"{layout}\"\nreading_error_arcsec = {sigma}\n",
                study_section(runs, 1.0, 2.0, 60.0),
                theodolite(
                    model,
                    "full",
                    LAT,
                    &format!("{keys}release_offset_deg = {{ dist = \"uniform\", low = 0.5, high = 2.0 }}")
                )
            );
            let st = study(&text);
            let north: Vec<f64> = run_all(&st)
                .iter()
                .map(|s| summary(&st, s, "north_computed_arcsec"))
                .collect();
            let expected = gain * sigma * weight_norm(layout, sets);
            let got = std(&north);
            // Sampling error of a std over 2000 runs: 1.6 % (1σ); 5 % is > 3σ.
            assert!(
                (got / expected - 1.0).abs() < 0.05,
                "{model} {layout} × {sets}: std {got:.3}″ vs propagated {expected:.3}″"
            );
            assert!(mean(&north).abs() < 4.0 * expected / (runs as f64).sqrt());
        }
    }
}

fn transit_run(model_keys: &str, model: &str, eq: &str, observation: &str) -> f64 {
    let text = format!(
        "{}{}[observation]\nmethod = \"transit\"\n{observation}\n",
        study_section(1, 1.0, 0.5, 1.0),
        theodolite(model, eq, LAT, model_keys)
    );
    let st = study(&text);
    summary(&st, &run0(&st), "north_computed_arcsec")
}

#[test]
fn transit_method_recovers_north_without_noise() {
    let d = torsion_for_lambda(0.025, LAT);
    let torsion = format!("tape_torsion_n_m_rad = {d:e}\n");
    // Sine formula, undamped: exact up to integration and nonlinearity (stated: 0.05″).
    for (model, keys) in [("gravity", String::new()), ("torsion", torsion.clone())] {
        for eq in ["full", "linear"] {
            for zero in [-10.0, 3.0, 20.0] {
                // Tape zero on the scale zero: N − A_s = (1 + λ)(N′ − A_s).
                let tape = if model == "torsion" {
                    format!("tape_zero_arcmin = {zero}\n")
                } else {
                    String::new()
                };
                let n = transit_run(
                    &format!("{keys}{tape}release_offset_deg = 1.0"),
                    model,
                    eq,
                    &format!("scale_zero_arcmin = {zero}\nsets = 2"),
                );
                assert!(n.abs() < 0.05, "{model} {eq}, zero {zero}′: N = {n:.4}″");
            }
        }
    }
    // The field (linear) formula errs by a (x − sin x), x = asin((N′ − A_s)/a).
    let (a, zero) = (3600.0, -600.0_f64);
    let x = (-zero / a).asin();
    let closed = a * (x - x.sin());
    let n = transit_run(
        "release_offset_deg = 1.0",
        "gravity",
        "linear",
        &format!(
            "scale_zero_arcmin = {}\ntransit_formula = \"linear\"\nsets = 1",
            zero / 60.0
        ),
    );
    assert!(
        closed > 2.0 && (n / closed - 1.0).abs() < 1e-4,
        "linear transit formula: error {n:.4}″ vs a(x − sin x) = {closed:.4}″"
    );
    // With air damping (f = 1.02) the sine formula is biased by the decay within the period;
    // stated: below 2″ for a 1° swing and the zero within 20′.
    let damped_keys = format!(
        "{torsion}air_damping_n_m_s_rad = {:e}\n",
        damping_for_ratio(1.02, LAT, d)
    );
    for zero in [-20.0, 5.0, 20.0] {
        let n = transit_run(
            &format!("{damped_keys}tape_zero_arcmin = {zero}\nrelease_offset_deg = 1.0"),
            "damped",
            "full",
            &format!("scale_zero_arcmin = {zero}"),
        );
        assert!(n.abs() < 2.0, "damped, zero {zero}′: N = {n:.4}″");
    }
}

#[test]
fn transit_timing_error_spread_matches_a_pi_sqrt6_sigma_over_2t() {
    // N′ ≈ A_s + (π/2T) a Δt with Δt = ±(2t₂ − t₁ − t₃): σ_N′ = (π/2T) a √6 σ_t per set.
    let (sigma_t, runs) = (0.2, 2000);
    let text = format!(
        "{}{}[observation]\nmethod = \"transit\"\nsets = 1\nscale_zero_arcmin = 5.0\ntiming_error_s = {sigma_t}\n",
        study_section(runs, 0.5, 1.0, 60.0),
        theodolite("gravity", "full", LAT, "release_offset_deg = 1.0")
    );
    let st = study(&text);
    let north: Vec<f64> = run_all(&st)
        .iter()
        .map(|s| summary(&st, s, "north_computed_arcsec"))
        .collect();
    let period = 2.0 * PI / k_gravity(LAT);
    let expected = PI / (2.0 * period) * 3600.0 * 6f64.sqrt() * sigma_t;
    let got = std(&north);
    assert!(
        (got / expected - 1.0).abs() < 0.05,
        "std {got:.3}″ vs propagated {expected:.3}″"
    );
}

#[test]
fn the_release_is_not_read_the_first_reversal_is_half_a_period_later_on_the_other_side() {
    // Released at rest (tilt = β*): α̇(0) is zero to rounding, on either side.
    for (model, eq) in [
        ("gravity", "full"),
        ("gravity", "linear"),
        ("torsion", "full"),
    ] {
        for release in [-2.0, 2.0] {
            let text = format!(
                "{}{}",
                study_section(1, 1.0, 0.5, 1.0),
                theodolite(
                    model,
                    eq,
                    LAT,
                    &format!("{}release_offset_deg = {release}", model_keys(model, LAT))
                )
            );
            let st = study(&text);
            let s = run0(&st);
            let u = reversals_arcmin(&st, &s);
            assert!(
                (u[0] + release * 60.0).abs() < 0.1,
                "{model} {eq} release {release}°: first reversal {:.4}′",
                u[0]
            );
            let period = summary(&st, &s, "period_measured_s");
            let k = if model == "gravity" {
                k_gravity(LAT)
            } else {
                k1_torsion(LAT, torsion_for_lambda(0.025, LAT))
            };
            assert!((period * k / (2.0 * PI) - 1.0).abs() < 1e-3, "{period} s");
        }
    }
}
