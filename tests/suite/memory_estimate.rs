//! `gyromc check`'s memory estimate (`Study::memory_estimate_bytes`, which `run` refuses a
//! study by) against the peak RSS the kernel reports for the real `run` process, at two run
//! counts ten times apart: the estimate must hold the measurement within a stated margin, and
//! what grows with the runs must be what the estimate says grows (a phase that came to hold a
//! copy of every run's values again would fail here).

use crate::common::{short_marine_study, tmp};
use std::process::{Command, Stdio};

/// Peak resident set size (bytes) of `gyromc ARGS` and whether it succeeded: the largest
/// `VmHWM` (the process's own high-water mark) read from /proc every 20 ms until it exits.
/// Not `wait4`'s ru_maxrss: Linux keeps in it the memory of the address space before `exec`,
/// which for a child spawned with vfork is this whole test process's.
fn peak_rss_bytes(args: &[&str]) -> (f64, bool) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0.0f64;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status) {
            if let Some(kb) = text
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
            {
                peak_kb = peak_kb.max(kb);
            }
        }
        if let Some(exit) = child.try_wait().unwrap() {
            return (peak_kb * 1024.0, exit.success());
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// `gyromc check`'s "needs about X MB of memory" in bytes.
fn estimate_bytes(config: &str, runs: usize) -> f64 {
    let o = Command::new(env!("CARGO_BIN_EXE_gyromc"))
        .args(["check", config, "--runs", &runs.to_string()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let mb: f64 = text
        .split("needs about ")
        .nth(1)
        .and_then(|s| s.split(" MB of memory").next())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no memory estimate in: {text}"));
    mb * 1e6
}

#[test]
fn peak_rss_of_a_run_is_within_the_memory_estimate_and_grows_as_it_says() {
    let dir = tmp("memory_estimate");
    let config = dir.join("study.toml");
    std::fs::write(&config, short_marine_study("memory_estimate", 1, 5)).unwrap();
    let config = config.to_str().unwrap();
    let mut measured = Vec::new();
    for runs in [4_000usize, 40_000] {
        let out = dir.join(format!("out{runs}"));
        let (rss, ok) = peak_rss_bytes(&[
            "run",
            config,
            "--runs",
            &runs.to_string(),
            "--threads",
            "2",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "run of {runs} runs");
        assert!(rss > 0.0, "no VmHWM read for the run of {runs} runs");
        let estimate = estimate_bytes(config, runs);
        // The estimate's base (40 MB) and per-run terms were fitted to the tolerance study;
        // a process is allowed 30 % beyond it (allocator slack, thread stacks).
        assert!(
            rss <= 1.3 * estimate,
            "{runs} runs: peak RSS {:.1} MB, estimate {:.1} MB",
            rss / 1e6,
            estimate / 1e6
        );
        measured.push((rss, estimate));
    }
    let grown = measured[1].0 - measured[0].0;
    let estimated = measured[1].1 - measured[0].1;
    assert!(
        grown <= 1.5 * estimated + 10e6,
        "RSS grew {:.1} MB from 4 000 to 40 000 runs; the estimate grows {:.1} MB",
        grown / 1e6,
        estimated / 1e6
    );
}
