//! Reading shards back: finding every shard of a study, refusing mismatched or incomplete
//! ones, and streaming their chunks in run order into the study's data.

use super::codec::read_chunk_located;
use super::{
    chunk_path, io, read_manifest, resume_command, shard_dir, shards_dir, ShardError,
    ShardManifest, ShardSpec,
};
use crate::analysis::data::{spill_above_bytes, ChunkSeries};
use crate::analysis::{StudyData, StudyDataBuilder};
use crate::output::{self, Computation};
use crate::record::RunRecord;
use crate::study::Study;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

/// [`read_chunk`] for a merge: a damaged chunk is refused naming the file and the command
/// that recomputes it.
fn read_chunk_to_merge(
    out: &Path,
    path: &Path,
    m: &ShardManifest,
    runs: &Range<usize>,
) -> Result<(Vec<RunRecord>, ChunkSeries), ShardError> {
    read_chunk_located(path, m, runs).map_err(|e| match e {
        ShardError::Corrupt { path, detail } => ShardError::Corrupt {
            detail: format!(
                "damaged chunk of runs {}..{} ({detail}); recompute it with `{}`",
                runs.start,
                runs.end,
                resume_command(out, m)
            ),
            path,
        },
        e => e,
    })
}

/// Refuses a shard with missing chunk files, naming them and the command that finishes it.
pub fn check_chunks(out: &Path, m: &ShardManifest) -> Result<(), ShardError> {
    let dir = shard_dir(out, m.spec());
    let chunks = m.chunks();
    let missing: Vec<String> = chunks
        .iter()
        .filter(|c| !chunk_path(&dir, c).exists())
        .map(|c| format!("runs {}..{}", c.start, c.end))
        .collect();
    if !missing.is_empty() {
        let shown = missing
            .iter()
            .take(8)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        let more = if missing.len() > 8 {
            format!(" and {} more", missing.len() - 8)
        } else {
            String::new()
        };
        return Err(ShardError::Refused(format!(
            "shard {}: {} of {} chunks missing ({shown}{more}); finish it with `{}`",
            m.spec(),
            missing.len(),
            chunks.len(),
            resume_command(out, m)
        )));
    }
    Ok(())
}

/// Chunk files read and decoded at once, in parallel, before their records are handed on in
/// run order: a few MB held whatever the number of runs.
const READ_AHEAD_CHUNKS: usize = 16;

/// Hands the records of one shard's chunk files to `take`, a chunk at a time in run order
/// (nothing is held beyond `READ_AHEAD_CHUNKS` chunks), with where the file holds their
/// series; names the missing chunks before reading any. The files of a batch are read and
/// decoded on the thread pool.
pub fn for_each_chunk(
    out: &Path,
    m: &ShardManifest,
    take: &mut dyn FnMut(Vec<RunRecord>, ChunkSeries) -> Result<(), ShardError>,
) -> Result<(), ShardError> {
    use rayon::prelude::*;
    check_chunks(out, m)?;
    let dir = shard_dir(out, m.spec());
    for batch in m.chunks().chunks(READ_AHEAD_CHUNKS) {
        let records: Vec<_> = batch
            .par_iter()
            .map(|c| read_chunk_to_merge(out, &chunk_path(&dir, c), m, c))
            .collect();
        // In order, so a bad chunk stops the reading where it did when read one by one.
        for r in records {
            let (records, chunk) = r?;
            take(records, chunk)?;
        }
    }
    Ok(())
}

/// Every shard found under `out/shards`, checked to be parts of one study with none missing.
pub struct ShardSet {
    pub manifests: Vec<ShardManifest>,
}

impl ShardSet {
    pub fn first(&self) -> &ShardManifest {
        &self.manifests[0]
    }
}

/// Reads the manifests of every shard under `out/shards`: refuses shards of different
/// configs, seeds, versions or N (naming them) and names the shards that are missing.
pub fn find_shards(out: &Path) -> Result<ShardSet, ShardError> {
    let root = shards_dir(out);
    let entries = match std::fs::read_dir(&root) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ShardError::Refused(format!(
                "{}: no shards to merge (run `gyromc run CONFIG --out {} --shard I/N` first)",
                root.display(),
                out.display()
            )))
        }
        Err(e) => return Err(io(&root)(e)),
    };
    let mut found: BTreeMap<(usize, usize), ShardManifest> = BTreeMap::new();
    for entry in entries {
        let p = entry.map_err(io(&root))?.path();
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some(spec) = ShardSpec::from_dir_name(&name) else {
            continue;
        };
        match read_manifest(&p)? {
            Some(m) if m.spec() == spec => {
                found.insert((spec.count, spec.index), m);
            }
            Some(_) => {
                return Err(ShardError::Corrupt {
                    path: p.join("manifest.json"),
                    detail: "manifest of another shard".into(),
                })
            }
            None => {}
        }
    }
    let manifests: Vec<ShardManifest> = found.into_values().collect();
    let Some(first) = manifests.first().cloned() else {
        return Err(ShardError::Refused(format!(
            "{}: no shards to merge",
            root.display()
        )));
    };
    let describe = |m: &ShardManifest| {
        format!(
            "shard {} (study `{}`, config {}, seed {}, gyromc {}{}, {} runs)",
            m.spec(),
            m.study,
            m.config_hash,
            m.seed,
            m.version,
            m.git_commit.as_deref().map_or(String::new(), |c| format!(
                " commit {}",
                &c[..c.len().min(12)]
            )),
            m.runs
        )
    };
    if let Some(other) = manifests.iter().find(|m| !m.same_study(&first)) {
        let what = if other.study != first.study {
            "different studies"
        } else if other.seed != first.seed {
            "different seeds"
        } else if other.config_hash != first.config_hash || other.runs != first.runs {
            "different configs"
        } else if other.version != first.version {
            "different gyromc versions"
        } else if !other.same_build(&first) {
            "different gyromc builds (git commits)"
        } else if other.shard_count != first.shard_count {
            "different shard counts N"
        } else {
            "different chunk sizes"
        };
        return Err(ShardError::Refused(format!(
            "{}: refusing to merge shards of {what}: {} and {}; remove the shards that do not belong",
            root.display(),
            describe(&first),
            describe(other)
        )));
    }
    let n = first.shard_count;
    let have: Vec<usize> = manifests.iter().map(|m| m.shard_index).collect();
    let missing: Vec<String> = (0..n)
        .filter(|i| !have.contains(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        let shown = missing
            .iter()
            .take(16)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        let more = if missing.len() > 16 {
            format!(" and {} more", missing.len() - 16)
        } else {
            String::new()
        };
        return Err(ShardError::Refused(format!(
            "{}: {} of {n} shards missing: {shown}{more} (run each with `{}`, I the shard's number)",
            root.display(),
            missing.len(),
            output::shell::command(&[
                output::shell::gyromc_binary(),
                "run".into(),
                first.config_file.clone(),
                "--out".into(),
                out.display().to_string(),
                "--shard".into(),
                format!("I/{n}"),
            ])
        )));
    }
    Ok(ShardSet { manifests })
}

/// A study's runs from the chunk files of `manifests` (shards in run order), streamed into
/// [`StudyData`]: one chunk of records in memory at a time. The series are held in memory when
/// they fit in the in-memory limit divided by `stores` (how many such stores are held at
/// once: a sweep's cells), else read from the chunk files a window of output times at a time
/// (so they are on disk once, and the chunk files must stay until the tables are written).
/// The set is checked complete first. `each_chunk` sees
/// every chunk's records first (e.g. to write the per-run series). Also returns how the runs
/// were computed: the most threads a shard used, the shards' computing time summed, and the
/// time this reading took.
pub fn study_data(
    study: &Study,
    out: &Path,
    manifests: &[ShardManifest],
    stores: usize,
    each_chunk: &mut dyn FnMut(&[RunRecord]) -> Result<(), ShardError>,
) -> Result<(StudyData, Computation), ShardError> {
    let started = std::time::Instant::now();
    for m in manifests {
        check_chunks(out, m)?;
    }
    let runs: usize = manifests.iter().map(|m| m.run_end - m.run_start).sum();
    let in_memory =
        runs as f64 * study.series_bytes_per_run() <= (spill_above_bytes() / stores.max(1)) as f64;
    let mut data = StudyDataBuilder::new(&study.view(), None);
    if !in_memory {
        data = data.series_in_chunk_files();
    }
    for m in manifests {
        for_each_chunk(out, m, &mut |block, chunk| {
            each_chunk(&block)?;
            let path = chunk.path.clone();
            data.push_chunk(block, chunk).map_err(io(&path))
        })?;
    }
    let data = data.finish().map_err(io(out))?;
    let computed = Computation {
        threads: manifests.iter().map(|m| m.threads).max().unwrap_or(1),
        wall_s: manifests.iter().map(|m| m.wall_time_s).sum(),
        read_s: started.elapsed().as_secs_f64(),
    };
    Ok((data, computed))
}
