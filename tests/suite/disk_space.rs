//! Free space checked before computing: `gyromc run` and `gyromc merge` refuse (exit 2) when
//! the filesystem under `--out` has less free space than the study's estimated scratch, naming
//! both figures and what reduces the need, and write nothing; the estimate is an honest upper
//! bound on the chunk files a run really writes. The free figure is injected through
//! `GYROMC_TEST_FREE_DISK_BYTES` (the statvfs path itself is tested in `output::space`).

use crate::common::tmp;
use gyromc::study::{load_study, Overrides};
use std::path::Path;
use std::process::Command;

const FREE_ENV: &str = "GYROMC_TEST_FREE_DISK_BYTES";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn gyromc_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_gyromc"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn smoke(runs: usize) -> gyromc::study::Study {
    let overrides = Overrides {
        runs: Some(runs),
        ..Default::default()
    };
    load_study(Path::new("configs/smoke.toml"), &overrides).unwrap()
}

#[test]
fn a_run_on_a_too_small_disk_is_refused_naming_both_figures_and_writes_nothing() {
    let out = tmp("disk_run_refused").join("out");
    let args = [
        "run",
        "configs/smoke.toml",
        "--runs",
        "40",
        "--quiet",
        "--out",
        s(&out),
    ];
    let o = gyromc_env(&args, &[(FREE_ENV, "1000")]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    let need = smoke(40).disk_estimate_bytes();
    assert!(
        e.contains(&format!("({need:.0} bytes)")),
        "need not named: {e}"
    );
    assert!(
        e.contains("(1000 bytes) free"),
        "free figure not named: {e}"
    );
    for hint in ["--runs", "--shard I/N", "GYROMC_NO_DISK_CHECK=1"] {
        assert!(e.contains(hint), "no `{hint}` in: {e}");
    }
    assert!(!out.join("manifest.json").exists() && !out.join("shards").exists());
    // One byte more than the estimate is enough; the override starts it on any figure.
    let enough = format!("{}", need.ceil() + 1.0);
    let o = gyromc_env(&args, &[(FREE_ENV, enough.as_str())]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = gyromc_env(&args, &[(FREE_ENV, "1000"), ("GYROMC_NO_DISK_CHECK", "1")]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("manifest.json").exists());
}

#[test]
fn a_shard_and_a_merge_are_refused_on_a_too_small_disk() {
    let out = tmp("disk_merge_refused").join("out");
    let shard = |i: &str, env: &[(&str, &str)]| {
        gyromc_env(
            &[
                "run",
                "configs/smoke.toml",
                "--runs",
                "40",
                "--quiet",
                "--out",
                s(&out),
                "--shard",
                i,
            ],
            env,
        )
    };
    let o = shard("0/2", &[(FREE_ENV, "1000")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.join("shards").join("shard-0-of-2").exists());
    for i in ["0/2", "1/2"] {
        let o = shard(i, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = gyromc_env(&["merge", s(&out)], &[(FREE_ENV, "1000")]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("`gyromc merge` needs about") && e.contains("(1000 bytes) free"),
        "{e}"
    );
    assert!(!out.join("manifest.json").exists());
    let o = gyromc_env(&["merge", s(&out)], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("manifest.json").exists());
}

/// Oracle: the bytes of the chunk files a shard really leaves (`--shard 0/1` keeps them) are
/// at most the estimate and not less than 80 % of it (an estimate that refuses runs that fit
/// would be as wrong as one that lets a full disk stop them).
#[test]
fn the_disk_estimate_bounds_the_chunk_files_written_from_above_and_closely() {
    for runs in [40usize, 333] {
        let out = tmp(&format!("disk_estimate_{runs}")).join("out");
        let r = runs.to_string();
        let o = gyromc_env(
            &[
                "run",
                "configs/smoke.toml",
                "--runs",
                &r,
                "--quiet",
                "--out",
                s(&out),
                "--shard",
                "0/1",
            ],
            &[],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let written: u64 = std::fs::read_dir(out.join("shards/shard-0-of-1"))
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.file_name().to_string_lossy().starts_with("chunk-"))
            .map(|e| e.metadata().unwrap().len())
            .sum();
        let study = smoke(runs);
        let chunks = runs as f64 * study.chunk_bytes_per_run();
        assert!(
            written as f64 <= chunks && written as f64 >= 0.8 * chunks,
            "{runs} runs: {written} bytes written, estimate {chunks:.0}"
        );
    }
}
