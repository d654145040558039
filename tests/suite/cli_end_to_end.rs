//! The real binary on real configs: files, schemas, failed-run rows and exit codes.

use crate::common::{gyromc, read_parquet as read, tmp};

#[test]
fn smoke_config_writes_runs_stats_and_manifest() {
    let out = tmp("e2e_smoke").join("results");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "16",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Not a terminal: no progress bar on stderr.
    assert!(
        String::from_utf8_lossy(&o.stderr).trim().is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );

    let runs = read(&out.join("runs.parquet"));
    assert_eq!(runs.height(), 16);
    for col in [
        "run",
        "status",
        "error",
        "compass.pendulosity_n_m",
        "compass.alpha0_deg",
        "heading_error_final_deg",
        "heading_error_max_abs_deg",
        "position_error_final_nmi",
    ] {
        assert!(runs.column(col).is_ok(), "runs.parquet lacks {col}");
    }
    assert_eq!(runs.column("error").unwrap().null_count(), 16);

    let stats = read(&out.join("stats.parquet"));
    // 12 h at 60 s: 721 output times × 4 metrics.
    assert_eq!(stats.height(), 721 * 4);
    let names: Vec<String> = stats
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(
        names,
        [
            "t_s", "metric", "n", "mean", "std", "rms", "min", "max", "p01", "p05", "p50", "p95",
            "p99"
        ]
    );

    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["runs"], 16);
    assert_eq!(manifest["seed"], 20261212);
    assert_eq!(manifest["threads"], 2);
    assert_eq!(manifest["tables"]["runs.parquet"]["rows"], 16);
    assert!(
        manifest["resolved_config"]["system"]["compass"]["pendulosity_n_m"]["dist"] == "uniform"
    );
    assert!(manifest["wall_time_s"].as_f64().unwrap() > 0.0);
    // No temporary file is left behind.
    for entry in std::fs::read_dir(&out).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("partial"), "left over: {name}");
    }
}

const FRAGILE: &str = r#"
[study]
name = "fragile"
runs = 40
seed = 3
duration_h = 1.0
output_interval_s = 60.0
max_failed_fraction = MAXFAIL

[compass]
variant = "undamped"
spin_momentum_n_m_s = { dist = "normal", mean = 5.0, std = 4.0 }
pendulosity_n_m = 0.15

[vessel]
start_latitude_deg = 45.0

[[vessel.legs]]
course_deg = 0.0
speed_kn = 10.0
duration_h = 1.0
"#;

#[test]
fn failed_runs_are_rows_with_reasons_and_set_exit_code_1_beyond_the_allowance() {
    let dir = tmp("e2e_fragile");
    for (maxfail, code) in [("0.0", 1), ("1.0", 0)] {
        let cfg = dir.join(format!("fragile_{maxfail}.toml"));
        std::fs::write(&cfg, FRAGILE.replace("MAXFAIL", maxfail)).unwrap();
        let out = dir.join(format!("out_{maxfail}"));
        let o = gyromc(&[
            "run",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(
            o.status.code(),
            Some(code),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let runs = read(&out.join("runs.parquet"));
        let status = runs.column("status").unwrap().str().unwrap().clone();
        let error = runs.column("error").unwrap().str().unwrap().clone();
        let failed: Vec<usize> = (0..runs.height())
            .filter(|&i| status.get(i) == Some("failed"))
            .collect();
        // H ~ N(5, 4): P(H ≤ 0) ≈ 11 %, so some of 40 runs fail; the rest succeed.
        assert!(
            !failed.is_empty() && failed.len() < 20,
            "{} failed",
            failed.len()
        );
        for i in failed {
            assert!(
                error
                    .get(i)
                    .unwrap()
                    .contains("compass.spin_momentum_n_m_s"),
                "{:?}",
                error.get(i)
            );
            assert!(runs
                .column("heading_error_final_deg")
                .unwrap()
                .f64()
                .unwrap()
                .get(i)
                .is_none());
        }
        assert!(out.join("manifest.json").exists());
    }
}

#[test]
fn a_run_whose_step_cannot_resolve_its_period_is_a_failed_row_and_the_study_goes_on() {
    // K = 1e5 N·m makes ω_n·Δt ≈ 5: RK4 would only produce integration noise.
    let dir = tmp("e2e_diverge");
    let cfg = dir.join("diverge.toml");
    let text = FRAGILE
        .replace("MAXFAIL", "1.0")
        .replace("pendulosity_n_m = 0.15", "pendulosity_n_m = 1.0e5")
        .replace(
            "{ dist = \"normal\", mean = 5.0, std = 4.0 }",
            "{ dist = \"uniform\", low = 1.0, high = 6.0 }",
        );
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("out");
    let o = gyromc(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let runs = read(&out.join("runs.parquet"));
    assert_eq!(runs.height(), 40);
    let error = runs.column("error").unwrap().str().unwrap().clone();
    let reason = error.get(0).expect("run 0 failed");
    assert!(
        reason.contains("natural period") && reason.contains("study.step_s"),
        "{reason}"
    );
}

#[test]
fn check_validates_without_writing_and_bench_reports_throughput() {
    let o = gyromc(&["check", "configs/smoke.toml"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("is valid"));
    let o = gyromc(&[
        "bench",
        "configs/smoke.toml",
        "--runs",
        "4",
        "--threads",
        "1,2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("steps/s")
            && text
                .lines()
                .filter(|l| l.starts_with("| 1 |") || l.starts_with("| 2 |"))
                .count()
                == 2
            && text.contains("flops")
            // The peak needs the clock from /proc/cpuinfo.
            && (gyromc::bench::fp64_peak_per_core().is_none()
                || text.contains("of one core's FP64 peak")),
        "{text}"
    );
    // The phases of a whole run are measured, not skipped with an error.
    assert!(
        text.contains("phases of a whole run of 4 runs")
            && text.contains("| statistics + write |")
            && !text.contains("phases not measured"),
        "{text}"
    );
}

#[test]
fn check_prints_distributions_as_a_study_file_writes_them_rounded_to_6_digits() {
    // smoke.toml: pendulosity { nominal = 0.1493, tol_pct = 2.0 } resolves to uniform on
    // 0.1493 × (1 ± 0.02) = [0.146314, 0.152286] (0.15228599999999998 in binary).
    let o = gyromc(&["check", "configs/smoke.toml"]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success());
    assert!(
        out.contains(
            "  compass.pendulosity_n_m ~ { nominal = 0.1493, tol_pct = 2.0 } = { dist = \"uniform\", low = 0.146314, high = 0.152286 }"
        ),
        "{out}"
    );
    assert!(
        out.contains("  compass.alpha0_deg ~ { dist = \"normal\", mean = 0, std = 0.5 }"),
        "{out}"
    );
    assert!(
        !out.contains("Uniform {") && !out.contains("99999"),
        "{out}"
    );
    // Each printed form parses back as a study value equal to within 6 digits.
    use gyromc::sampling::dist::{display_number, Dist};
    for (x, want) in [
        (0.15228599999999998, "0.152286"),
        (96.0, "96"),
        (1.5e-5, "1.5e-5"),
        (-0.0, "0"),
        (1234567.0, "1.23457e6"),
    ] {
        assert_eq!(display_number(x), want);
    }
    let d = Dist::TruncatedNormal {
        mean: 1.5,
        std: 0.2,
        low: 1.2,
        high: 1.8,
    };
    assert_eq!(
        d.to_string(),
        "{ dist = \"truncated_normal\", mean = 1.5, std = 0.2, low = 1.2, high = 1.8 }"
    );
    let text = format!("x = {d}");
    let v: toml::Value = toml::from_str(&text).unwrap();
    assert_eq!(v["x"]["high"].as_float(), Some(1.8));
}
