//! `study.stats_interval_s`: the per-time tables on a grid of their own, a whole multiple of
//! the output interval, while the per-run quantities keep every output time and step. Oracle:
//! the same study without the key — its `runs.parquet`, summary, convergence and sensitivity
//! bit for bit, and its per-time tables' rows at the coarser times bit for bit — and the chunk
//! files' size, which must shrink with the series they keep.

use crate::common::{gyromc, kill_moment_ms, read_parquet, tmp};
use crate::shards::{assert_same_table, assert_same_tables};
use gyromc::study::{load_study, parse_study, Overrides};
use polars::prelude::*;
use std::path::{Path, PathBuf};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(o: &std::process::Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The smoke study (12 h, 1-min output) with `extra` added to its `[study]`, written to `dir`.
fn smoke_with(dir: &Path, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string("configs/smoke.toml")
        .unwrap()
        .replace(
            "max_failed_fraction = 0.0",
            &format!("max_failed_fraction = 0.0\n{extra}"),
        );
    let cfg = dir.join("smoke.toml");
    std::fs::write(&cfg, text).unwrap();
    cfg
}

fn run(cfg: &Path, out: &Path, runs: &str, spill_at_once: bool) {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_gyromc"));
    c.args(["run", s(cfg), "--runs", runs, "--out", s(out), "--quiet"]);
    if spill_at_once {
        // No series held in memory: the tables read them from the chunk files.
        c.env("GYROMC_SPILL_ABOVE_MB", "0");
    }
    ok(&c.output().unwrap());
}

/// The rows of `df` whose `t_s` is a whole multiple of `every_s`.
fn rows_at_multiples(df: &DataFrame, every_s: f64) -> DataFrame {
    let mask: BooleanChunked = df
        .column("t_s")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|t| t.map(|t| (t / every_s - (t / every_s).round()).abs() < 1e-9))
        .collect();
    df.filter(&mask).unwrap()
}

const PER_TIME: [&str; 4] = [
    "stats.parquet",
    "stats_ci.parquet",
    "position_stats.parquet",
    "heading_stats.parquet",
];
const PER_RUN: [&str; 4] = [
    "runs.parquet",
    "summary.parquet",
    "convergence.parquet",
    "sensitivity.parquet",
];

#[test]
fn per_run_tables_ignore_stats_interval_and_per_time_rows_are_the_default_runs_at_its_times() {
    let dir = tmp("stats_interval_tables");
    let fine = dir.join("fine");
    run(Path::new("configs/smoke.toml"), &fine, "120", false);
    // Every 5th output time (5 min): 145 of the 721 times.
    let cfg = smoke_with(&dir, "stats_interval_s = 300.0");
    let coarse = dir.join("coarse");
    run(&cfg, &coarse, "120", false);
    let from_chunks = dir.join("from_chunks");
    run(&cfg, &from_chunks, "120", true);
    for name in PER_RUN {
        let want = read_parquet(&fine.join(name));
        assert_same_table(&want, &read_parquet(&coarse.join(name)), name);
        assert_same_table(&want, &read_parquet(&from_chunks.join(name)), name);
    }
    for name in PER_TIME {
        let want = rows_at_multiples(&read_parquet(&fine.join(name)), 300.0);
        let got = read_parquet(&coarse.join(name));
        assert!(got.height() > 0 && got.height() * 4 < read_parquet(&fine.join(name)).height());
        assert_same_table(&want, &got, name);
        assert_same_table(&got, &read_parquet(&from_chunks.join(name)), name);
    }
    // The example runs are drawn at statistics times only.
    let ex = read_parquet(&coarse.join("example_runs.parquet"));
    assert_eq!(rows_at_multiples(&ex, 300.0).height(), ex.height());
    assert!(ex.height() > 0);
}

#[test]
fn chunk_files_keep_only_the_series_of_the_statistics_times() {
    // A shard's chunk files stay until the merge: their size per run is what a run puts
    // on disk. 4 metrics × 8 B per kept time; 12 h at 1 min is 721 times, at 10 min 73.
    let dir = tmp("stats_interval_chunks");
    let bytes_per_run = |cfg: &Path, name: &str| {
        let out = dir.join(name);
        ok(&gyromc(&[
            "run",
            s(cfg),
            "--runs",
            "64",
            "--out",
            s(&out),
            "--quiet",
            "--shard",
            "0/1",
        ]));
        let shard = out.join("shards").join("shard-0-of-1");
        let total: u64 = std::fs::read_dir(&shard)
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.file_name().to_string_lossy().starts_with("chunk-"))
            .map(|e| e.metadata().unwrap().len())
            .sum();
        total as f64 / 64.0
    };
    let fine = bytes_per_run(Path::new("configs/smoke.toml"), "fine");
    let cfg = smoke_with(&dir, "stats_interval_s = 600.0");
    let coarse = bytes_per_run(&cfg, "coarse");
    let metrics = load_study(&cfg, &Overrides::default())
        .unwrap()
        .system
        .metrics()
        .len() as f64;
    let series = |times: f64| metrics * times * 8.0;
    // The series dominate; the rest (drawn values, per-run quantities) is under 1 kB a run.
    assert!(
        fine > series(721.0) && fine < series(721.0) + 1000.0,
        "{fine}"
    );
    assert!(
        coarse > series(73.0) && coarse < series(73.0) + 1000.0,
        "{coarse}"
    );
    assert!(
        fine - coarse > series(721.0 - 73.0) - 1.0,
        "{fine} vs {coarse}"
    );
}

#[test]
fn the_disk_estimate_follows_the_statistics_interval() {
    let text = std::fs::read_to_string("configs/tolerance_study.toml").unwrap();
    let with = |extra: &str| {
        let t = text.replace(
            "output_interval_s = 60.0",
            &format!("output_interval_s = 60.0\n{extra}"),
        );
        let o = Overrides {
            runs: Some(20_000),
            ..Overrides::default()
        };
        parse_study(&t, Path::new("tolerance_study.toml"), &o).unwrap()
    };
    let fine = with("");
    let coarse = with("stats_interval_s = 300.0");
    // 4 metrics × 1 441 times × 8 B against 4 × 289 × 8 B, plus the same per-run rest.
    let per_run = |st: &gyromc::study::Study| st.chunk_bytes_per_run();
    assert_eq!(fine.series_bytes_per_run(), 4.0 * 1441.0 * 8.0);
    assert_eq!(coarse.series_bytes_per_run(), 4.0 * 289.0 * 8.0);
    assert_eq!(
        per_run(&fine) - per_run(&coarse),
        4.0 * (1441.0 - 289.0) * 8.0
    );
    assert!(coarse.disk_estimate_bytes() / 20_000.0 < 15e3);
    assert!(fine.disk_estimate_bytes() > 3.0 * coarse.disk_estimate_bytes());
}

/// `gyromc check` on the smoke study with `extra`: its stderr, asserting exit 2.
fn refused(name: &str, extra: &str) -> String {
    let dir = tmp(name);
    let cfg = smoke_with(&dir, extra);
    let o = gyromc(&["check", s(&cfg)]);
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains(s(&cfg)), "names the file: {e}");
    e
}

#[test]
fn a_stats_interval_off_the_output_grid_is_a_config_error_naming_key_and_expected_value() {
    for bad in ["90.0", "30.0", "0.0", "-60.0", "25200.0"] {
        // 25 200 s (7 h) is a whole multiple of 60 s but does not divide 12 h.
        let e = refused("stats_interval_bad", &format!("stats_interval_s = {bad}"));
        assert!(e.contains("study.stats_interval_s"), "{e}");
        assert!(
            e.contains(
                "expected a whole multiple of output_interval_s = 60 s that divides duration_h = 12 h"
            ),
            "{e}"
        );
    }
    let e = refused(
        "stats_interval_series",
        "stats_interval_s = 600.0\nseries_interval_s = 900.0",
    );
    assert!(e.contains("study.series_interval_s"), "{e}");
    assert!(
        e.contains("expected a whole multiple of stats_interval_s = 600 s"),
        "{e}"
    );
}

#[test]
fn a_check_between_statistics_times_is_a_config_error() {
    let dir = tmp("stats_interval_check");
    let text = std::fs::read_to_string("configs/smoke.toml")
        .unwrap()
        .replace(
            "max_failed_fraction = 0.0",
            "max_failed_fraction = 0.0\nstats_interval_s = 1800.0",
        )
        + "\n[[check]]\nmetric = \"heading_error_deg\"\nstatistic = \"p95\"\ntime_h = 6.25\nbelow = 5.0\n";
    let cfg = dir.join("check.toml");
    std::fs::write(&cfg, &text).unwrap();
    let o = gyromc(&["check", s(&cfg)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains(".time_h"), "{e}");
    assert!(
        e.contains("expected a statistics time: a multiple of stats_interval_s = 1800 s"),
        "{e}"
    );
    // On the statistics grid the check is accepted and read at its time.
    std::fs::write(&cfg, text.replace("time_h = 6.25", "time_h = 6.5")).unwrap();
    ok(&gyromc(&["check", s(&cfg)]));
}

#[test]
fn a_run_with_a_statistics_interval_killed_at_random_moments_resumes_to_identical_tables() {
    // Chunk files that keep only the statistics times' series are the checkpoint as before:
    // a SIGKILL anywhere (in the kernel, writing a chunk, reading them back for the tables)
    // and `--resume` give the uninterrupted run's tables bit for bit, read from the chunk
    // files (no series held in memory).
    use rand::SeedableRng;
    let dir = tmp("stats_interval_kill");
    let cfg = smoke_with(&dir, "stats_interval_s = 600.0");
    let whole = dir.join("whole");
    let started = std::time::Instant::now();
    run(&cfg, &whole, "1200", true);
    let whole_ms = started.elapsed().as_millis() as u64;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let mut resumed = 0;
    for trial in 0..5 {
        let out = dir.join(format!("killed_{trial}"));
        let args = [
            "run",
            s(&cfg),
            "--runs",
            "1200",
            "--out",
            s(&out),
            "--quiet",
        ];
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_gyromc"))
            .args(args)
            .env("GYROMC_SPILL_ABOVE_MB", "0")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let ms = kill_moment_ms(&mut rng, whole_ms);
        std::thread::sleep(std::time::Duration::from_millis(ms));
        let _ = child.kill(); // SIGKILL
        let killed = !child.wait().unwrap().success();
        // The manifest is the last file of the tables: a run that ended by itself has one, and
        // one killed after it (removing its chunk files, or exiting) has every table complete.
        let has_manifest = out.join("manifest.json").exists();
        assert!(
            killed || has_manifest,
            "trial {trial}: a finished run has a manifest"
        );
        eprintln!("trial {trial}: killed at {ms} of {whole_ms} ms, manifest: {has_manifest}");
        if has_manifest {
            assert_same_tables(&whole, &out);
        }
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_gyromc"));
        c.args(args)
            .arg("--resume")
            .env("GYROMC_SPILL_ABOVE_MB", "0");
        ok(&c.output().unwrap());
        resumed += usize::from(!has_manifest);
        assert_same_tables(&whole, &out);
    }
    assert!(
        resumed >= 2,
        "only {resumed} of 5 trials were killed mid-run"
    );
}
