//! `series.parquet` (study.series_interval_s): every good run's metrics at the decimated output
//! times, streamed while the chunk files are read, for a whole run and a merge of shards.

use crate::common::{gyromc, read_parquet, tmp};
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The smoke study with per-run series every 30 min (24 of its 721 output times + t = 0).
fn config_with_series(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string("configs/smoke.toml")
        .unwrap()
        .replace(
            "max_failed_fraction = 0.0",
            "max_failed_fraction = 0.0\nseries_interval_s = 1800.0",
        );
    let path = dir.join("smoke_series.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run_ok(args: &[&str]) {
    let o = gyromc(args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn series_table_holds_each_runs_decimated_series_consistent_with_stats() {
    let dir = tmp("series_table");
    let cfg = config_with_series(&dir);
    let out = dir.join("whole");
    run_ok(&["run", s(&cfg), "--runs", "40", "--out", s(&out), "--quiet"]);
    let series = read_parquet(&out.join("series.parquet"));
    // 40 runs × 25 times (0, 0.5 h, …, 12 h), in run then time order.
    assert_eq!(series.height(), 40 * 25);
    let run = series.column("run").unwrap().u32().unwrap();
    let t = series.column("t_s").unwrap().f64().unwrap();
    assert_eq!((run.get(0), t.get(0)), (Some(0), Some(0.0)));
    assert_eq!((run.get(26), t.get(26)), (Some(1), Some(1800.0)));
    assert_eq!(t.get(24), Some(43_200.0));
    // Oracle: stats.parquet's mean of heading_error_deg at t = 6 h equals the mean of the
    // series rows at that time (same values, summed in another order: 1e-12 relative).
    let stats = read_parquet(&out.join("stats.parquet"));
    let (sm, st, sv) = (
        stats.column("metric").unwrap().str().unwrap(),
        stats.column("t_s").unwrap().f64().unwrap(),
        stats.column("mean").unwrap().f64().unwrap(),
    );
    let want = (0..stats.height())
        .find(|&i| sm.get(i) == Some("heading_error_deg") && st.get(i) == Some(21_600.0))
        .and_then(|i| sv.get(i))
        .unwrap();
    let h = series.column("heading_error_deg").unwrap().f64().unwrap();
    let at6: Vec<f64> = (0..series.height())
        .filter(|&i| t.get(i) == Some(21_600.0))
        .map(|i| h.get(i).unwrap())
        .collect();
    assert_eq!(at6.len(), 40);
    let got = at6.iter().sum::<f64>() / 40.0;
    assert!(
        (got - want).abs() <= 1e-12 * want.abs().max(1e-3),
        "{got} vs {want}"
    );
    // Listed in the manifest, units per column; no temporary file left.
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    let m: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(m["tables"]["series.parquet"]["rows"], 1000);
    assert!(!out.join(".series.parquet.partial").exists());

    // Three shards merged write the same table.
    let merged = dir.join("merged");
    for i in 0..3 {
        let shard = format!("{i}/3");
        run_ok(&[
            "run",
            s(&cfg),
            "--runs",
            "40",
            "--out",
            s(&merged),
            "--quiet",
            "--shard",
            &shard,
        ]);
    }
    run_ok(&["merge", s(&merged)]);
    assert!(read_parquet(&merged.join("series.parquet")).equals_missing(&series));

    // Off by default: the smoke study writes no series.parquet, and a rerun without the key
    // removes the earlier one.
    run_ok(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "4",
        "--out",
        s(&out),
        "--quiet",
        "--force",
    ]);
    assert!(!out.join("series.parquet").exists());
}

#[test]
fn series_interval_must_be_a_multiple_of_the_output_interval() {
    let dir = tmp("series_interval_bad");
    let text = std::fs::read_to_string("configs/smoke.toml")
        .unwrap()
        .replace(
            "max_failed_fraction = 0.0",
            "max_failed_fraction = 0.0\nseries_interval_s = 90.0",
        );
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, text).unwrap();
    let o = gyromc(&["check", s(&cfg)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("study.series_interval_s"), "{e}");
    assert!(
        e.contains("whole multiple of output_interval_s = 60 s"),
        "{e}"
    );
}
