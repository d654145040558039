//! Top-up (`gyromc run CONFIG --out DIR --resume --runs N`): a run of N₀ runs, stopped or
//! finished with its chunk files kept (`--keep-chunks`), continued to N > N₀. Run i's random
//! inputs are a function of (seed, stream key, i) under plain Monte Carlo, not of the run
//! count, so runs 0..N₀ of the earlier run are runs 0..N₀ of a fresh run of N: its chunk files
//! are kept and only the runs they lack are simulated, and the tables equal a fresh run's.
//!
//! The chunk files carry the config hash, which covers `runs`: a kept chunk is checked against
//! the earlier run's hash (the same study at N₀ runs) and written again under the new one, so
//! every later read of the shard checks one hash. Only chunks at the fresh run's boundaries
//! are kept (runs cut into chunks of `chunk_runs_for(N)` from the shard's first run); a chunk
//! whose boundaries moved — the earlier run's last, shorter chunk, every chunk once N passes
//! 16 384 runs and chunks grow, a shard's whose range moved with N — is simulated again.

use super::codec::read_chunk;
use super::{encode_chunk, ShardError, ShardManifest};
use crate::output;
use crate::record::RunRecord;
use crate::sampling::Method;
use crate::study::Study;
use std::ops::Range;
use std::path::Path;

/// Whether `old` (the shard's earlier manifest) is this study at fewer runs, which a top-up
/// to `new.runs` may continue; an error for a top-up that cannot be made exact (fewer runs
/// than before, a sampling plan that changes with the run count). `dir` names the shard's
/// folder in messages.
pub(super) fn continues(
    study: &Study,
    old: &ShardManifest,
    new: &ShardManifest,
    dir: &Path,
) -> Result<bool, ShardError> {
    if new.runs < old.runs {
        return Err(ShardError::Refused(format!(
            "{}: holds {} runs; --resume --runs {} would drop runs, and a top-up only adds them: expected --runs {} or more (or rerun without --resume to start afresh)",
            dir.display(),
            old.runs,
            new.runs,
            old.runs
        )));
    }
    if study.sampling.method != Method::MonteCarlo {
        let name = Method::ALL
            .iter()
            .position(|m| *m == study.sampling.method)
            .map_or("?", |k| Method::NAMES[k]);
        return Err(ShardError::Refused(format!(
            "{}: a top-up (--resume --runs N) keeps runs 0..{} and adds the rest of the same streams, which needs sampling.method = \"monte_carlo\" (a Latin hypercube or Sobol plan changes with the run count), got \"{name}\"; rerun without --resume",
            dir.display(),
            old.runs
        )));
    }
    // The study as the earlier run resolved it: the same but for `runs`.
    let mut earlier = serde_json::to_value(study).expect("study serialises");
    earlier["runs"] = serde_json::json!(old.runs);
    Ok(old.config_hash == output::manifest::config_hash(&earlier)
        && old.seed == new.seed
        && old.version == new.version
        && old.same_build(new)
        && old.shard_count == new.shard_count
        && old.shard_index == new.shard_index)
}

/// The records of chunk `runs` kept for the topped-up shard `new` (None when its file is not
/// a valid chunk at these boundaries): a file already under the new hash (a top-up stopped
/// after writing it) as it is, one of the earlier run `old` written again under the new hash.
pub(super) fn keep_chunk(
    path: &Path,
    old: &ShardManifest,
    new: &ShardManifest,
    runs: &Range<usize>,
) -> Option<Vec<RunRecord>> {
    if let Ok(records) = read_chunk(path, new, runs) {
        return Some(records);
    }
    let records = read_chunk(path, old, runs).ok()?;
    let bytes = encode_chunk(&new.config_hash, new.seed, runs, &records);
    output::write::write_bytes_unsynced(path, &bytes).ok()?;
    Some(records)
}
