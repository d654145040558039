//! `[[check]]` gates and pass probabilities: the binary on configs/smoke_checks.toml (every
//! check printed with its value and interval; a violated one exits 3), check config errors
//! (exit 2, naming file and key), and `pass_*` columns on synthetic records against
//! Clopper–Pearson.

use crate::common::{gyromc, tmp};

use gyromc::analysis::checks::{evaluate_checks, resolve_checks, CheckSpec, CheckStatistic, Limit};
use gyromc::analysis::{convergence, per_time_tables, study_summary, StudyData, StudyView};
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
            e.starts_with("bad.toml:") && e.contains(key) && e.contains(reason),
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

fn synthetic_view() -> StudyView {
    StudyView {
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
        output_times_s: vec![0.0, 60.0],
        settling_window_s: 0.0,
        inputs: vec![("compass.x".into(), 0)],
        verdicts: Vec::new(),
    }
}

#[test]
fn pass_columns_give_probabilities_with_clopper_pearson_intervals() {
    let (view, records) = (synthetic_view(), synthetic_records());
    let data = StudyData::from_records(&view, &records);
    let slices = per_time_tables(&view, &data.series, &[0, 1])
        .unwrap()
        .slices;
    let rows = study_summary(&view, &data, &slices);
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
    assert!(convergence(&view, &data, &slices)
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
        strict: false,
    };
    let checks = resolve_checks(vec![spec], &view, &grid, Path::new("t.toml")).unwrap();
    let res = evaluate_checks(&view, &checks, &data, &slices);
    assert!(!res[0].passed && !res[0].conclusive, "{}", res[0].line());
    assert!(
        res[0]
            .line()
            .contains("0.9000 (95 % CI 0.7819 … 0.9667), n = 50: FAIL, not conclusive"),
        "{}",
        res[0].line()
    );
}

#[test]
fn strict_gate_fails_an_inconclusive_pass_with_exit_3_and_more_runs_make_it_conclusive() {
    // configs/smoke_checks.toml at 60 runs: "heading p95 at 12 h" passes (0.09 ≤ 0.5) but its
    // 95 % interval is open above (60 runs have no upper order statistic for p95): not
    // conclusive. Non-strict that exits 0 (the first test); strict it fails the gate.
    let dir = tmp("checks_strict");
    let run = |cfg: &str, name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec!["run", cfg, "--out", out.to_str().unwrap(), "--quiet"];
        args.extend_from_slice(extra);
        let o = gyromc(&args);
        (o, out)
    };
    let (o, out) = run("configs/smoke_checks.toml", "flag", &["--strict"]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    );
    assert_eq!(o.status.code(), Some(3), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("≤ 0.5 (strict): 0.0909") && stdout.contains("fails the strict gate"),
        "{stdout}"
    );
    assert!(
        stderr.contains("1 of 4 checks violated (1 passed but not conclusively"),
        "{stderr}"
    );
    let df = ParquetReader::new(std::fs::File::open(out.join("checks.parquet")).unwrap())
        .finish()
        .unwrap();
    let b = |c: &str| -> Vec<Option<bool>> {
        let ca = df.column(c).unwrap().bool().unwrap().clone();
        (0..ca.len()).map(|i| ca.get(i)).collect()
    };
    assert_eq!(b("strict"), vec![Some(true); 4]);
    assert_eq!(
        b("gate_passed"),
        vec![Some(false), Some(true), Some(true), Some(true)]
    );
    assert_eq!(b("conclusive")[0], Some(false));
    let verdict = df.column("verdict").unwrap().str().unwrap().get(0);
    assert_eq!(verdict, Some("pass"));

    // Per check: `strict = true` on the inconclusive check fails; on a conclusive one passes.
    let text = std::fs::read_to_string("configs/smoke_checks.toml").unwrap();
    let with = |after: &str| text.replacen(after, &format!("{after}\nstrict = true"), 1);
    let p95 = dir.join("p95.toml");
    std::fs::write(&p95, with("below = 0.5")).unwrap();
    assert_eq!(
        run(p95.to_str().unwrap(), "p95", &[]).0.status.code(),
        Some(3)
    );
    let cep = dir.join("cep.toml");
    std::fs::write(&cep, with("below = 8.0")).unwrap();
    let (o, _) = run(cep.to_str().unwrap(), "cep", &[]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // 200 runs close the p95 interval (0.07 … 0.10 ≪ 0.5): strict passes.
    let (o, _) = run(
        "configs/smoke_checks.toml",
        "many",
        &["--strict", "--runs", "200"],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // `strict` must be a boolean.
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        text.replacen("below = 0.5", "below = 0.5\nstrict = \"yes\"", 1),
    )
    .unwrap();
    let (o, _) = run(bad.to_str().unwrap(), "bad", &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("check[0].strict"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
