//! Type-approval quantities against hand-built heading-error series (docs/models.md, performance
//! standards), and the pass-probability interval against known binomial cases.

use gyromc::stats::binomial::clopper_pearson;
use gyromc::systems::marine::compliance::ComplianceConfig;
use gyromc::systems::marine::compliance::{
    dynamic_error_max_deg, evaluate, settle_point, settled_time_s,
};

/// Readings every 10 min.
const DT: f64 = 600.0;

fn decaying() -> Vec<f64> {
    // Three readings 30 min (3 samples) apart first fit in a 0.7° band at sample 11:
    // (1.0, 0.7, 0.45) → 0.55 ≤ 0.7; at 10: (1.5, 0.8, 0.5) → 1.0.
    let mut v = vec![5.0, 4.0, 3.0, 2.0, 1.5, 1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.45];
    // Then alternating 0.3 / 0.5 readings: settle point 0.4, RMS 0.1.
    for i in 0..30 {
        v.push(if i % 2 == 0 { 0.3 } else { 0.5 });
    }
    v
}

#[test]
fn settled_time_is_the_third_of_three_readings_30_min_apart_within_a_0_7_deg_band() {
    assert_eq!(
        settled_time_s(&decaying(), DT, 0.0, 1800.0, 0.7),
        Some(11.0 * DT)
    );
    // Looking only from sample 20 on: the third reading of the first fitting triple is sample 26.
    assert_eq!(
        settled_time_s(&decaying(), DT, 20.0 * DT, 1800.0, 0.7),
        Some(26.0 * DT)
    );
    assert_eq!(
        settled_time_s(
            &[3.0, -3.0, 3.0, -3.0, 3.0, -3.0, 3.0],
            DT,
            0.0,
            1800.0,
            0.7
        ),
        None
    );
}

#[test]
fn settle_point_is_the_mean_of_ten_readings_20_min_apart_and_rms_about_it() {
    let e = decaying();
    // From sample 12 (a 0.3 reading), every 2nd sample is 0.3: mean 0.3, RMS 0.
    let (mean, rms) = settle_point(&e, DT, 12.0 * DT, 10, 1200.0).unwrap();
    assert!((mean - 0.3).abs() < 1e-12 && rms.abs() < 1e-12);
    // Readings 10 min apart alternate: mean 0.4, RMS 0.1.
    let (mean, rms) = settle_point(&e, DT, 12.0 * DT, 10, 600.0).unwrap();
    assert!((mean - 0.4).abs() < 1e-12 && (rms - 0.1).abs() < 1e-12);
    assert!(
        settle_point(&e, DT, 40.0 * DT, 10, 1200.0).is_none(),
        "past the end of the run"
    );
}

#[test]
fn dynamic_error_is_the_largest_absolute_error_in_the_window() {
    let e = [0.0, 5.0, -1.0, 2.5, -3.0, 1.0];
    assert_eq!(dynamic_error_max_deg(&e, DT, 0.0), 5.0);
    assert_eq!(dynamic_error_max_deg(&e, DT, 2.0 * DT), 3.0);
}

fn a424() -> ComplianceConfig {
    ComplianceConfig {
        settle_search_start_h: 0.0,
        settle_band_deg: 0.7,
        settle_reading_interval_min: 30.0,
        settle_point_readings: 10,
        settle_point_interval_min: 20.0,
        settle_time_max_h: Some(6.0),
        settle_point_error_max_deg_sec_lat: Some(0.75),
        settle_point_rms_max_deg_sec_lat: Some(0.25),
        dynamic_window_start_h: 0.0,
        dynamic_error_max_deg: None,
        dynamic_error_max_deg_sec_lat: None,
        settle_window_written: false,
        dynamic_window_written: false,
    }
}

#[test]
fn sec_phi_limits_pass_at_high_latitude_what_they_fail_at_the_equator() {
    // Settled at once with readings of 1.2°: settle-point error 1.2° against 0.75° sec φ.
    let e = vec![1.2; 40];
    let names = gyromc::systems::marine::compliance::column_names(&a424());
    assert_eq!(
        names,
        [
            "settled_time_h",
            "settle_point_error_deg",
            "settle_point_rms_deg",
            "pass_settle_time",
            "pass_settle_point_error",
            "pass_settle_point_rms",
            "pass_all"
        ]
    );
    let at_equator = evaluate(&a424(), &e, DT, 0.0);
    let at_60n = evaluate(&a424(), &e, DT, 60f64.to_radians());
    // Readings 30 min = 3 samples apart: the third is sample 6, at 1 h.
    assert_eq!(at_equator[0], 1.0);
    assert_eq!(at_equator[3..], [1.0, 0.0, 1.0, 0.0]); // 1.2 > 0.75
    assert_eq!(at_60n[3..], [1.0, 1.0, 1.0, 1.0]); // 1.2 ≤ 0.75 · 2
}

/// Each standard judges only its own criteria: A.424's settling test has no dynamic-error
/// criterion, so no `dynamic_error_max_deg` (the switch-on transient) is computed; an A.821
/// turn judges the dynamic error alone, so no settle quantities; writing a window asks for its
/// quantity without a limit.
#[test]
fn compliance_columns_are_those_of_the_criteria_given_a424_without_dynamic_error() {
    use gyromc::systems::marine::compliance::column_names;
    let a424 = a424();
    assert!(!column_names(&a424).iter().any(|c| c.contains("dynamic")));
    let e = vec![1.2; 40];
    assert_eq!(
        evaluate(&a424, &e, DT, 0.0).len(),
        column_names(&a424).len()
    );
    let turn = ComplianceConfig {
        settle_time_max_h: None,
        settle_point_error_max_deg_sec_lat: None,
        settle_point_rms_max_deg_sec_lat: None,
        dynamic_error_max_deg: Some(3.0),
        ..a424.clone()
    };
    assert_eq!(
        column_names(&turn),
        ["dynamic_error_max_deg", "pass_dynamic_error", "pass_all"]
    );
    // Largest |error| 5° against 3°: fails.
    let mut e = vec![0.5; 40];
    e[20] = -5.0;
    assert_eq!(evaluate(&turn, &e, DT, 0.0), [5.0, 0.0, 0.0]);
    let asked = ComplianceConfig {
        dynamic_window_written: true,
        ..a424.clone()
    };
    assert_eq!(
        column_names(&asked)[..4],
        [
            "settled_time_h",
            "settle_point_error_deg",
            "settle_point_rms_deg",
            "dynamic_error_max_deg"
        ]
    );
}

#[test]
fn a_compass_that_never_settles_fails_every_settling_criterion() {
    let e: Vec<f64> = (0..60)
        .map(|i| if i % 2 == 0 { 3.0 } else { -3.0 })
        .collect();
    let v = evaluate(&a424(), &e, DT, 0.0);
    assert!(v[0].is_nan() && v[1].is_nan());
    // A.424's three quantities, then its three criteria and pass_all: every one failed.
    assert_eq!(v.len(), 7);
    assert_eq!(v[3..], [0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn pass_probability_interval_matches_known_binomial_cases() {
    // 59 of 59 runs pass: the two-sided 95 % Clopper–Pearson lower bound is 0.025^(1/59).
    let (lo, hi) = clopper_pearson(59, 59, 0.95);
    assert!((lo - 0.025_f64.powf(1.0 / 59.0)).abs() < 1e-9 && hi == 1.0);
    // 190 of 200: (0.9102, 0.9758) (R: binom.test(190, 200)).
    let (lo, hi) = clopper_pearson(190, 200, 0.95);
    assert!(
        (lo - 0.9102).abs() < 5e-4 && (hi - 0.9758).abs() < 5e-4,
        "{lo} {hi}"
    );
}
