//! Every documented config error names the file, the key and the reason; the binary exits
//! with code 2 and writes nothing.

use gyromc::study::{parse_study, Overrides};
use std::path::Path;
use std::process::Command;

const BASE: &str = r#"
[study]
name = "cfg"
runs = 4
seed = 1
duration_h = 1.0
step_s = 5.0
output_interval_s = 60.0

[compass]
variant = "horizontal_damping"
spin_momentum_n_m_s = 5.0
pendulosity_n_m = 0.15
horizontal_damping_n_m_s = 96.0
alpha0_deg = { dist = "normal", mean = 0.0, std = 0.5 }

[vessel]
start_latitude_deg = 45.0

[[vessel.legs]]
course_deg = 0.0
speed_kn = 10.0
duration_h = 1.0
"#;

/// (what to replace, replacement, key the error must name, words the reason must contain)
const CASES: &[(&str, &str, &str, &str)] = &[
    ("variant = \"horizontal_damping\"", "variant = \"horizontal_damping\"\nfoo = 1", "compass.foo", "unknown key"),
    ("std = 0.5", "std = -0.5", "compass.alpha0_deg", "`std` must be ≥ 0"),
    ("start_latitude_deg = 45.0", "start_latitude_deg = 95.0", "vessel.start_latitude_deg", "expected a value in (-88, 88)"),
    ("step_s = 5.0", "step_s = 0.0", "study.step_s", "expected a value > 0"),
    ("step_s = 5.0", "step_s = 7.0", "study.output_interval_s", "whole multiple of step_s"),
    ("output_interval_s = 60.0", "output_interval_s = 420.0", "study.duration_h", "whole multiple of output_interval_s"),
    ("variant = \"horizontal_damping\"", "variant = \"sperry\"", "compass.variant", "expected one of"),
    ("runs = 4", "runs = \"many\"", "study.runs", "non-negative integer"),
    ("runs = 4", "runs = 0", "study.runs", "≥ 1"),
    ("dist = \"normal\"", "dist = \"gaussian\"", "compass.alpha0_deg.dist", "expected one of"),
    ("std = 0.5 }", "std = 0.5, sigma = 1 }", "compass.alpha0_deg.sigma", "unknown key"),
    ("pendulosity_n_m = 0.15", "pendulosity_n_m = -0.15", "compass.pendulosity_n_m", "> 0"),
    ("pendulosity_n_m = 0.15", "pendulosity_n_m = \"big\"", "compass.pendulosity_n_m", "expected a number or a distribution"),
    ("pendulosity_n_m = 0.15\n", "", "compass.pendulosity_n_m", "missing"),
    ("horizontal_damping_n_m_s = 96.0", "horizontal_damping_n_m_s = 96.0\nvertical_damping_n_m = 1.0", "compass.vertical_damping_n_m", "not used by variant"),
    ("horizontal_damping_n_m_s = 96.0", "horizontal_damping_n_m_s = 96.0\ndamping_lag_s = 2.0", "compass.damping_lag_s", "≥ study.step_s"),
    ("horizontal_damping_n_m_s = 96.0", "horizontal_damping_n_m_s = 96.0\nspeed_error_correction = 1", "compass.speed_error_correction", "true or false"),
    ("speed_kn = 10.0", "speed_kn = { dist = \"truncated_normal\", mean = 10.0, std = 1.0, low = 11.0, high = 12.0 }", "vessel.legs[0].speed_kn", "must lie within"),
    ("speed_kn = 10.0", "speed_kn = { dist = \"uniform\", low = -5.0, high = 10.0 }", "vessel.legs[0].speed_kn", "outside the allowed values"),
    ("speed_kn = 10.0", "speed_kn = { nominal = 10.0 }", "vessel.legs[0].speed_kn.tol_pct", "exactly one of"),
    ("[[vessel.legs]]\ncourse_deg = 0.0\nspeed_kn = 10.0\nduration_h = 1.0\n", "", "vessel.legs", "at least one"),
];

#[test]
fn each_documented_config_error_names_file_key_and_reason() {
    for (from, to, key, reason) in CASES {
        assert!(BASE.contains(from), "case {key}: base lacks {from:?}");
        let text = BASE.replacen(from, to, 1);
        let err = match parse_study(&text, Path::new("studies/bad.toml"), &Overrides::default()) {
            Ok(_) => panic!("case {key}: accepted\n{text}"),
            Err(e) => e,
        };
        assert_eq!(err.key(), Some(*key), "case {key}: wrong key in: {err}");
        let msg = err.to_string();
        assert!(msg.starts_with("studies/bad.toml:"), "no file name: {msg}");
        assert!(
            msg.contains(reason),
            "case {key}: reason lacks {reason:?}: {msg}"
        );
    }
}

#[test]
fn the_base_config_is_valid() {
    parse_study(BASE, Path::new("ok.toml"), &Overrides::default()).unwrap();
}

#[test]
fn missing_section_and_bad_toml_name_the_file() {
    let no_vessel = &BASE[..BASE.find("[vessel]").unwrap()];
    let err = parse_study(no_vessel, Path::new("a.toml"), &Overrides::default()).unwrap_err();
    assert_eq!(err.key(), Some("vessel"));
    let err = parse_study(
        "[study\nname = 1",
        Path::new("b.toml"),
        &Overrides::default(),
    )
    .unwrap_err();
    assert!(
        err.to_string().starts_with("b.toml: not valid TOML"),
        "{err}"
    );
}

#[test]
fn binary_exits_2_names_file_and_key_and_writes_nothing() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("config_errors_binary");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, BASE.replacen("std = 0.5", "std = -0.5", 1)).unwrap();
    let out_dir = dir.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .args([
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.toml")
            && stderr.contains("compass.alpha0_deg")
            && stderr.contains("std"),
        "{stderr}"
    );
    assert!(!out_dir.exists(), "a failed config must write nothing");
    // A bad command line is also exit code 2.
    let out = Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .args(["run", "--threads", "many"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_config_error_gives_the_line_and_column_of_its_key() {
    // The bad value's own line: `start_latitude_deg = 95.0` in [vessel].
    let text = BASE.replacen("start_latitude_deg = 45.0", "start_latitude_deg = 95.0", 1);
    let line = text
        .lines()
        .position(|l| l.contains("start_latitude_deg = 95.0"))
        .unwrap()
        + 1;
    let e = parse_study(&text, Path::new("studies/bad.toml"), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!(
            "studies/bad.toml:{line}:1: `vessel.start_latitude_deg`"
        )),
        "{e}"
    );
}
