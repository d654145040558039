//! Helpers shared by the integration tests: build a study from TOML text and run one sample.
#![allow(dead_code)]

use gyromc::earth::Earth;
use gyromc::record::RunSeries;
use gyromc::runner::simulate_run;
use gyromc::study::{parse_study, Overrides, Study};
use polars::prelude::{DataFrame, ParquetReader, SerReader};
use std::path::{Path, PathBuf};
use std::process::Command;

pub const H: f64 = 5.0;

pub fn earth() -> Earth {
    Earth::default()
}

/// Parses a study; panics with the config error if it does not parse.
pub fn study(text: &str) -> Study {
    parse_study(text, Path::new("test.toml"), &Overrides::default())
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The study of the cell of a shipped sweep over `compass.design` whose design is `design` (the
/// design file's stem, as the sweep's tables label it).
pub fn design_cell(config: &Path, design: &str, overrides: &Overrides) -> Study {
    match gyromc::sweep::load(config, overrides).unwrap_or_else(|e| panic!("{e}")) {
        gyromc::sweep::Loaded::Sweep(mut d) => {
            let want = format!("compass.design = {design}");
            let k = d
                .cells
                .iter()
                .position(|c| d.describe_cell(c) == want)
                .unwrap_or_else(|| panic!("{}: no cell {want}", config.display()));
            d.studies.swap_remove(k)
        }
        gyromc::sweep::Loaded::Study(_) => panic!("{}: not a sweep", config.display()),
    }
}

/// A shipped study: `configs/x.toml`, or `configs/x.toml#design` for the cell of a sweep over
/// `compass.design` whose design is `design` ([`design_cell`]).
pub fn shipped_study(spec: &str, overrides: &Overrides) -> Study {
    match spec.split_once('#') {
        Some((config, design)) => design_cell(Path::new(config), design, overrides),
        None => {
            gyromc::study::load_study(Path::new(spec), overrides).unwrap_or_else(|e| panic!("{e}"))
        }
    }
}

/// A shipped study's file: `configs/x.toml` itself, or for `configs/x.toml#design` the sweep's
/// cell of that design written as a study file of its own (the scenario without `[sweep]`,
/// `compass.design` the design's absolute path), for code that re-reads a study from its file.
pub fn shipped_study_file(spec: &str) -> PathBuf {
    let Some((config, design)) = spec.split_once('#') else {
        return PathBuf::from(spec);
    };
    let mut t: toml::Table = std::fs::read_to_string(config).unwrap().parse().unwrap();
    t.remove("sweep");
    let designs = Path::new(config)
        .parent()
        .unwrap()
        .canonicalize()
        .unwrap()
        .join("designs");
    let path = designs.join(format!("{design}.toml")).display().to_string();
    t["compass"]
        .as_table_mut()
        .unwrap()
        .insert("design".into(), toml::Value::String(path));
    let stem = Path::new(config).file_stem().unwrap().to_string_lossy();
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{stem}-{design}.toml"));
    std::fs::write(&out, toml::to_string(&t).unwrap()).unwrap();
    out
}

/// Runs sample 0 of a study and returns its series (panics if the run failed).
pub fn run0(study: &Study) -> RunSeries {
    simulate_run(study, 0)
        .outcome
        .unwrap_or_else(|e| panic!("run failed: {e}"))
}

/// `[study]` section of a one-run study.
pub fn study_section(duration_h: f64, step_s: f64, output_interval_s: f64) -> String {
    format!(
        "[study]\nname = \"t\"\nruns = 1\nseed = 1\nduration_h = {duration_h}\nstep_s = {step_s}\noutput_interval_s = {output_interval_s}\n"
    )
}

/// A `[vessel]` on one leg.
pub fn vessel_one_leg(lat_deg: f64, course_deg: f64, speed_kn: f64) -> String {
    format!(
        "[vessel]\nstart_latitude_deg = {lat_deg}\n[[vessel.legs]]\ncourse_deg = {course_deg}\nspeed_kn = {speed_kn}\nduration_h = 1000.0\n"
    )
}

/// Earth rate component u_N = Ω cos φ at rest.
pub fn u_north(lat_deg: f64) -> f64 {
    earth().rate_rad_s * lat_deg.to_radians().cos()
}

/// Undamped natural frequency √(u_N(u_N + K/H)) at rest.
pub fn omega_n(lat_deg: f64, k: f64) -> f64 {
    let u = u_north(lat_deg);
    (u * (u + k / H)).sqrt()
}

/// Pendulosity that Schuler-tunes the compass at `lat_deg`: K = H g/(R Ω cos φ).
pub fn schuler_k(lat_deg: f64) -> f64 {
    earth().schuler_pendulosity_n_m(H, lat_deg.to_radians())
}

/// Heading error series → azimuth of the spin axis α = −error (valid without speed correction).
pub fn alpha_deg(s: &RunSeries) -> Vec<f64> {
    s.metrics[0].iter().map(|e| -e).collect()
}

/// Times of the upward zero crossings of `y` sampled every `dt_s`, linearly interpolated.
pub fn upward_crossings_s(y: &[f64], dt_s: f64) -> Vec<f64> {
    y.windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
        .map(|(i, w)| (i as f64 + w[0] / (w[0] - w[1])) * dt_s)
        .collect()
}

/// Local extremes of `y` (index-refined by a parabola through the three samples): (t, value).
pub fn extremes(y: &[f64], dt_s: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in 1..y.len() - 1 {
        let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
        if (b > a && b >= c) || (b < a && b <= c) {
            let denom = a - 2.0 * b + c;
            let off = if denom != 0.0 {
                0.5 * (a - c) / denom
            } else {
                0.0
            };
            let value = b - 0.25 * (a - c) * off;
            out.push(((i as f64 + off) * dt_s, value));
        }
    }
    out
}

/// A fresh, empty directory under the test target's tmp dir.
pub fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A moment to kill a run at, in ms after its start: drawn over 5–95 % of `whole_ms`, the
/// uninterrupted run's own duration, so most kills land mid-run on a fast machine as on a slow
/// one.
pub fn kill_moment_ms(rng: &mut impl rand::Rng, whole_ms: u64) -> u64 {
    rng.random_range(whole_ms / 20..=whole_ms * 19 / 20)
}

/// Runs the real `gyromc` binary.
pub fn gyromc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .args(args)
        .output()
        .unwrap()
}

/// `gyromc run CONFIG --runs RUNS --out OUT --quiet`, asserting that it succeeded (exit 0).
pub fn run_quiet(config: &Path, runs: usize, out: &Path) -> std::process::Output {
    let o = gyromc(&[
        "run",
        config.to_str().unwrap(),
        "--runs",
        &runs.to_string(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        o.status.success(),
        "{}: {}",
        config.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Reads a Parquet table the binary wrote.
pub fn read_parquet(path: &Path) -> DataFrame {
    ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap()
}

/// `GYROMC_REQUIRE_TOOLS=1` (set by `.ci/run`): a test whose external tool is missing fails.
pub const REQUIRE_TOOLS_ENV: &str = "GYROMC_REQUIRE_TOOLS";

/// A test part that needs an external tool (headless Chromium, python3 with polars) found it
/// missing: with [`REQUIRE_TOOLS_ENV`] = 1 the test fails; otherwise the skip is written to the
/// process's stderr directly, past libtest's capture, so that `cargo test` shows it beside
/// the `ok` of a test that did not do everything it says.
pub fn tool_missing(what: &str, why: &str) {
    use std::io::Write;
    let message = format!("SKIPPED {what}: {why}");
    if std::env::var(REQUIRE_TOOLS_ENV).is_ok_and(|v| v == "1") {
        panic!("{message} ({REQUIRE_TOOLS_ENV}=1: a missing tool is a failure)");
    }
    let _ = writeln!(
        std::io::stderr(),
        "{message} (set {REQUIRE_TOOLS_ENV}=1 to make this a failure)"
    );
}

/// A short marine study (1 h at 10 s; two tolerance parameters, uniform, and a normal initial
/// error): a few seconds at hundreds of runs. `[study]` carries `name`, `runs` and `seed`.
pub fn short_marine_study(name: &str, runs: usize, seed: u64) -> String {
    format!(
        "\n[study]\nname = \"{name}\"\nruns = {runs}\nseed = {seed}\n{}",
        SHORT_MARINE_STUDY_REST
    )
}

const SHORT_MARINE_STUDY_REST: &str = r#"duration_h = 1.0
step_s = 10.0
output_interval_s = 600.0

[compass]
variant = "horizontal_damping"
spin_momentum_n_m_s = 5.0
pendulosity_n_m = { nominal = 0.1493, tol_pct = 2.0 }
horizontal_damping_n_m_s = { nominal = 96.0, tol_pct = 10.0 }
damping_lag_s = 60.0
initial_state = "settled"
alpha0_deg = { dist = "normal", mean = 0.0, std = 0.5 }

[vessel]
start_latitude_deg = 45.0
[[vessel.legs]]
course_deg = 30.0
speed_kn = 12.0
duration_h = 1.0
"#;
