//! `[[check]]` gates and pass probabilities: the binary on configs/smoke_checks.toml (every
//! check printed with its value and interval; a violated one exits 3), check config errors
//! (exit 2, naming file and key), and `pass_*` columns on synthetic records against
//! Clopper–Pearson.

use crate::common::{gyromc, tmp};

use gyromc::analysis::{convergence, study_summary, View};
use gyromc::checks::{evaluate_checks, resolve_checks, CheckSpec, CheckStatistic, Limit};
use gyromc::record::{MetricId, Role, RunFailure, RunRecord, RunSeries, Unit};
use gyromc::stats::binomial::clopper_pearson;
use gyromc::study::{parse_study, Overrides};
use polars::prelude::*;
use std::path::Path;

#[test]
fn smoke_checks_print_value_interval_verdict_and_a_violated_one_exits_3() {
    let dir = tmp("checks_smoke");
    let out = dir.join("ok");
    let o = gyromc(&[
        "run",
        "configs/smoke_checks.toml",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let lines: Vec<&str> = stdout
        .lines()
        .skip_while(|l| *l != "checks:")
        .skip(1)
        .collect();
    assert_eq!(lines.len(), 4, "{stdout}");
    assert!(lines.iter().all(|l| l.contains(": pass")), "{stdout}");
    assert!(
        lines[2].contains("cep of position_error_nmi at 12 h ≤ 8") && lines[2].contains("95 % CI"),
        "{}",
        lines[2]
    );
    let checks = ParquetReader::new(std::fs::File::open(out.join("checks.parquet")).unwrap())
        .finish()
        .unwrap();
    assert_eq!(checks.height(), 4);
    // The CEP check's value is the summary's final-time CEP.
    let summary = ParquetReader::new(std::fs::File::open(out.join("summary.parquet")).unwrap())
        .finish()
        .unwrap();
    let q = summary.column("quantity").unwrap().str().unwrap().clone();
    let s = summary.column("statistic").unwrap().str().unwrap().clone();
    let v = summary.column("value").unwrap().f64().unwrap().clone();
    let i = (0..summary.height())
        .find(|&i| q.get(i) == Some("position_error_nmi") && s.get(i) == Some("cep"))
        .unwrap();
    let cep = checks
        .column("value")
        .unwrap()
        .f64()
        .unwrap()
        .get(2)
        .unwrap();
    assert!((cep - v.get(i).unwrap()).abs() < 1e-12);

    // Tighten the CEP limit below the value: exit 3, FAIL printed, tables still written.
    let text = std::fs::read_to_string("configs/smoke_checks.toml")
        .unwrap()
        .replace("below = 8.0", "below = 1.0");
    let cfg = dir.join("fail.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("fail");
    let o = gyromc(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("≤ 1: ")
            && String::from_utf8_lossy(&o.stdout).contains("FAIL")
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 4 checks violated"));
    assert!(out.join("manifest.json").exists());
}

const STUDY: &str = r#"
[study]
name = "c"
runs = 10
seed = 1
duration_h = 1.0
output_interval_s = 60.0
[compass]
variant = "undamped"
spin_momentum_n_m_s = 5.0
pendulosity_n_m = 0.15
[vessel]
start_latitude_deg = 45.0
[[vessel.legs]]
course_deg = 0.0
speed_kn = 10.0
duration_h = 1.0
"#;

fn check_error(check: &str) -> String {
    let text = format!("{STUDY}\n[[check]]\n{check}\n");
    // A study that exists is valid: checks are resolved against the system at load time.
    parse_study(&text, Path::new("bad.toml"), &Overrides::default())
        .expect_err(check)
        .to_string()
}

#[test]
fn check_config_errors_name_file_key_and_expectation() {
    let cases = [
        ("metric = \"heading_error_deg\"\nstatistic = \"median\"\ntime_h = 1.0\nbelow = 1.0", "`check[0].statistic`", "got \"median\""),
        ("metric = \"heading_error_deg\"\nstatistic = \"p95\"\ntime_h = 1.0", "`check[0].below`", "missing"),
        ("metric = \"heading_error_deg\"\nstatistic = \"p95\"\ntime_h = 1.0\nbelow = 1.0\nabove = 0.0", "`check[0].above`", "not both"),
        ("metric = \"heading_error_deg\"\nstatistic = \"p95\"\ntime_h = 1.0\nbelow = 1.0\nlimit = 2", "`check[0].limit`", "unknown key"),
        ("metric = \"heading_err\"\nstatistic = \"p95\"\ntime_h = 1.0\nbelow = 1.0", "`check[0].metric`", "\"heading_error_deg\""),
        ("metric = \"heading_error_deg\"\nstatistic = \"p95\"\ntime_h = 0.51\nbelow = 1.0", "`check[0].time_h`", "multiple of output_interval_s"),
        ("metric = \"heading_error_deg\"\nstatistic = \"p95\"\ntime_h = 2.0\nbelow = 1.0", "`check[0].time_h`", "up to duration_h"),
        ("metric = \"heading_error_deg\"\nstatistic = \"p95\"\nbelow = 1.0", "`check[0].metric`", "per-run quantity"),
        ("metric = \"position_error_final_nmi\"\nstatistic = \"cep\"\nbelow = 1.0", "`check[0].time_h`", "position statistic"),
        ("metric = \"heading_error_deg\"\nstatistic = \"cep\"\ntime_h = 1.0\nbelow = 1.0", "`check[0].metric`", "needs a position"),
        ("metric = \"position_error_final_nmi\"\nstatistic = \"circular_std\"\nbelow = 1.0", "`check[0].statistic`", "heading or azimuth error"),
        ("metric = \"heading_error_final_deg\"\nstatistic = \"pass_probability\"\nabove = 0.9", "`check[0].statistic`", "pass_*"),
    ];
    for (check, key, reason) in cases {
        let e = check_error(check);
        assert!(
            e.starts_with("bad.toml: ") && e.contains(key) && e.contains(reason),
            "{check}\n→ {e}"
        );
    }
    // The binary exits 2 and writes nothing.
    let dir = tmp("checks_bad");
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, format!("{STUDY}\n[[check]]\nmetric = \"nope\"\nstatistic = \"p95\"\ntime_h = 1.0\nbelow = 1.0\n")).unwrap();
    let out = dir.join("out");
    let o = gyromc(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`check[0].metric`"));
    assert!(!out.exists());
}

fn synthetic_records() -> Vec<RunRecord> {
    // 50 good runs, 45 pass; one failed run (null verdict) that must not count.
    let mut r: Vec<RunRecord> = (0..50)
        .map(|i| RunRecord {
            run: i,
            drawn: vec![i as f64],
            outcome: Ok(RunSeries {
                metrics: vec![vec![0.0, 0.01 * i as f64]],
                summary: vec![0.01 * i as f64, if i % 10 == 3 { 0.0 } else { 1.0 }],
            }),
        })
        .collect();
    r.push(RunRecord {
        run: 50,
        drawn: vec![f64::NAN],
        outcome: Err(RunFailure::non_finite("diverged")),
    });
    r
}

fn synthetic_view() -> View {
    View {
        metrics: vec![MetricId::new(
            "heading_error_deg",
            Unit::Deg,
            Role::AngleError,
        )],
        summaries: vec![
            MetricId::new("heading_error_final_deg", Unit::Deg, Role::AngleError),
            MetricId::new("pass_heading", Unit::Flag, Role::PassFlag),
        ],
        times_s: vec![0.0, 60.0],
        settling_window_s: 0.0,
        inputs: vec![("compass.x".into(), 0)],
    }
}

#[test]
fn pass_columns_give_probabilities_with_clopper_pearson_intervals() {
    let (view, records) = (synthetic_view(), synthetic_records());
    let rows = study_summary(&view, &records);
    let p = rows
        .iter()
        .find(|r| r.quantity == "pass_heading")
        .expect("pass row");
    assert_eq!(p.statistic, "pass_probability");
    assert_eq!(p.estimate.n, 50);
    assert!((p.estimate.value - 0.9).abs() < 1e-12);
    let (lo, hi) = clopper_pearson(45, 50, 0.95);
    assert!((p.estimate.lo - lo).abs() < 1e-12 && (p.estimate.hi - hi).abs() < 1e-12);
    // Exact binomial tails (bisection on the sums, independent of the crate): 0.781865, 0.966725.
    assert!(
        (lo - 0.781_865).abs() < 1e-5 && (hi - 0.966_725).abs() < 1e-5,
        "{lo} {hi}"
    );
    // Only the probability is reported for a verdict column, and convergence tracks it.
    assert_eq!(
        rows.iter().filter(|r| r.quantity == "pass_heading").count(),
        1
    );
    assert!(convergence(&view, &records)
        .iter()
        .any(|r| r.quantity == "pass_heading"
            && r.statistic == "pass_probability"
            && r.estimate.n == 50));
    // A gate on it, resolved against the synthetic view (whose system has that column).
    let grid = parse_study(STUDY, Path::new("t.toml"), &Overrides::default())
        .unwrap()
        .grid;
    let spec = CheckSpec {
        key: "check[0]".into(),
        name: None,
        metric: "pass_heading".into(),
        statistic_name: "pass_probability".into(),
        statistic: CheckStatistic::parse("pass_probability").unwrap(),
        time_s: None,
        limit: Limit::Above(0.95),
    };
    let checks = resolve_checks(vec![spec], &view, &grid, Path::new("t.toml")).unwrap();
    let res = evaluate_checks(&view, &checks, &records);
    assert!(!res[0].passed && !res[0].conclusive, "{}", res[0].line());
    assert!(
        res[0]
            .line()
            .contains("0.9000 (95 % CI 0.7819 … 0.9667), n = 50: FAIL, not conclusive"),
        "{}",
        res[0].line()
    );
}
