//! `manifest.json`: what a results directory holds and where it came from. Written last (a
//! directory without it is incomplete) and read back by `report` and `compare`.

use crate::record::{MetricId, Role};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub tool: String,
    pub version: String,
    pub git_commit: Option<String>,
    pub config_file: String,
    pub study: String,
    pub seed: u64,
    pub runs: usize,
    pub runs_failed: usize,
    /// Failed runs by `error_kind` (kinds with none left out).
    #[serde(default)]
    pub failures_by_kind: BTreeMap<String, usize>,
    pub threads: usize,
    pub wall_time_s: f64,
    pub created_unix_s: u64,
    /// The study as resolved (every default filled in, config units).
    pub resolved_config: serde_json::Value,
    /// The system's per-time metrics and every per-run quantity, with unit and role.
    #[serde(default)]
    pub quantities: Quantities,
    /// Every table written: rows and columns (name, type, unit, role).
    pub tables: BTreeMap<String, TableInfo>,
    /// A sweep's design, variables, cells and specification (absent for a single study).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<serde_json::Value>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Quantities {
    /// Per-output-time metrics (`stats.parquet`'s `metric` values), in table order.
    pub metrics: Vec<MetricId>,
    /// Per-run quantities (`runs.parquet` columns after the parameters), in table order.
    pub per_run: Vec<MetricId>,
}

impl Quantities {
    /// The identity of a metric or per-run quantity by its column name.
    pub fn find(&self, name: &str) -> Option<&MetricId> {
        self.metrics
            .iter()
            .chain(&self.per_run)
            .find(|m| m.name == name)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TableInfo {
    pub rows: usize,
    pub columns: Vec<ColumnInfo>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ColumnInfo {
    pub name: String,
    pub dtype: String,
    /// Unit symbol when the column is one quantity in one unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<Role>,
}
