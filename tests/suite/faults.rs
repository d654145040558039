//! Defects found by trying gyromc as a hostile user would, each a test: absurd sizes are config
//! errors (exit 2) instead of allocation aborts, the output directory is taken (locked, probed,
//! cleaned) before computing, another study's directory is refused without --force, threads are
//! capped, and the configured latitude range matches the model's pole limit.

use crate::common::{gyromc, tmp};
use polars::prelude::SerReader;
use std::path::Path;

fn smoke_with(dir: &Path, name: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string("configs/smoke.toml").unwrap();
    assert!(text.contains(from), "{from}");
    let p = dir.join(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p.to_str().unwrap().to_string()
}

/// `gyromc check` on smoke.toml with `from` replaced by `to`: its stderr, after asserting that
/// it is a config error (exit 2).
fn config_error(dir: &Path, from: &str, to: &str) -> String {
    let cfg = smoke_with(dir, "bad.toml", from, to);
    let o = gyromc(&["check", &cfg]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{to}: {e}");
    e
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn absurd_sizes_are_config_errors_naming_the_key_not_aborts() {
    let dir = tmp("faults_sizes");
    for (from, to, key, reason) in [
        (
            "runs = 200",
            "runs = 1000000000000",
            "study.runs",
            "at most 4294967295",
        ),
        (
            "duration_h = 12.0",
            "duration_h = 1e9",
            "study.step_s",
            "at most 1e8",
        ),
        (
            "step_s = 5.0",
            "step_s = 1e-9",
            "study.step_s",
            "at most 1e8",
        ),
        (
            "name = \"smoke\"",
            &format!("name = \"{}\"", "n".repeat(300)),
            "study.name",
            "at most 200",
        ),
        (
            "start_latitude_deg = 45.0",
            "start_latitude_deg = 88.99",
            "vessel.start_latitude_deg",
            "(-88, 88)",
        ),
    ] {
        let e = config_error(&dir, from, to);
        assert!(e.contains(key) && e.contains(reason), "{to}: {e}");
        assert!(
            !e.contains("panicked") && !e.contains("memory allocation"),
            "{e}"
        );
    }
    // --runs beyond memory: refused before computing, with how many would fit.
    let out = dir.join("out");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "4294967295",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("study.runs") && e.contains("GB") && e.contains("fit"),
        "{e}"
    );
    assert!(!out.join("manifest.json").exists());
}

/// Found by the loader's fuzzing (`[sampling]` appended, `--runs 4294967295`): `check` built the
/// Latin hypercube's strata, 16 GB per sampled parameter, and aborted (exit 134); a Saltelli
/// design's N (d + 2) runs passed the u32 limit on N unchecked.
#[test]
fn sampling_designs_too_large_to_hold_or_number_are_config_errors_not_aborts() {
    let dir = tmp("faults_sampling_sizes");
    let text = std::fs::read_to_string("configs/smoke.toml").unwrap();
    for (method, runs, key, reason) in [
        (
            "latin_hypercube",
            "4294967295",
            "sampling.method",
            "at most 2.5e8",
        ),
        (
            "saltelli",
            "2000000000",
            "study.runs",
            "at most 4294967295 in all",
        ),
    ] {
        let cfg = dir.join(format!("{method}.toml"));
        std::fs::write(&cfg, format!("{text}\n[sampling]\nmethod = \"{method}\"\n")).unwrap();
        let cfg = cfg.to_str().unwrap();
        let o = gyromc(&["check", cfg, "--runs", runs]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{method}: {e}");
        assert!(
            e.contains(cfg) && e.contains(key) && e.contains(reason),
            "{method}: {e}"
        );
        // The file's own 200 runs are fine.
        let o = gyromc(&["check", cfg]);
        assert_eq!(o.status.code(), Some(0), "{method}: {}", stderr(&o));
    }
}

/// Found while reviewing the readers beside the loader's fuzzing: `settle_point_readings =
/// 1000000000000000` passed `check`, and every run then aborted allocating the readings'
/// indices (exit 134).
#[test]
fn settle_point_readings_beyond_the_run_are_a_config_error_not_an_abort() {
    let dir = tmp("faults_settle_readings");
    let text = std::fs::read_to_string("configs/compliance_a424_settling.toml").unwrap();
    assert!(text.contains("[compliance]\n"));
    let cfg = dir.join("bad.toml");
    std::fs::write(
        &cfg,
        text.replacen(
            "[compliance]\n",
            "[compliance]\nsettle_point_readings = 1000000000000000\n",
            1,
        ),
    )
    .unwrap();
    let cfg = cfg.to_str().unwrap();
    let o = gyromc(&["check", cfg]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains(cfg)
            && e.contains("compliance.settle_point_readings")
            && e.contains("at most 721"),
        "{e}"
    );
}

#[test]
fn an_unwritable_out_fails_before_computing() {
    let dir = tmp("faults_unwritable");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a directory").unwrap();
    let start = std::time::Instant::now();
    // 20 000 runs would take tens of seconds: the failure must come first.
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "20000",
        "--out",
        file.to_str().unwrap(),
        "--quiet",
    ]);
    // A file as --out is refused as bad input (exit 2) saying so.
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is a file, not a directory"),
        "{}",
        stderr(&o)
    );
    assert!(
        start.elapsed().as_secs_f64() < 5.0,
        "failed only after {:?}",
        start.elapsed()
    );
    assert!(stderr(&o).contains("a_file"), "{}", stderr(&o));
}

#[test]
fn a_second_run_into_a_busy_directory_is_refused_and_another_study_needs_force() {
    let dir = tmp("faults_lock");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // A live writer: this test process's pid in the lock.
    std::fs::write(
        out.join(".gyromc.lock"),
        format!("{}\n", std::process::id()),
    )
    .unwrap();
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another gyromc run"), "{}", stderr(&o));
    // A stale lock (its process is gone) is taken over.
    std::fs::write(out.join(".gyromc.lock"), "999999999\n").unwrap();
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join(".gyromc.lock").exists(), "lock left behind");
    // A report and CSVs of that study, then another study into the same directory.
    assert!(
        gyromc(&["report", out.to_str().unwrap(), "--format", "csv"])
            .status
            .success()
    );
    assert!(out.join("report.md").exists() && out.join("runs.csv").exists());
    let o = gyromc(&[
        "run",
        "configs/compliance_a424_settling.toml",
        "--runs",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--force") && stderr(&o).contains("smoke"),
        "{}",
        stderr(&o)
    );
    assert!(
        out.join("report.md").exists(),
        "a refused run must not touch the directory"
    );
    let o = gyromc(&[
        "run",
        "configs/compliance_a424_settling.toml",
        "--runs",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--force",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The earlier study's derived files are gone.
    for f in ["report.md", "report.html", "runs.csv", "plots"] {
        assert!(
            !out.join(f).exists(),
            "{f} of the earlier study left behind"
        );
    }
}

#[test]
fn two_runs_into_one_directory_at_once_never_mix_their_tables() {
    let dir = tmp("faults_race");
    let out = dir.join("out");
    let bin = env!("CARGO_BIN_EXE_gyromc");
    for trial in 0..3 {
        let _ = std::fs::remove_dir_all(&out);
        let spawn = |seed: &str| {
            std::process::Command::new(bin)
                .args([
                    "run",
                    "configs/smoke.toml",
                    "--runs",
                    "40",
                    "--seed",
                    seed,
                    "--quiet",
                    "--out",
                ])
                .arg(&out)
                .output()
        };
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(|| spawn("1").unwrap());
            let b = s.spawn(|| spawn("2").unwrap());
            (a.join().unwrap(), b.join().unwrap())
        });
        let ok: Vec<&std::process::Output> = [&a, &b]
            .into_iter()
            .filter(|o| o.status.success())
            .collect();
        assert!(!ok.is_empty(), "trial {trial}: neither run succeeded");
        for o in [&a, &b] {
            if !o.status.success() {
                assert!(
                    stderr(o).contains("another gyromc run"),
                    "trial {trial}: {}",
                    stderr(o)
                );
            }
        }
        // The directory holds one study's results: the manifest's seed is the seed of the
        // tables (the Parquet metadata of every table).
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        let seed = m["seed"].as_u64().unwrap().to_string();
        for t in ["runs.parquet", "stats.parquet", "summary.parquet"] {
            let mut f = std::fs::File::open(out.join(t)).unwrap();
            let mut r = polars::prelude::ParquetReader::new(&mut f);
            let meta = r.get_metadata().unwrap().clone();
            let kv = meta.key_value_metadata().as_ref().unwrap();
            let s = kv.iter().find(|k| k.key == "gyromc:seed").unwrap();
            assert_eq!(
                s.value.as_deref(),
                Some(seed.as_str()),
                "trial {trial}: {t}"
            );
        }
    }
}

#[test]
fn threads_beyond_the_machine_are_capped_with_a_note() {
    let out = tmp("faults_threads");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "8",
        "--threads",
        "10000",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("capped"), "{}", stderr(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let cores = std::thread::available_parallelism().unwrap().get() as u64;
    assert_eq!(m["threads"].as_u64(), Some(cores));
}

#[test]
fn a_misspelled_key_is_named_with_the_key_it_probably_means() {
    let dir = tmp("faults_did_you_mean");
    for (from, to, key, hint) in [
        // A required key misspelled: reported as missing, with the near key the file has.
        (
            "pendulosity_n_m = ",
            "pendulosty_n_m = ",
            "compass.pendulosity_n_m",
            "did you mean `pendulosity_n_m`",
        ),
        // An optional key misspelled: reported as unknown, with the key it probably means.
        (
            "noise_tau_s = 60.0",
            "noise_tau = 60.0",
            "log.noise_tau",
            "did you mean `noise_tau_s`",
        ),
    ] {
        let e = config_error(&dir, from, to);
        assert!(e.contains(key) && e.contains(hint), "{e}");
    }
}

#[test]
fn check_warns_of_the_fraction_of_runs_a_tail_outside_the_domain_will_fail() {
    // Latitude ~ N(70°, 15°) with the domain (−88°, 88°): P(φ > 88°) = 1 − Φ(1.2) = 0.11507.
    let dir = tmp("faults_tail_warning");
    let cfg = smoke_with(
        &dir,
        "tail.toml",
        "start_latitude_deg = 45.0",
        "start_latitude_deg = { dist = \"normal\", mean = 70.0, std = 15.0 }",
    );
    let o = gyromc(&["check", &cfg]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("vessel.start_latitude_deg") && e.contains("11.507 %"),
        "{e}"
    );
    // And the runs do fail at that rate: 2000 draws, 11.5 % ± 4σ (σ = 0.71 %).
    let text = std::fs::read_to_string(&cfg).unwrap();
    let study =
        gyromc::study::parse_study(&text, Path::new("tail.toml"), &Default::default()).unwrap();
    let p = study
        .params
        .iter()
        .find(|p| p.path == "vessel.start_latitude_deg")
        .unwrap();
    let failed = (0..2000u64)
        .filter(|&i| {
            let mut drawn = vec![f64::NAN; study.params.len()];
            gyromc::sampling::Sampler::new(study.seed, i, &mut drawn)
                .draw(p)
                .is_err()
        })
        .count() as f64
        / 2000.0;
    assert!((failed - 0.11507).abs() < 4.0 * 0.0071, "{failed}");
}
