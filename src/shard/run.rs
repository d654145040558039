//! Running a shard: its chunks on the thread pool, each finished chunk to its file, resume
//! from the valid files, a stop at a chunk boundary.

use super::codec::read_chunk;
use super::manifest::write_manifest;
use super::{
    chunk_path, encode_chunk, io, is_chunk_name, read_manifest, ShardError, ShardManifest,
    ShardSpec,
};
use crate::analysis::data::RunCondenser;
use crate::output;
use crate::record::RunRecord;
use crate::runner;
use crate::study::Study;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// What a shard's session did.
#[derive(Debug, Clone)]
pub struct ShardRun {
    pub spec: ShardSpec,
    pub range: Range<usize>,
    pub chunks: usize,
    /// Chunks whose files a `--resume` kept.
    pub reused: usize,
    /// Chunks run and written by this process (not reused from an earlier one).
    pub ran: usize,
    /// Stopped by a signal at a chunk boundary before every chunk was done.
    pub stopped: bool,
    pub threads: usize,
    pub wall_s: f64,
}

impl ShardRun {
    pub fn complete(&self) -> bool {
        self.reused + self.ran == self.chunks
    }
}

/// Whether the shard `old` (its folder `dir`) holds chunks `--resume` may continue as
/// `manifest`'s: Ok(true) for a top-up (`top_up`, fewer runs before), Ok(false) for the same
/// study, an error naming why not.
fn resumable(
    study: &Study,
    old: &ShardManifest,
    manifest: &ShardManifest,
    dir: &Path,
    top_up: bool,
) -> Result<bool, ShardError> {
    let topped_up = top_up && old.runs != manifest.runs;
    let same = match topped_up {
        true => super::top_up::continues(study, old, manifest, dir)?,
        false => old.same_study(manifest),
    };
    if !same || old.shard_index != manifest.shard_index {
        return Err(ShardError::Refused(format!(
            "{}: holds chunks of another study or build (config {}, seed {}, gyromc {} commit {}, shard {}); rerun without --resume to replace them",
            dir.display(),
            old.config_hash,
            old.seed,
            old.version,
            old.git_commit.as_deref().unwrap_or("unknown"),
            old.spec()
        )));
    }
    Ok(topped_up)
}

/// The refusals of a `--resume` of shard `spec` into `out` ([`run_shard`]'s), made before
/// the directory is prepared, so that a refused resume or top-up leaves the earlier run's
/// tables and manifest where they are. Nothing to check when the shard has no chunks yet.
pub fn check_resume(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    top_up: bool,
) -> Result<(), ShardError> {
    let dir = super::shard_dir(out, spec);
    match read_manifest(&dir).ok().flatten() {
        Some(old) => {
            resumable(study, &old, &ShardManifest::new(study, spec), &dir, top_up).map(drop)
        }
        None => Ok(()),
    }
}

/// Runs shard `spec` of `study` into `out/shards/shard-I-of-N/`: with `resume`, keeps every
/// chunk whose file is valid and runs the others; without, starts the shard afresh. With
/// `top_up` (`--runs` given) a resume may also continue a shard of fewer runs of the same
/// study (`shard::top_up`). Stops at a chunk boundary when `stop` is set (a signal). Locks
/// the shard's folder while it runs. `on_run_done` is called once per run done (kept chunks
/// included).
#[allow(clippy::too_many_arguments)] // each a separate setting of the one call that runs a shard
pub fn run_shard(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    threads: usize,
    resume: bool,
    top_up: bool,
    stop: &AtomicBool,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<ShardRun, ShardError> {
    // Real folders of gyromc's own: a link planted as `shards` or `shard-I-of-N` is refused,
    // so no chunk is written or removed through it.
    let dir = output::safe::real_dirs_under(out, &["shards", spec.dir_name().as_str()])
        .map_err(|e| ShardError::Refused(e.to_string()))?;
    let _lock = output::write::DirLock::acquire(&dir).map_err(|e| match e {
        output::write::LockError::Output(e) => ShardError::Output(e),
        _ => ShardError::Refused(e.to_string()),
    })?;
    let mut manifest = ShardManifest::new(study, spec);
    let old = read_manifest(&dir).ok().flatten();
    let mut keep = vec![false; manifest.chunks().len()];
    let mut earlier_wall = 0.0;
    let mut kept_failed = 0;
    match old {
        Some(old) if resume => {
            let topped_up = resumable(study, &old, &manifest, &dir, top_up)?;
            earlier_wall = old.wall_time_s;
            for (k, c) in manifest.chunks().iter().enumerate() {
                let path = chunk_path(&dir, c);
                let records = match topped_up {
                    true => super::top_up::keep_chunk(&path, &old, &manifest, c),
                    false => read_chunk(&path, &manifest, c).ok(),
                };
                if let Some(records) = records {
                    keep[k] = true;
                    kept_failed += records.iter().filter(|r| r.outcome.is_err()).count();
                }
            }
        }
        _ => {}
    }
    // Remove everything of this shard that is not kept (old chunks, leftovers of a kill).
    let kept_names: Vec<PathBuf> = manifest
        .chunks()
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(c, _)| chunk_path(&dir, c))
        .collect();
    for entry in std::fs::read_dir(&dir).map_err(io(&dir))? {
        let p = entry.map_err(io(&dir))?.path();
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if is_chunk_name(&name) && !kept_names.contains(&p) {
            output::safe::remove_name(&p).map_err(io(&p))?;
        }
    }
    write_manifest(&dir, &manifest)?;

    let all = manifest.chunks();
    let todo: Vec<Range<usize>> = all
        .iter()
        .zip(&keep)
        .filter(|(_, k)| !**k)
        .map(|(c, _)| c.clone())
        .collect();
    for (c, _) in all.iter().zip(&keep).filter(|(_, k)| **k) {
        (0..c.len()).for_each(|_| on_run_done());
    }
    let failed = Mutex::new(None::<ShardError>);
    let runs_failed = AtomicUsize::new(kept_failed);
    // Each run's per-run quantities are computed here, from its series at every output time,
    // and only the series the per-time tables read are kept (`study.stats_interval_s`).
    let condenser = RunCondenser::new(&study.view());
    let write_chunk = |c: Range<usize>, records: Vec<RunRecord>| {
        let f = records.iter().filter(|r| r.outcome.is_err()).count();
        runs_failed.fetch_add(f, Ordering::SeqCst);
        let records: Vec<RunRecord> = records.into_iter().map(|r| condenser.condense(r)).collect();
        let bytes = encode_chunk(&manifest.config_hash, manifest.seed, &c, &records);
        if let Err(e) = output::write::write_bytes_unsynced(&chunk_path(&dir, &c), &bytes) {
            failed.lock().unwrap().get_or_insert(e.into());
            return false;
        }
        true
    };
    let ran = runner::run_chunk_list(study, &todo, threads, stop, &write_chunk, on_run_done)
        .map_err(|e| ShardError::Threads(format!("cannot start {threads} threads: {e}")))?;
    if let Some(e) = failed.into_inner().unwrap() {
        return Err(e);
    }
    let reused = keep.iter().filter(|k| **k).count();
    let done: Vec<[usize; 2]> = all
        .iter()
        .filter(|c| chunk_path(&dir, c).exists())
        .map(|c| [c.start, c.end])
        .collect();
    manifest.complete = done.len() == all.len();
    manifest.chunks_done = done;
    manifest.threads = ran.threads;
    manifest.wall_time_s = earlier_wall + ran.wall_s;
    if manifest.complete {
        manifest.runs_failed = Some(runs_failed.into_inner());
    }
    write_manifest(&dir, &manifest)?;
    Ok(ShardRun {
        spec,
        range: manifest.run_start..manifest.run_end,
        chunks: all.len(),
        reused,
        ran: ran.done,
        stopped: ran.stopped,
        threads: ran.threads,
        wall_s: ran.wall_s,
    })
}
