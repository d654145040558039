//! Atomic file output: every file is written under a temporary name in the same directory and
//! renamed when complete, so a reader never sees a half-written table under its final name.
//! `manifest.json` is written last and removed first: a results directory without it is
//! incomplete.

use polars::prelude::*;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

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
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn temp_path(path: &Path) -> PathBuf {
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
        let mut file = File::create(&tmp).map_err(io_err(&tmp))?;
        write(&mut file)?;
        if sync {
            file.sync_all().map_err(io_err(&tmp))?;
        }
        std::fs::rename(&tmp, path).map_err(io_err(path))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `df` as Parquet with file-level key-value metadata `metadata`, Snappy-compressed:
/// the codec every Parquet reader has, and on the tolerance study's tables (2 MB) a third
/// faster to write than zstd for files 7 % larger.
pub fn write_parquet(
    path: &Path,
    df: &mut DataFrame,
    metadata: Vec<(String, String)>,
) -> Result<(), OutputError> {
    write_atomic(path, |file| {
        ParquetWriter::new(file)
            .with_compression(ParquetCompression::Snappy)
            .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
            .finish(df)
            .map(|_| ())
            .map_err(|source| OutputError::Polars {
                path: path.to_path_buf(),
                source,
            })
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
/// rerun removes them so that another study's report, CSV copies, plots or sweep tables never
/// sit beside the new tables.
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

/// Creates the results directory and removes a previous manifest (first, so that the
/// directory does not look complete while this study is being written) and the derived files
/// of an earlier run (report, CSV, plots, sweep tables). Called when a run starts, before any
/// computing, so an unwritable directory fails at once.
pub fn prepare_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let remove = |p: &Path| match std::fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_err(p)(e)),
    };
    remove(&dir.join("manifest.json"))?;
    // A spill file left by a killed run (its series are in the chunk files too).
    remove(&dir.join(crate::analysis::data::SPILL_FILE))?;
    for name in DERIVED {
        remove(&dir.join(name))?;
    }
    match std::fs::remove_dir_all(dir.join("plots")) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_err(&dir.join("plots"))(e)),
    }?;
    // Probe: the directory must take a file now, not after the computation.
    let probe = dir.join(".gyromc.probe");
    std::fs::write(&probe, b"").map_err(io_err(&probe))?;
    remove(&probe)
}

/// The exclusive right to write a results directory: `.gyromc.lock` created with O_EXCL,
/// holding the writer's pid; removed when dropped. A lock whose process is gone (a killed run)
/// is taken over.
pub struct DirLock {
    path: PathBuf,
}

#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("{dir}: another gyromc run (pid {pid}) is writing this directory; wait for it or choose another --out")]
    Busy { dir: PathBuf, pid: String },
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl DirLock {
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let path = dir.join(".gyromc.lock");
        for _ in 0..2 {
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
                    let alive = if pid.is_empty() {
                        young || !path.exists()
                    } else {
                        Path::new("/proc").join(&pid).exists()
                    };
                    if alive && path.exists() {
                        return Err(LockError::Busy {
                            dir: dir.to_path_buf(),
                            pid: if pid.is_empty() {
                                "starting".into()
                            } else {
                                pid
                            },
                        });
                    }
                    if !path.exists() {
                        // Released meanwhile: try again.
                        continue;
                    }
                    // Stale (the writer was killed): take it over.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(io_err(&path)(e).into()),
            }
        }
        Err(LockError::Busy {
            dir: dir.to_path_buf(),
            pid: "unknown".into(),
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
