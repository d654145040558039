//! A shard's manifest (`shard-I-of-N/manifest.json`): what the shard is, whether it is
//! complete, its checksum; read, written, and the command that finishes the shard.

use super::{io, shard_dir, ShardError, ShardSpec};
use crate::analysis::data::chunk_runs_for;
use crate::output;
use crate::runner;
use crate::study::Study;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::Path;

/// `DIR/shards/shard-I-of-N/manifest.json`: what the shard is (config hash, seed, version,
/// N, I, run range, chunk size) and, once finished, that it is complete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    pub tool: String,
    pub version: String,
    pub git_commit: Option<String>,
    pub study: String,
    /// The config file as given to `gyromc run`, made absolute (merge loads it from here).
    pub config_file: String,
    pub config_hash: String,
    pub seed: u64,
    /// The study's runs (all shards together).
    pub runs: usize,
    pub shard_index: usize,
    pub shard_count: usize,
    pub run_start: usize,
    pub run_end: usize,
    pub chunk_runs: usize,
    /// True once every chunk of the shard has its file.
    pub complete: bool,
    /// Chunks with a file, as [start, end) pairs (filled in when the shard finishes or stops).
    pub chunks_done: Vec<[usize; 2]>,
    pub runs_failed: Option<usize>,
    pub threads: usize,
    /// Computing time of the sessions that ran this shard's chunks, summed.
    pub wall_time_s: f64,
    /// `crc32:<8 hex digits>` of the manifest's values ([`ShardManifest::checksum_of`]).
    #[serde(default)]
    pub checksum: String,
}

impl ShardManifest {
    pub fn new(study: &Study, spec: ShardSpec) -> ShardManifest {
        let range = spec.range(study.runs);
        let config_file = std::path::absolute(&study.source)
            .unwrap_or_else(|_| study.source.clone())
            .display()
            .to_string();
        ShardManifest {
            tool: "gyromc".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            git_commit: output::GIT_COMMIT.map(String::from),
            study: study.name.clone(),
            config_file,
            config_hash: output::config_hash(study),
            seed: study.seed,
            runs: study.runs,
            shard_index: spec.index,
            shard_count: spec.count,
            run_start: range.start,
            run_end: range.end,
            chunk_runs: chunk_runs_for(study.runs),
            complete: false,
            chunks_done: Vec::new(),
            runs_failed: None,
            threads: 0,
            wall_time_s: 0.0,
            checksum: String::new(),
        }
    }

    /// The CRC-32 of the manifest's values as compact JSON with the checksum left empty: a
    /// damaged manifest that still parses (a digit changed) is recognised.
    pub fn checksum_of(&self) -> String {
        let bare = ShardManifest {
            checksum: String::new(),
            ..self.clone()
        };
        let text = serde_json::to_string(&bare).expect("shard manifest serialises");
        format!("crc32:{:08x}", crc32fast::hash(text.as_bytes()))
    }

    pub fn spec(&self) -> ShardSpec {
        ShardSpec {
            index: self.shard_index,
            count: self.shard_count,
        }
    }

    /// The shard's chunks (the fixed cut of its run range).
    pub fn chunks(&self) -> Vec<Range<usize>> {
        runner::chunks(self.run_start..self.run_end, self.chunk_runs)
    }

    /// What makes two shards parts of the same study (config hash, seed, version, build, N,
    /// chunking).
    pub(super) fn same_study(&self, other: &ShardManifest) -> bool {
        self.config_hash == other.config_hash
            && self.seed == other.seed
            && self.version == other.version
            && self.same_build(other)
            && self.runs == other.runs
            && self.shard_count == other.shard_count
            && self.chunk_runs == other.chunk_runs
    }

    /// Built from the same git commit (or either build's commit unknown): two builds of one
    /// version may integrate differently, and their runs must not be mixed in one table.
    pub(super) fn same_build(&self, other: &ShardManifest) -> bool {
        match (&self.git_commit, &other.git_commit) {
            (Some(a), Some(b)) => a == b,
            _ => true,
        }
    }
}

/// The manifest of the shard folder `dir` (None when it has none), its checksum verified.
pub fn read_manifest(dir: &Path) -> Result<Option<ShardManifest>, ShardError> {
    let path = dir.join("manifest.json");
    let damaged = |detail: String| {
        ShardError::Corrupt {
        path: path.clone(),
        detail: format!(
            "damaged shard manifest ({detail}); rerun the shard with `{} run CONFIG --out OUT --shard I/N` (without --resume)",
            output::shell::gyromc_binary()
        ),
    }
    };
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(&path)(e)),
    };
    let m: ShardManifest = serde_json::from_slice(&bytes).map_err(|e| damaged(e.to_string()))?;
    if m.checksum != m.checksum_of() {
        return Err(damaged(if m.checksum.is_empty() {
            "no checksum: written by an earlier gyromc, or its checksum line is damaged".into()
        } else {
            format!(
                "checksum {} where its values give {}",
                m.checksum,
                m.checksum_of()
            )
        }));
    }
    Ok(Some(m))
}

pub(super) fn write_manifest(dir: &Path, m: &ShardManifest) -> Result<(), ShardError> {
    let m = ShardManifest {
        checksum: m.checksum_of(),
        ..m.clone()
    };
    let json = serde_json::to_value(&m).expect("shard manifest serialises");
    Ok(output::write::write_json(
        &dir.join("manifest.json"),
        &json,
    )?)
}

/// The command that finishes or repairs shard `m` under `out`: runs its missing or damaged
/// chunks again and keeps the valid ones (with the shard's runs and seed, which may have been
/// given on the command line).
pub fn resume_command(out: &Path, m: &ShardManifest) -> String {
    output::shell::command(&[
        output::shell::gyromc_binary(),
        "run".into(),
        m.config_file.clone(),
        "--out".into(),
        out.display().to_string(),
        "--runs".into(),
        m.runs.to_string(),
        "--seed".into(),
        m.seed.to_string(),
        "--shard".into(),
        m.spec().to_string(),
        "--resume".into(),
    ])
}

/// The manifest of the shard `spec` under `out`, which must be there (the shard has run).
pub fn finished_manifest(out: &Path, spec: ShardSpec) -> Result<ShardManifest, ShardError> {
    let dir = shard_dir(out, spec);
    read_manifest(&dir)?.ok_or_else(|| ShardError::Corrupt {
        path: dir.join("manifest.json"),
        detail: "shard manifest vanished".into(),
    })
}

#[cfg(test)]
mod tests {
    use crate::analysis::data::chunk_runs_for;
    use crate::runner::CHUNK_RUNS;

    /// Small studies are cut into the runner's chunks; large ones into whole multiples of them,
    /// about 2 048 files, at most 32× as long.
    #[test]
    fn chunks_are_the_runners_up_to_16384_runs_then_grow_to_about_2048_files() {
        assert_eq!(chunk_runs_for(1), CHUNK_RUNS);
        assert_eq!(chunk_runs_for(16_383), CHUNK_RUNS);
        assert_eq!(chunk_runs_for(100_000), 6 * CHUNK_RUNS);
        assert_eq!(chunk_runs_for(1_000_000), 32 * CHUNK_RUNS);
        for runs in [20_000_usize, 100_000, 300_000, 500_000] {
            let files = runs.div_ceil(chunk_runs_for(runs));
            assert!((2048..4096).contains(&files), "{runs} runs: {files} files");
        }
    }
}
