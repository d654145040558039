//! Whether the machine can hold a run before it starts: memory (`/proc/meminfo`) for the
//! per-run rows a study or a sweep's cells keep, and free disk under `--out` for the chunk
//! files and tables (`output::space`). A run that would not fit is refused with both figures
//! and what needs less (exit 2), before anything is computed or written.

use super::error::CommandError;
use crate::output;
use crate::shard::{self, ShardSpec};
use crate::study::Study;
use crate::sweep;
use std::path::Path;

/// Bytes the kernel reports as available (MemAvailable of /proc/meminfo), when known.
fn memory_available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Memory a study or a sweep's cells need: the cells share one bounded working set (their
/// stores split the in-memory limit) and hold every run's row.
pub fn memory_need_bytes(studies: &[&Study]) -> f64 {
    let working = studies
        .iter()
        .map(|s| s.memory_working_bytes())
        .fold(0.0, f64::max);
    working + studies.iter().map(|s| s.memory_rows_bytes()).sum::<f64>()
}

/// Refuses a study (or a sweep's cells, whose per-run rows are held together until the
/// sweep's tables are written) that would not fit in memory ([`Study::memory_estimate_bytes`]).
pub fn check_memory(studies: &[&Study]) -> Result<(), CommandError> {
    let need = memory_need_bytes(studies);
    if let Some(avail) = memory_available_bytes() {
        if need > 0.8 * avail {
            let s = studies[0];
            let per_run = need / studies.iter().map(|s| s.runs).sum::<usize>() as f64;
            let fit = (0.8 * avail / per_run / studies.len() as f64).floor();
            return Err(CommandError::BadInput(format!(
                "{}: `study.runs` = {} needs about {:.1} GB of memory, more than the {:.1} GB available; at most about {fit} runs{} fit (or run it as shards, --shard I/N, on machines with more memory)",
                s.source.display(),
                s.runs,
                need / 1e9,
                avail / 1e9,
                if studies.len() > 1 { " per cell" } else { "" }
            )));
        }
    }
    Ok(())
}

/// Refuses to start (exit 2) when the filesystem under `out` has less free space than the
/// runs of `spec` of `studies` (a study, or a sweep's cells) take while they run
/// ([`Study::disk_estimate_bytes`]: chunk files, and with `tables` the tables beside them),
/// less what an earlier run of them already left there (a resumed run keeps it; a fresh one
/// removes it first).
pub fn check_disk_for_run(
    studies: &[&Study],
    out: &Path,
    spec: ShardSpec,
    tables: bool,
) -> Result<(), CommandError> {
    let mut need = 0.0;
    let mut runs = 0;
    for (k, s) in studies.iter().enumerate() {
        let shard_runs = spec.range(s.runs).len();
        runs += shard_runs;
        need += shard_runs as f64 * s.chunk_bytes_per_run();
        if tables {
            need += s.tables_bytes_estimate();
        }
        let dir = if studies.len() > 1 {
            sweep::cell_dir(out, k)
        } else {
            out.to_path_buf()
        };
        need -= output::space::bytes_under(&shard::shard_dir(&dir, spec)) as f64;
    }
    let doing = format!("`gyromc run` of {}", super::plural(runs, "run"));
    output::space::check_free(
        out,
        need,
        &doing,
        "free some space, choose an --out on a larger filesystem, run fewer runs (--runs), take the per-time statistics at a coarser interval (study.stats_interval_s, a whole multiple of output_interval_s; the per-run quantities keep every output time), or run it as shards (--shard I/N) on machines with their own disks",
    )
    .map_err(CommandError::BadInput)
}

/// Refuses a merge (exit 2) when the filesystem under `out` cannot take the tables of
/// `studies` (the chunk files are already there; the tables read the series from them).
pub fn check_disk_for_merge(studies: &[&Study], out: &Path) -> Result<(), CommandError> {
    let need = studies.iter().map(|s| s.tables_bytes_estimate()).sum();
    output::space::check_free(
        out,
        need,
        "`gyromc merge`",
        "free space beside the shards (their chunk files stay until the tables are written)",
    )
    .map_err(CommandError::BadInput)
}
