//! Shards, chunk files and resume: a study's runs cut into N contiguous shards, each shard's
//! runs into chunks (`runner::chunks(range, CHUNK_RUNS)`), every finished chunk written as one
//! file under `DIR/shards/shard-I-of-N/` (atomically: a temporary name, then a rename). The
//! chunk files are the checkpoint: `--resume` re-runs only the chunks without a valid file, and
//! `gyromc merge` streams the records of all shards in run order into `analysis::StudyData`
//! ([`study_data`]) for `output::write_study`.
//!
//! A chunk file (`chunk-<start>-<end>.bin`, little-endian) holds every record exactly: the run
//! index, the drawn values, the status, the failure's kind and detail, the summaries and every
//! metric series as raw f64 bits, framed by a header (magic, config hash, seed, run range) and
//! an end mark, followed by the CRC-32 of everything before it: a file of another study or a
//! damaged file (a flipped bit anywhere, a cut) is recognised on every read — `--resume` runs
//! it again, `merge` refuses it naming the file and the command that recomputes it. The shard
//! manifest carries a CRC-32 of its values too.

mod codec;
mod layout;
mod manifest;
mod merge;
mod run;
mod spec;
mod top_up;

pub use codec::{decode_chunk, decode_chunk_located, encode_chunk};
pub use layout::{chunk_path, is_chunk_name, remove_finished, shard_dir, shards_dir};
pub use manifest::{finished_manifest, read_manifest, resume_command, ShardManifest};
pub use merge::{check_chunks, find_shards, for_each_chunk, study_data, ShardSet};
pub use run::{check_resume, run_shard, ShardRun};
pub use spec::ShardSpec;

use crate::output::OutputError;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// The directory holds something that does not fit (another config, missing shards…):
    /// a usage problem, exit 2.
    #[error("{0}")]
    Refused(String),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("{path}: {detail}")]
    Corrupt { path: PathBuf, detail: String },
    /// The machine would not start the worker threads: not bad input (exit 1).
    #[error("{0}")]
    Threads(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ShardError + '_ {
    move |source| {
        ShardError::Output(OutputError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}
