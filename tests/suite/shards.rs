//! Shards, merge and resume: chunk files hold every record bit for bit; `gyromc merge` of N
//! shards gives the tables of a single-process run (runs.parquet row for row, stats.parquet
//! value for value); merge refuses shards of different configs/seeds/N and names missing
//! shards and chunks; a run killed at a random moment (SIGKILL) and rerun with `--resume`
//! gives the uninterrupted run's tables, re-running only the chunks without a file; SIGINT and
//! SIGTERM stop at a chunk boundary and print the resume command.

use crate::common::{gyromc, kill_moment_ms, read_parquet, tmp};
use gyromc::output::tables::runs_frame;
use gyromc::record::{FailureKind, RunFailure, RunRecord, RunSeries};
use gyromc::runner::run_study;
use gyromc::shard::{decode_chunk, encode_chunk, ShardSpec};
use gyromc::study::{load_study, Overrides};
use polars::prelude::*;
use rand::SeedableRng;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_gyromc");

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(o: &std::process::Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(0), "stdout:\n{out}\nstderr:\n{err}");
    out + &err
}

/// Two tables equal exactly: same columns in the same order, same rows, floats bit for bit
/// (NaN equals NaN), other columns value for value.
pub(crate) fn assert_same_table(a: &DataFrame, b: &DataFrame, what: &str) {
    assert_eq!(
        a.get_column_names(),
        b.get_column_names(),
        "{what}: columns"
    );
    assert_eq!(a.height(), b.height(), "{what}: rows");
    for (ca, cb) in a.columns().iter().zip(b.columns()) {
        let name = ca.name();
        if ca.dtype() == &DataType::Float64 && cb.dtype() == &DataType::Float64 {
            let (fa, fb) = (ca.f64().unwrap(), cb.f64().unwrap());
            for (i, (x, y)) in fa.iter().zip(fb.iter()).enumerate() {
                assert_eq!(
                    x.map(f64::to_bits),
                    y.map(f64::to_bits),
                    "{what}: column {name} row {i}: {x:?} vs {y:?}"
                );
            }
        } else {
            assert!(
                ca.as_materialized_series()
                    .equals_missing(cb.as_materialized_series()),
                "{what}: column {name} differs"
            );
        }
    }
}

/// Every table of a single-process run is in `b` and equal to `a`'s.
pub(crate) fn assert_same_tables(a: &Path, b: &Path) {
    let mut n = 0;
    for e in std::fs::read_dir(a).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "parquet") {
            let name = p.file_name().unwrap();
            let other = b.join(name);
            assert!(other.exists(), "{} missing", other.display());
            assert_same_table(
                &read_parquet(&p),
                &read_parquet(&other),
                &name.to_string_lossy(),
            );
            n += 1;
        }
    }
    assert!(n >= 8, "{n} tables in {}", a.display());
    assert!(b.join("manifest.json").exists());
}

fn run_args<'a>(out: &'a str, runs: &'a str) -> Vec<&'a str> {
    vec![
        "run",
        "configs/smoke.toml",
        "--runs",
        runs,
        "--out",
        out,
        "--quiet",
    ]
}

/// A single-process run of the smoke study at `runs` runs (the reference).
fn reference(name: &str, runs: usize) -> std::path::PathBuf {
    let dir = tmp(name);
    let out = dir.join("whole");
    let r = runs.to_string();
    ok(&gyromc(&run_args(s(&out), &r)));
    out
}

#[test]
fn chunk_files_hold_every_record_bit_for_bit() {
    let records = vec![
        RunRecord {
            run: 5,
            drawn: vec![1.5, f64::NAN, -0.0, f64::from_bits(0x7ff8_dead_beef_0001)],
            outcome: Ok(RunSeries {
                metrics: vec![
                    vec![0.1, f64::INFINITY, 1e-310],
                    vec![-0.0, f64::NAN, 5e300],
                    vec![-3.0, 1.0, f64::MIN_POSITIVE],
                ],
                summary: vec![f64::NEG_INFINITY, 2.0],
            }),
        },
        RunRecord {
            run: 6,
            drawn: vec![],
            outcome: Err(RunFailure::new(
                FailureKind::DomainLeft,
                "within 2° of a pole — ünïcode",
            )),
        },
        RunRecord {
            run: 7,
            drawn: vec![0.0],
            outcome: Err(RunFailure::no_measurement("")),
        },
    ];
    let bytes = encode_chunk("fnv1a64:0123", 42, &(5..8), &records);
    let back = decode_chunk(&bytes, "fnv1a64:0123", 42, &(5..8)).unwrap();
    assert_eq!(back.len(), 3);
    for (a, b) in records.iter().zip(&back) {
        assert_eq!(a.run, b.run);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.drawn), bits(&b.drawn));
        match (&a.outcome, &b.outcome) {
            (Ok(x), Ok(y)) => {
                assert_eq!(bits(&x.summary), bits(&y.summary));
                assert_eq!(x.metrics.len(), y.metrics.len());
                for (m, n) in x.metrics.iter().zip(&y.metrics) {
                    assert_eq!(bits(m), bits(n));
                }
            }
            (Err(x), Err(y)) => assert_eq!(x, y),
            _ => panic!("status changed"),
        }
    }
    // Another study's chunk, another range, a cut file: recognised, never read as records.
    assert!(decode_chunk(&bytes, "fnv1a64:9999", 42, &(5..8)).is_err());
    assert!(decode_chunk(&bytes, "fnv1a64:0123", 43, &(5..8)).is_err());
    assert!(decode_chunk(&bytes, "fnv1a64:0123", 42, &(5..9)).is_err());
    for cut in [0, 8, bytes.len() / 2, bytes.len() - 1] {
        assert!(decode_chunk(&bytes[..cut], "fnv1a64:0123", 42, &(5..8)).is_err());
    }
}

#[test]
fn shards_are_a_fixed_contiguous_partition() {
    assert!(ShardSpec::parse("3/3").is_err());
    assert!(ShardSpec::parse("0/0").is_err());
    assert!(ShardSpec::parse("x").is_err());
    for runs in [0, 1, 7, 200, 4_294_967_295] {
        for n in [1, 2, 3, 7, 64] {
            let mut next = 0;
            for i in 0..n {
                let r = ShardSpec::parse(&format!("{i}/{n}")).unwrap().range(runs);
                assert_eq!(r.start, next);
                assert!(r.len() <= runs / n + 1 && r.len() >= runs / n);
                next = r.end;
            }
            assert_eq!(next, runs);
        }
    }
}

#[test]
fn merged_shards_equal_a_single_process_run() {
    let whole = reference("shards_merge", 61);
    // The single-process run (now through chunk files) equals the in-memory runner.
    let study = load_study(
        Path::new("configs/smoke.toml"),
        &Overrides {
            runs: Some(61),
            seed: None,
        },
    )
    .unwrap();
    let records = run_study(&study, 0..61, 2, &|| {}).unwrap().records;
    let data = gyromc::analysis::StudyData::from_records(&study.view(), &records);
    let mut expected = runs_frame(&study, &data).unwrap();
    let got = read_parquet(&whole.join("runs.parquet"));
    expected = expected
        .select(got.get_column_names().into_iter().cloned())
        .unwrap();
    assert_same_table(&expected, &got, "runs.parquet vs run_study");
    assert!(
        !whole.join("shards").exists(),
        "a finished run keeps no chunks"
    );

    for n in [1, 3, 4] {
        let out = tmp(&format!("shards_merge_{n}")).join("out");
        // Shards in any order, one with 1 thread.
        for i in (0..n).rev() {
            let shard = format!("{i}/{n}");
            let mut args = run_args(s(&out), "61");
            args.extend([
                "--shard",
                &shard,
                "--threads",
                if i == 0 { "1" } else { "2" },
            ]);
            let text = ok(&gyromc(&args));
            assert!(text.contains(&format!("shard {shard}")), "{text}");
        }
        assert!(!out.join("manifest.json").exists());
        let text = ok(&gyromc(&["merge", s(&out)]));
        assert!(
            text.contains(&format!("merged {n} shards of 61 runs")),
            "{text}"
        );
        assert_same_tables(&whole, &out);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(m["runs"], 61);
        assert_eq!(
            m["config_hash"],
            serde_json::json!(gyromc::output::config_hash(&study))
        );
    }
}

#[test]
fn merge_refuses_mixed_or_incomplete_shards_and_names_what_is_missing() {
    let dir = tmp("shards_refuse");
    let out = dir.join("out");
    let run = |shard: &str, seed: &str| {
        let mut args = run_args(s(&out), "30");
        args.extend(["--shard", shard, "--seed", seed]);
        gyromc(&args)
    };
    ok(&run("0/3", "1"));
    ok(&run("2/3", "1"));
    // Missing shard named.
    let o = gyromc(&["merge", s(&out)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("1 of 3 shards missing: 1/3"), "{e}");
    // A shard of another seed.
    ok(&run("1/3", "2"));
    let o = gyromc(&["merge", s(&out)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("different seeds"), "{e}");
    // A shard of another config (another run count).
    ok(&run("1/3", "1"));
    let mut args = run_args(s(&out), "31");
    args.extend(["--shard", "1/3", "--seed", "1"]);
    ok(&gyromc(&args));
    let e = String::from_utf8_lossy(&gyromc(&["merge", s(&out)]).stderr).into_owned();
    assert!(e.contains("different configs"), "{e}");
    // Shards of another N.
    ok(&run("1/3", "1"));
    ok(&run("0/2", "1"));
    let e = String::from_utf8_lossy(&gyromc(&["merge", s(&out)]).stderr).into_owned();
    assert!(e.contains("different shard counts"), "{e}");
    std::fs::remove_dir_all(out.join("shards/shard-0-of-2")).unwrap();
    // A missing chunk named by its runs.
    let chunk = out.join("shards/shard-1-of-3/chunk-0000000018-0000000020.bin");
    assert!(chunk.exists());
    std::fs::remove_file(&chunk).unwrap();
    let o = gyromc(&["merge", s(&out)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("shard 1/3: 1 of 2 chunks missing (runs 18..20)"),
        "{e}"
    );
    assert!(e.contains("--shard 1/3 --resume"), "{e}");
    assert!(!out.join("manifest.json").exists());
    // Resume of that shard re-runs just the missing chunk; then merge works.
    let mut args = run_args(s(&out), "30");
    args.extend(["--shard", "1/3", "--seed", "1", "--resume"]);
    let text = ok(&gyromc(&args));
    assert!(text.contains("1 kept from before"), "{text}");
    ok(&gyromc(&["merge", s(&out)]));
    // Resume with another config is refused, not mixed.
    let mut args = run_args(s(&out), "30");
    args.extend(["--shard", "1/3", "--seed", "9", "--resume"]);
    let o = gyromc(&args);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("holds chunks of another study"), "{e}");
    // A shard built from another git commit of the same version: refused, and its chunks are
    // not resumed into this build's shard either.
    let manifest = out.join("shards/shard-2-of-3/manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: gyromc::shard::ShardManifest = serde_json::from_str(&text).unwrap();
    m.git_commit = Some("0123456789abcdef0123456789abcdef01234567".into());
    // As that build would write it: with the checksum of its values (an edit without it is a
    // damaged manifest).
    m.checksum = m.checksum_of();
    std::fs::write(&manifest, serde_json::to_string(&m).unwrap()).unwrap();
    let o = gyromc(&["merge", s(&out)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("different gyromc builds (git commits)"), "{e}");
    assert!(e.contains("commit 0123456789ab"), "{e}");
    let mut args = run_args(s(&out), "30");
    args.extend(["--shard", "2/3", "--seed", "1", "--resume"]);
    let o = gyromc(&args);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("holds chunks of another study or build"), "{e}");
    // Nothing to merge.
    let o = gyromc(&["merge", s(&dir.join("empty"))]);
    assert_eq!(o.status.code(), Some(2));
    // (Sweeps shard and resume cell by cell: tests/suite/design_studies.rs.)
}

fn chunk_files(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|d| {
            d.filter(|e| {
                let n = e.as_ref().unwrap().file_name();
                let n = n.to_string_lossy();
                n.starts_with("chunk-") && n.ends_with(".bin")
            })
            .count()
        })
        .unwrap_or(0)
}

#[test]
fn a_run_killed_at_random_moments_resumes_to_identical_tables() {
    // Large enough that most kills land while the batched kernel is running.
    let runs: usize = 1500;
    let chunks = runs.div_ceil(gyromc::runner::CHUNK_RUNS);
    let started = std::time::Instant::now();
    let whole = reference("shards_kill", runs);
    let whole_ms = started.elapsed().as_millis() as u64;
    let seed: u64 = std::env::var("GYROMC_KILL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut kept_some = 0;
    for trial in 0..12 {
        let out = tmp(&format!("shards_kill_{trial}")).join("out");
        let r = runs.to_string();
        let mut child = Command::new(BIN)
            .args(run_args(s(&out), &r))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let ms = kill_moment_ms(&mut rng, whole_ms);
        std::thread::sleep(Duration::from_millis(ms));
        let _ = child.kill(); // SIGKILL
        let status = child.wait().unwrap();
        let shard = out.join("shards/shard-0-of-1");
        let files = chunk_files(&shard);
        let has_manifest = shard.join("manifest.json").exists();
        // Never a partial file under a final name: every chunk file present decodes (resume
        // would keep it), so "kept" below must equal the count of files.
        eprintln!("trial {trial}: killed at {ms} of {whole_ms} ms ({status}), {files} chunk files");
        let mut args = run_args(s(&out), &r);
        args.push("--resume");
        let text = ok(&gyromc(&args));
        if status.success() {
            // Finished before the kill: nothing to resume, tables already there.
            assert!(!shard.exists());
        } else if files > 0 && has_manifest {
            assert!(
                text.contains(&format!("resumed: {files} of {chunks} chunks kept")),
                "trial {trial} (kill at {ms} ms, {files} chunk files): {text}"
            );
            kept_some += 1;
        }
        assert_same_tables(&whole, &out);
        assert!(!shard.exists());
    }
    eprintln!("kill trials (seed {seed}): {kept_some} of 12 resumed from kept chunks");
    assert!(
        kept_some >= 3,
        "only {kept_some} trials were killed mid-run"
    );
}

#[test]
fn sigint_and_sigterm_stop_at_a_chunk_boundary_and_print_the_resume_command() {
    // Several seconds of work, so the signal at 400 ms always finds the run going.
    let runs = 6000;
    let whole = reference("shards_signal", runs);
    for (sig, trial) in [("-INT", 0), ("-TERM", 1), ("-INT", 2)] {
        let out = tmp(&format!("shards_signal_{trial}")).join("out");
        let r = runs.to_string();
        let shard_args = ["--shard", "1/2"];
        let mut args = run_args(s(&out), &r);
        if trial == 2 {
            args.extend(shard_args);
        }
        let child = Command::new(BIN)
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(400));
        let k = Command::new("kill")
            .args([sig, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(130), "{sig}: {e}");
        assert!(e.contains("stopped: "), "{e}");
        let cmd = e
            .lines()
            .find_map(|l| l.strip_prefix(&format!("resume with: {BIN} ")))
            .unwrap_or_else(|| panic!("no resume command: {e}"));
        assert!(cmd.ends_with("--resume"), "{cmd}");
        // Every chunk file that is there is whole (the stop waited for the running chunks).
        let dir = out.join(if trial == 2 {
            "shards/shard-1-of-2"
        } else {
            "shards/shard-0-of-1"
        });
        assert!(chunk_files(&dir) > 0, "{e}");
        assert!(!out.join("manifest.json").exists());
        let o = Command::new(BIN)
            .args(cmd.split(' '))
            .arg("--quiet")
            .output()
            .unwrap();
        ok(&o);
        if trial == 2 {
            let mut a0 = run_args(s(&out), &r);
            a0.extend(["--shard", "0/2"]);
            ok(&gyromc(&a0));
            ok(&gyromc(&["merge", s(&out)]));
        }
        assert_same_tables(&whole, &out);
    }
}

/// Runs the binary with no series held in memory (`GYROMC_SPILL_ABOVE_MB=0`): the tables
/// read them back from the chunk files a window of output times at a time.
fn gyromc_spilling(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .args(args)
        .env("GYROMC_SPILL_ABOVE_MB", "0")
        .output()
        .unwrap()
}

#[test]
fn spilled_series_give_the_tables_of_series_in_memory_for_a_run_and_a_merge() {
    // 300 runs: 38 chunk files, their series read back from them a window at a time (no
    // second copy in a spill file); the tables equal the default run's (series in memory) bit
    // for bit.
    let whole = reference("spill_reference", 300);
    let dir = tmp("spill_run");
    let out = dir.join("spilled");
    ok(&gyromc_spilling(&run_args(s(&out), "300")));
    assert_same_tables(&whole, &out);
    assert!(
        !out.join(".gyromc-series.spill").exists() && !out.join("shards").exists(),
        "no spill file, and the chunk files are removed once the tables are written"
    );
    // Three shards merged, the series read from their chunk files.
    let merged = dir.join("merged");
    for i in 0..3 {
        let shard = format!("{i}/3");
        let mut args = run_args(s(&merged), "300");
        args.extend(["--shard", shard.as_str()]);
        ok(&gyromc(&args));
    }
    ok(&gyromc_spilling(&["merge", s(&merged)]));
    assert_same_tables(&whole, &merged);
    assert!(!merged.join(".gyromc-series.spill").exists());
}
