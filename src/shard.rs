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

use crate::analysis::data::{spill_above_bytes, ChunkSeries};
use crate::analysis::{StudyData, StudyDataBuilder};
use crate::output::{self, Computed, OutputError};
use crate::record::{FailureKind, RunFailure, RunRecord, RunSeries};
use crate::runner::{self, CHUNK_RUNS};
use crate::study::Study;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

const MAGIC: &[u8; 8] = b"GYROMCK2";
/// The magic of the first format, which had no checksum: recognised to say so.
const MAGIC_V1: &[u8; 8] = b"GYROMCK1";
const END: &[u8; 8] = b"GYROMEND";

/// Shard `index` of `count` (`--shard I/N`, 0 ≤ I < N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    pub index: usize,
    pub count: usize,
}

impl ShardSpec {
    /// The whole study as one shard (a run without `--shard`).
    pub const WHOLE: ShardSpec = ShardSpec { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<ShardSpec, String> {
        let bad = || format!("--shard {text}: expected I/N with 0 ≤ I < N (e.g. 0/4)");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count || count > 1_000_000 {
            return Err(bad());
        }
        Ok(ShardSpec { index, count })
    }

    /// The shard's runs among `runs`: a fixed partition of 0..runs into `count` contiguous
    /// ranges whose sizes differ by at most one.
    pub fn range(self, runs: usize) -> Range<usize> {
        let at = |i: usize| ((i as u128 * runs as u128) / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }

    /// The shard's folder name, `shard-I-of-N`.
    pub fn dir_name(self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    fn from_dir_name(name: &str) -> Option<ShardSpec> {
        let rest = name.strip_prefix("shard-")?;
        let (i, n) = rest.split_once("-of-")?;
        let spec = ShardSpec {
            index: i.parse().ok()?,
            count: n.parse().ok()?,
        };
        (spec.index < spec.count).then_some(spec)
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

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
            chunk_runs: CHUNK_RUNS,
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
    fn same_study(&self, other: &ShardManifest) -> bool {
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
    fn same_build(&self, other: &ShardManifest) -> bool {
        match (&self.git_commit, &other.git_commit) {
            (Some(a), Some(b)) => a == b,
            _ => true,
        }
    }
}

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

fn write_manifest(dir: &Path, m: &ShardManifest) -> Result<(), ShardError> {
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

// ---- chunk files -------------------------------------------------------------------------

struct Enc(Vec<u8>);

impl Enc {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.0.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }
}

struct Dec<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Dec<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or("truncated")?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn len(&mut self, item: usize) -> Result<usize, String> {
        let n = self.u64()? as usize;
        if n.saturating_mul(item) > self.b.len() - self.at {
            return Err("length beyond the file".into());
        }
        Ok(n)
    }
    fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.len(1)?;
        self.take(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        let raw = self.take(n * 8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().unwrap())))
            .collect())
    }
}

/// The bytes of a chunk file holding `records` (the runs `runs`, in order).
pub fn encode_chunk(hash: &str, seed: u64, runs: &Range<usize>, records: &[RunRecord]) -> Vec<u8> {
    let mut e = Enc(Vec::with_capacity(64 + records.len() * 1024));
    e.0.extend_from_slice(MAGIC);
    e.bytes(hash.as_bytes());
    e.u64(seed);
    e.u64(runs.start as u64);
    e.u64(runs.end as u64);
    e.u64(records.len() as u64);
    for r in records {
        e.u64(r.run as u64);
        e.f64s(&r.drawn);
        match &r.outcome {
            Ok(s) => {
                e.u8(0);
                e.f64s(&s.summary);
                e.u64(s.metrics.len() as u64);
                for m in &s.metrics {
                    e.f64s(m);
                }
            }
            Err(f) => {
                e.u8(1);
                let kind = FailureKind::ALL
                    .iter()
                    .position(|k| *k == f.kind)
                    .expect("a known kind");
                e.u8(kind as u8);
                e.bytes(f.detail.as_bytes());
            }
        }
    }
    e.0.extend_from_slice(END);
    let crc = crc32fast::hash(&e.0);
    e.0.extend_from_slice(&crc.to_le_bytes());
    e.0
}

/// The records of a chunk file's bytes, checked against the expected study and run range.
pub fn decode_chunk(
    bytes: &[u8],
    hash: &str,
    seed: u64,
    runs: &Range<usize>,
) -> Result<Vec<RunRecord>, String> {
    decode_chunk_located(bytes, hash, seed, runs).map(|(records, _)| records)
}

/// [`decode_chunk`] with where the bytes hold each good run's series: the offset of the first
/// value of every metric, run after run ([`ChunkSeries::starts`]).
pub fn decode_chunk_located(
    bytes: &[u8],
    hash: &str,
    seed: u64,
    runs: &Range<usize>,
) -> Result<(Vec<RunRecord>, Vec<u64>), String> {
    if bytes.starts_with(MAGIC_V1) {
        return Err("a chunk file of an earlier gyromc format, without a checksum".into());
    }
    if !bytes.starts_with(MAGIC) {
        return Err("not a gyromc chunk file (no header)".into());
    }
    let Some(body_len) = bytes.len().checked_sub(4) else {
        return Err("truncated".into());
    };
    let (body, crc) = bytes.split_at(body_len);
    let crc = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
    if crc32fast::hash(body) != crc {
        return Err("checksum mismatch: the file is damaged (a changed byte, or cut short)".into());
    }
    let bytes = body;
    let mut d = Dec { b: bytes, at: 0 };
    d.take(8)?;
    let h = d.bytes()?;
    if h != hash.as_bytes() {
        return Err(format!(
            "chunk of config {}, expected {hash}",
            String::from_utf8_lossy(h)
        ));
    }
    if d.u64()? != seed {
        return Err("chunk of another seed".into());
    }
    let (a, b) = (d.u64()? as usize, d.u64()? as usize);
    if a != runs.start || b != runs.end {
        return Err(format!("chunk of runs {a}..{b}, expected {runs:?}"));
    }
    let n = d.u64()? as usize;
    if n != runs.len() {
        return Err(format!("{n} records for {} runs", runs.len()));
    }
    let mut out = Vec::with_capacity(n);
    let mut starts = Vec::new();
    for i in runs.clone() {
        let run = d.u64()? as usize;
        if run != i {
            return Err(format!("record of run {run} where run {i} belongs"));
        }
        let drawn = d.f64s()?;
        let outcome = match d.u8()? {
            0 => {
                let summary = d.f64s()?;
                let m = d.len(8)?;
                let metrics = (0..m)
                    .map(|_| {
                        // The values follow their count.
                        starts.push(d.at as u64 + 8);
                        d.f64s()
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(RunSeries { metrics, summary })
            }
            1 => {
                let kind = *FailureKind::ALL
                    .get(d.u8()? as usize)
                    .ok_or("unknown failure kind")?;
                let detail = String::from_utf8(d.bytes()?.to_vec()).map_err(|e| e.to_string())?;
                Err(RunFailure { kind, detail })
            }
            s => return Err(format!("unknown status {s}")),
        };
        out.push(RunRecord {
            run,
            drawn,
            outcome,
        });
    }
    if d.take(8)? != END || d.at != bytes.len() {
        return Err("no end mark".into());
    }
    Ok((out, starts))
}

fn read_chunk(
    path: &Path,
    m: &ShardManifest,
    runs: &Range<usize>,
) -> Result<Vec<RunRecord>, ShardError> {
    read_chunk_located(path, m, runs).map(|(records, _)| records)
}

/// [`read_chunk`] with where the file holds the good runs' series.
fn read_chunk_located(
    path: &Path,
    m: &ShardManifest,
    runs: &Range<usize>,
) -> Result<(Vec<RunRecord>, ChunkSeries), ShardError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let (records, starts) =
        decode_chunk_located(&bytes, &m.config_hash, m.seed, runs).map_err(|detail| {
            ShardError::Corrupt {
                path: path.to_path_buf(),
                detail,
            }
        })?;
    let chunk = ChunkSeries {
        path: path.to_path_buf(),
        starts,
    };
    Ok((records, chunk))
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

// ---- running a shard ---------------------------------------------------------------------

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

/// Runs shard `spec` of `study` into `out/shards/shard-I-of-N/`: with `resume`, keeps every
/// chunk whose file is valid and runs the others; without, starts the shard afresh. Stops at a
/// chunk boundary when `stop` is set (a signal). Locks the shard's folder while it runs.
/// `on_run_done` is called once per run done (kept chunks included).
pub fn run_shard(
    study: &Study,
    out: &Path,
    spec: ShardSpec,
    threads: usize,
    resume: bool,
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
            if !old.same_study(&manifest) || old.shard_index != manifest.shard_index {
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
            earlier_wall = old.wall_time_s;
            for (k, c) in manifest.chunks().iter().enumerate() {
                if let Ok(records) = read_chunk(&chunk_path(&dir, c), &manifest, c) {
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
    let write_chunk = |c: Range<usize>, records: Vec<RunRecord>| {
        let f = records.iter().filter(|r| r.outcome.is_err()).count();
        runs_failed.fetch_add(f, Ordering::SeqCst);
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
) -> Result<(StudyData, Computed), ShardError> {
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
    let computed = Computed {
        threads: manifests.iter().map(|m| m.threads).max().unwrap_or(1),
        wall_s: manifests.iter().map(|m| m.wall_time_s).sum(),
        read_s: started.elapsed().as_secs_f64(),
    };
    Ok((data, computed))
}

/// The manifest of the shard `spec` under `out`, which must be there (the shard has run).
pub fn finished_manifest(out: &Path, spec: ShardSpec) -> Result<ShardManifest, ShardError> {
    let dir = shard_dir(out, spec);
    read_manifest(&dir)?.ok_or_else(|| ShardError::Corrupt {
        path: dir.join("manifest.json"),
        detail: "shard manifest vanished".into(),
    })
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
