//! A finished study's runs as the analysis reads them, in bounded memory: one [`RunRow`] per
//! run (drawn values, per-run quantities or why it failed) and the good runs' series in a
//! [`SeriesStore`], read a window of output times at a time.
//!
//! Records arrive in run order, a block at a time ([`StudyDataBuilder::push`]), straight from
//! the kernel or from chunk files, and are dropped once taken apart. A study whose series fit
//! in [`SPILL_ABOVE_BYTES`] keeps them in memory, in groups of [`GROUP_RUNS`] runs laid out
//! time-major (`[time][metric][run]`); a larger one read from chunk files keeps only where
//! each chunk file holds its runs' series ([`ChunkSeries`]) and reads a window of output times
//! straight from the chunk files, so the series are on disk once (the chunk files, the
//! checkpoint) instead of twice. Records pushed without a chunk file are spilled to a file
//! beside the results beyond the limit. Either way every per-time statistic stays exact (the
//! same values in the same run order as a study held in memory) while memory stays at a few
//! tens of MB whatever the number of runs.

use super::{derived_ids, DerivedKind, StudyView};
use crate::record::{RunFailure, RunRecord, RunSeries};
use crate::stats::position::growth_rate;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Runs per group of the series store (one contiguous piece per group and window).
pub const GROUP_RUNS: usize = 256;
/// Series held in memory up to this size; beyond it they go to the spill file (the
/// environment variable [`SPILL_ABOVE_ENV`], in MB, overrides it).
pub const SPILL_ABOVE_BYTES: usize = 128 << 20;
/// `GYROMC_SPILL_ABOVE_MB`: MB of series held in memory before spilling (0: spill at once).
pub const SPILL_ABOVE_ENV: &str = "GYROMC_SPILL_ABOVE_MB";

/// The spill limit: [`SPILL_ABOVE_ENV`] when set to a number of MB, else [`SPILL_ABOVE_BYTES`].
pub fn spill_above_bytes() -> usize {
    std::env::var(SPILL_ABOVE_ENV)
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|mb| *mb >= 0.0)
        .map_or(SPILL_ABOVE_BYTES, |mb| (mb * 1e6) as usize)
}
/// Size of one window of output times (all metrics, all good runs).
pub const WINDOW_BYTES: usize = 32 << 20;
/// Name of the spill file in a results directory (removed when the tables are written).
pub const SPILL_FILE: &str = ".gyromc-series.spill";

/// One run as the tables need it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    pub run: usize,
    /// Values drawn (config units, one per study parameter; NaN if never drawn).
    pub drawn: Vec<f64>,
    /// The per-run quantities in [`super::per_run_ids`] order (the system's summaries, then
    /// the ones derived from the series), or why the run failed.
    pub outcome: Result<Vec<f64>, RunFailure>,
}

/// Values of one window of output times `k0..k0 + times`: `column(m, k)` is metric m at
/// output time k over the good runs, in run order. It holds each group's piece of the window
/// as stored (`[time][metric][run of group]`), so a window of series held in memory is read
/// without copying them.
pub struct Window<'a> {
    pub k0: usize,
    pub times: usize,
    metrics: usize,
    runs: usize,
    /// Per group: its runs and its values at the window's times.
    pieces: Vec<(usize, &'a [f64])>,
}

impl Window<'_> {
    pub fn column(&self, m: usize, k: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.runs);
        let i = (k - self.k0) * self.metrics + m;
        for &(g_runs, values) in &self.pieces {
            out.extend_from_slice(&values[i * g_runs..(i + 1) * g_runs]);
        }
        out
    }

    pub fn ks(&self) -> std::ops::Range<usize> {
        self.k0..self.k0 + self.times
    }
}

enum Backing {
    /// Each group's values.
    Memory(Vec<Vec<f64>>),
    /// Groups one after the other in a file (removed when the store is dropped).
    File { file: Mutex<File>, path: PathBuf },
    /// Each group's series where a chunk file holds them (the files stay; their owner removes
    /// them once the tables are written).
    Chunks(Vec<ChunkSeries>),
}

/// Where a chunk file holds the series of its good runs: one group of the store. The series
/// are run-major there (`[run][metric][time]`, little-endian f64), so a window of output
/// times is one read of `times` values per run and metric.
#[derive(Debug, Clone)]
pub struct ChunkSeries {
    pub path: PathBuf,
    /// Byte offset of the first value (output time 0) of metric m of the chunk's j-th good
    /// run at `[j * metrics + m]`.
    pub starts: Vec<u64>,
}

impl ChunkSeries {
    /// Output times `k0..k0 + times` of the chunk's series into `piece`, laid out like a
    /// group in memory (`[time][metric][run of chunk]`).
    fn read_window(&self, metrics: usize, k0: usize, piece: &mut [f64]) -> std::io::Result<()> {
        use std::os::unix::fs::FileExt;
        let context = |e: std::io::Error| {
            std::io::Error::new(e.kind(), format!("{}: {e}", self.path.display()))
        };
        let runs = self.starts.len() / metrics.max(1);
        if runs == 0 {
            return Ok(());
        }
        let times = piece.len() / (metrics * runs);
        let f = File::open(&self.path).map_err(context)?;
        let mut raw = vec![0u8; times * 8];
        for (i, &start) in self.starts.iter().enumerate() {
            let (j, m) = (i / metrics, i % metrics);
            f.read_exact_at(&mut raw, start + 8 * k0 as u64)
                .map_err(context)?;
            for (k, b) in raw.chunks_exact(8).enumerate() {
                piece[(k * metrics + m) * runs + j] =
                    f64::from_le_bytes(b.try_into().expect("8 bytes"));
            }
        }
        Ok(())
    }
}

/// The good runs' series, in run order, in groups laid out `[time][metric][run of group]`.
pub struct SeriesStore {
    metrics: usize,
    times: usize,
    /// Runs per group (the last may have fewer).
    group_runs: Vec<usize>,
    backing: Backing,
    /// (north, east, m): metric m is the radial error `north.hypot(east)` bit for bit in every
    /// value held (see [`RadialCheck`]).
    radial: Vec<(usize, usize, usize)>,
}

impl SeriesStore {
    fn empty(metrics: usize, times: usize) -> SeriesStore {
        SeriesStore {
            metrics,
            times,
            group_runs: Vec::new(),
            backing: Backing::Memory(Vec::new()),
            radial: Vec::new(),
        }
    }

    /// The metric that is the radial error of metrics `north` and `east` bit for bit in every
    /// run and at every time, if the records showed one.
    pub fn radial_metric(&self, north: usize, east: usize) -> Option<usize> {
        self.radial
            .iter()
            .find(|(n, e, _)| (*n, *e) == (north, east))
            .map(|(_, _, m)| *m)
    }

    /// Good runs held.
    pub fn runs(&self) -> usize {
        self.group_runs.iter().sum()
    }

    pub fn times(&self) -> usize {
        self.times
    }

    /// Whether the series are in a spill file (else in memory or in chunk files).
    pub fn spilled(&self) -> bool {
        matches!(self.backing, Backing::File { .. })
    }

    /// Whether the series are read from the chunk files they came from.
    pub fn in_chunk_files(&self) -> bool {
        matches!(self.backing, Backing::Chunks(_))
    }

    /// The spill file, when the series are in one (what an I/O error is about; an error
    /// reading a chunk file names that file itself).
    pub fn path(&self) -> Option<&Path> {
        match &self.backing {
            Backing::File { path, .. } => Some(path),
            Backing::Memory(_) | Backing::Chunks(_) => None,
        }
    }

    fn group_values(&self, g: usize) -> usize {
        self.group_runs[g] * self.metrics * self.times
    }

    fn held_bytes(&self) -> usize {
        match &self.backing {
            Backing::Memory(groups) => groups.iter().map(|g| g.len() * 8).sum(),
            Backing::File { .. } | Backing::Chunks(_) => 0,
        }
    }

    fn add_group(&mut self, runs: usize, values: Vec<f64>) -> std::io::Result<()> {
        self.group_runs.push(runs);
        match &mut self.backing {
            Backing::Memory(groups) => groups.push(values),
            Backing::File { file, .. } => {
                let f = file.get_mut().expect("spill file lock");
                f.seek(SeekFrom::End(0))?;
                f.write_all(as_bytes(&values))?;
            }
            Backing::Chunks(_) => unreachable!("a store of chunk files takes chunks only"),
        }
        Ok(())
    }

    /// Moves the groups held in memory to a new file at `path`.
    fn spill_to(&mut self, path: &Path) -> std::io::Result<()> {
        // A new file (never through a name planted as a link), removed again if the disk
        // cannot take the series: a failed spill leaves nothing on a full disk.
        let mut f = new_spill_file(path)?;
        if let Backing::Memory(groups) = &self.backing {
            if let Err(e) = groups.iter().try_for_each(|g| f.write_all(as_bytes(g))) {
                drop(f);
                let _ = std::fs::remove_file(path);
                return Err(e);
            }
        }
        self.backing = Backing::File {
            file: Mutex::new(f),
            path: path.to_path_buf(),
        };
        Ok(())
    }

    /// Output times per window so that a window takes about `budget_bytes` (at least one).
    /// A window read from chunk files costs one read per run and metric, so it takes up to
    /// the in-memory limit instead: the memory a study just under the limit holds anyway
    /// (on the 24-h tolerance study at 20 000 runs, 7 windows instead of 28).
    pub fn window_times(&self, budget_bytes: usize) -> usize {
        let budget_bytes = if self.in_chunk_files() {
            budget_bytes.max(spill_above_bytes())
        } else {
            budget_bytes
        };
        let per_time = (self.metrics * self.runs() * 8).max(1);
        (budget_bytes / per_time).clamp(1, self.times.max(1))
    }

    /// Output times `k0..k1` of every group as one window: the groups' own values when held
    /// in memory, else read from the spill file into `buf` (resized).
    pub fn read_window<'a>(
        &'a self,
        k0: usize,
        k1: usize,
        buf: &'a mut Vec<f64>,
    ) -> std::io::Result<Window<'a>> {
        let (m, times) = (self.metrics, k1 - k0);
        // Times k0..k1 of a group: values [k0·m·g_runs, k1·m·g_runs), contiguous.
        let range = |g_runs: usize| (k0 * m * g_runs, k1 * m * g_runs);
        let pieces = match &self.backing {
            Backing::Memory(groups) => self
                .group_runs
                .iter()
                .zip(groups)
                .map(|(&g_runs, values)| {
                    let (a, b) = range(g_runs);
                    (g_runs, &values[a..b])
                })
                .collect(),
            Backing::File { file, .. } => {
                buf.clear();
                buf.resize(times * m * self.runs(), 0.0);
                let mut f = file.lock().expect("spill file lock");
                let (mut offset_values, mut rest) = (0u64, buf.as_mut_slice());
                let mut pieces = Vec::with_capacity(self.group_runs.len());
                for (g, &g_runs) in self.group_runs.iter().enumerate() {
                    let (a, b) = range(g_runs);
                    let (piece, tail) = rest.split_at_mut(b - a);
                    f.seek(SeekFrom::Start((offset_values + a as u64) * 8))?;
                    f.read_exact(as_bytes_mut(piece))?;
                    pieces.push((g_runs, &*piece));
                    rest = tail;
                    offset_values += self.group_values(g) as u64;
                }
                pieces
            }
            Backing::Chunks(chunks) => {
                use rayon::prelude::*;
                buf.clear();
                buf.resize(times * m * self.runs(), 0.0);
                let mut parts: Vec<&'a mut [f64]> = Vec::with_capacity(chunks.len());
                let mut rest = buf.as_mut_slice();
                for &g_runs in &self.group_runs {
                    let (piece, tail) = rest.split_at_mut(times * m * g_runs);
                    parts.push(piece);
                    rest = tail;
                }
                // Chunk files read on the thread pool: from the page cache, a few hundred
                // bytes per run and metric.
                parts
                    .par_iter_mut()
                    .zip(chunks)
                    .try_for_each(|(piece, c)| c.read_window(m, k0, piece))?;
                self.group_runs
                    .iter()
                    .zip(parts)
                    .map(|(&g_runs, piece)| -> (usize, &'a [f64]) { (g_runs, piece) })
                    .collect()
            }
        };
        Ok(Window {
            k0,
            times,
            metrics: m,
            runs: self.runs(),
            pieces,
        })
    }

    /// Metric m at output time k over the good runs, in run order.
    pub fn column(&self, m: usize, k: usize) -> std::io::Result<Vec<f64>> {
        let mut buf = Vec::new();
        let w = self.read_window(k, k + 1, &mut buf)?;
        Ok(w.column(m, k))
    }
}

impl Drop for SeriesStore {
    fn drop(&mut self) {
        if let Backing::File { path, .. } = &self.backing {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Creates the spill file with O_EXCL: a name left by a killed run, or a link planted there,
/// is unlinked first (the link, never its target) rather than written through.
fn new_spill_file(path: &Path) -> std::io::Result<File> {
    let open = || {
        File::options()
            .read(true)
            .write(true)
            .create_new(true)
            .open(path)
    };
    match open() {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(path)?;
            open()
        }
        other => other,
    }
}

fn as_bytes(v: &[f64]) -> &[u8] {
    // SAFETY: f64 has no padding and every bit pattern is a valid u8 sequence; same length.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

fn as_bytes_mut(v: &mut [f64]) -> &mut [u8] {
    // SAFETY: every bit pattern of 8 bytes is a valid f64 (the file holds what `as_bytes` wrote).
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

/// A finished study's runs: one row per run, in run order, and the good runs' series.
pub struct StudyData {
    pub rows: Vec<RunRow>,
    pub series: SeriesStore,
}

impl StudyData {
    /// From records held in memory (the series are copied; nothing is spilled).
    pub fn from_records(view: &StudyView, records: &[RunRecord]) -> StudyData {
        let mut b = StudyDataBuilder::new(view, None);
        for r in records {
            b.push(r.clone())
                .expect("nothing is written without a spill file");
        }
        b.finish().expect("nothing is written without a spill file")
    }

    pub fn runs(&self) -> usize {
        self.rows.len()
    }

    /// Indices (into `rows`) of the runs that succeeded: the order of the series' runs.
    pub fn ok_rows(&self) -> Vec<usize> {
        (0..self.rows.len())
            .filter(|&i| self.rows[i].outcome.is_ok())
            .collect()
    }

    pub fn failed(&self) -> usize {
        self.rows.iter().filter(|r| r.outcome.is_err()).count()
    }

    pub fn failures(&self) -> impl Iterator<Item = (usize, &RunFailure)> {
        self.rows
            .iter()
            .filter_map(|r| r.outcome.as_ref().err().map(|e| (r.run, e)))
    }
}

/// Output times per block of a group's transposition (a task of the thread pool).
const FLUSH_TIMES: usize = 64;

/// Writes times `k0..` of the runs' series into `block`, laid out `[time][metric][run]`
/// (as many times as it holds).
fn transpose(series: &[RunSeries], metrics: usize, k0: usize, block: &mut [f64]) {
    let runs = series.len();
    let times = block.len() / (metrics * runs);
    // Eight runs at a time: each (time, metric) gets 8 neighbouring values (one cache line)
    // while the 8 series are read in order.
    for (b, eight) in series.chunks(8).enumerate() {
        let j0 = 8 * b;
        for mi in 0..metrics {
            let rows: Vec<&[f64]> = eight
                .iter()
                .map(|s| &s.metrics[mi][k0..k0 + times])
                .collect();
            for k in 0..times {
                let out = &mut block[(k * metrics + mi) * runs + j0..][..rows.len()];
                for (o, row) in out.iter_mut().zip(&rows) {
                    *o = row[k];
                }
            }
        }
    }
}

/// Which metric of the runs seen so far is a position pair's radial error √(N² + E²) bit for
/// bit at every time: the per-time position statistics then take that metric's sorted values
/// instead of checking it again at each time. Checked while the growth rate's radial errors
/// (libm's hypot after the settling window) are at hand; before the window by
/// [`super::is_radial`].
#[derive(Debug, Clone, Copy)]
struct RadialCheck {
    north: usize,
    east: usize,
    metric: RadialMetric,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum RadialMetric {
    /// No run seen yet.
    Unknown,
    /// Metric m in every run so far.
    Is(usize),
    /// Some run had no such metric.
    Not,
}

/// Builds [`StudyData`] from records pushed in run order.
pub struct StudyDataBuilder {
    metrics: usize,
    times: usize,
    derived: Vec<DerivedKind>,
    first_settled: usize,
    t_h: Vec<f64>,
    rows: Vec<RunRow>,
    pending: Vec<RunSeries>,
    store: SeriesStore,
    /// Per position pair with a growth column, which metric has been its radial error so far.
    radial: Vec<RadialCheck>,
    spill: Option<PathBuf>,
    spill_above_bytes: usize,
}

/// Whether a record's series all hold `times` values (what a window read from a chunk file
/// assumes).
fn full_length(s: &RunSeries, times: usize) -> bool {
    s.metrics.iter().all(|m| m.len() == times)
}

impl StudyDataBuilder {
    /// `spill`: the file to move the series to once they exceed [`SPILL_ABOVE_BYTES`] (None:
    /// keep them in memory).
    pub fn new(view: &StudyView, spill: Option<PathBuf>) -> StudyDataBuilder {
        let first_settled = super::first_settled(view);
        StudyDataBuilder {
            metrics: view.metrics.len(),
            times: view.times_s.len(),
            derived: derived_ids(view).into_iter().map(|(_, k)| k).collect(),
            first_settled,
            t_h: view.times_s[first_settled..]
                .iter()
                .map(|t| t / 3600.0)
                .collect(),
            rows: Vec::new(),
            pending: Vec::with_capacity(GROUP_RUNS),
            store: SeriesStore::empty(view.metrics.len(), view.times_s.len()),
            radial: Vec::new(),
            spill,
            spill_above_bytes: spill_above_bytes(),
        }
    }

    /// Spill beyond `bytes` instead of [`spill_above_bytes`] (tests use 0 to spill at once).
    pub fn spill_above(mut self, bytes: usize) -> StudyDataBuilder {
        self.spill_above_bytes = bytes;
        self
    }

    /// Series read from the chunk files they arrive from ([`StudyDataBuilder::push_chunk`])
    /// instead of held or spilled.
    pub fn series_in_chunk_files(mut self) -> StudyDataBuilder {
        self.store.backing = Backing::Chunks(Vec::new());
        self
    }

    /// Takes one record apart (records must come in run order).
    pub fn push(&mut self, record: RunRecord) -> std::io::Result<()> {
        assert!(
            !self.store.in_chunk_files(),
            "a store of chunk files takes chunks"
        );
        if let Some(s) = self.take_apart(record) {
            self.pending.push(s);
            if self.pending.len() == GROUP_RUNS {
                self.flush()?;
            }
        }
        Ok(())
    }

    /// Takes a chunk file's records apart (chunks must come in run order); `chunk` says where
    /// the file holds the good runs' series. A store not of chunk files takes the records
    /// as [`StudyDataBuilder::push`] does.
    pub fn push_chunk(
        &mut self,
        records: Vec<RunRecord>,
        chunk: ChunkSeries,
    ) -> std::io::Result<()> {
        if !self.store.in_chunk_files() {
            return records.into_iter().try_for_each(|r| self.push(r));
        }
        let mut good = 0;
        for r in records {
            if let Some(s) = self.take_apart(r) {
                if s.metrics.len() != self.metrics || !full_length(&s, self.times) {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!(
                            "a run's series do not have {} metrics of {} output times",
                            self.metrics, self.times
                        ),
                    ));
                }
                good += 1;
            }
        }
        assert_eq!(
            chunk.starts.len(),
            good * self.metrics,
            "one start per series"
        );
        if good > 0 {
            self.store.group_runs.push(good);
            if let Backing::Chunks(chunks) = &mut self.store.backing {
                chunks.push(chunk);
            }
        }
        Ok(())
    }

    /// Keeps a record's row (its per-run quantities computed from its series) and hands back
    /// its series if it succeeded.
    fn take_apart(&mut self, record: RunRecord) -> Option<RunSeries> {
        let RunRecord {
            run,
            drawn,
            outcome,
        } = record;
        let (outcome, series) = match outcome {
            Ok(s) => {
                let mut values = s.summary.clone();
                for i in 0..self.derived.len() {
                    let v = self.derived_value(i, &s, &values);
                    values.push(v);
                }
                (Ok(values), Some(s))
            }
            Err(e) => (Err(e), None),
        };
        self.rows.push(RunRow {
            run,
            drawn,
            outcome,
        });
        series
    }

    /// Derived per-run quantity `i` of one run's series (see [`derived_ids`]). A growth rate
    /// takes the radial error after the settling window; the same values, and the roots
    /// before it, tell which metric is that radial error (see [`RadialCheck`]).
    /// `before` holds the run's per-run quantities so far (a verdict judges one of them).
    fn derived_value(&mut self, i: usize, s: &RunSeries, before: &[f64]) -> f64 {
        match &self.derived[i] {
            DerivedKind::Final(m) => s.metrics[*m][self.times - 1],
            DerivedKind::Verdict { quantity, limit } => {
                if limit.passes(before[*quantity]) {
                    1.0
                } else {
                    0.0
                }
            }
            DerivedKind::Growth(pair) => {
                let (north, east) = (&s.metrics[pair.north], &s.metrics[pair.east]);
                let r: Vec<f64> = (self.first_settled..self.times)
                    .map(|k| north[k].hypot(east[k]))
                    .collect();
                let (pn, pe) = (pair.north, pair.east);
                let at = match self
                    .radial
                    .iter()
                    .position(|c| (c.north, c.east) == (pn, pe))
                {
                    Some(at) => at,
                    None => {
                        self.radial.push(RadialCheck {
                            north: pn,
                            east: pe,
                            metric: RadialMetric::Unknown,
                        });
                        self.radial.len() - 1
                    }
                };
                let first_settled = self.first_settled;
                let is = |m: usize| {
                    let v = &s.metrics[m];
                    v.len() == north.len()
                        && super::is_radial(
                            &v[..first_settled],
                            &north[..first_settled],
                            &east[..first_settled],
                        )
                        && v[first_settled..]
                            .iter()
                            .zip(&r)
                            .all(|(a, b)| a.to_bits() == b.to_bits())
                };
                let check = &mut self.radial[at];
                check.metric = match check.metric {
                    RadialMetric::Unknown => match (0..s.metrics.len()).find(|&m| is(m)) {
                        Some(m) => RadialMetric::Is(m),
                        None => RadialMetric::Not,
                    },
                    RadialMetric::Is(m) if !is(m) => RadialMetric::Not,
                    kept => kept,
                };
                growth_rate(&self.t_h, &r)
            }
        }
    }

    /// Moves the pending runs' series into a time-major group of the store.
    fn flush(&mut self) -> std::io::Result<()> {
        use rayon::prelude::*;
        let runs = self.pending.len();
        if runs == 0 {
            return Ok(());
        }
        let (m, t) = (self.metrics, self.times);
        let mut values = vec![0.0; runs * m * t];
        // Blocks of output times are contiguous in the group: transposed on the thread pool.
        let pending = &self.pending;
        values
            .par_chunks_mut((FLUSH_TIMES * m * runs).max(1))
            .enumerate()
            .for_each(|(b, block)| transpose(pending, m, FLUSH_TIMES * b, block));
        self.pending.clear();
        self.store.add_group(runs, values)?;
        if let Some(path) = &self.spill {
            if !self.store.spilled() && self.store.held_bytes() > self.spill_above_bytes {
                self.store.spill_to(path)?;
            }
        }
        Ok(())
    }

    pub fn finish(mut self) -> std::io::Result<StudyData> {
        self.flush()?;
        self.store.radial = self
            .radial
            .iter()
            .filter_map(|c| match c.metric {
                RadialMetric::Is(m) => Some((c.north, c.east, m)),
                _ => None,
            })
            .collect();
        Ok(StudyData {
            rows: std::mem::take(&mut self.rows),
            series: std::mem::replace(&mut self.store, SeriesStore::empty(0, 0)),
        })
    }
}
