//! Clear errors: inputs that were accepted and misled (or hung) are refused, each
//! with what is wrong and what to do — a config error names file, key and expected value.

use crate::common::{gyromc, read_parquet, tmp};
use std::path::Path;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `config` with `from` replaced by `to`, written into `dir`.
fn edited(dir: &Path, config: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(config).unwrap();
    assert!(text.contains(from), "{config}: {from}");
    let p = dir.join(Path::new(config).file_name().unwrap());
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    s(&p).to_string()
}

/// `gyromc check` of `cfg`: its stderr, after asserting a config error (exit 2) naming `cfg`.
fn check_refuses(cfg: &str) -> String {
    let o = gyromc(&["check", cfg]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains(cfg), "{e}");
    e
}

/// Reproducer: `dynamic_window_start_h = 13` in a 12-h study was accepted; the window was
/// clamped to the last reading and one sample "passed".
#[test]
fn a_dynamic_window_starting_past_the_study_is_a_config_error() {
    let dir = tmp("refuse_dynamic_window");
    let cfg = edited(
        &dir,
        "configs/compliance_a424_settling.toml",
        "[compliance]\n",
        "[compliance]\ndynamic_window_start_h = 13.0\n",
    );
    let e = check_refuses(&cfg);
    assert!(
        e.contains("compliance.dynamic_window_start_h")
            && e.contains("expected less than study.duration_h = 12 h")
            && e.contains("got 13"),
        "{e}"
    );
}

/// Reproducer: `mean_leg_h = 1e-9` passed `check`; `run --runs 8` allocated until killed.
#[test]
fn random_voyage_legs_are_bounded_and_check_says_how() {
    let dir = tmp("refuse_mean_leg");
    let cfg = edited(
        &dir,
        "configs/tolerance_study.toml",
        "mean_leg_h = 4.0",
        "mean_leg_h = 1e-9",
    );
    let started = std::time::Instant::now();
    let e = check_refuses(&cfg);
    assert!(started.elapsed().as_secs_f64() < 10.0);
    assert!(
        e.contains("vessel.random_voyage.mean_leg_h")
            && e.contains("expected at least")
            && e.contains("at most 1000000 legs"),
        "{e}"
    );
    // `check` of the shipped file states the bound: 24 h, legs of at least 0.4 h.
    let o = gyromc(&["check", "configs/tolerance_study.toml"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("random voyage: legs of at least 0.400 h")
            && out.contains("at most 61 legs a run (the limit is 1000000)"),
        "{out}"
    );
    // The run is refused as well, before anything is written.
    let out = dir.join("out");
    let o = gyromc(&["run", &cfg, "--runs", "8", "--quiet", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
}

/// Reproducer: `gyromc bench --threads 100000` started 7 000+ OS threads for 7 minutes.
#[test]
fn bench_threads_are_capped_like_runs() {
    let started = std::time::Instant::now();
    let o = gyromc(&[
        "bench",
        "configs/bench_linear.toml",
        "--runs",
        "2",
        "--threads",
        "100000",
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    let cores = std::thread::available_parallelism().unwrap().get();
    assert!(
        e.contains(&format!(
            "--threads 100000 capped at this machine's {cores} cores"
        )),
        "{e}"
    );
    assert!(started.elapsed().as_secs_f64() < 120.0);
}

/// A sweep over the smoke study with one `[[sweep.variable]]` of `path` and `levels`.
fn sweep(dir: &Path, path: &str, levels: &str) -> String {
    let text = std::fs::read_to_string("configs/smoke.toml").unwrap();
    let p = dir.join("sweep.toml");
    std::fs::write(
        &p,
        format!("{text}\n[sweep]\n[[sweep.variable]]\npath = \"{path}\"\nlevels = {levels}\n"),
    )
    .unwrap();
    s(&p).to_string()
}

/// Reproducers: duplicate levels `[1.0, 1.0]` were accepted (duplicate cells, differences of
/// exactly 0); `study.runs` levels `[2, 3]` said "expected a non-negative integer, got 2.0";
/// sweeping `study.duration_h` was accepted with only cell 0's timing in the manifest.
#[test]
fn sweeps_refuse_duplicate_levels_and_study_keys_and_keep_integer_keys_integers() {
    let dir = tmp("refuse_sweeps");
    let e = check_refuses(&sweep(
        &dir,
        "compass.pendulosity_n_m.tol_pct",
        "[1.0, 1.0]",
    ));
    assert!(
        e.contains("sweep.variable[0].levels") && e.contains("expected distinct levels"),
        "{e}"
    );
    for key in [
        "study.runs",
        "study.duration_h",
        "study.step_s",
        "study.output_interval_s",
    ] {
        let e = check_refuses(&sweep(&dir, key, "[2, 3]"));
        assert!(
            e.contains("sweep.variable[0].path")
                && e.contains(&format!("\"{key}\" cannot be swept"))
                && !e.contains("got 2.0"),
            "{key}: {e}"
        );
    }
    // An integer key elsewhere: its levels stay integers (and a fraction is refused).
    let text = std::fs::read_to_string("configs/compliance_a424_settling.toml").unwrap();
    let base = text.replacen(
        "[compliance]\n",
        "[compliance]\nsettle_point_readings = 10\n",
        1,
    );
    let p = dir.join("readings.toml");
    let with = |levels: &str| {
        std::fs::write(
            &p,
            format!("{base}\n[sweep]\n[[sweep.variable]]\npath = \"compliance.settle_point_readings\"\nlevels = {levels}\n"),
        )
        .unwrap();
        gyromc(&["check", s(&p)])
    };
    let o = with("[5, 10]");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = with("[5.5, 10]");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("expected whole-number levels, got 5.5"),
        "{}",
        stderr(&o)
    );
}

/// Reproducer: `--runs 0` was blamed on the file (`smoke.toml:9:1: study.runs: … got 0`).
#[test]
fn runs_zero_on_the_command_line_blames_the_flag() {
    let o = gyromc(&["check", "configs/smoke.toml", "--runs", "0"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("--runs 0: expected a whole number ≥ 1") && !e.contains("smoke.toml:9:"),
        "{e}"
    );
}

/// Reproducer: a 50 MB `study.name` was echoed whole (52 MB of stderr).
#[test]
fn a_huge_study_name_is_refused_without_echoing_it() {
    let dir = tmp("refuse_name");
    for name in [
        "n".repeat(1 << 20),
        format!("bad name {}", "x".repeat(1 << 20)),
    ] {
        let cfg = edited(
            &dir,
            "configs/smoke.toml",
            "name = \"smoke\"",
            &format!("name = \"{name}\""),
        );
        let o = gyromc(&["check", &cfg]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}", &e[..e.len().min(400)]);
        assert!(e.len() < 2000, "{} bytes of stderr", e.len());
        assert!(e.contains("study.name") && e.contains("at most 200"), "{e}");
    }
}

/// Reproducer: merging marine shards with gyro-theodolite shards was refused as "different
/// seeds".
#[test]
fn merging_shards_of_two_studies_says_different_studies() {
    let out = tmp("refuse_mixed_studies").join("out");
    for (cfg, shard) in [
        ("configs/smoke.toml", "0/2"),
        ("configs/gyrotheodolite.toml", "1/2"),
    ] {
        let o = gyromc(&[
            "run",
            cfg,
            "--runs",
            "4",
            "--shard",
            shard,
            "--quiet",
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = gyromc(&["merge", s(&out)]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("different studies") && !e.contains("different seeds"),
        "{e}"
    );
}

/// Reproducer: the printed command that finishes a shard was not shell-quoted (a path with a
/// space or `;` broke it or ran something else) and named `gyromc`, not the binary as run.
#[test]
fn the_printed_resume_command_is_quoted_and_names_the_binary_as_invoked() {
    let dir = tmp("refuse_quoting");
    let out = dir.join("my out; touch injected");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "16",
        "--shard",
        "0/1",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let shard = out.join("shards/shard-0-of-1");
    let chunk = std::fs::read_dir(&shard)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "bin"))
        .unwrap();
    std::fs::remove_file(&chunk).unwrap();
    let o = gyromc(&["merge", s(&out)]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    let cmd = e.split('`').nth(1).unwrap_or_else(|| panic!("{e}"));
    let bin = env!("CARGO_BIN_EXE_gyromc");
    assert!(cmd.starts_with(&format!("{bin} run ")), "{cmd}");
    assert!(cmd.contains("'"), "{cmd}");
    let o = std::process::Command::new("sh")
        .current_dir(&dir)
        .args(["-c", cmd])
        .output()
        .unwrap();
    assert!(o.status.success(), "{cmd}: {}", stderr(&o));
    assert!(
        !dir.join("injected").exists(),
        "the command ran `touch injected`"
    );
    assert!(chunk.exists(), "the chunk was not recomputed");
}

/// Reproducer: `report --rel-half-width nan` (or 0, inf) was accepted ("±NaN %"); `report`
/// exited 0 with `runs.parquet` replaced by another table.
#[test]
fn report_refuses_bad_half_widths_and_tables_that_are_not_the_manifests() {
    let out = tmp("refuse_report").join("out");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "8",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for v in ["nan", "0", "inf", "-0.1"] {
        for flag in ["--rel-half-width", "--pass-half-width"] {
            let o = gyromc(&["report", s(&out), &format!("{flag}={v}")]);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{flag} {v}: {e}");
            assert!(
                e.contains(flag) && e.contains("expected a number in (0,"),
                "{e}"
            );
        }
    }
    assert!(!out.join("report.md").exists());
    std::fs::copy(out.join("stats.parquet"), out.join("runs.parquet")).unwrap();
    let o = gyromc(&["report", s(&out)]);
    let e = stderr(&o);
    assert_ne!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains("runs.parquet") && e.contains("not the table manifest.json lists"),
        "{e}"
    );
}

/// Reproducer: `compare` against a sweep silently pooled all its cells.
#[test]
fn compare_refuses_a_sweep() {
    let dir = tmp("refuse_compare_sweep");
    let cfg = sweep(&dir, "compass.pendulosity_n_m.tol_pct", "[1.0, 2.0]");
    let (a, b) = (dir.join("sweep"), dir.join("study"));
    for (cfg, out) in [(cfg.as_str(), &a), ("configs/smoke.toml", &b)] {
        let o = gyromc(&["run", cfg, "--runs", "4", "--quiet", "--out", s(out)]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(read_parquet(&a.join("cells.parquet")).height(), 2);
    for (x, y) in [(&a, &b), (&b, &a)] {
        let o = gyromc(&["compare", s(x), s(y)]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains("holds a sweep of 2 cells"), "{e}");
    }
}

/// The key reference (docs/config.md) and reference.toml give the latitude limit the code
/// enforces, (−88°, 88°).
#[test]
fn the_documented_latitude_limit_is_the_one_the_code_enforces() {
    let readme = std::fs::read_to_string("docs/config.md").unwrap();
    let row = readme
        .lines()
        .find(|l| l.contains("`start_latitude_deg` [P]"))
        .unwrap();
    assert!(row.contains("< 88 "), "{row}");
    let reference = std::fs::read_to_string("configs/reference.toml").unwrap();
    let line = reference
        .lines()
        .find(|l| l.starts_with("start_latitude_deg"))
        .unwrap();
    assert!(line.contains("|φ| < 88"), "{line}");
    assert!(!readme.contains("< 89") && !reference.contains("< 89"));
    let dir = tmp("refuse_latitude");
    for (lat, code) in [("87.99", 0), ("88.0", 2), ("-88.0", 2)] {
        let cfg = edited(
            &dir,
            "configs/smoke.toml",
            "start_latitude_deg = 45.0",
            &format!("start_latitude_deg = {lat}"),
        );
        assert_eq!(gyromc(&["check", &cfg]).status.code(), Some(code), "{lat}");
    }
}
