//! Gyro-theodolite config: every documented error names the file, the key and the reason;
//! sampled runs the grid cannot resolve fail with a reason; the shipped study is what it says.

use crate::theodolite_common::*;
use gyromc::study::{load_study, parse_study, Overrides};
use gyromc::systems::theodolite::TheodoliteConfig;
use std::f64::consts::PI;
use std::path::Path;

const BASE: &str = r#"
[study]
name = "gt"
system = "gyro_theodolite"
runs = 4
seed = 1
duration_h = 0.5
step_s = 1.0
output_interval_s = 10.0

[theodolite]
model = "damped"
spin_momentum_n_m_s = 0.3
pendulous_moment_n_m = 0.9
tape_torsion_n_m_rad = 4.2e-7
air_damping_n_m_s_rad = 1.65e-5
tape_zero_arcmin = 5.0
latitude_deg = 40.0
release_offset_deg = 1.0

[observation]
method = "reversal"
sets = 3
reading_error_arcsec = 20.0
"#;

/// (what to replace, replacement, key the error must name, words the reason must contain)
const CASES: &[(&str, &str, &str, &str)] = &[
    (
        "model = \"damped\"",
        "model = \"damped\"\nfoo = 1",
        "theodolite.foo",
        "unknown key",
    ),
    (
        "sets = 3",
        "sets = 3\nbar = 2",
        "observation.bar",
        "unknown key",
    ),
    (
        "model = \"damped\"",
        "model = \"magnetic\"",
        "theodolite.model",
        "expected one of \"gravity\", \"torsion\", \"damped\"",
    ),
    ("model = \"damped\"\n", "", "theodolite.model", "missing"),
    (
        "model = \"damped\"",
        "model = \"torsion\"",
        "theodolite.air_damping_n_m_s_rad",
        "not used by model \"torsion\"",
    ),
    (
        "model = \"damped\"",
        "model = \"gravity\"",
        "theodolite.tape_torsion_n_m_rad",
        "not used by model \"gravity\"",
    ),
    (
        "model = \"damped\"",
        "model = \"damped\"\nequations = \"exact\"",
        "theodolite.equations",
        "expected one of \"full\", \"linear\"",
    ),
    (
        "spin_momentum_n_m_s = 0.3\n",
        "",
        "theodolite.spin_momentum_n_m_s",
        "missing",
    ),
    (
        "spin_momentum_n_m_s = 0.3",
        "spin_momentum_n_m_s = -0.3",
        "theodolite.spin_momentum_n_m_s",
        "> 0",
    ),
    (
        "pendulous_moment_n_m = 0.9",
        "pendulous_moment_n_m = \"heavy\"",
        "theodolite.pendulous_moment_n_m",
        "expected a number or a distribution",
    ),
    (
        "tape_torsion_n_m_rad = 4.2e-7",
        "tape_torsion_n_m_rad = { nominal = 4.2e-7 }",
        "theodolite.tape_torsion_n_m_rad.tol_pct",
        "exactly one of",
    ),
    (
        "latitude_deg = 40.0",
        "latitude_deg = 95.0",
        "theodolite.latitude_deg",
        "expected a value in (-89, 89)",
    ),
    (
        "release_offset_deg = 1.0",
        "release_offset_deg = { dist = \"uniform\", low = -1.0, high = 100.0 }",
        "theodolite.release_offset_deg",
        "outside the allowed values",
    ),
    (
        "release_offset_deg = 1.0\n",
        "",
        "theodolite.release_offset_deg",
        "missing",
    ),
    (
        "tape_zero_arcmin = 5.0",
        "tape_zero_arcmin = { dist = \"normal\", mean = 0.0, std = -1.0 }",
        "theodolite.tape_zero_arcmin",
        "`std` must be ≥ 0",
    ),
    (
        "step_s = 1.0",
        "step_s = 10.0",
        "study.step_s",
        "needs study.step_s ≤ 9.59 s",
    ),
    (
        "duration_h = 0.5",
        "duration_h = 0.25",
        "study.duration_h",
        "5 reversal points",
    ),
    (
        "air_damping_n_m_s_rad = 1.65e-5",
        "air_damping_n_m_s_rad = 1.0",
        "theodolite.air_damping_n_m_s_rad",
        "overdamped",
    ),
    (
        "method = \"reversal\"",
        "method = \"tracking\"",
        "observation.method",
        "expected one of \"reversal\", \"transit\"",
    ),
    (
        "sets = 3",
        "sets = 0",
        "observation.sets",
        "expected 1 to 100 sets",
    ),
    (
        "sets = 3",
        "sets = 2.5",
        "observation.sets",
        "non-negative integer",
    ),
    (
        "sets = 3",
        "set_layout = \"random\"",
        "observation.set_layout",
        "expected one of",
    ),
    (
        "sets = 3",
        "timing_error_s = 0.1",
        "observation.timing_error_s",
        "not used by method \"reversal\"",
    ),
    (
        "sets = 3",
        "scale_zero_arcmin = 2.0",
        "observation.scale_zero_arcmin",
        "not used by method \"reversal\"",
    ),
    (
        "sets = 3",
        "transit_formula = \"sine\"",
        "observation.transit_formula",
        "not used by method \"reversal\"",
    ),
    (
        "method = \"reversal\"",
        "method = \"transit\"\nscale_zero_arcmin = 300.0",
        "observation.scale_zero_arcmin",
        "would not cross it",
    ),
    (
        "reading_error_arcsec = 20.0",
        "reading_error_arcsec = -1.0",
        "observation.reading_error_arcsec",
        "≥ 0",
    ),
    (
        "[observation]",
        "[compass]\nvariant = \"undamped\"\n[observation]",
        "compass",
        "unknown key",
    ),
];

#[test]
fn each_theodolite_config_error_names_file_key_and_reason() {
    for (from, to, key, reason) in CASES {
        assert!(BASE.contains(from), "case {key}: base lacks {from:?}");
        let text = BASE.replacen(from, to, 1);
        let err = match parse_study(&text, Path::new("x.toml"), &Overrides::default()) {
            Ok(_) => panic!("case {key}: accepted\n{text}"),
            Err(e) => e,
        };
        assert_eq!(err.key(), Some(*key), "case {key}: wrong key in: {err}");
        let msg = err.to_string();
        assert!(msg.starts_with("x.toml:"), "no file name: {msg}");
        assert!(
            msg.contains(reason),
            "case {key}: reason lacks {reason:?}: {msg}"
        );
    }
}

#[test]
fn gravity_model_rejects_the_torsion_observation_keys() {
    let base = BASE
        .replacen("model = \"damped\"", "model = \"gravity\"", 1)
        .replacen("tape_torsion_n_m_rad = 4.2e-7\n", "", 1)
        .replacen("air_damping_n_m_s_rad = 1.65e-5\n", "", 1)
        .replacen("tape_zero_arcmin = 5.0\n", "", 1);
    parse_study(&base, Path::new("x.toml"), &Overrides::default()).unwrap();
    for key in ["lambda_error_pct", "tape_zero_error_arcsec"] {
        let text = base.replacen("sets = 3", &format!("sets = 3\n{key} = 1.0"), 1);
        let err = parse_study(&text, Path::new("x.toml"), &Overrides::default()).unwrap_err();
        assert_eq!(err.key(), Some(format!("observation.{key}").as_str()));
        assert!(
            err.to_string().contains("not used by model \"gravity\""),
            "{err}"
        );
    }
    let err = parse_study(
        &BASE[..BASE.find("[theodolite]").unwrap()],
        Path::new("x.toml"),
        &Overrides::default(),
    )
    .unwrap_err();
    assert_eq!(err.key(), Some("theodolite"));
}

#[test]
fn the_base_config_is_valid_and_its_tables_have_the_documented_columns() {
    let st = parse_study(BASE, Path::new("x.toml"), &Overrides::default()).unwrap();
    assert_eq!(
        st.system.metric_names(),
        vec!["alpha_arcmin", "beta_arcsec"]
    );
    let names = st.system.summary_names();
    assert_eq!(names[0], "azimuth_error_arcsec");
    assert_eq!(
        names.iter().filter(|n| n.starts_with("reversal_")).count(),
        5
    );
    let s = run0(&st);
    assert_eq!(s.summary.len(), names.len());
    assert_eq!(s.metrics[0].len(), st.grid.output_count());
    let ic: Vec<&str> = st
        .system
        .initial_conditions()
        .iter()
        .map(|p| p.path.as_str())
        .collect();
    assert_eq!(
        ic,
        [
            "theodolite.release_offset_deg",
            "theodolite.release_tilt_arcsec",
            "theodolite.latitude_deg"
        ]
    );
    // Transit: one turning point between each pair of transits, and the transit times.
    let transit = BASE.replacen(
        "method = \"reversal\"",
        "method = \"transit\"\ntiming_error_s = 0.1",
        1,
    );
    let st = parse_study(&transit, Path::new("x.toml"), &Overrides::default()).unwrap();
    let names = st.system.summary_names();
    assert_eq!(
        names.iter().filter(|n| n.starts_with("transit_")).count(),
        5
    );
    assert_eq!(
        names.iter().filter(|n| n.starts_with("reversal_")).count(),
        4
    );
    assert_eq!(run0(&st).summary.len(), names.len());
}

#[test]
fn sampled_runs_the_grid_cannot_resolve_fail_with_their_reason() {
    // Nominal period 8 min; P·a up to 100× nominal gives periods down to 48 s < 50 × 1 s.
    let text = BASE
        .replacen(
            "pendulous_moment_n_m = 0.9",
            "pendulous_moment_n_m = { dist = \"lognormal\", median = 0.9, sigma_ln = 2.0 }",
            1,
        )
        .replacen("runs = 4", "runs = 40", 1);
    let st = parse_study(&text, Path::new("x.toml"), &Overrides::default()).unwrap();
    let records = gyromc::runner::run_study(&st, 0..st.runs, 1, &|| {})
        .unwrap()
        .records;
    let reasons: Vec<&gyromc::record::RunFailure> = records
        .iter()
        .filter_map(|r| r.outcome.as_ref().err())
        .collect();
    assert!(!reasons.is_empty(), "no run failed");
    assert!(reasons.len() < records.len(), "every run failed");
    for r in reasons {
        assert!(
            r.detail.contains("needs study.step_s") || r.detail.contains("reversal points needed"),
            "{r}"
        );
    }
}

#[test]
fn shipped_study_is_10000_runs_at_40_north_with_an_7_to_10_min_swing_and_tolerances() {
    let st = load_study(
        Path::new("configs/gyrotheodolite.toml"),
        &Overrides::default(),
    )
    .unwrap();
    assert_eq!(st.runs, 10_000);
    let Some(t) = st.system.as_any().downcast_ref::<TheodoliteConfig>() else {
        panic!("not a gyro-theodolite study")
    };
    let i = &t.theodolite;
    assert_eq!(i.latitude_deg.dist.nominal(), 40.0);
    for p in [
        &i.spin_momentum_n_m_s,
        &i.pendulous_moment_n_m,
        i.tape_torsion_n_m_rad.as_ref().unwrap(),
        i.air_damping_n_m_s_rad.as_ref().unwrap(),
        i.tape_zero_arcmin.as_ref().unwrap(),
        &i.release_offset_deg,
    ] {
        assert!(p.is_random(), "{} has no tolerance", p.path);
    }
    let (h, pa, d) = (
        i.spin_momentum_n_m_s.nominal_si(),
        i.pendulous_moment_n_m.nominal_si(),
        i.tape_torsion_n_m_rad.as_ref().unwrap().nominal_si(),
    );
    let u = OMEGA * 40f64.to_radians().cos();
    let period_min = 2.0 * PI / ((u + d / h) * (u + pa / h)).sqrt() / 60.0;
    assert!((7.0..=10.0).contains(&period_min), "{period_min} min");
}
