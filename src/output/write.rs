//! Atomic file output: every file is written under a temporary name in the same directory and
//! renamed when complete, so a reader never sees a half-written table under its final name.
//! `manifest.json` is written last and removed first: a results directory without it is
//! incomplete.

use polars::prelude::*;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::owned::{self, DirState};
use super::safe;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Polars {
        path: PathBuf,
        #[source]
        source: PolarsError,
    },
    /// A directory gyromc will not write (not its own, a file, a link): a usage problem.
    #[error("{path}: {reason}")]
    Refused { path: PathBuf, reason: String },
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The temporary name a file is written under before it is renamed to `path`.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.partial"))
}

/// Writes through `write` into a temporary file, syncs it, then renames it to `path`.
fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut File) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    write_renamed(path, true, write)
}

/// Writes through `write` into a temporary file, syncs it when `sync`, then renames it to
/// `path`: a file under its final name is always whole as far as this process is concerned.
fn write_renamed(
    path: &Path,
    sync: bool,
    write: impl FnOnce(&mut File) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let tmp = temp_path(path);
    let result = (|| {
        let mut file = safe::create_fresh(&tmp).map_err(io_err(&tmp))?;
        write(&mut file)?;
        if sync {
            file.sync_all().map_err(io_err(&tmp))?;
        }
        std::fs::rename(&tmp, path).map_err(io_err(path))
    })();
    if result.is_err() {
        let _ = safe::remove_name(&tmp);
    }
    result
}

/// A writer that keeps the first I/O error its inner writer returned. The Parquet encoder
/// reports a failed write as "Invalid thrift: transport error"; the kept error says what the
/// disk said ("No space left on device").
pub struct Recording<W> {
    inner: W,
    first_error: std::sync::Arc<std::sync::Mutex<Option<std::io::Error>>>,
}

/// Where a [`Recording`] writer keeps its first error, readable after the writer moved on.
#[derive(Clone, Default)]
pub struct ErrorSlot(std::sync::Arc<std::sync::Mutex<Option<std::io::Error>>>);

impl ErrorSlot {
    /// The polars error `source` about `path` as an output error: the I/O error behind it
    /// when the file returned one.
    pub fn explain(&self, path: &Path, source: PolarsError) -> OutputError {
        match self.0.lock().expect("error slot").take() {
            Some(e) => io_err(path)(e),
            None => OutputError::Polars {
                path: path.to_path_buf(),
                source,
            },
        }
    }
}

impl<W> Recording<W> {
    pub fn new(inner: W) -> (Recording<W>, ErrorSlot) {
        let slot = ErrorSlot::default();
        (
            Recording {
                inner,
                first_error: slot.0.clone(),
            },
            slot,
        )
    }

    fn keep(&self, e: &std::io::Error) {
        let copy = match e.raw_os_error() {
            Some(code) => std::io::Error::from_raw_os_error(code),
            None => std::io::Error::new(e.kind(), e.to_string()),
        };
        self.first_error
            .lock()
            .expect("error slot")
            .get_or_insert(copy);
    }
}

impl<W: Write> Write for Recording<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).inspect_err(|e| self.keep(e))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().inspect_err(|e| self.keep(e))
    }
}

/// Encodes `df` as Parquet into `out` (see [`write_parquet`]); errors are about `path`.
fn encode_parquet<W: Write>(
    out: W,
    path: &Path,
    df: &mut DataFrame,
    metadata: Vec<(String, String)>,
) -> Result<(), OutputError> {
    let (out, slot) = Recording::new(out);
    table_writer(out, metadata)
        .finish(df)
        .map(|_| ())
        .map_err(|source| slot.explain(path, source))
}

/// The tables' Parquet writer, with file-level key-value metadata `metadata`, Snappy-compressed:
/// the codec every Parquet reader has, and on the tolerance study's tables (2 MB) a third
/// faster to write than zstd for files 7 % larger.
fn table_writer<W: Write>(out: W, metadata: Vec<(String, String)>) -> ParquetWriter<W> {
    ParquetWriter::new(out)
        .with_compression(ParquetCompression::Snappy)
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
}

/// Writes `df` as Parquet: Snappy-compressed, with file-level key-value metadata `metadata`.
pub fn write_parquet(
    path: &Path,
    df: &mut DataFrame,
    metadata: Vec<(String, String)>,
) -> Result<(), OutputError> {
    write_atomic(path, |file| encode_parquet(file, path, df, metadata))
}

/// [`write_parquet`] of a table of `rows` rows built and encoded `batch_rows` at a time:
/// `batch(range)` gives those rows as a frame of `schema`. Memory is one batch's frame and its
/// encoding, not the whole table's (a 10⁶-run `runs.parquet` is ~750 MB as one frame).
pub fn write_parquet_batched(
    path: &Path,
    schema: &Schema,
    rows: usize,
    batch_rows: usize,
    metadata: Vec<(String, String)>,
    mut batch: impl FnMut(std::ops::Range<usize>) -> PolarsResult<DataFrame>,
) -> Result<(), OutputError> {
    write_atomic(path, |file| {
        let (out, slot) = Recording::new(file);
        let mut writer = table_writer(out, metadata)
            .batched(schema)
            .map_err(|source| slot.explain(path, source))?;
        let mut start = 0;
        while start < rows {
            let end = (start + batch_rows.max(1)).min(rows);
            let df = batch(start..end).map_err(|source| OutputError::Polars {
                path: path.to_path_buf(),
                source,
            })?;
            writer
                .write_batch(&df)
                .map_err(|source| slot.explain(path, source))?;
            start = end;
        }
        writer
            .finish()
            .map(|_| ())
            .map_err(|source| slot.explain(path, source))
    })
}

pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), OutputError> {
    write_atomic(path, |file| {
        let text = serde_json::to_string_pretty(value).expect("JSON values serialise");
        file.write_all(text.as_bytes())
            .and_then(|_| file.write_all(b"\n"))
            .map_err(io_err(path))
    })
}

/// Files gyromc writes into a results directory besides the tables it is about to write: a
/// rerun removes them (when the directory's marker lists them) so that another study's report,
/// CSV copies, plots or sweep tables never sit beside the new tables.
const DERIVED: [&str; 19] = [
    "series.parquet",
    "runs.csv",
    "stats.csv",
    "stats_ci.csv",
    "position_stats.csv",
    "heading_stats.csv",
    "summary.csv",
    "convergence.csv",
    "sensitivity.csv",
    "checks.csv",
    "checks.parquet",
    "report.md",
    "report.html",
    "cells.parquet",
    "cell_differences.parquet",
    "allocation.parquet",
    "sobol_indices.parquet",
    "compare.md",
    "compare.parquet",
];

/// Takes the results directory `dir` for a run or a merge: refuses it unless it is new, empty
/// or a gyromc results directory ([`owned::classify`]); removes the previous manifest (first,
/// so that the directory does not look complete while this study is being written), the
/// derived files of an earlier run (report, CSV, plots, sweep tables) and temporary files
/// left by a killed one — only names the directory's marker lists; claims `claims` (working
/// folders the caller creates) and probes that the directory takes a file. Called when a run
/// starts, before any computing, so an unwritable directory fails at once.
pub fn prepare_dir(dir: &Path, claims: &[&str]) -> Result<(), OutputError> {
    clear_dir(dir, claims, true)
}

/// [`prepare_dir`] just before a finished study's tables are written: the same removals but
/// for temporary files, which are now this run's own (the series being written).
pub fn clear_for_tables(dir: &Path) -> Result<(), OutputError> {
    clear_dir(dir, &[], false)
}

fn clear_dir(dir: &Path, claims: &[&str], stale_temps: bool) -> Result<(), OutputError> {
    let mut owned = match owned::classify(dir)? {
        DirState::New => Default::default(),
        DirState::Results { owned } => owned,
    };
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let remove = |name: &str| {
        let p = dir.join(name);
        safe::remove_name(&p).map_err(io_err(&p))
    };
    if owned.contains("manifest.json") {
        remove("manifest.json")?;
    }
    let mut removed = vec!["manifest.json".to_string()];
    // A spill file left by a killed run (its series are in the chunk files too).
    for name in std::iter::once(crate::analysis::data::SPILL_FILE).chain(DERIVED) {
        if owned.contains(name) {
            remove(name)?;
            removed.push(name.to_string());
        }
    }
    // Temporary files of a killed run: `.<name>.partial` of every name it claimed.
    for name in owned.iter().filter(|n| stale_temps && !n.contains('/')) {
        remove(&format!(".{name}.partial"))?;
    }
    if owned.contains("plots") {
        remove_plots(dir, &owned)?;
        removed.extend(owned.iter().filter(|n| n.starts_with("plots")).cloned());
    }
    owned.retain(|n| !removed.contains(n));
    owned.insert(crate::analysis::data::SPILL_FILE.to_string());
    owned.extend(claims.iter().map(|c| c.to_string()));
    owned::write_marker(dir, &owned)?;
    // Probe: the directory must take a file now, not after the computation.
    let probe = dir.join(format!(".gyromc.probe.{}", std::process::id()));
    safe::create_fresh(&probe).map_err(io_err(&probe))?;
    safe::remove_name(&probe).map_err(io_err(&probe))
}

/// Removes the figures a report wrote (those the marker lists) and `plots/` itself once
/// empty; a link named `plots` is unlinked, never followed.
fn remove_plots(dir: &Path, owned: &std::collections::BTreeSet<String>) -> Result<(), OutputError> {
    let plots = dir.join("plots");
    match safe::entry(&plots).map_err(io_err(&plots))? {
        safe::Entry::Dir => {
            for name in owned.iter().filter_map(|n| n.strip_prefix("plots/")) {
                // A figure and its temporary files (the PNG's keeps its extension last).
                let png_tmp = name
                    .strip_suffix(".png")
                    .map(|stem| format!(".{stem}.partial.png"));
                let tmps = [Some(format!(".{name}.partial")), png_tmp];
                for p in std::iter::once(plots.join(name))
                    .chain(tmps.iter().flatten().map(|t| plots.join(t)))
                {
                    safe::remove_name(&p).map_err(io_err(&p))?;
                }
            }
            safe::remove_dir_if_empty(&plots);
            Ok(())
        }
        safe::Entry::Missing => Ok(()),
        _ => safe::remove_name(&plots).map_err(io_err(&plots)),
    }
}

/// The exclusive right to write a results directory: `.gyromc.lock` created with O_EXCL,
/// holding the writer's pid; removed when dropped. A lock whose process is gone (a killed run)
/// is taken over.
pub struct DirLock {
    path: PathBuf,
}

#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("{dir}: another gyromc run (pid {pid}) is writing this directory; wait for it or choose another --out{hint}")]
    Busy {
        dir: PathBuf,
        pid: String,
        /// What to do if the pid is not a gyromc run (a pid reused after a crash).
        hint: String,
    },
    /// The lock's name holds something that is not a lock file (a directory, a link).
    #[error("{path}: {reason}")]
    NotALock { path: PathBuf, reason: String },
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The name of a live process `pid` (`/proc/<pid>/comm`), when it is one.
fn live_process(pid: &str) -> Option<String> {
    let pid: u32 = pid.parse().ok()?;
    let proc = Path::new("/proc").join(pid.to_string());
    proc.exists().then(|| {
        std::fs::read_to_string(proc.join("comm"))
            .map(|c| c.trim().to_string())
            .unwrap_or_else(|_| "unknown".into())
    })
}

impl DirLock {
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let path = dir.join(owned::LOCK);
        let not_a_lock = |what: &str| LockError::NotALock {
            path: path.clone(),
            reason: format!(
                "{what}, not gyromc's lock file; remove it (no gyromc run makes one) and run again"
            ),
        };
        for _ in 0..2 {
            match safe::entry(&path).map_err(io_err(&path))? {
                safe::Entry::Dir => return Err(not_a_lock("is a directory")),
                safe::Entry::Link { .. } => return Err(not_a_lock("is a symbolic link")),
                _ => {}
            }
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let _ = writeln!(f, "{}", std::process::id());
                    return Ok(DirLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid = pid.trim().to_string();
                    // An empty lock is one being created this instant (its pid is written
                    // just after): busy, unless it has stayed empty for seconds.
                    let young = std::fs::metadata(&path)
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_some_and(|age| age < std::time::Duration::from_secs(5));
                    let process = live_process(&pid);
                    let alive = if pid.is_empty() {
                        young || !path.exists()
                    } else {
                        process.is_some()
                    };
                    if alive && path.exists() {
                        let hint = match process {
                            Some(name) => format!(
                                " (pid {pid} is `{name}`; if it is not a gyromc run writing here — a pid reused after a crash — remove {} and run again)",
                                path.display()
                            ),
                            None => String::new(),
                        };
                        return Err(LockError::Busy {
                            dir: dir.to_path_buf(),
                            pid: if pid.is_empty() {
                                "starting".into()
                            } else {
                                pid
                            },
                            hint,
                        });
                    }
                    if !path.exists() {
                        // Released meanwhile: try again.
                        continue;
                    }
                    // Stale (the writer was killed): take it over.
                    let _ = safe::remove_name(&path);
                }
                Err(e) => return Err(io_err(&path)(e).into()),
            }
        }
        Err(LockError::Busy {
            dir: dir.to_path_buf(),
            pid: "unknown".into(),
            hint: String::new(),
        })
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Writes a text file (Markdown, HTML, SVG, CSV) atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    write_bytes(path, text.as_bytes())
}

/// Writes bytes (a PNG) atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |file| file.write_all(bytes).map_err(io_err(path)))
}

/// Writes bytes under a temporary name and renames them to `path`, without waiting for the
/// disk: for files whose readers validate them (chunk files carry a header and an end mark,
/// so one cut or zeroed by a machine crash is recognised and re-run). A kill of the process
/// cannot lose what the kernel already holds; an fsync per chunk cost ~25 % of a fast study.
pub fn write_bytes_unsynced(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_renamed(path, false, |file| {
        file.write_all(bytes).map_err(io_err(path))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by filling a disk while `series.parquet` was written: the error said "Invalid
    /// thrift: transport error". /dev/full fails every write with ENOSPC.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_is_named_not_a_thrift_transport_error() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let mut df =
            polars::df!("x" => (0..100_000).map(|i| i as f64).collect::<Vec<_>>()).unwrap();
        let e = encode_parquet(full, Path::new("t.parquet"), &mut df, Vec::new()).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("No space left on device"), "{text}");
        assert!(text.starts_with("t.parquet: "), "{text}");
    }
}
