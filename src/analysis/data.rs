//! A finished study's runs as the analysis reads them, in bounded memory: one [`RunRow`] per
//! run (drawn values, per-run quantities or why it failed) and the good runs' series in a
//! [`SeriesStore`], read a window of output times at a time.
//!
//! Records arrive in run order, a block at a time ([`StudyDataBuilder::push`]), straight from
//! the kernel or from chunk files, and are dropped once taken apart. A study whose series fit
//! in [`SPILL_ABOVE_BYTES`] keeps them in memory, in groups of [`GROUP_RUNS`] runs laid out
//! time-major (`[time][metric][run]`); a larger one read from chunk files keeps only where
//! each chunk file holds its runs' series ([`ChunkSeries`], time-major there too) and reads a
//! window of times straight from the chunk files, one read per file, so the series are on
//! disk once (the chunk files, the checkpoint) instead of twice. A record is condensed first
//! ([`RunCondenser`]): its per-run quantities computed from the series at every output time,
//! its series kept only at the times of the per-time tables (`study.stats_interval_s`). Records pushed without a chunk file are spilled to a file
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

/// Runs per chunk the runner hands a thread (`runner::CHUNK_RUNS`) and a chunk file holds at
/// least (one block of the lane kernel).
pub const BASE_CHUNK_RUNS: usize = 8;
/// Chunk files a study of many runs is cut into, about: beyond it the chunks grow instead.
const CHUNK_FILES: usize = 2048;
/// Most runs of a chunk, in units of [`BASE_CHUNK_RUNS`].
const MAX_CHUNK_FACTOR: usize = 32;

/// Runs per chunk file of a study of `runs` runs: 8 up to 16 384 runs, then a whole multiple
/// of 8 so that the study has about 2 048 chunk files (at most 256 runs a chunk). A
/// window of the tables' times costs one read per chunk file, so fewer, larger files keep the
/// statistics' reads from growing with the square of the runs; a chunk of 256 runs is a few
/// seconds of work lost to a kill. The tables do not depend on it (records are taken in run
/// order); every shard of a study cuts the same way.
pub fn chunk_runs_for(runs: usize) -> usize {
    BASE_CHUNK_RUNS * (runs / (BASE_CHUNK_RUNS * CHUNK_FILES)).clamp(1, MAX_CHUNK_FACTOR)
}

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

    /// The first `n` values of [`Window::column`] (all of them when there are fewer good
    /// runs), without building the whole column: a few runs' values kept for the whole study
    /// (the example runs) must not hold a column's worth of capacity each.
    pub fn column_head(&self, m: usize, k: usize, n: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(n.min(self.runs));
        let i = (k - self.k0) * self.metrics + m;
        for &(g_runs, values) in &self.pieces {
            let take = (n - out.len()).min(g_runs);
            if take == 0 {
                break;
            }
            out.extend_from_slice(&values[i * g_runs..i * g_runs + take]);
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

/// Where a chunk file holds the series of its good runs: one group of the store. The file
/// keeps them time-major (`[time][metric][run of chunk]`, little-endian f64) from byte
/// `offset` on, laid out like a group in memory, so a window of times is one read per chunk
/// file whatever the number of runs in it.
#[derive(Debug, Clone)]
pub struct ChunkSeries {
    pub path: PathBuf,
    /// Byte offset of the first value (time 0, metric 0, the chunk's first good run).
    pub offset: u64,
    /// The chunk's good runs.
    pub runs: usize,
}

impl ChunkSeries {
    /// Times `k0..k0 + times` of the chunk's series into `piece` (`times · metrics · runs`
    /// values), laid out like a group in memory (`[time][metric][run of chunk]`).
    fn read_window(&self, metrics: usize, k0: usize, piece: &mut [f64]) -> std::io::Result<()> {
        use std::os::unix::fs::FileExt;
        let context = |e: std::io::Error| {
            std::io::Error::new(e.kind(), format!("{}: {e}", self.path.display()))
        };
        if self.runs == 0 || piece.is_empty() {
            return Ok(());
        }
        let at = self.offset + 8 * (k0 * metrics * self.runs) as u64;
        let f = File::open(&self.path).map_err(context)?;
        f.read_exact_at(as_bytes_mut(piece), at).map_err(context)?;
        for x in piece.iter_mut() {
            *x = f64::from_bits(u64::from_le(x.to_bits()));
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

    /// Bytes of one output time of every metric over the good runs (what a window holds per
    /// time when it is read from a file).
    pub fn time_bytes(&self) -> usize {
        self.metrics * self.runs() * 8
    }

    /// Output times per window so that a window takes about `budget_bytes` (at least one).
    /// A window read from the spill file or from chunk files is a copy of that size, whatever
    /// the number of runs, so peak memory does not grow with the series beyond it.
    pub fn window_times(&self, budget_bytes: usize) -> usize {
        (budget_bytes / self.time_bytes().max(1)).clamp(1, self.times.max(1))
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
/// bit at every time of the tables: the per-time position statistics then take that metric's
/// sorted values instead of checking it again at each time. Before the settling window the
/// test is [`super::is_radial`], from it on libm's hypot bit for bit.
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

/// Turns a run's record as the kernel gives it (series at every output time) into the record
/// the chunk files keep and the tables read: the summary extended by the per-run quantities
/// derived from the series ([`derived_ids`]: final values, growth rates over every output
/// time after the settling window, verdicts), so it holds every [`super::per_run_ids`] value,
/// and the series only at the tables' times ([`StudyView::times_s`], every `stride`-th output
/// time). The per-run quantities therefore do not depend on `study.stats_interval_s`.
#[derive(Debug, Clone)]
pub struct RunCondenser {
    derived: Vec<DerivedKind>,
    /// Output times of a run's series.
    times: usize,
    first_settled: usize,
    /// Hours of the output times from the settled one on (the growth rate's abscissae).
    t_h: Vec<f64>,
    stride: usize,
}

impl RunCondenser {
    pub fn new(view: &StudyView) -> RunCondenser {
        let first_settled = super::first_settled(view);
        RunCondenser {
            derived: derived_ids(view).into_iter().map(|(_, k)| k).collect(),
            times: view.output_times_s.len(),
            first_settled,
            t_h: view.output_times_s[first_settled..]
                .iter()
                .map(|t| t / 3600.0)
                .collect(),
            stride: view.stats_stride(),
        }
    }

    /// The record the chunk files keep (see [`RunCondenser`]); a failed run's is unchanged.
    pub fn condense(&self, record: RunRecord) -> RunRecord {
        let RunRecord {
            run,
            drawn,
            outcome,
        } = record;
        let outcome = outcome.map(|s| {
            let mut summary = s.summary.clone();
            for kind in &self.derived {
                let v = self.derived_value(kind, &s, &summary);
                summary.push(v);
            }
            let metrics = if self.stride == 1 {
                s.metrics
            } else {
                s.metrics
                    .iter()
                    .map(|m| super::every_nth(m, self.stride))
                    .collect()
            };
            RunSeries { metrics, summary }
        });
        RunRecord {
            run,
            drawn,
            outcome,
        }
    }

    /// Derived per-run quantity `kind` of one run's series at every output time. `before`
    /// holds the run's per-run quantities so far (a verdict judges one of them).
    fn derived_value(&self, kind: &DerivedKind, s: &RunSeries, before: &[f64]) -> f64 {
        match kind {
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
                growth_rate(&self.t_h, &r)
            }
        }
    }
}

/// Builds [`StudyData`] from records pushed in run order.
pub struct StudyDataBuilder {
    metrics: usize,
    /// Times of the tables: what a condensed record's series hold.
    times: usize,
    condenser: RunCondenser,
    /// The first of the tables' times from the settling window on.
    first_settled: usize,
    rows: Vec<RunRow>,
    pending: Vec<RunSeries>,
    store: SeriesStore,
    /// Per position pair with a growth column, which metric has been its radial error so far.
    radial: Vec<RadialCheck>,
    spill: Option<PathBuf>,
    spill_above_bytes: usize,
}

/// Whether a record's series are `metrics` series of `times` values each (what a window
/// read from a chunk file assumes).
fn full_length(s: &RunSeries, metrics: usize, times: usize) -> bool {
    s.metrics.len() == metrics && s.metrics.iter().all(|m| m.len() == times)
}

impl StudyDataBuilder {
    /// `spill`: the file to move the series to once they exceed [`SPILL_ABOVE_BYTES`] (None:
    /// keep them in memory).
    pub fn new(view: &StudyView, spill: Option<PathBuf>) -> StudyDataBuilder {
        let radial = derived_ids(view)
            .into_iter()
            .filter_map(|(_, k)| match k {
                DerivedKind::Growth(p) => Some(RadialCheck {
                    north: p.north,
                    east: p.east,
                    metric: RadialMetric::Unknown,
                }),
                _ => None,
            })
            .collect();
        StudyDataBuilder {
            metrics: view.metrics.len(),
            times: view.times_s.len(),
            condenser: RunCondenser::new(view),
            first_settled: view
                .times_s
                .iter()
                .position(|t| *t >= view.settling_window_s)
                .unwrap_or(0),
            rows: Vec::new(),
            pending: Vec::with_capacity(GROUP_RUNS),
            store: SeriesStore::empty(view.metrics.len(), view.times_s.len()),
            radial,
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

    /// Takes one record as the kernel gives it apart (records must come in run order).
    pub fn push(&mut self, record: RunRecord) -> std::io::Result<()> {
        let record = self.condenser.condense(record);
        self.push_condensed(record)
    }

    /// Takes one record as [`RunCondenser::condense`] gives it apart.
    fn push_condensed(&mut self, record: RunRecord) -> std::io::Result<()> {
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

    /// Takes a chunk file's records apart (chunks must come in run order; records as
    /// [`RunCondenser::condense`] gives them); `chunk` says where the file holds the good
    /// runs' series. A store not of chunk files takes the records as they are.
    pub fn push_chunk(
        &mut self,
        records: Vec<RunRecord>,
        chunk: ChunkSeries,
    ) -> std::io::Result<()> {
        let bad = |what: String| std::io::Error::new(std::io::ErrorKind::InvalidData, what);
        let quantities = self.condenser.derived.len();
        for r in &records {
            if let Ok(s) = &r.outcome {
                if !full_length(s, self.metrics, self.times) {
                    return Err(bad(format!(
                        "run {}: its series are not {} metrics of {} times",
                        r.run, self.metrics, self.times
                    )));
                }
                if s.summary.len() < quantities {
                    return Err(bad(format!("run {}: per-run quantities missing", r.run)));
                }
            }
        }
        if !self.store.in_chunk_files() {
            return records.into_iter().try_for_each(|r| self.push_condensed(r));
        }
        let mut good = 0;
        for r in records {
            if self.take_apart(r).is_some() {
                good += 1;
            }
        }
        assert_eq!(chunk.runs, good, "the chunk's series are its good runs'");
        if good > 0 {
            self.store.group_runs.push(good);
            if let Backing::Chunks(chunks) = &mut self.store.backing {
                chunks.push(chunk);
            }
        }
        Ok(())
    }

    /// Keeps a condensed record's row and hands back its series if it succeeded.
    fn take_apart(&mut self, record: RunRecord) -> Option<RunSeries> {
        let RunRecord {
            run,
            drawn,
            outcome,
        } = record;
        let (outcome, series) = match outcome {
            Ok(s) => {
                self.check_radial(&s);
                let RunSeries {
                    metrics,
                    mut summary,
                } = s;
                // Held to the end: no spare capacity (the derived quantities were pushed
                // onto the system's summaries, which may have doubled it).
                summary.shrink_to_fit();
                (
                    Ok(summary),
                    Some(RunSeries {
                        metrics,
                        summary: Vec::new(),
                    }),
                )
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

    /// Updates which metric is each growth pair's radial error (see [`RadialCheck`]) with one
    /// run's series at the tables' times.
    fn check_radial(&mut self, s: &RunSeries) {
        let first_settled = self.first_settled;
        for check in &mut self.radial {
            let (north, east) = (&s.metrics[check.north], &s.metrics[check.east]);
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
                        .zip(&north[first_settled..])
                        .zip(&east[first_settled..])
                        .all(|((a, n), e)| a.to_bits() == n.hypot(*e).to_bits())
            };
            check.metric = match check.metric {
                RadialMetric::Unknown => match (0..s.metrics.len()).find(|&m| is(m)) {
                    Some(m) => RadialMetric::Is(m),
                    None => RadialMetric::Not,
                },
                RadialMetric::Is(m) if !is(m) => RadialMetric::Not,
                kept => kept,
            };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_head_is_the_columns_first_values_across_groups_with_its_own_capacity() {
        // Oracle: `Window::column` truncated. Groups of 2, 3 and 4 runs, 2 metrics, times 4..6
        // of a window starting at time 4; value = 1000·run + 100·metric + time.
        let (metrics, k0, times, group_runs) = (2, 4, 2, [2usize, 3, 4]);
        let mut first_run = 0;
        let groups: Vec<Vec<f64>> = group_runs
            .iter()
            .map(|&g| {
                let mut v = vec![0.0; times * metrics * g];
                for k in 0..times {
                    for m in 0..metrics {
                        for j in 0..g {
                            v[(k * metrics + m) * g + j] =
                                (1000 * (first_run + j) + 100 * m + k0 + k) as f64;
                        }
                    }
                }
                first_run += g;
                v
            })
            .collect();
        let w = Window {
            k0,
            times,
            metrics,
            runs: first_run,
            pieces: group_runs
                .iter()
                .copied()
                .zip(groups.iter().map(|g| &g[..]))
                .collect(),
        };
        for k in w.ks() {
            for m in 0..metrics {
                let column = w.column(m, k);
                assert_eq!(column.len(), 9);
                assert_eq!(column[8], (8000 + 100 * m + k) as f64);
                for n in 0..12 {
                    let head = w.column_head(m, k, n);
                    assert_eq!(head, column[..n.min(9)], "m {m} k {k} n {n}");
                    assert!(head.capacity() <= n.max(1), "capacity {}", head.capacity());
                }
            }
        }
    }
}
