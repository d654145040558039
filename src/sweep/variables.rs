//! `[sweep]`: design variables and their levels, the cells they make (full factorial or one at
//! a time), and how a cell's value is written into the study file before it is read.
//!
//! ```toml
//! [sweep]
//! design = "full_factorial"            # or "one_at_a_time" (each variable alone, the others as written)
//! [[sweep.variable]]
//! path = "compass.pendulosity_n_m.tol_pct"   # a [P] value, or a tolerance width: .tol_pct, .tol_abs, .std
//! levels = [0.5, 1.0, 2.0, 5.0]
//! [[sweep.variable]]
//! path = "compass.horizontal_damping_n_m_s.tol_pct"
//! from = 5.0                           # or a range: from, to, count (evenly spaced)
//! to = 20.0
//! count = 4
//! ```
//!
//! A variable may also take strings: a design file (`path = "compass.design"`, `levels =
//! ["designs/liquid_damped.toml", "designs/hsc_electric.toml"]`, each resolved relative to the
//! study file) or a choice such as `compass.variant`. Its cells are labelled by the string (a
//! design by its file stem, `hsc_electric`); it has no order, so the allocation passes over it.
//! A key a design writes (`compass.pendulosity_n_m.tol_pct`) can be swept as if the study wrote
//! it: each cell takes it from its own design and sets the level.
//!
//! A cell is the study file with each swept key set to the cell's level, read and validated
//! like any study: a level a parameter cannot take is a config error naming the cell. Run i of
//! every cell draws the same random inputs whatever its design (common random numbers: a
//! parameter's stream is keyed by its path, which a design does not change).

use crate::config::include::{design_table, DESIGN_SECTIONS};
use crate::config::{ConfigError, Section};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Most cells a sweep may have (and most levels of one variable): every cell is a full study,
/// read and validated when the file is loaded.
pub const MAX_CELLS: usize = 10_000;

/// How the cells combine the variables' levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignKind {
    /// Every combination of levels.
    FullFactorial,
    /// Each variable over its levels with the others as the study file writes them.
    OneAtATime,
}

/// One swept variable: a key path of the study file and its levels.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Variable {
    pub path: String,
    /// The levels; for a variable over strings, their indices 0, 1, … into `strings`.
    pub levels: Vec<f64>,
    /// The value the study file writes at `path` (None when the file gives none; for strings,
    /// its index when it is one of the levels).
    pub as_written: Option<f64>,
    /// The levels of a variable over strings, as written (None for a numeric variable).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strings: Option<Vec<String>>,
    /// `cost_per_unit`: what one unit of the level below its largest costs (tightening a
    /// tolerance by a point), for the frontier's cheapest combination (`super::frontier`).
    /// Absent from the manifest without it, so the config hash of a sweep without it is
    /// unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_per_unit: Option<f64>,
}

impl Variable {
    /// How a cell's value of this variable reads in tables and messages: the number, or the
    /// string (a design file by its stem: `designs/hsc_electric.toml` → `hsc_electric`).
    pub fn label(&self, value: f64) -> String {
        match &self.strings {
            None => format!("{value}"),
            Some(s) if value.is_finite() && value >= 0.0 && (value as usize) < s.len() => {
                label_of(&s[value as usize])
            }
            Some(_) => "(as written)".into(),
        }
    }

    pub fn is_categorical(&self) -> bool {
        self.strings.is_some()
    }
}

/// A string level's label: a `.toml` path by its file stem, anything else as written.
pub fn label_of(level: &str) -> String {
    match level.strip_suffix(".toml") {
        Some(_) => Path::new(level)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| level.to_string()),
        None => level.to_string(),
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepConfig {
    pub design: DesignKind,
    pub variables: Vec<Variable>,
    /// The study file (string levels that are design files are relative to its folder).
    #[serde(skip)]
    pub file: PathBuf,
}

/// One cell: its index and the value of every variable in it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CellCoords {
    pub cell: usize,
    /// One per variable, in the sweep's order (the value written in the file for a variable
    /// a one-at-a-time cell does not vary; NaN if the file has none).
    pub values: Vec<f64>,
    /// Index of the variable this cell varies (one at a time only).
    pub varied: Option<usize>,
}

/// Reads `[sweep]` and its `[sweep.specification]` or `[[sweep.specification]]` (None when
/// the study has no sweep).
pub fn read_sweep(
    root: &Section,
    table: &Table,
) -> Result<Option<(SweepConfig, Vec<super::spec::Specification>)>, ConfigError> {
    let Some(s) = root.opt_section("sweep")? else {
        return Ok(None);
    };
    let design = [DesignKind::FullFactorial, DesignKind::OneAtATime]
        [s.choice("design", &["full_factorial", "one_at_a_time"], Some(0))?];
    let mut variables = Vec::new();
    // The study file with the variables read so far set, as a cell sets them.
    let mut cumulative = table.clone();
    cumulative.remove("sweep");
    for (i, v) in s.array_of_sections("variable")?.iter().enumerate() {
        let path = v
            .opt_str("path")?
            .ok_or_else(|| {
                v.error(
                    "path",
                    "missing; expected a key path such as \"compass.pendulosity_n_m.tol_pct\"",
                )
            })?
            .to_string();
        let strings = match v.raw("levels") {
            Some(Value::Array(a)) if a.first().is_some_and(Value::is_str) => {
                let l = v.opt_strings("levels")?.unwrap_or_default();
                if v.has("from") {
                    return Err(v.error(
                        "from",
                        "give either `levels` or `from`/`to`/`count`, not both",
                    ));
                }
                Some(l)
            }
            _ => None,
        };
        let levels = match (v.has("levels"), v.has("from")) {
            (true, false) if strings.is_some() => (0..strings.as_ref().map_or(0, Vec::len))
                .map(|k| k as f64)
                .collect(),
            (true, false) => v.f64_list("levels")?,
            (false, true) => {
                let from = v.f64_in("from", None, crate::sampling::Domain::ANY)?;
                let to = v.f64_in("to", None, crate::sampling::Domain::ANY)?;
                let count = v
                    .opt_u64("count")?
                    .ok_or_else(|| v.error("count", "missing; expected a whole number ≥ 2"))?;
                if count < 2 {
                    return Err(
                        v.error("count", format!("expected a whole number ≥ 2, got {count}"))
                    );
                }
                if count > MAX_CELLS as u64 {
                    return Err(v.error(
                        "count",
                        format!("expected at most {MAX_CELLS} levels (a sweep has at most {MAX_CELLS} cells), got {count}"),
                    ));
                }
                let levels: Vec<f64> = (0..count)
                    .map(|k| from + (to - from) * k as f64 / (count - 1) as f64)
                    .collect();
                if levels.iter().any(|x| !x.is_finite()) {
                    return Err(v.error(
                        "to",
                        format!("the range from = {from} to = {to} overflows: expected levels that are finite numbers"),
                    ));
                }
                levels
            }
            (true, true) => {
                return Err(v.error(
                    "from",
                    "give either `levels` or `from`/`to`/`count`, not both",
                ))
            }
            (false, false) => {
                return Err(v.error(
                    "levels",
                    "missing; expected a list of levels or `from`, `to`, `count`",
                ))
            }
        };
        if levels.is_empty() {
            return Err(v.error("levels", "expected at least one level, got an empty list"));
        }
        // Two equal levels make two identical cells, whose differences are exactly 0.
        if let Some((k, x)) = strings
            .iter()
            .flatten()
            .enumerate()
            .find(|(k, x)| strings.as_ref().is_some_and(|s| s[..*k].contains(x)))
        {
            return Err(v.error(
                "levels",
                format!(
                    "expected distinct levels, got \"{x}\" twice (level {k} repeats an earlier one)"
                ),
            ));
        }
        if levels.len() > MAX_CELLS {
            return Err(v.error(
                "levels",
                format!("expected at most {MAX_CELLS} levels (a sweep has at most {MAX_CELLS} cells), got {}", levels.len()),
            ));
        }
        if let Some((k, x)) = levels
            .iter()
            .enumerate()
            .find(|(k, x)| levels[..*k].contains(x))
        {
            return Err(v.error(
                "levels",
                format!(
                    "expected distinct levels, got {x} twice (level {k} repeats an earlier one)"
                ),
            ));
        }
        // Every cell runs the same timing, runs and seed: the manifest records one study
        // section for the sweep, and cells of different lengths would not compare.
        if let Some(key) = path.strip_prefix("study.") {
            return Err(v.error(
                "path",
                format!("\"{path}\" cannot be swept: study.{key} is the same in every cell (sweep the instrument, vessel, sea or compliance keys; run studies of different timing, runs or seed as separate studies)"),
            ));
        }
        if variables.iter().any(|o: &Variable| o.path == path) {
            return Err(v.error("path", format!("\"{path}\" is swept twice")));
        }
        // The path must name a value of the study file (checked on a copy), and it must still
        // name one after the variables before it are set (as every cell sets them in turn:
        // `x.std` turns a number `x` into a normal distribution, which has no `x.tol_pct`).
        let mut probe = table.clone();
        probe.remove("sweep");
        let file = v.file();
        let as_written = match &strings {
            Some(s) => set_string(&mut probe, &path, &s[0], file).map(|old| {
                old.and_then(|o| s.iter().position(|x| *x == o))
                    .map(|k| k as f64)
            }),
            None => set_level(&mut probe, &path, levels[0], file),
        }
        .map_err(|reason| v.error("path", reason))?;
        match &strings {
            Some(s) => set_string(&mut cumulative, &path, &s[0], file).map(|_| None),
            None => set_level(&mut cumulative, &path, levels[0], file),
        }
        .map_err(|reason| {
            v.error(
                "path",
                format!(
                    "{reason}, once the variables before it are set (a cell sets sweep.variable[0] to [{}] first): it conflicts with one of them",
                    i.saturating_sub(1)
                ),
            )
        })?;
        let cost_per_unit = match v.opt_f64("cost_per_unit")? {
            Some(c) if strings.is_some() => {
                return Err(v.error(
                    "cost_per_unit",
                    format!("applies to a numeric variable (a cost per unit of its level): \"{path}\" takes strings, got {c}"),
                ))
            }
            Some(c) if !(c.is_finite() && c >= 0.0) => {
                return Err(v.error(
                    "cost_per_unit",
                    format!("expected a cost ≥ 0 per unit of the level below its largest, got {c}"),
                ))
            }
            c => c,
        };
        v.finish()?;
        variables.push(Variable {
            path,
            levels,
            as_written,
            strings,
            cost_per_unit,
        });
    }
    if variables.is_empty() {
        return Err(s.error(
            "variable",
            "missing; expected at least one [[sweep.variable]]",
        ));
    }
    let cells = match design {
        DesignKind::FullFactorial => variables
            .iter()
            .fold(1usize, |n, v| n.saturating_mul(v.levels.len())),
        DesignKind::OneAtATime => variables.iter().map(|v| v.levels.len()).sum(),
    };
    if cells > MAX_CELLS {
        return Err(s.error(
            "variable",
            format!(
                "expected at most {MAX_CELLS} cells, got {cells} (the variables' levels {})",
                match design {
                    DesignKind::FullFactorial => "multiplied",
                    DesignKind::OneAtATime => "added",
                }
            ),
        ));
    }
    if design == DesignKind::OneAtATime {
        if let Some(v) = variables.iter().find(|v| v.as_written.is_none()) {
            return Err(s.error(
                "design",
                format!("one_at_a_time keeps unvaried variables as the file writes them, but the file gives no value at \"{}\"", v.path),
            ));
        }
    }
    let spec = super::spec::read_specifications(&s)?;
    s.finish()?;
    Ok(Some((
        SweepConfig {
            design,
            variables,
            file: s.file().to_path_buf(),
        },
        spec,
    )))
}

impl SweepConfig {
    /// The cells in order: full factorial with the last variable fastest; one at a time
    /// variable by variable.
    pub fn cells(&self) -> Vec<CellCoords> {
        let mut out = Vec::new();
        match self.design {
            DesignKind::FullFactorial => {
                let total: usize = self.variables.iter().map(|v| v.levels.len()).product();
                for c in 0..total {
                    let mut rest = c;
                    let mut values = vec![0.0; self.variables.len()];
                    for (j, v) in self.variables.iter().enumerate().rev() {
                        values[j] = v.levels[rest % v.levels.len()];
                        rest /= v.levels.len();
                    }
                    out.push(CellCoords {
                        cell: c,
                        values,
                        varied: None,
                    });
                }
            }
            DesignKind::OneAtATime => {
                for (j, v) in self.variables.iter().enumerate() {
                    for &level in &v.levels {
                        let mut values: Vec<f64> = self
                            .variables
                            .iter()
                            .map(|o| o.as_written.unwrap_or(f64::NAN))
                            .collect();
                        values[j] = level;
                        out.push(CellCoords {
                            cell: out.len(),
                            values,
                            varied: Some(j),
                        });
                    }
                }
            }
        }
        out
    }

    /// The study file of one cell: `table` without `[sweep]`, every variable set to its value.
    /// An error (the variable's index and the reason) when a path does not take its value;
    /// [`read_sweep`] checks that every path does.
    /// Strings (a design) are set first, so that a numeric variable sets a key of the cell's
    /// own design.
    pub fn cell_table(&self, table: &Table, cell: &CellCoords) -> Result<Table, (usize, String)> {
        let mut t = table.clone();
        t.remove("sweep");
        let vars = || self.variables.iter().zip(&cell.values).enumerate();
        for (k, (v, value)) in vars() {
            if let (Some(s), true) = (&v.strings, value.is_finite()) {
                set_string(&mut t, &v.path, &s[*value as usize], &self.file)
                    .map_err(|reason| (k, reason))?;
            }
        }
        for (k, (v, value)) in vars() {
            if v.strings.is_none() && value.is_finite() {
                set_level(&mut t, &v.path, *value, &self.file).map_err(|reason| (k, reason))?;
            }
        }
        Ok(t)
    }
}

/// Sets a string at a dotted key path the study file (or the design it names) writes as a
/// string; returns the string written there before.
pub fn set_string(
    root: &mut Table,
    path: &str,
    level: &str,
    file: &Path,
) -> Result<Option<String>, String> {
    take_from_design(root, path, file);
    let (parent, key) = match path.rsplit_once('.') {
        Some((p, k)) => (Some(p), k),
        None => (None, path),
    };
    let mut table = root;
    if let Some(parent) = parent {
        let segs: Vec<&str> = parent.split('.').collect();
        for (i, seg) in segs.iter().enumerate() {
            if !matches!(table.get(*seg), Some(Value::Table(_))) {
                return Err(format!(
                    "{}the study file has no table \"{parent}\" (of \"{path}\"): a string level is set at a key of a table (such as compass.design)",
                    did_you_mean(table.keys().map(String::as_str), seg, &segs[..i])
                ));
            }
            table = match table.get_mut(*seg) {
                Some(Value::Table(t)) => t,
                _ => unreachable!("checked just above"),
            };
        }
    }
    match table.get_mut(key) {
        Some(Value::String(old)) => Ok(Some(std::mem::replace(old, level.to_string()))),
        Some(v) => Err(format!(
            "\"{path}\" is {} in the study file: string levels need a string there",
            v.type_str()
        )),
        None => Err(format!(
            "{}the study file has no key \"{path}\" (a swept key must be written in the file: write the first level there)",
            did_you_mean(table.keys().map(String::as_str), key, &parent.map(|p| p.split('.').collect::<Vec<_>>()).unwrap_or_default())
        )),
    }
}

/// [`set_path`], where a key the study takes from a design (`[compass] design = …`) and does
/// not write itself is first copied from the design ([`take_from_design`]) and then set.
pub fn set_level(
    root: &mut Table,
    path: &str,
    level: f64,
    file: &Path,
) -> Result<Option<f64>, String> {
    take_from_design(root, path, file);
    set_path(root, path, level)
}

/// Copies the key of `path` from the design the section names into the study's section when
/// the study does not write it (which changes nothing: the study's keys override the
/// design's), so that a sweep can set it.
pub fn take_from_design(root: &mut Table, path: &str, file: &Path) {
    for section in DESIGN_SECTIONS {
        let Some(rest) = path.strip_prefix(section).and_then(|r| r.strip_prefix('.')) else {
            continue;
        };
        let key = rest.split(['.', '[']).next().unwrap_or(rest);
        let needs = matches!(root.get(section), Some(Value::Table(t)) if t.contains_key("design") && !t.contains_key(key));
        if !needs {
            continue;
        }
        if let Some(v) = design_table(root, section, file).and_then(|d| d.get(key).cloned()) {
            if let Some(Value::Table(t)) = root.get_mut(section) {
                t.insert(key.to_string(), v);
            }
        }
    }
}

/// "did you mean \"compass.pendulosity_n_m\"? " when a key of the table at `prefix` is near
/// the mistyped `key` (as for every other config key), else "".
fn did_you_mean<'k>(keys: impl Iterator<Item = &'k str>, key: &str, prefix: &[&str]) -> String {
    let keys: Vec<&str> = keys.collect();
    keys.iter()
        .find(|k| crate::config::is_near(k, key))
        .map(|k| {
            let mut full: Vec<&str> = prefix.to_vec();
            full.push(k);
            format!("did you mean \"{}\"? ", full.join("."))
        })
        .unwrap_or_default()
}

/// Where a parameter given as a table keeps its value: the key a sweep of the parameter
/// itself (not of a width) sets.
const VALUE_KEYS: [&str; 4] = ["nominal", "mean", "median", "value"];
/// Widths a sweep can set on a parameter written as a plain number (turning it into a
/// tolerance or a normal distribution about that number).
const WIDTH_KEYS: [&str; 3] = ["tol_pct", "tol_abs", "std"];

fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Sets the value at a dotted key path (`a.b[2].c`) of a study file to `level`; returns the
/// value written there before (None if none). A path naming a parameter written as a table
/// sets its nominal/mean/median; a width key on a parameter written as a number turns it into
/// `{ nominal, tol_pct }` (or `{ dist = "normal", mean, std }`).
pub fn set_path(root: &mut Table, path: &str, level: f64) -> Result<Option<f64>, String> {
    let segs: Vec<&str> = path.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("\"{path}\" is not a key path"));
    }
    let mut table = root;
    for (i, seg) in segs.iter().enumerate() {
        let (key, index) = match seg.split_once('[') {
            Some((k, rest)) => {
                let n: usize = rest
                    .strip_suffix(']')
                    .and_then(|n| n.parse().ok())
                    .ok_or_else(|| format!("\"{seg}\" in \"{path}\": expected name[index]"))?;
                (k, Some(n))
            }
            None => (*seg, None),
        };
        let last = i + 1 == segs.len();
        if last && index.is_none() {
            return match table.get_mut(key) {
                Some(Value::Table(t)) => {
                    let k = VALUE_KEYS
                        .iter()
                        .find(|k| t.contains_key(**k))
                        .ok_or_else(|| format!("\"{path}\" is a table without {}", VALUE_KEYS.join("/")))?;
                    let old = t.get(*k).and_then(number);
                    t.insert(k.to_string(), Value::Float(level));
                    Ok(old)
                }
                Some(Value::Integer(old)) => {
                    // A key the study reads as a whole number keeps its type.
                    if level.fract() != 0.0 || level.abs() > 2f64.powi(53) {
                        return Err(format!(
                            "\"{path}\" is a whole number in the study file: expected whole-number levels, got {level}"
                        ));
                    }
                    let was = *old as f64;
                    *old = level as i64;
                    Ok(Some(was))
                }
                Some(v) => {
                    let old = number(v).ok_or_else(|| format!("\"{path}\" is not a number"))?;
                    *v = Value::Float(level);
                    Ok(Some(old))
                }
                None if WIDTH_KEYS.contains(&key) => Err(format!(
                    "the study file gives no \"{key}\" at \"{path}\"; write the parameter with its width first"
                )),
                None => Err(format!(
                    "{}the study file has no key \"{path}\" (a swept key must be written in the file)",
                    did_you_mean(table.keys().map(String::as_str).chain(WIDTH_KEYS), key, &segs[..i])
                )),
            };
        }
        // A width of a parameter written as a plain number.
        if i + 2 == segs.len() && index.is_none() && WIDTH_KEYS.contains(&segs[i + 1]) {
            if let Some(v) = table.get(key).and_then(number) {
                let mut t = Table::new();
                match segs[i + 1] {
                    "std" => {
                        t.insert("dist".into(), Value::String("normal".into()));
                        t.insert("mean".into(), Value::Float(v));
                    }
                    _ => {
                        t.insert("nominal".into(), Value::Float(v));
                    }
                }
                t.insert(segs[i + 1].to_string(), Value::Float(level));
                table.insert(key.to_string(), Value::Table(t));
                return Ok(None);
            }
        }
        if !table.contains_key(key) {
            return Err(format!(
                "{}the study file has no key \"{}\" (of \"{path}\")",
                did_you_mean(table.keys().map(String::as_str), key, &segs[..i]),
                segs[..=i].join(".")
            ));
        }
        let next = table.get_mut(key).expect("checked just above");
        table = match (next, index) {
            (Value::Table(t), None) => t,
            (Value::Array(a), Some(n)) => {
                let len = a.len();
                match a.get_mut(n) {
                    Some(Value::Table(t)) => t,
                    _ => {
                        return Err(format!(
                            "\"{seg}\" in \"{path}\": no table at index {n} (of {len})"
                        ))
                    }
                }
            }
            _ => {
                return Err(format!(
                    "\"{}\" in \"{path}\" is not a table",
                    segs[..=i].join(".")
                ))
            }
        };
    }
    unreachable!("the last segment returns")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: &str) -> Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn set_path_sets_values_nominals_widths_and_legs() {
        let mut x = t("[c]\na = 1.0\nb = { nominal = 2.0, tol_pct = 1.0 }\nd = 3\n[[v.legs]]\ns = 5.0\n[[v.legs]]\ns = 6.0\n");
        assert_eq!(set_path(&mut x, "c.a", 9.0), Ok(Some(1.0)));
        assert_eq!(set_path(&mut x, "c.b", 2.5), Ok(Some(2.0)));
        assert_eq!(set_path(&mut x, "c.b.tol_pct", 4.0), Ok(Some(1.0)));
        assert_eq!(set_path(&mut x, "c.d.tol_pct", 2.0), Ok(None));
        assert_eq!(set_path(&mut x, "v.legs[1].s", 7.0), Ok(Some(6.0)));
        assert_eq!(x["c"]["b"]["nominal"].as_float(), Some(2.5));
        assert_eq!(x["c"]["d"]["nominal"].as_float(), Some(3.0));
        assert_eq!(x["c"]["d"]["tol_pct"].as_float(), Some(2.0));
        assert_eq!(x["v"]["legs"][1]["s"].as_float(), Some(7.0));
        assert!(set_path(&mut x, "c.zz", 1.0)
            .unwrap_err()
            .contains("no key"));
        assert!(set_path(&mut x, "v.legs[5].s", 1.0)
            .unwrap_err()
            .contains("index 5"));
    }

    #[test]
    fn full_factorial_has_every_combination_last_variable_fastest() {
        let s = SweepConfig {
            design: DesignKind::FullFactorial,
            variables: vec![
                Variable {
                    path: "a".into(),
                    levels: vec![1.0, 2.0],
                    as_written: None,
                    strings: None,
                    cost_per_unit: None,
                },
                Variable {
                    path: "b".into(),
                    levels: vec![10.0, 20.0, 30.0],
                    as_written: None,
                    strings: None,
                    cost_per_unit: None,
                },
            ],
            file: PathBuf::new(),
        };
        let c = s.cells();
        assert_eq!(c.len(), 6);
        assert_eq!(c[1].values, vec![1.0, 20.0]);
        assert_eq!(c[3].values, vec![2.0, 10.0]);
        let o = SweepConfig {
            design: DesignKind::OneAtATime,
            variables: vec![
                Variable {
                    path: "a".into(),
                    levels: vec![1.0, 2.0],
                    as_written: Some(1.5),
                    strings: None,
                    cost_per_unit: None,
                },
                Variable {
                    path: "b".into(),
                    levels: vec![10.0],
                    as_written: Some(15.0),
                    strings: None,
                    cost_per_unit: None,
                },
            ],
            file: PathBuf::new(),
        };
        let c = o.cells();
        assert_eq!(c.len(), 3);
        assert_eq!(
            (c[2].values.clone(), c[2].varied),
            (vec![1.5, 10.0], Some(1))
        );
    }
}
