//! Reads a results directory back: the manifest and the tables `gyromc run` wrote.

use crate::output::manifest::{Manifest, Quantities};
use crate::record::MetricId;
use polars::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{0}: no such results directory")]
    NoDir(PathBuf),
    #[error("{0}: missing; expected a results directory written by `gyromc run` (rerun the study to get the analysis tables)")]
    Missing(PathBuf),
    #[error("{path}: {message}")]
    Bad { path: PathBuf, message: String },
    /// Two results `compare` cannot compare (different systems, nothing in common).
    #[error("{0}")]
    Incomparable(String),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}

/// A results directory's manifest and tables.
pub struct Results {
    pub dir: PathBuf,
    pub manifest: serde_json::Value,
    /// The quantities' identities (unit, role) as the manifest records them.
    pub quantities: Quantities,
    pub runs: DataFrame,
    pub stats: DataFrame,
    pub stats_ci: DataFrame,
    pub position: DataFrame,
    pub heading: DataFrame,
    pub summary: DataFrame,
    pub convergence: DataFrame,
    pub sensitivity: DataFrame,
    pub checks: Option<DataFrame>,
    /// A few individual runs' series (`example_runs.parquet`; absent from results written
    /// before gyromc kept them).
    pub examples: Option<DataFrame>,
}

/// The table files of a results directory, in the order the report lists them.
pub const TABLES: [&str; 10] = [
    "runs.parquet",
    "stats.parquet",
    "example_runs.parquet",
    "stats_ci.parquet",
    "position_stats.parquet",
    "heading_stats.parquet",
    "summary.parquet",
    "convergence.parquet",
    "sensitivity.parquet",
    "checks.parquet",
];

pub fn read_parquet(path: &Path) -> Result<DataFrame, ReportError> {
    let file = std::fs::File::open(path).map_err(|_| ReportError::Missing(path.to_path_buf()))?;
    ParquetReader::new(file)
        .finish()
        .map_err(|e| ReportError::Bad {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
}

/// Refuses a table that is not the one the manifest lists (replaced or copied in from
/// elsewhere): its rows, column names and types must be the manifest's.
fn match_manifest(
    path: &Path,
    df: &DataFrame,
    listed: Option<&crate::output::manifest::TableInfo>,
) -> Result<(), ReportError> {
    let bad = |message: String| ReportError::Bad {
        path: path.to_path_buf(),
        message: format!(
            "{message}; it is not the table manifest.json lists (rerun the study to get its tables)"
        ),
    };
    let Some(info) = listed else {
        return Err(bad("manifest.json does not list this table".into()));
    };
    if df.height() != info.rows {
        return Err(bad(format!(
            "{} rows where the manifest lists {}",
            df.height(),
            info.rows
        )));
    }
    let have: Vec<(String, String)> = df
        .columns()
        .iter()
        .map(|c| (c.name().to_string(), c.dtype().to_string()))
        .collect();
    let want: Vec<(String, String)> = info
        .columns
        .iter()
        .map(|c| (c.name.clone(), c.dtype.clone()))
        .collect();
    if have != want {
        let first = have
            .iter()
            .zip(&want)
            .find(|(h, w)| h != w)
            .map(|(h, w)| {
                format!(
                    "column `{}` ({}) where the manifest lists `{}` ({})",
                    h.0, h.1, w.0, w.1
                )
            })
            .unwrap_or_else(|| {
                format!(
                    "{} columns where the manifest lists {}",
                    have.len(),
                    want.len()
                )
            });
        return Err(bad(first));
    }
    Ok(())
}

impl Results {
    pub fn load(dir: &Path) -> Result<Results, ReportError> {
        if !dir.is_dir() {
            return Err(ReportError::NoDir(dir.to_path_buf()));
        }
        let mpath = dir.join("manifest.json");
        let text =
            std::fs::read_to_string(&mpath).map_err(|_| ReportError::Missing(mpath.clone()))?;
        let manifest: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| ReportError::Bad {
                path: mpath.clone(),
                message: format!("not valid JSON: {e}"),
            })?;
        let typed: Manifest =
            serde_json::from_value(manifest.clone()).map_err(|e| ReportError::Bad {
                path: mpath.clone(),
                message: format!("not a gyromc manifest: {e}"),
            })?;
        let t = |name: &str| {
            let path = dir.join(name);
            let df = read_parquet(&path)?;
            match_manifest(&path, &df, typed.tables.get(name))?;
            Ok::<_, ReportError>(df)
        };
        let checks_path = dir.join("checks.parquet");
        let optional = |name: &str| -> Result<Option<DataFrame>, ReportError> {
            match typed.tables.contains_key(name) {
                true => t(name).map(Some),
                false => Ok(None),
            }
        };
        Ok(Results {
            dir: dir.to_path_buf(),
            manifest,
            quantities: typed.quantities,
            runs: t("runs.parquet")?,
            stats: t("stats.parquet")?,
            stats_ci: t("stats_ci.parquet")?,
            position: t("position_stats.parquet")?,
            heading: t("heading_stats.parquet")?,
            summary: t("summary.parquet")?,
            convergence: t("convergence.parquet")?,
            sensitivity: t("sensitivity.parquet")?,
            checks: if checks_path.exists() {
                Some(t("checks.parquet")?)
            } else {
                None
            },
            examples: optional("example_runs.parquet")?,
        })
    }

    fn find(&self, name: &str) -> Option<&MetricId> {
        self.quantities.find(name)
    }

    /// A quantity's label and unit for captions and axes: "heading_error_deg" → ("heading
    /// error", "deg"), from the unit the manifest records, written as a reader writes it ("nmi/h").
    pub fn split_name(&self, name: &str) -> (String, String) {
        match self.find(name) {
            Some(id) => {
                let unit = id.unit.symbol();
                let head = name
                    .strip_suffix(unit)
                    .and_then(|h| h.strip_suffix('_'))
                    .unwrap_or(name);
                (head.replace('_', " "), id.unit.display().to_string())
            }
            None => (name.replace('_', " "), String::new()),
        }
    }

    /// The per-run column of a metric's final value, `<name without unit>_final_<unit>`, when
    /// `runs.parquet` has it.
    pub fn final_column(&self, metric: &str) -> Option<String> {
        let id = self.find(metric)?;
        let unit = id.unit.symbol();
        let head = metric.strip_suffix(unit)?.strip_suffix('_')?;
        let name = format!("{head}_final_{unit}");
        self.find(&name).map(|_| name)
    }

    /// (file name, frame) of every table present.
    pub fn tables(&self) -> Vec<(&'static str, &DataFrame)> {
        let mut v = vec![(TABLES[0], &self.runs), (TABLES[1], &self.stats)];
        if let Some(e) = &self.examples {
            v.push((TABLES[2], e));
        }
        v.extend([
            (TABLES[3], &self.stats_ci),
            (TABLES[4], &self.position),
            (TABLES[5], &self.heading),
            (TABLES[6], &self.summary),
            (TABLES[7], &self.convergence),
            (TABLES[8], &self.sensitivity),
        ]);
        if let Some(c) = &self.checks {
            v.push((TABLES[9], c));
        }
        v
    }
}

/// A float column as options (nulls and non-float columns give None).
pub fn f64s(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    match df
        .column(name)
        .ok()
        .and_then(|c| c.cast(&DataType::Float64).ok())
    {
        Some(c) => c
            .f64()
            .map(|ca| (0..ca.len()).map(|i| ca.get(i)).collect())
            .unwrap_or_default(),
        None => vec![None; df.height()],
    }
}

/// A string column (nulls as "").
pub fn strs(df: &DataFrame, name: &str) -> Vec<String> {
    match df.column(name).ok().and_then(|c| c.str().ok().cloned()) {
        Some(ca) => (0..ca.len())
            .map(|i| ca.get(i).unwrap_or("").to_string())
            .collect(),
        None => vec![String::new(); df.height()],
    }
}

/// A summary-style table (`quantity, t_s, statistic, n, value, lo, hi`) as rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub quantity: String,
    pub t_s: Option<f64>,
    pub statistic: String,
    pub n: usize,
    pub value: Option<f64>,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
}

pub fn summary_rows(df: &DataFrame) -> Vec<Row> {
    let (q, t, s, n) = (
        strs(df, "quantity"),
        f64s(df, "t_s"),
        strs(df, "statistic"),
        f64s(df, "n"),
    );
    let (v, lo, hi) = (f64s(df, "value"), f64s(df, "lo"), f64s(df, "hi"));
    (0..df.height())
        .map(|i| Row {
            quantity: q[i].clone(),
            t_s: t[i],
            statistic: s[i].clone(),
            n: n[i].unwrap_or(0.0) as usize,
            value: v[i],
            lo: lo[i],
            hi: hi[i],
        })
        .collect()
}

/// The row of quantity `q` and statistic `stat`.
pub fn get<'a>(rows: &'a [Row], q: &str, stat: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.quantity == q && r.statistic == stat)
}

pub fn value(rows: &[Row], q: &str, stat: &str) -> Option<f64> {
    get(rows, q, stat).and_then(|r| r.value)
}
