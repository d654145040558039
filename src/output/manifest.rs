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
    /// Computing and writing, in all (the sum of `phases_s`).
    pub wall_time_s: f64,
    /// Where the wall time went.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases_s: Option<Phases>,
    pub created_unix_s: u64,
    /// The study as resolved (every default filled in, config units).
    pub resolved_config: serde_json::Value,
    /// Parameters the file writes as a tolerance (`{ nominal = 0.2111, tol_pct = 2.0 }`), as
    /// written, by path (`resolved_config` has the distribution each resolves to).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inputs_as_written: BTreeMap<String, String>,
    /// [`config_hash`] of `resolved_config`; also in every Parquet file's metadata.
    #[serde(default)]
    pub config_hash: Option<String>,
    /// The system's per-time metrics and every per-run quantity, with unit and role.
    #[serde(default)]
    pub quantities: Quantities,
    /// Every table written: rows and columns (name, type, unit, role).
    pub tables: BTreeMap<String, TableInfo>,
    /// A sweep's design, variables, cells and specification (absent for a single study).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<serde_json::Value>,
    /// `gyromc run --verify-step`: each quantity's largest per-run difference between step_s
    /// and step_s/2 beside its narrowest 95 % interval (absent when not verified).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub numerical_error: Option<serde_json::Value>,
}

/// Wall time of a study's phases, in seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Phases {
    /// Sampling and integrating the runs, and writing their chunk files (shards: summed).
    pub simulate_s: f64,
    /// Reading the chunk files back into per-run rows and the series store (and writing
    /// `series.parquet`).
    pub read_chunks_s: f64,
    /// Computing every table.
    pub statistics_s: f64,
    /// Writing the Parquet files and the manifest.
    pub write_s: f64,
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

/// A stable identity of a resolved study: FNV-1a (64 bit) of its JSON written compactly with
/// object keys sorted, leaving out `source` (where the file was, not what it says), as
/// `fnv1a64:<16 hex digits>`. The same study (same config, seed, runs and overrides) gives the
/// same hash wherever its file lies and on any machine; any changed value changes it.
pub fn config_hash(resolved: &serde_json::Value) -> String {
    let mut v = resolved.clone();
    if let Some(m) = v.as_object_mut() {
        m.remove("source");
    }
    let mut text = String::new();
    canonical_json(&v, &mut text);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// Compact JSON with object keys in byte order (independent of the map type serde_json uses).
fn canonical_json(v: &serde_json::Value, out: &mut String) {
    use serde_json::Value;
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String((*k).clone()).to_string());
                out.push(':');
                canonical_json(&m[k.as_str()], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                canonical_json(x, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_hash_ignores_key_order_and_source_and_sees_any_value() {
        let a = serde_json::json!({"source": "a.toml", "seed": 1, "x": {"b": 1.5, "a": [1, 2]}});
        let b = serde_json::json!({"x": {"a": [1, 2], "b": 1.5}, "seed": 1, "source": "elsewhere/b.toml"});
        let c = serde_json::json!({"x": {"a": [1, 2], "b": 1.5}, "seed": 2, "source": "a.toml"});
        assert_eq!(config_hash(&a), config_hash(&b));
        assert_ne!(config_hash(&a), config_hash(&c));
        // FNV-1a 64 of "{}" (offset basis, then '{' and '}'), computed by hand.
        let mut h: u64 = 0xcbf29ce484222325;
        for byte in b"{}" {
            h = (h ^ *byte as u64).wrapping_mul(0x100000001b3);
        }
        assert_eq!(
            config_hash(&serde_json::json!({"source": "x"})),
            format!("fnv1a64:{h:016x}")
        );
        assert_eq!(config_hash(&a).len(), "fnv1a64:".len() + 16);
    }
}
