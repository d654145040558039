//! The chunk file's binary format: every record of a chunk bit for bit, framed by a header
//! and an end mark, closed by a CRC-32 (module docs of [`crate::shard`]). The records come
//! first (run, drawn values, status, per-run quantities or the failure), then the good runs'
//! series in one block laid out time-major (`[time][metric][run]`), so the tables read a
//! window of times from a chunk file in one read.

use super::{io, ShardError, ShardManifest};
use crate::analysis::data::ChunkSeries;
use crate::record::{FailureKind, RunFailure, RunRecord, RunSeries};
use std::ops::Range;
use std::path::Path;

const MAGIC: &[u8; 8] = b"GYROMCK3";
/// The magic of the first format, which had no checksum: recognised to say so.
const MAGIC_V1: &[u8; 8] = b"GYROMCK1";
/// The magic of the second format (series run-major, beside each record): recognised to say
/// so.
const MAGIC_V2: &[u8; 8] = b"GYROMCK2";
const END: &[u8; 8] = b"GYROMEND";

struct ChunkEncoder(Vec<u8>);

impl ChunkEncoder {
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

struct ChunkDecoder<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> ChunkDecoder<'a> {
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

/// The bytes of a chunk file holding `records` (the runs `runs`, in order). The good runs'
/// series must share one grid: as many metrics of as many values each (what a study's kernel
/// gives; panics otherwise).
pub fn encode_chunk(hash: &str, seed: u64, runs: &Range<usize>, records: &[RunRecord]) -> Vec<u8> {
    let good: Vec<&RunSeries> = records
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let metrics = good.first().map_or(0, |s| s.metrics.len());
    let times = good
        .first()
        .and_then(|s| s.metrics.first())
        .map_or(0, Vec::len);
    assert!(
        good.iter()
            .all(|s| s.metrics.len() == metrics && s.metrics.iter().all(|m| m.len() == times)),
        "a chunk's series share one grid"
    );
    let series_bytes = 8 * metrics * times * good.len();
    let mut e = ChunkEncoder(Vec::with_capacity(96 + records.len() * 1024 + series_bytes));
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
    e.u64(metrics as u64);
    e.u64(times as u64);
    e.u64(good.len() as u64);
    for k in 0..times {
        for m in 0..metrics {
            for s in &good {
                e.0.extend_from_slice(&s.metrics[m][k].to_bits().to_le_bytes());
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

/// [`decode_chunk`] with where the bytes hold the good runs' series: the byte offset of the
/// time-major block ([`ChunkSeries::offset`]).
pub fn decode_chunk_located(
    bytes: &[u8],
    hash: &str,
    seed: u64,
    runs: &Range<usize>,
) -> Result<(Vec<RunRecord>, u64), String> {
    if bytes.starts_with(MAGIC_V1) {
        return Err("a chunk file of an earlier gyromc format, without a checksum".into());
    }
    if bytes.starts_with(MAGIC_V2) {
        return Err("a chunk file of an earlier gyromc format (series beside each run)".into());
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
    let mut d = ChunkDecoder { b: bytes, at: 0 };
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
    for i in runs.clone() {
        let run = d.u64()? as usize;
        if run != i {
            return Err(format!("record of run {run} where run {i} belongs"));
        }
        let drawn = d.f64s()?;
        let outcome = match d.u8()? {
            0 => Ok(RunSeries {
                metrics: Vec::new(),
                summary: d.f64s()?,
            }),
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
    let (metrics, times, good) = (d.u64()? as usize, d.u64()? as usize, d.u64()? as usize);
    if good != out.iter().filter(|r| r.outcome.is_ok()).count() {
        return Err(format!(
            "series of {good} runs for another number of good runs"
        ));
    }
    let values = metrics
        .checked_mul(times)
        .and_then(|v| v.checked_mul(good))
        .filter(|v| v.saturating_mul(8) <= bytes.len() - d.at)
        .ok_or("series beyond the file")?;
    let offset = d.at as u64;
    let block = d.take(8 * values)?;
    let value = |i: usize| {
        f64::from_bits(u64::from_le_bytes(
            block[8 * i..8 * i + 8].try_into().expect("8 bytes"),
        ))
    };
    let mut j = 0;
    for r in &mut out {
        if let Ok(s) = &mut r.outcome {
            s.metrics = (0..metrics)
                .map(|m| {
                    (0..times)
                        .map(|k| value((k * metrics + m) * good + j))
                        .collect()
                })
                .collect();
            j += 1;
        }
    }
    if d.take(8)? != END || d.at != bytes.len() {
        return Err("no end mark".into());
    }
    Ok((out, offset))
}

pub(super) fn read_chunk(
    path: &Path,
    m: &ShardManifest,
    runs: &Range<usize>,
) -> Result<Vec<RunRecord>, ShardError> {
    read_chunk_located(path, m, runs).map(|(records, _)| records)
}

/// [`read_chunk`] with where the file holds the good runs' series.
pub(super) fn read_chunk_located(
    path: &Path,
    m: &ShardManifest,
    runs: &Range<usize>,
) -> Result<(Vec<RunRecord>, ChunkSeries), ShardError> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    let (records, offset) =
        decode_chunk_located(&bytes, &m.config_hash, m.seed, runs).map_err(|detail| {
            ShardError::Corrupt {
                path: path.to_path_buf(),
                detail,
            }
        })?;
    let chunk = ChunkSeries {
        path: path.to_path_buf(),
        offset,
        runs: records.iter().filter(|r| r.outcome.is_ok()).count(),
    };
    Ok((records, chunk))
}
