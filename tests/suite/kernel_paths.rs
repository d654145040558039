//! Every kernel path this CPU can run (`GYROMC_KERNEL=portable|avx2|avx512`) gives bit-identical
//! tables on every shipped config: the paths differ in instructions, never in arithmetic, so a
//! cluster of mixed nodes merges exactly. A path the CPU lacks, or a name that is no path, is
//! refused with exit 2 before any work.

use crate::common::{read_parquet, tmp};
use crate::shards::assert_same_table;
use gyromc::simd::KernelPath;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `gyromc run CONFIG --runs RUNS --out OUT --quiet` on the kernel path `path`.
fn run_on(path: &str, config: &Path, runs: usize, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .env("GYROMC_KERNEL", path)
        .args(["run", config.to_str().unwrap(), "--runs", &runs.to_string()])
        .args(["--threads", "2", "--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap()
}

/// Every Parquet table under `dir` (a sweep's cells included), relative to it.
fn tables(dir: &Path, rel: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir.join(rel))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        let name = rel.join(p.file_name().unwrap());
        if p.is_dir() {
            tables(dir, &name, out);
        } else if p.extension().is_some_and(|x| x == "parquet") {
            out.push(name);
        }
    }
}

#[test]
fn every_supported_kernel_path_gives_bit_identical_tables_on_every_shipped_config() {
    let paths = KernelPath::supported_paths();
    let configs: Vec<PathBuf> = {
        let mut v: Vec<PathBuf> = std::fs::read_dir("configs")
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        v.sort();
        v
    };
    assert!(configs.len() >= 10, "{configs:?}");
    let dir = tmp("kernel_paths");
    // 9 runs: one full block of 8 and one block filled with copies of its live run.
    let runs = 9;
    for config in &configs {
        let stem = config.file_stem().unwrap().to_string_lossy().into_owned();
        let mut reference: Option<(KernelPath, PathBuf, Vec<PathBuf>, Option<i32>)> = None;
        for &path in &paths {
            let out = dir.join(format!("{stem}-{path}"));
            let o = run_on(path.name(), config, runs, &out);
            let code = o.status.code();
            // 1 (runs failed beyond the allowance) and 3 (a check violated) still write tables.
            assert!(
                matches!(code, Some(0 | 1 | 3)),
                "{stem} on {path}: exit {code:?}\n{}",
                String::from_utf8_lossy(&o.stderr)
            );
            let mut found = Vec::new();
            tables(&out, Path::new(""), &mut found);
            assert!(found.len() >= 8, "{stem} on {path}: {found:?}");
            match &reference {
                None => reference = Some((path, out, found, code)),
                Some((ref_path, ref_out, ref_tables, ref_code)) => {
                    assert_eq!(&found, ref_tables, "{stem}: tables on {path} vs {ref_path}");
                    assert_eq!(code, *ref_code, "{stem}: exit code on {path} vs {ref_path}");
                    for t in &found {
                        assert_same_table(
                            &read_parquet(&ref_out.join(t)),
                            &read_parquet(&out.join(t)),
                            &format!("{stem} {} on {path} vs {ref_path}", t.display()),
                        );
                    }
                }
            }
        }
    }
    // On a CPU without the wide units this compares one path with itself: say so.
    if paths.len() == 1 {
        crate::common::tool_missing(
            "kernel path comparison",
            "this CPU runs only the portable path; nothing to compare it with",
        );
    }
}

#[test]
fn gyromc_kernel_that_names_no_path_or_one_this_cpu_lacks_is_refused_with_exit_2() {
    let dir = tmp("kernel_path_refused");
    let o = run_on("sse9", Path::new("configs/smoke.toml"), 1, &dir.join("out"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("GYROMC_KERNEL") && err.contains("portable, avx2 or avx512"),
        "{err}"
    );
    assert!(!dir.join("out").exists(), "nothing written");
    for path in KernelPath::ALL.into_iter().filter(|p| !p.supported()) {
        let o = run_on(
            path.name(),
            Path::new("configs/smoke.toml"),
            1,
            &dir.join("out"),
        );
        assert_eq!(o.status.code(), Some(2), "{path}");
    }
}
