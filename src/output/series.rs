//! `series.parquet`, for users who plot individual runs: every good run's metrics at the output
//! times that are whole multiples of `study.series_interval_s` (off unless that key is set; a
//! whole multiple of `study.stats_interval_s` when that is set).
//! One row per (run, time): `run` (u32), `t_s`, then one column per metric (unit last in its
//! name), rows in run order then time order. Written while the records stream from the chunk
//! files, a row group per [`ROW_GROUP_ROWS`] rows, so memory stays bounded; the file sits
//! under a temporary name until [`SeriesWriter::finish`] renames it, so a half-written
//! `series.parquet` never looks complete.

use super::manifest::{Quantities, TableInfo};
use super::tables::{nullable, table_info};
use super::write::{ErrorSlot, OutputError, Recording};
use crate::record::RunRecord;
use crate::study::Study;
use polars::prelude::*;
use std::fs::File;
use std::path::{Path, PathBuf};

/// The table's file name.
pub const SERIES_FILE: &str = "series.parquet";
/// Rows buffered before a row group is written.
pub const ROW_GROUP_ROWS: usize = 1 << 16;

/// Streams `series.parquet`.
pub struct SeriesWriter {
    path: PathBuf,
    tmp: PathBuf,
    writer: BatchedWriter<Recording<File>>,
    /// The first I/O error of the file (a full disk), which the encoder does not report.
    io_error: ErrorSlot,
    /// Output-time indices written and their times.
    ks: Vec<usize>,
    times_s: Vec<f64>,
    names: Vec<String>,
    run: Vec<u32>,
    t_s: Vec<f64>,
    values: Vec<Vec<f64>>,
    rows: usize,
    schema: Schema,
    /// Renamed to its final name (else dropping removes the temporary file).
    done: bool,
}

impl Drop for SeriesWriter {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

fn polars_err(path: &Path) -> impl FnOnce(PolarsError) -> OutputError + '_ {
    move |source| OutputError::Polars {
        path: path.to_path_buf(),
        source,
    }
}

impl SeriesWriter {
    /// A writer for `dir/series.parquet` when the study asks for the series (else None); the
    /// file carries `metadata` like every table of the study, plus its columns' units.
    pub fn create(
        dir: &Path,
        study: &Study,
        mut metadata: Vec<(String, String)>,
    ) -> Result<Option<SeriesWriter>, OutputError> {
        let Some(every_s) = study.series_interval_s else {
            return Ok(None);
        };
        // The records hold their series at the tables' times (`study.stats_interval_s`, of
        // which `series_interval_s` is a whole multiple): indices into those.
        let times_s = study.stats_times_s();
        let every_stats_s = study.grid.output_interval_s * study.stats_stride() as f64;
        let stride = (every_s / every_stats_s).round().max(1.0) as usize;
        let ks: Vec<usize> = (0..times_s.len()).step_by(stride).collect();
        let names = study.system.metric_names();
        let mut units: std::collections::BTreeMap<String, &str> = study
            .system
            .metrics()
            .iter()
            .map(|m| (m.name.clone(), m.unit.symbol()))
            .collect();
        units.insert("t_s".into(), "s");
        metadata.push((
            "gyromc:column_units".to_string(),
            serde_json::to_string(&units).expect("units serialise"),
        ));
        let mut schema = Schema::default();
        schema.insert("run".into(), DataType::UInt32);
        schema.insert("t_s".into(), DataType::Float64);
        for n in &names {
            schema.insert(n.as_str().into(), DataType::Float64);
        }
        let path = dir.join(SERIES_FILE);
        let tmp = dir.join(format!(".{SERIES_FILE}.partial"));
        super::owned::claim(dir, [SERIES_FILE])?;
        let file = super::safe::create_fresh(&tmp).map_err(|source| OutputError::Io {
            path: tmp.clone(),
            source,
        })?;
        let (file, io_error) = Recording::new(file);
        let writer = ParquetWriter::new(file)
            .with_compression(ParquetCompression::Zstd(None))
            .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
            .batched(&schema)
            .map_err(polars_err(&tmp))?;
        Ok(Some(SeriesWriter {
            path,
            tmp,
            writer,
            io_error,
            times_s: ks.iter().map(|&k| times_s[k]).collect(),
            ks,
            values: vec![Vec::new(); names.len()],
            names,
            run: Vec::new(),
            t_s: Vec::new(),
            rows: 0,
            schema,
            done: false,
        }))
    }

    /// Adds a block of records (in run order, as the chunk files keep them: series at the
    /// tables' times); failed runs have no series and no rows.
    pub fn add(&mut self, records: &[RunRecord]) -> Result<(), OutputError> {
        for r in records {
            let Ok(s) = &r.outcome else { continue };
            for (&k, &t) in self.ks.iter().zip(&self.times_s) {
                self.run.push(r.run as u32);
                self.t_s.push(t);
                for (m, col) in self.values.iter_mut().enumerate() {
                    col.push(s.metrics[m][k]);
                }
            }
            if self.run.len() >= ROW_GROUP_ROWS {
                self.flush()?;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), OutputError> {
        let n = self.run.len();
        if n == 0 {
            return Ok(());
        }
        let mut cols = vec![
            Column::new("run".into(), std::mem::take(&mut self.run)),
            Column::new("t_s".into(), std::mem::take(&mut self.t_s)),
        ];
        for (name, col) in self.names.iter().zip(&mut self.values) {
            let v = std::mem::take(col);
            cols.push(Column::new(name.as_str().into(), nullable(v.into_iter())));
        }
        let df = DataFrame::new(n, cols).map_err(polars_err(&self.tmp))?;
        self.writer
            .write_batch(&df)
            .map_err(|e| self.io_error.explain(&self.tmp, e))?;
        self.rows += n;
        Ok(())
    }

    /// Writes the last rows and the footer, syncs, and renames the file to `series.parquet`;
    /// returns what the manifest lists for it.
    pub fn finish(mut self, quantities: &Quantities) -> Result<TableInfo, OutputError> {
        let result = (|| {
            self.flush()?;
            self.writer
                .finish()
                .map_err(|e| self.io_error.explain(&self.tmp, e))?;
            File::open(&self.tmp)
                .and_then(|f| f.sync_all())
                .map_err(|source| OutputError::Io {
                    path: self.tmp.clone(),
                    source,
                })?;
            // Listed again: preparing the directory for the tables dropped it with the
            // derived files of the run before.
            if let Some(dir) = self.path.parent() {
                super::owned::claim(dir, [SERIES_FILE])?;
            }
            std::fs::rename(&self.tmp, &self.path).map_err(|source| OutputError::Io {
                path: self.path.clone(),
                source,
            })
        })();
        result?;
        self.done = true;
        let mut info = table_info(&DataFrame::empty_with_schema(&self.schema), quantities);
        info.rows = self.rows;
        Ok(info)
    }
}
