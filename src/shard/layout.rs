//! Where a shard's files live under `--out` and which names are gyromc's: `shards/`,
//! `shard-I-of-N/`, the chunk files, and their removal once the tables are written.

use super::ShardSpec;
use crate::output;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// `DIR/shards`.
pub fn shards_dir(out: &Path) -> PathBuf {
    out.join("shards")
}

/// `DIR/shards/shard-I-of-N`.
pub fn shard_dir(out: &Path, spec: ShardSpec) -> PathBuf {
    shards_dir(out).join(spec.dir_name())
}

/// The chunk file of `runs`.
pub fn chunk_path(dir: &Path, runs: &Range<usize>) -> PathBuf {
    dir.join(format!("chunk-{:010}-{:010}.bin", runs.start, runs.end))
}

/// Whether `name` is one gyromc gives a chunk file (`chunk-<10 digits>-<10 digits>.bin`) or its
/// temporary file: the only names, besides its manifest and lock, it removes from a shard's
/// folder.
pub fn is_chunk_name(name: &str) -> bool {
    let name = name
        .strip_prefix('.')
        .and_then(|n| n.strip_suffix(".partial"))
        .unwrap_or(name);
    let Some(mid) = name
        .strip_prefix("chunk-")
        .and_then(|n| n.strip_suffix(".bin"))
    else {
        return false;
    };
    let digits = |d: &str| d.len() == 10 && d.bytes().all(|b| b.is_ascii_digit());
    mid.split_once('-')
        .is_some_and(|(a, b)| digits(a) && digits(b))
}

/// Removes a finished shard's folder: its chunk files, manifest and their temporary files —
/// names gyromc gives them — then the folder, and `shards/`, when nothing else is left in
/// them. A link is never followed; a file gyromc did not write stays where it is.
pub fn remove_finished(out: &Path, spec: ShardSpec) {
    let dir = shard_dir(out, spec);
    if output::safe::entry(&dir).ok() == Some(output::safe::Entry::Dir) {
        if let Ok(entries) = std::fs::read_dir(&dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if is_chunk_name(&name)
                    || name == "manifest.json"
                    || name == ".manifest.json.partial"
                {
                    let _ = output::safe::remove_name(&e.path());
                }
            }
        }
        output::safe::remove_dir_if_empty(&dir);
    }
    output::safe::remove_dir_if_empty(&shards_dir(out));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_chunk_names_of_gyromc_are_chunk_names() {
        assert!(is_chunk_name("chunk-0000000000-0000000008.bin"));
        assert!(is_chunk_name(".chunk-0000000000-0000000008.bin.partial"));
        for n in [
            "chunk-important.dat",
            "chunk-0-8.bin",
            "chunk-0000000000-0000000008.bin.bak",
            ".chunk-0000000000-0000000008.bin",
            "manifest.json",
        ] {
            assert!(!is_chunk_name(n), "{n}");
        }
    }
}
