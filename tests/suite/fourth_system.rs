//! A fourth, test-only system — a "perfect compass" that reads true heading plus a constant
//! sampled offset — added through a registry of its own, without touching config/, stats/,
//! output/ or report/: the study reader, the runner, the analysis, the checks and the tables
//! all work from the `System` interface and the quantities' roles.

use crate::common::{read_parquet, tmp};
use gyromc::config::{ConfigError, Section};
use gyromc::grid::StudyGrid;
use gyromc::record::{MetricId, Role, RunFailure, RunSeries, Unit};
use gyromc::sampling::{Domain, Param, Sampler};
use gyromc::study::{parse_study_with, Overrides};
use gyromc::systems::{System, SystemKind, REGISTRY};
use gyromc::units::RAD_PER_DEG;
use std::path::Path;

#[derive(Debug)]
struct PerfectCompass {
    /// Mounting offset of the lubber line: the whole heading error.
    offset_deg: Param,
}

fn read(root: &Section, _grid: &StudyGrid) -> Result<Box<dyn System>, ConfigError> {
    let s = root.required_section("perfect")?;
    let offset_deg = s.param(
        "offset_deg",
        Some(0.0),
        RAD_PER_DEG,
        Domain::open(-10.0, 10.0),
    )?;
    s.finish()?;
    Ok(Box::new(PerfectCompass { offset_deg }))
}

const PERFECT: SystemKind = SystemKind {
    name: "perfect_compass",
    description: "a compass that reads true heading plus a mounting offset",
    read,
};

impl System for PerfectCompass {
    fn name(&self) -> &'static str {
        PERFECT.name
    }
    fn metrics(&self) -> Vec<MetricId> {
        vec![MetricId::new(
            "heading_error_deg",
            Unit::Deg,
            Role::AngleError,
        )]
    }
    fn summaries(&self) -> Vec<MetricId> {
        vec![
            MetricId::new("heading_error_final_deg", Unit::Deg, Role::AngleError),
            MetricId::new("pass_within_1deg", Unit::Flag, Role::PassFlag),
        ]
    }
    fn initial_conditions(&self) -> Vec<&Param> {
        vec![&self.offset_deg]
    }
    fn steps_per_run(&self, grid: &StudyGrid) -> usize {
        grid.total_steps()
    }
    fn simulate(&self, grid: &StudyGrid, sampler: &mut Sampler) -> Result<RunSeries, RunFailure> {
        let offset = sampler.draw(&self.offset_deg)? / RAD_PER_DEG;
        Ok(RunSeries {
            metrics: vec![vec![offset; grid.output_count()]],
            summary: vec![offset, if offset.abs() <= 1.0 { 1.0 } else { 0.0 }],
        })
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn config_json(&self) -> serde_json::Value {
        serde_json::json!({ "system": PERFECT.name, "offset_deg": format!("{:?}", self.offset_deg.dist) })
    }
}

const STUDY: &str = r#"
[study]
name = "perfect"
system = "perfect_compass"
runs = 400
seed = 7
duration_h = 1.0
step_s = 60.0
output_interval_s = 600.0

[perfect]
offset_deg = { dist = "normal", mean = 0.0, std = 0.5 }

[[check]]
metric = "pass_within_1deg"
statistic = "pass_probability"
above = 0.9

[[check]]
metric = "heading_error_deg"
statistic = "abs_p95"
time_h = 1.0
below = 1.5
"#;

fn registry() -> Vec<SystemKind> {
    let mut r = REGISTRY.to_vec();
    r.push(PERFECT);
    r
}

#[test]
fn a_fourth_system_runs_through_the_whole_engine_with_normal_oracle_statistics() {
    let study = parse_study_with(
        STUDY,
        Path::new("perfect.toml"),
        &Overrides::default(),
        &registry(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(study.system.name(), "perfect_compass");
    assert_eq!(study.checks.len(), 2);
    let run = gyromc::runner::run_study(&study, 0..study.runs, 2, &|| {}).unwrap();
    assert_eq!(run.failed(), 0);
    let dir = tmp("fourth_system");
    let written = gyromc::output::write_records(&dir, &study, &run).unwrap();

    // Oracle: |N(0, 0.5°)| has p95 = 1.95996 · 0.5° = 0.980°, and P(|x| ≤ 1°) = P(|z| ≤ 2) =
    // 0.9545. With 400 runs the sample p95 is within ±0.1° and the probability within ±0.03.
    let p95 = written
        .checks
        .iter()
        .find(|c| c.check.statistic_name == "abs_p95")
        .unwrap();
    assert!((p95.estimate.value - 0.980).abs() < 0.1, "{}", p95.line());
    assert!(p95.passed);
    let pass = written
        .summary
        .iter()
        .find(|r| r.quantity == "pass_within_1deg" && r.statistic == "pass_probability")
        .unwrap();
    assert!((pass.estimate.value - 0.9545).abs() < 0.03, "{pass:?}");
    // Its heading error is an angle error: it gets the wrap-aware statistics.
    assert!(written
        .summary
        .iter()
        .any(|r| r.quantity == "heading_error_final_deg" && r.statistic == "circular_std"));

    // The tables and the manifest carry its quantities with units and roles.
    let runs = read_parquet(&dir.join("runs.parquet"));
    assert_eq!(runs.height(), 400);
    assert!(runs.column("perfect.offset_deg").is_ok());
    let stats = read_parquet(&dir.join("stats.parquet"));
    assert_eq!(stats.height(), 7);
    assert_eq!(
        written.manifest.quantities.metrics[0].role,
        Role::AngleError
    );
    assert_eq!(written.manifest.quantities.per_run[1].role, Role::PassFlag);
}

#[test]
fn the_builtin_registry_does_not_know_the_test_system() {
    let e = gyromc::study::parse_study(STUDY, Path::new("perfect.toml"), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("perfect.toml") && e.contains("study.system"),
        "{e}"
    );
    assert!(e.contains("marine_gyrocompass"), "{e}");
}

#[test]
fn a_check_on_a_quantity_the_system_lacks_is_a_load_error() {
    let text = STUDY.replace("metric = \"pass_within_1deg\"", "metric = \"pass_all\"");
    let e = parse_study_with(
        &text,
        Path::new("perfect.toml"),
        &Overrides::default(),
        &registry(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("check[0].metric") && e.contains("pass_within_1deg"),
        "{e}"
    );
}
