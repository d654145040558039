//! Top-up (`gyromc run CONFIG --out DIR --resume --runs N`): an earlier run of N₀ runs
//! continued to N with runs N₀..N of the same streams. Oracle: a fresh run of N — every table
//! equal bit for bit (plain Monte Carlo: run i's inputs do not depend on the run count), for a
//! study and for a sweep; the earlier chunks are kept, fewer runs and a plan that changes with
//! the run count are refused.

use crate::common::{gyromc, read_parquet, short_marine_study, tmp};
use std::path::Path;

/// A short marine study (a few seconds at 400 runs).
fn study_text() -> String {
    short_marine_study("top_up", 200, 25)
}

fn run(config: &str, out: &Path, runs: usize, extra: &[&str]) -> std::process::Output {
    let runs = runs.to_string();
    let mut args = vec!["run", config, "--runs", &runs, "--quiet", "--out"];
    args.push(out.to_str().unwrap());
    args.extend_from_slice(extra);
    gyromc(&args)
}

fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Every Parquet table of `fresh` equals the one of the same name in `topped`.
fn same_tables(fresh: &Path, topped: &Path) {
    let mut n = 0;
    for e in std::fs::read_dir(fresh).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        if name.ends_with(".parquet") {
            let (x, y) = (
                read_parquet(&fresh.join(&name)),
                read_parquet(&topped.join(&name)),
            );
            assert!(x.equals_missing(&y), "{name} differs from a fresh run's");
            n += 1;
        }
    }
    assert!(n >= 3, "only {n} tables");
}

fn manifest_runs(out: &Path) -> u64 {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    m["runs"].as_u64().unwrap()
}

#[test]
fn study_topped_up_from_200_to_400_runs_equals_a_fresh_run_of_400_keeping_the_earlier_chunks() {
    let dir = tmp("top_up_study");
    let cfg = dir.join("study.toml");
    std::fs::write(&cfg, study_text()).unwrap();
    let cfg = cfg.to_str().unwrap();
    let fresh = dir.join("fresh");
    ok(&run(cfg, &fresh, 400, &[]));
    // 200 runs with the chunks kept, topped up to 400: the 25 chunks of 8 runs are kept.
    let topped = dir.join("topped");
    ok(&run(cfg, &topped, 200, &["--keep-chunks"]));
    assert!(topped.join("shards").exists(), "--keep-chunks removed them");
    assert_eq!(manifest_runs(&topped), 200);
    let note = ok(&run(cfg, &topped, 400, &["--resume"]));
    assert!(
        note.contains("resumed: 25 of 50 chunks kept, 25 run"),
        "{note}"
    );
    assert_eq!(manifest_runs(&topped), 400);
    assert!(
        !topped.join("shards").exists(),
        "checkpoint left after the tables"
    );
    same_tables(&fresh, &topped);
    // A finished run without its chunks: nothing to keep, said so, and still the same tables.
    let again = dir.join("again");
    ok(&run(cfg, &again, 200, &[]));
    let note = ok(&run(cfg, &again, 400, &["--resume"]));
    assert!(note.contains("all 400 runs computed"), "{note}");
    same_tables(&fresh, &again);
    // Fewer runs than kept: refused (exit 2), naming the runs there.
    let fewer = dir.join("fewer");
    ok(&run(cfg, &fewer, 200, &["--keep-chunks"]));
    let o = run(cfg, &fewer, 100, &["--resume"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("holds 200 runs") && e.contains("expected --runs 200 or more"),
        "{e}"
    );
    // Refused before the directory is touched: the earlier run's tables are still there.
    for kept in ["manifest.json", "runs.parquet", "summary.parquet"] {
        assert!(
            fewer.join(kept).is_file(),
            "{kept} removed by a refused top-up"
        );
    }
    // Without --runs, a config whose runs changed is still another study's chunks.
    let edited = dir.join("edited.toml");
    std::fs::write(&edited, study_text().replace("runs = 200", "runs = 300")).unwrap();
    let o = gyromc(&[
        "run",
        edited.to_str().unwrap(),
        "--quiet",
        "--resume",
        "--out",
        fewer.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn top_up_of_a_latin_hypercube_is_refused_since_its_plan_changes_with_the_run_count() {
    let dir = tmp("top_up_lhs");
    let cfg = dir.join("lhs.toml");
    std::fs::write(
        &cfg,
        format!(
            "{}\n[sampling]\nmethod = \"latin_hypercube\"\n",
            study_text()
        ),
    )
    .unwrap();
    let cfg = cfg.to_str().unwrap();
    let out = dir.join("out");
    ok(&run(cfg, &out, 40, &["--keep-chunks"]));
    let o = run(cfg, &out, 80, &["--resume"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("monte_carlo") && e.contains("latin_hypercube"),
        "{e}"
    );
}

#[test]
fn sweep_topped_up_from_50_to_100_runs_per_cell_equals_a_fresh_sweep_of_100() {
    let dir = tmp("top_up_sweep");
    let cfg = "configs/pendulosity_damping_sweep.toml";
    let fresh = dir.join("fresh");
    ok(&run(cfg, &fresh, 100, &[]));
    let topped = dir.join("topped");
    ok(&run(cfg, &topped, 50, &["--keep-chunks"]));
    assert!(topped.join("cells").exists(), "--keep-chunks removed them");
    ok(&run(cfg, &topped, 100, &["--resume"]));
    assert!(
        !topped.join("cells").exists(),
        "checkpoint left after the tables"
    );
    assert_eq!(manifest_runs(&topped), 1200);
    same_tables(&fresh, &topped);
}
