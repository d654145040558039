//! Throughput benchmark: wall time, runs/s and run-steps/s of a study on given thread counts,
//! the process's peak memory, and the accuracy of the study's step (the largest per-run
//! difference of each metric's final value against the same runs at a 10× smaller step).
//! Used by `gyromc bench` and `cargo bench` (benches/throughput.rs, which also runs the NumPy
//! peer in benches/peers/ side by side when Python with NumPy is available).

use crate::record::RunRecord;
use crate::runner::run_study;
use crate::study::{parse_study, Overrides, Study};

#[derive(Debug, Clone, Copy)]
pub struct BenchResult {
    pub threads: usize,
    pub runs: usize,
    pub wall_s: f64,
    pub runs_per_s: f64,
    pub steps_per_s: f64,
    /// CPU time of the process over the measurement (all threads, s; NaN if unknown), and
    /// run-steps per CPU-second per thread: on a machine shared with other work this is
    /// what the kernel does when it has a core, where wall time also counts waiting for one.
    pub cpu_s: f64,
    pub steps_per_cpu_s_per_thread: f64,
    /// The process's peak resident set (VmHWM) after the measurement, KiB (0 if unknown).
    /// It is the peak of the whole process so far, so it never falls between measurements.
    pub peak_rss_kib: u64,
}

/// The process's peak resident set size (VmHWM of /proc/self/status), KiB; 0 if unavailable.
pub fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

/// CPU time (user + system) of this process so far, s, from /proc/self/stat (clock ticks of
/// 1/100 s); NaN where unavailable.
pub fn process_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the command name (which is in parentheses and may hold spaces).
            let rest = &s[s.rfind(')')? + 2..];
            let f: Vec<&str> = rest.split_whitespace().collect();
            let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
            Some(ticks / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// Measurements per thread count of which [`bench_study`] keeps the fastest: on a machine
/// shared with other work a single measurement scatters by ±10 % and more (other processes
/// take the core for a while), and the fastest of a few is the one least disturbed.
pub const BENCH_REPEATS: usize = 3;

/// Runs the first `runs` runs of `study` [`BENCH_REPEATS`] times per thread count (after one
/// warm-up run) and keeps the fastest measurement of each.
pub fn bench_study(
    study: &Study,
    runs: usize,
    thread_counts: &[usize],
) -> Result<Vec<BenchResult>, rayon::ThreadPoolBuildError> {
    let runs = runs.min(study.runs).max(1);
    run_study(study, 0..1, 1, &|| {})?;
    let steps_per_run = study.system.steps_per_run(&study.grid) as f64;
    thread_counts
        .iter()
        .map(|&threads| {
            let mut best: Option<BenchResult> = None;
            for _ in 0..BENCH_REPEATS {
                let cpu0 = process_cpu_s();
                let r = run_study(study, 0..runs, threads, &|| {})?;
                let cpu_s = process_cpu_s() - cpu0;
                let m = BenchResult {
                    cpu_s,
                    steps_per_cpu_s_per_thread: runs as f64 * steps_per_run / cpu_s,
                    threads: r.threads,
                    runs,
                    wall_s: r.wall_s,
                    runs_per_s: runs as f64 / r.wall_s,
                    steps_per_s: runs as f64 * steps_per_run / r.wall_s,
                    peak_rss_kib: peak_rss_kib(),
                };
                if best.is_none_or(|b| m.wall_s < b.wall_s) {
                    best = Some(m);
                }
            }
            Ok(best.expect("at least one measurement"))
        })
        .collect()
}

/// Accuracy of a study's step: for each per-time metric, the largest |difference| over runs of
/// its final value between the study's step and a 10× smaller one (same runs, same draws).
#[derive(Debug, Clone)]
pub struct Accuracy {
    pub runs: usize,
    pub fine_step_s: f64,
    /// (metric name, unit, largest |final(h) − final(h/10)|) per metric.
    pub final_diff: Vec<(String, String, f64)>,
    /// Runs that failed at one step and not the other.
    pub mismatched_failures: usize,
}

/// The study re-read from its file with `study.step_s` divided by `factor` (same seed, runs).
pub fn with_finer_step(study: &Study, factor: f64) -> Result<Study, String> {
    let text = std::fs::read_to_string(&study.source).map_err(|e| e.to_string())?;
    let mut table: toml::Table = text.parse().map_err(|e| format!("{e}"))?;
    let s = table
        .get_mut("study")
        .and_then(|v| v.as_table_mut())
        .ok_or("no [study] section")?;
    s.insert(
        "step_s".into(),
        toml::Value::Float(study.grid.step_s / factor),
    );
    let text = toml::to_string(&table).map_err(|e| e.to_string())?;
    parse_study(
        &text,
        &study.source,
        &Overrides {
            runs: Some(study.runs),
            seed: Some(study.seed),
        },
    )
    .map_err(|e| e.to_string())
}

fn finals(records: &[RunRecord]) -> Vec<Option<Vec<f64>>> {
    records
        .iter()
        .map(|r| {
            r.outcome.as_ref().ok().map(|s| {
                s.metrics
                    .iter()
                    .map(|m| m.last().copied().unwrap_or(f64::NAN))
                    .collect()
            })
        })
        .collect()
}

/// Runs the first `runs` runs at the study's step and at a 10× smaller one on `threads`
/// threads and compares the metrics' final values run by run.
pub fn accuracy(study: &Study, runs: usize, threads: usize) -> Result<Accuracy, String> {
    let fine = with_finer_step(study, 10.0)?;
    let runs = runs.min(study.runs).max(1);
    let a = run_study(study, 0..runs, threads, &|| {}).map_err(|e| e.to_string())?;
    let b = run_study(&fine, 0..runs, threads, &|| {}).map_err(|e| e.to_string())?;
    let (fa, fb) = (finals(&a.records), finals(&b.records));
    let ids = study.system.metrics();
    let mut diff = vec![0.0_f64; ids.len()];
    let mut mismatched = 0;
    for (x, y) in fa.iter().zip(&fb) {
        match (x, y) {
            (Some(x), Some(y)) => {
                for (k, (p, q)) in x.iter().zip(y).enumerate() {
                    let d = (p - q).abs();
                    // Angle errors are wrapped: compare modulo 360°.
                    let d = if matches!(ids[k].unit, crate::record::Unit::Deg) {
                        d.min((360.0 - d).abs())
                    } else {
                        d
                    };
                    if d.is_nan() || d > diff[k] {
                        diff[k] = d;
                    }
                }
            }
            (None, None) => {}
            _ => mismatched += 1,
        }
    }
    Ok(Accuracy {
        runs,
        fine_step_s: fine.grid.step_s,
        final_diff: ids
            .iter()
            .zip(diff)
            .map(|(m, d)| (m.name.clone(), m.unit.symbol().to_string(), d))
            .collect(),
        mismatched_failures: mismatched,
    })
}

/// A Markdown table of results.
pub fn format_results(study: &Study, results: &[BenchResult]) -> String {
    let mut s = format!(
        "study `{}`: {} steps of {} s per run ({} h); each row the fastest of {} measurements\n\n| threads | runs | wall (s) | runs/s | run-steps/s | CPU (s) | run-steps per CPU-s | peak RSS (MiB) |\n|---|---|---|---|---|---|---|---|\n",
        study.name,
        study.total_steps(),
        study.grid.step_s,
        study.grid.duration_s / 3600.0,
        BENCH_REPEATS
    );
    for r in results {
        s += &format!(
            "| {} | {} | {:.2} | {:.1} | {:.3e} | {:.2} | {:.3e} | {:.1} |\n",
            r.threads,
            r.runs,
            r.wall_s,
            r.runs_per_s,
            r.steps_per_s,
            r.cpu_s,
            r.steps_per_cpu_s_per_thread,
            r.peak_rss_kib as f64 / 1024.0
        );
    }
    if let (Some(a), Some(b)) = (
        results.iter().find(|r| r.threads == 1),
        results.iter().find(|r| r.threads == 2),
    ) {
        s += &format!("\n1 → 2 threads: {:.2}×\n", b.steps_per_s / a.steps_per_s);
    }
    s
}

/// The accuracy check in words and a table.
pub fn format_accuracy(study: &Study, a: &Accuracy) -> String {
    let mut s = format!(
        "\naccuracy of step {} s (first {} runs against step {} s): largest per-run |Δ final value|\n\n| metric | max abs diff |\n|---|---|\n",
        study.grid.step_s, a.runs, a.fine_step_s
    );
    for (name, unit, d) in &a.final_diff {
        s += &format!("| {name} | {d:.3e} {unit} |\n");
    }
    if a.mismatched_failures > 0 {
        s += &format!(
            "\n{} runs failed at one step and not at the other\n",
            a.mismatched_failures
        );
    }
    s
}

/// Per-run accuracy the time-to-accuracy line asks for: 1e-3° of heading, 1e-3 nmi of position.
const TARGET_DEG: f64 = 1e-3;
const TARGET_NMI: f64 = 1e-3;

/// Time to a converged answer: the fastest measured wall time of the bench's runs on the most
/// threads, with the accuracy the step reached (largest per-run |Δ| of the final heading and
/// position errors against step/10, same noise paths). When the step misses 1e-3° or 1e-3 nmi,
/// the step that would meet it and the time it would take, extrapolated at RK4's fourth order.
pub fn format_time_to_accuracy(study: &Study, results: &[BenchResult], a: &Accuracy) -> String {
    let Some(r) = results.iter().max_by_key(|r| r.threads) else {
        return String::new();
    };
    let worst = |unit: &str| {
        a.final_diff
            .iter()
            .filter(|(_, u, _)| u == unit)
            .map(|(_, _, d)| *d)
            .fold(0.0_f64, f64::max)
    };
    if !a
        .final_diff
        .iter()
        .any(|(_, u, _)| u == "deg" || u == "nmi")
    {
        return String::new();
    }
    let (deg, nmi) = (worst("deg"), worst("nmi"));
    // How much smaller a step each target needs (1 when met), at order 4.
    let shrink = |err: f64, target: f64| (err / target).powf(0.25).max(1.0);
    let factor = shrink(deg, TARGET_DEG).max(shrink(nmi, TARGET_NMI));
    let mut s = format!(
        "
time to accuracy: {} runs on {} threads in {:.2} s at step {} s, per-run error {:.1e} deg and {:.1e} nmi (final values against step {} s)",
        r.runs, r.threads, r.wall_s, study.grid.step_s, deg, nmi, a.fine_step_s
    );
    if factor > 1.0 {
        s += &format!(
            "; to reach {TARGET_DEG:e} deg and {TARGET_NMI:e} nmi: step ≈ {:.3} s, ≈ {:.1} s (extrapolated at order 4)\n",
            study.grid.step_s / factor,
            r.wall_s * factor
        );
    } else {
        s += &format!(": within {TARGET_DEG:e} deg and {TARGET_NMI:e} nmi\n");
    }
    s
}

/// Wall time of each phase of a whole run through the path `gyromc run` takes: simulate into
/// chunk files, read them back into the runs' rows and series store, compute every table,
/// write the Parquet files (into a temporary directory, removed afterwards).
pub fn phases(study: &Study, threads: usize) -> Result<crate::output::manifest::Phases, String> {
    use crate::output::write_study;
    use crate::shard::{self, ShardSpec};
    let dir = std::env::temp_dir().join(format!("gyromc-bench-phases-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let result = (|| {
        // A fresh folder of the process's own, as `run` prepares `--out` before the shards.
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let stop = std::sync::atomic::AtomicBool::new(false);
        let spec = ShardSpec::WHOLE;
        shard::run_shard(study, &dir, spec, threads, false, false, &stop, &|| {})
            .map_err(|e| e.to_string())?;
        let manifest = shard::finished_manifest(&dir, spec).map_err(|e| e.to_string())?;
        let (data, computed) = shard::study_data(study, &dir, &[manifest], 1, &mut |_| Ok(()))
            .map_err(|e| e.to_string())?;
        let written = write_study(&dir, study, &data, computed, None).map_err(|e| e.to_string())?;
        written
            .manifest
            .phases_s
            .ok_or_else(|| "no phases".to_string())
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Whole runs [`phases_median`] takes the median of.
pub const PHASE_REPEATS: usize = 3;

/// Each phase's median over [`PHASE_REPEATS`] whole runs ([`phases`]): one run on a shared
/// machine scatters by ±10 % in any phase.
pub fn phases_median(
    study: &Study,
    threads: usize,
) -> Result<crate::output::manifest::Phases, String> {
    let runs = (0..PHASE_REPEATS)
        .map(|_| phases(study, threads))
        .collect::<Result<Vec<_>, _>>()?;
    let median = |f: fn(&crate::output::manifest::Phases) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok(crate::output::manifest::Phases {
        simulate_s: median(|p| p.simulate_s),
        read_chunks_s: median(|p| p.read_chunks_s),
        statistics_s: median(|p| p.statistics_s),
        write_s: median(|p| p.write_s),
    })
}

/// The phases (each the median of [`PHASE_REPEATS`] runs) as a Markdown table with each one's
/// share of their sum, and the share of statistics and writing together.
pub fn format_phases(study: &Study, threads: usize, p: &crate::output::manifest::Phases) -> String {
    let total = p.simulate_s + p.read_chunks_s + p.statistics_s + p.write_s;
    let mut out = format!(
        "\nphases of a whole run of {} runs on {threads} threads (as `gyromc run`; each the median of {PHASE_REPEATS} runs): {total:.2} s\n\n| phase | s | share |\n|---|---|---|\n",
        study.runs
    );
    for (name, s) in [
        (
            "simulate (sampling, integration, chunk files)",
            p.simulate_s,
        ),
        ("read chunks back (rows, series store)", p.read_chunks_s),
        ("statistics (every table)", p.statistics_s),
        ("write (Parquet, manifest)", p.write_s),
    ] {
        out.push_str(&format!(
            "| {name} | {s:.3} | {:.1} % |\n",
            100.0 * s / total
        ));
    }
    out.push_str(&format!(
        "| statistics + write | {:.3} | {:.1} % |\n",
        p.statistics_s + p.write_s,
        100.0 * (p.statistics_s + p.write_s) / total
    ));
    out
}

/// The kernel's floating-point operations per run-step, counted by stepping the study's first
/// run on a counting number type (`simd::flop_count`); None for a system whose kernel is not
/// written over it (the gyro-theodolite; for Ishlinsky's study the count is its compass + DR
/// part, not the navigator's own integrator).
pub fn kernel_flops(study: &Study) -> Option<Result<KernelFlops, String>> {
    let mut drawn = vec![f64::NAN; study.params.len()];
    let mut sampler =
        crate::sampling::Sampler::with_plan(study.seed, 0, &mut drawn, &study.sampling);
    let count = study.system.count_flops(&study.grid, &mut sampler)?;
    Some(
        count
            .map(|c| KernelFlops {
                per_step: c.counts.per(study.total_steps() as f64),
                scope: c.scope,
            })
            .map_err(|e| e.to_string()),
    )
}

/// [`kernel_flops`]'s count per run-step and what it covers.
#[derive(Debug, Clone, Copy)]
pub struct KernelFlops {
    pub per_step: crate::simd::flop_count::FlopRates,
    pub scope: &'static str,
}

/// One core's FP64 peak, GFLOP/s, and how it was made up: f64 lanes of the widest vector unit
/// the CPU has × 2 FMA units (assumed: the CPU does not say) × 2 flops per FMA × the clock
/// /proc/cpuinfo reports. None where the clock is not known.
pub fn fp64_peak_per_core() -> Option<(f64, String)> {
    let mhz: f64 = std::fs::read_to_string("/proc/cpuinfo")
        .ok()?
        .lines()
        .find(|l| l.starts_with("cpu MHz"))?
        .split(':')
        .nth(1)?
        .trim()
        .parse()
        .ok()?;
    // The kernel path's vector width (a forced GYROMC_KERNEL counts: it is what runs).
    let (lanes, unit) = match crate::simd::dispatch::kernel_path() {
        crate::simd::KernelPath::Avx512 => (8.0, "AVX-512"),
        crate::simd::KernelPath::Avx2 => (4.0, "AVX2"),
        crate::simd::KernelPath::Portable if cfg!(target_arch = "x86_64") => (2.0, "SSE2"),
        crate::simd::KernelPath::Portable => (2.0, "128-bit"),
    };
    let ghz = mhz / 1000.0;
    Some((
        lanes * 2.0 * 2.0 * ghz,
        format!("{lanes} f64 lanes ({unit}) × 2 FMA units × 2 flops × {ghz:.2} GHz"),
    ))
}

/// The counted operations and the 1-thread rate they give, as a fraction of one core's peak.
pub fn format_flops(k: &KernelFlops, results: &[BenchResult]) -> String {
    let r = &k.per_step;
    let mut s = format!(
        "\nkernel arithmetic per run-step, counted by stepping one run on a counting number type \
         ({}; at the source level, so it includes what the compiler drops or takes out of the \
         loop, about 7 % on the linear study): {:.0} flops ({:.0} add/sub, {:.0} mul, {:.0} FMA counted as 2, \
         {:.1} div, {:.1} sqrt; {:.2} libm calls)\n",
        k.scope, r.flops, r.add_sub, r.mul, r.fma, r.div, r.sqrt, r.libm_calls
    );
    if let (Some(one), Some((peak, how))) = (
        results.iter().find(|b| b.threads == 1),
        fp64_peak_per_core(),
    ) {
        let gflops = r.flops * one.steps_per_cpu_s_per_thread / 1e9;
        s += &format!(
            "on 1 thread: {gflops:.1} GFLOP/s per CPU-second, {:.0} % of one core's FP64 peak of {peak:.0} GFLOP/s ({how})\n",
            100.0 * gflops / peak
        );
    }
    s
}
