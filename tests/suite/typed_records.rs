//! Typed failures and typed quantities as a user sees them: `error_kind` next to `error` in
//! runs.parquet, failures counted by kind in the manifest and the run summary, units in the
//! manifest and in the Parquet files' metadata, and a closed stdout ending the program quietly.

use crate::common::{gyromc, read_parquet, tmp};
use polars::prelude::*;
use std::collections::BTreeMap;

/// A short marine study whose draws fail in two known ways: H ≤ 0 (impossible draw) and a
/// pendulosity so large that the 5-s step cannot resolve the natural period (step too long).
const FAILING: &str = r#"
[study]
name = "failing"
runs = 60
seed = 3
duration_h = 1.0
step_s = 5.0
output_interval_s = 60.0
max_failed_fraction = 1.0

[compass]
variant = "undamped"
spin_momentum_n_m_s = { dist = "normal", mean = 5.0, std = 5.0 }
pendulosity_n_m = { dist = "uniform", low = 0.1, high = 200.0 }

[vessel]
start_latitude_deg = 45.0
[[vessel.legs]]
course_deg = 0.0
speed_kn = 10.0
duration_h = 1.0
"#;

fn failing_dir() -> std::path::PathBuf {
    let dir = tmp("typed_failures");
    let cfg = dir.join("failing.toml");
    std::fs::write(&cfg, FAILING).unwrap();
    let out = dir.join("out");
    let o = gyromc(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("impossible_draw") && stdout.contains("step_too_long"),
        "{stdout}"
    );
    out
}

#[test]
fn failed_runs_carry_their_kind_in_runs_parquet_and_the_manifest() {
    let out = failing_dir();
    let runs = read_parquet(&out.join("runs.parquet"));
    let status = runs.column("status").unwrap().str().unwrap().clone();
    let kind = runs.column("error_kind").unwrap().str().unwrap().clone();
    let error = runs.column("error").unwrap().str().unwrap().clone();
    let mut counted: BTreeMap<String, usize> = BTreeMap::new();
    for i in 0..runs.height() {
        match (status.get(i), kind.get(i)) {
            (Some("ok"), None) => assert!(error.get(i).is_none()),
            (Some("failed"), Some(k)) => {
                let e = error.get(i).unwrap();
                match k {
                    "impossible_draw" => assert!(e.contains("spin_momentum_n_m_s"), "{e}"),
                    "step_too_long" => assert!(e.contains("study.step_s"), "{e}"),
                    _ => panic!("unexpected kind {k}: {e}"),
                }
                *counted.entry(k.to_string()).or_default() += 1;
            }
            other => panic!("run {i}: status/kind {other:?}"),
        }
    }
    // P(H ≤ 0) = Φ(−1) = 0.16 of 60 runs; most of the rest have K above ~6 N·m, too stiff.
    assert!(
        counted["impossible_draw"] >= 3 && counted["step_too_long"] >= 20,
        "{counted:?}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    for (k, n) in &counted {
        assert_eq!(m["failures_by_kind"][k].as_u64(), Some(*n as u64), "{k}");
    }
    assert_eq!(
        m["runs_failed"].as_u64(),
        Some(counted.values().sum::<usize>() as u64)
    );
}

#[test]
fn manifest_and_parquet_metadata_carry_units_and_roles() {
    let out = tmp("typed_units");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "8",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    let m: gyromc::output::manifest::Manifest = serde_json::from_str(&text).unwrap();
    let heading = m.quantities.find("heading_error_deg").unwrap();
    assert_eq!(heading.unit, gyromc::record::Unit::Deg);
    assert_eq!(heading.role, gyromc::record::Role::AngleError);
    let runs = &m.tables["runs.parquet"];
    let col = runs
        .columns
        .iter()
        .find(|c| c.name == "position_error_final_nmi")
        .unwrap();
    assert_eq!(col.unit.as_deref(), Some("nmi"));

    // The Parquet file itself says what it is, away from its manifest.
    let mut file = std::fs::File::open(out.join("runs.parquet")).unwrap();
    let mut reader = ParquetReader::new(&mut file);
    let meta = reader.get_metadata().unwrap().clone();
    let kv: BTreeMap<String, String> = meta
        .key_value_metadata()
        .as_ref()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    assert_eq!(kv["gyromc:study"], "smoke");
    assert_eq!(kv["gyromc:seed"], "20261212");
    let units: BTreeMap<String, String> = serde_json::from_str(&kv["gyromc:column_units"]).unwrap();
    assert_eq!(units["heading_error_final_deg"], "deg");
    assert_eq!(units["distance_run_nmi"], "nmi");
}

#[test]
fn a_closed_stdout_ends_the_program_quietly() {
    // `| true` closes the pipe before gyromc writes: the old binary panicked with "failed
    // printing to stdout: Broken pipe" and a backtrace.
    let bin = env!("CARGO_BIN_EXE_gyromc");
    for args in [
        "check configs/smoke.toml",
        "run configs/smoke.toml --runs 4 --quiet --out",
    ] {
        let out = tmp("closed_stdout");
        let cmd = if args.ends_with("--out") {
            format!("{bin} {args} {} | true", out.display())
        } else {
            format!("{bin} {args} | true")
        };
        let o = std::process::Command::new("bash")
            .args(["-c", &format!("set -o pipefail; {cmd}")])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("panicked"), "{args}: {stderr}");
        assert!(!stderr.contains("Broken pipe"), "{args}: {stderr}");
        assert!(
            o.status.success(),
            "{args}: exit {:?}, {stderr}",
            o.status.code()
        );
    }
}

#[test]
fn pass_flag_columns_are_boolean_by_role_and_run_prints_their_probability_not_a_p95() {
    // The A.424 settling scenario has four pass verdicts (Role::PassFlag in the manifest).
    let dir = tmp("pass_bool");
    let out = dir.join("a424");
    let o = gyromc(&[
        "run",
        "configs/compliance_a424_settling.toml",
        "--runs",
        "30",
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
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let flags: Vec<String> = m["quantities"]["per_run"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|q| q["role"]["kind"] == "pass_flag")
        .map(|q| q["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(flags.len(), 4, "{flags:?}");
    let runs = read_parquet(&out.join("runs.parquet"));
    for c in runs.columns() {
        let is_flag = flags.iter().any(|f| f == c.name().as_str());
        assert_eq!(
            c.dtype() == &DataType::Boolean,
            is_flag,
            "{}: {}",
            c.name(),
            c.dtype()
        );
    }
    for f in &flags {
        // 30 of 30 pass: probability 1 with Clopper–Pearson lower bound (0.025)^(1/30) = 0.8843.
        assert!(
            stdout.contains(&format!(
                "  {f}: pass probability 1.0000 (95 % CI 0.8843 … 1.0000, 30 of 30 runs)"
            )),
            "{stdout}"
        );
        assert!(!stdout.contains(&format!("  {f}: mean")), "{stdout}");
    }
    // The manifest's schema says bool, and compare reads the Boolean columns as proportions:
    // a study against itself (paired, no discordant pair) has Δ 0, and 30 of 30 passes leave
    // p in Wilson's [0.8865, 1], so Newcombe's interval is ±0.1135, not [0, 0].
    let pass_all = &m["tables"]["runs.parquet"]["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "pass_all")
        .unwrap()["dtype"];
    assert!(pass_all.as_str().unwrap().contains("bool"), "{pass_all}");
    let o = gyromc(&["compare", out.to_str().unwrap(), out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout)
        .contains("| `pass_all` | 30 | 1.000 [0.8865, 1.000] | 1.000 [0.8865, 1.000] | 0 | [-0.1135, 0.1135] | McNemar exact (0 / 0) | 1.000 |"));
}

fn kv_metadata(path: &std::path::Path) -> BTreeMap<String, String> {
    let mut file = std::fs::File::open(path).unwrap();
    let mut reader = ParquetReader::new(&mut file);
    let meta = reader.get_metadata().unwrap().clone();
    meta.key_value_metadata()
        .as_ref()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect()
}

#[test]
fn config_hash_is_in_the_manifest_and_every_parquet_file_and_follows_the_study_not_its_path() {
    let dir = tmp("config_hash");
    let run = |cfg: &str, name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "run",
            cfg,
            "--runs",
            "6",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let o = gyromc(&args);
        // 6 runs violate a check (exit 3); the tables are written all the same.
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let m: gyromc::output::manifest::Manifest =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        (out, m.config_hash.unwrap())
    };
    let (out, hash) = run("configs/smoke_checks.toml", "a", &[]);
    assert!(hash.starts_with("fnv1a64:") && hash.len() == 24, "{hash}");
    let mut files = 0;
    for f in std::fs::read_dir(&out).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "parquet") {
            assert_eq!(
                kv_metadata(&p)["gyromc:config_hash"],
                hash,
                "{}",
                p.display()
            );
            files += 1;
        }
    }
    assert_eq!(files, 10);
    // The same file elsewhere, on one thread: the same hash. Another seed: another hash.
    let copy = dir.join("copy.toml");
    std::fs::copy("configs/smoke_checks.toml", &copy).unwrap();
    assert_eq!(
        run(copy.to_str().unwrap(), "b", &["--threads", "1"]).1,
        hash
    );
    assert_ne!(
        run("configs/smoke_checks.toml", "c", &["--seed", "2"]).1,
        hash
    );
}
