//! Output-directory safety: `run`, `run --shard` and `merge` remove only files gyromc
//! can prove it wrote (listed in the directory's `.gyromc-owned` marker), refuse a non-empty
//! directory that is not a gyromc results directory (exit 2, with or without --force), and never
//! write or delete through a symbolic link planted in the directory.

use crate::common::{gyromc, tmp};
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run8(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        "configs/smoke.toml",
        "--runs",
        "8",
        "--quiet",
        "--out",
        s(out),
    ];
    args.extend(extra);
    gyromc(&args)
}

/// A user's files: `plots/f.png` and `report.md`, the reproducer.
fn plant_user_files(dir: &Path) {
    std::fs::create_dir_all(dir.join("plots")).unwrap();
    std::fs::write(dir.join("plots/f.png"), "x").unwrap();
    std::fs::write(dir.join("report.md"), "n").unwrap();
}

fn assert_user_files_intact(dir: &Path, what: &str) {
    assert_eq!(
        std::fs::read_to_string(dir.join("plots/f.png"))
            .ok()
            .as_deref(),
        Some("x"),
        "{what}: plots/f.png"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("report.md"))
            .ok()
            .as_deref(),
        Some("n"),
        "{what}: report.md"
    );
}

/// Reproducer: `mkdir -p u/plots; echo x > u/plots/f.png; echo n > u/report.md; gyromc run
/// configs/smoke.toml --runs 8 --out u` exited 0 and deleted `plots/` and `report.md`.
#[test]
fn run_shard_and_merge_refuse_a_foreign_directory_and_delete_nothing_in_it() {
    let dir = tmp("outdir_foreign");
    let u = dir.join("u");
    plant_user_files(&u);
    for (what, extra) in [
        ("run", vec![]),
        ("run --force", vec!["--force"]),
        ("run --shard", vec!["--shard", "0/2"]),
        ("run --shard --force", vec!["--shard", "0/2", "--force"]),
    ] {
        let o = run8(&u, &extra);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {e}");
        assert!(
            e.contains("not a gyromc results directory") && e.contains("choose another --out"),
            "{what}: {e}"
        );
        assert_user_files_intact(&u, what);
        assert!(!u.join("shards").exists(), "{what} wrote shards/");
        assert!(!u.join(".gyromc.lock").exists(), "{what} left a lock");
    }
    // merge: the shards of a study copied into the user's directory: the tables are written
    // beside the user's files, and none of them is removed.
    let results = dir.join("results");
    assert!(run8(&results, &["--shard", "0/1"]).status.success());
    let copy = std::process::Command::new("cp")
        .args(["-a", s(&results.join("shards")), s(&u)])
        .status()
        .unwrap();
    assert!(copy.success());
    let o = gyromc(&["merge", s(&u)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_user_files_intact(&u, "merge");
    assert!(u.join("runs.parquet").exists() && u.join("manifest.json").exists());
}

/// `--out .` in a project folder deleted the folder's `plots/` and `report.md`.
#[test]
fn out_dot_in_a_project_folder_is_refused() {
    let project = tmp("outdir_dot");
    plant_user_files(&project);
    std::fs::write(project.join("Cargo.toml"), "[package]").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .current_dir(&project)
        .args([
            "run",
            &std::fs::canonicalize("configs/smoke.toml")
                .unwrap()
                .display()
                .to_string(),
            "--runs",
            "8",
            "--quiet",
            "--out",
            ".",
        ])
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("not a gyromc results directory"), "{e}");
    assert_user_files_intact(&project, "--out .");
    assert!(project.join("Cargo.toml").exists());
}

/// In a gyromc results directory, a rerun (and a --force run of another study) removes the
/// report, CSVs and plots gyromc wrote there, never a file the user put beside them.
#[test]
fn reruns_remove_only_what_the_marker_lists() {
    let out = tmp("outdir_rerun").join("out");
    assert!(run8(&out, &[]).status.success());
    assert!(gyromc(&["report", s(&out), "--format", "csv"])
        .status
        .success());
    assert!(out.join(".gyromc-owned").exists());
    let marker = std::fs::read_to_string(out.join(".gyromc-owned")).unwrap();
    assert!(
        marker.contains("report.md") && marker.contains("plots/"),
        "{marker}"
    );
    std::fs::write(out.join("notes.md"), "mine").unwrap();
    std::fs::write(out.join("plots/mine.png"), "mine").unwrap();
    let o = gyromc(&[
        "run",
        "configs/compliance_a424_settling.toml",
        "--runs",
        "4",
        "--quiet",
        "--force",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["report.md", "report.html", "runs.csv"] {
        assert!(
            !out.join(f).exists(),
            "{f} of the earlier study left behind"
        );
    }
    let plots: Vec<String> = std::fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        plots,
        ["mine.png"],
        "the earlier report's figures left behind"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.md")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("plots/mine.png")).unwrap(),
        "mine"
    );
    // A file the user put under a name gyromc is about to write is refused, not overwritten.
    std::fs::remove_file(out.join("plots/mine.png")).unwrap();
    std::fs::write(out.join("report.md"), "my report").unwrap();
    let o = gyromc(&["report", s(&out)]);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("report.md"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).unwrap(),
        "my report"
    );
}

/// A killed run's `.checks.parquet.partial` survived a later successful `--force` run.
#[test]
fn a_killed_runs_temporary_table_is_removed_by_a_later_force_run() {
    let out = tmp("outdir_partial").join("out");
    let o = gyromc(&[
        "run",
        "configs/smoke_checks.toml",
        "--runs",
        "8",
        "--quiet",
        "--out",
        s(&out),
    ]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    assert!(out.join("checks.parquet").exists());
    // What a kill while the tables were written leaves.
    std::fs::write(out.join(".checks.parquet.partial"), "half a table").unwrap();
    let o = run8(&out, &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join(".checks.parquet.partial").exists());
    assert!(!out.join("checks.parquet").exists());
}

/// `--out` an existing file or a dangling symlink said "File exists (os error 17)".
#[cfg(unix)]
#[test]
fn out_a_file_or_a_dangling_link_says_what_is_wrong() {
    let dir = tmp("outdir_file");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a directory").unwrap();
    let o = run8(&file, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("a_file") && e.contains("is a file, not a directory"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
    let link = dir.join("dangling");
    std::os::unix::fs::symlink(dir.join("nowhere"), &link).unwrap();
    let o = run8(&link, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("dangling") && e.contains("link to nothing"),
        "{e}"
    );
    assert!(!dir.join("nowhere").exists());
}

/// A lock path that is a directory said "another gyromc run (pid starting)"; a lock naming a
/// live process that is not gyromc refused for ever with no hint.
#[test]
fn a_lock_that_is_a_directory_or_names_an_unrelated_live_process_says_what_to_do() {
    let out = tmp("outdir_lock").join("out");
    std::fs::create_dir_all(out.join(".gyromc.lock")).unwrap();
    let o = run8(&out, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("is a directory, not gyromc's lock file") && e.contains("remove it"),
        "{e}"
    );
    std::fs::remove_dir(out.join(".gyromc.lock")).unwrap();
    // This test's own pid: alive, and not a gyromc run.
    std::fs::write(
        out.join(".gyromc.lock"),
        format!("{}\n", std::process::id()),
    )
    .unwrap();
    let o = run8(&out, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("another gyromc run")
            && e.contains("if it is not a gyromc run")
            && e.contains(".gyromc.lock and run again"),
        "{e}"
    );
}

#[cfg(unix)]
mod links {
    use super::*;
    use std::os::unix::fs::symlink;

    /// Reproducer: `.stats.parquet.partial`, `.manifest.json.partial`, `.report.md.partial`,
    /// `.runs.csv.partial` and `.gyromc.probe` planted as links to a victim: the victim was
    /// overwritten (or truncated).
    #[test]
    fn planted_temporary_file_links_never_reach_their_victim() {
        let dir = tmp("outdir_links_tmp");
        let out = dir.join("out");
        assert!(run8(&out, &[]).status.success());
        let victim = dir.join("victim");
        std::fs::write(&victim, "precious").unwrap();
        for name in [
            ".stats.parquet.partial",
            ".manifest.json.partial",
            ".report.md.partial",
            ".runs.csv.partial",
            ".gyromc.probe",
            ".gyromc-series.spill",
        ] {
            symlink(&victim, out.join(name)).unwrap();
        }
        let o = run8(&out, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = gyromc(&["report", s(&out), "--format", "csv"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert!(out.join("stats.parquet").is_file() && out.join("runs.csv").is_file());
    }

    /// Reproducer: `shards/shard-0-of-1` a link to a directory holding the user's
    /// `chunk-important.dat`: it was deleted.
    #[test]
    fn a_symlinked_shard_folder_is_refused_and_nothing_is_deleted_through_it() {
        let dir = tmp("outdir_links_shard");
        let out = dir.join("out");
        assert!(run8(&out, &[]).status.success());
        let elsewhere = dir.join("elsewhere");
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::fs::write(elsewhere.join("chunk-important.dat"), "keep").unwrap();
        std::fs::write(
            elsewhere.join("chunk-0000000000-0000000008.bin"),
            "not gyromc's",
        )
        .unwrap();
        std::fs::create_dir_all(out.join("shards")).unwrap();
        symlink(&elsewhere, out.join("shards/shard-0-of-1")).unwrap();
        for extra in [vec![], vec!["--shard", "0/1"], vec!["--resume"]] {
            let o = run8(&out, &extra);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{extra:?}: {e}");
            assert!(e.contains("symbolic link"), "{extra:?}: {e}");
            assert_eq!(
                std::fs::read_dir(&elsewhere).unwrap().count(),
                2,
                "{extra:?}"
            );
        }
        assert_eq!(
            std::fs::read_to_string(elsewhere.join("chunk-important.dat")).unwrap(),
            "keep"
        );
    }

    /// Reproducer: `plots` a link to another directory: the report wrote into its target.
    #[test]
    fn a_symlinked_plots_folder_is_refused_by_report() {
        let dir = tmp("outdir_links_plots");
        let out = dir.join("out");
        assert!(run8(&out, &[]).status.success());
        let elsewhere = dir.join("elsewhere");
        std::fs::create_dir_all(&elsewhere).unwrap();
        symlink(&elsewhere, out.join("plots")).unwrap();
        let o = gyromc(&["report", s(&out)]);
        let e = stderr(&o);
        assert_ne!(o.status.code(), Some(0), "{e}");
        assert!(e.contains("plots") && e.contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    }
}

/// Shards of one study started at the same moment into one new directory: none may take the
/// directory another shard is preparing for someone else's (each writes the marker before
/// anything else), and the merge is the whole run.
#[test]
fn shards_started_at_once_into_a_new_directory_all_run() {
    let dir = tmp("outdir_shards_at_once");
    let whole = dir.join("whole");
    assert!(gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "16",
        "--quiet",
        "--out",
        s(&whole)
    ])
    .status
    .success());
    for trial in 0..4 {
        let out = dir.join(format!("out{trial}"));
        let outs: Vec<std::process::Output> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..4)
                .map(|i| {
                    let out = &out;
                    scope.spawn(move || {
                        let shard = format!("{i}/4");
                        gyromc(&[
                            "run",
                            "configs/smoke.toml",
                            "--runs",
                            "16",
                            "--quiet",
                            "--threads",
                            "1",
                            "--shard",
                            &shard,
                            "--out",
                            s(out),
                        ])
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for o in &outs {
            assert!(o.status.success(), "trial {trial}: {}", stderr(o));
        }
        let o = gyromc(&["merge", s(&out)]);
        assert!(o.status.success(), "trial {trial}: {}", stderr(&o));
        crate::shards::assert_same_tables(&whole, &out);
    }
}

/// Reproducer (first seen with the spill file the series once went through): a write that
/// failed on a full disk left its file behind. A file-size limit (ulimit -f, SIGXFSZ ignored)
/// makes every chunk file's write (188 kB) fail the same way: the run fails naming the file
/// and the disk's error, and leaves no temporary chunk and nothing that looks complete.
#[cfg(target_os = "linux")]
#[test]
fn a_failed_chunk_write_leaves_nothing_that_looks_complete() {
    let out = tmp("outdir_write_fails").join("out");
    let o = std::process::Command::new("sh")
        .args([
            "-c",
            "trap '' XFSZ; ulimit -f 100; exec \"$0\" \"$@\"",
            env!("CARGO_BIN_EXE_gyromc"),
            "run",
            "configs/smoke.toml",
            "--runs",
            "264",
            "--quiet",
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("chunk-") && e.contains("File too large"), "{e}");
    assert!(!out.join("manifest.json").exists(), "looks complete: {e}");
    let shard = out.join("shards/shard-0-of-1");
    let partial: Vec<_> = std::fs::read_dir(&shard)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(partial.is_empty(), "left behind: {partial:?}");
}
