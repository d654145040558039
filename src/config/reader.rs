//! A path-aware reader over a parsed TOML table. Each section knows its dotted path, so every
//! error names the exact key; keys a section does not read are reported as unknown.

use super::error::ConfigError;
use crate::sampling::{Dist, Domain, Param};
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Shared state of one config file being read: its name and the parameter registry.
pub struct ReadContext {
    pub file: PathBuf,
    pub params: RefCell<Vec<Param>>,
}

impl ReadContext {
    pub fn new(file: &Path) -> Self {
        ReadContext {
            file: file.to_path_buf(),
            params: RefCell::new(Vec::new()),
        }
    }

    pub fn error(&self, key: &str, reason: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            file: self.file.clone(),
            key: key.to_string(),
            reason: reason.into(),
        }
    }
}

/// One TOML table at a known path.
pub struct Section<'a> {
    ctx: &'a ReadContext,
    path: String,
    table: &'a Table,
    read: RefCell<BTreeSet<String>>,
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn as_number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl<'a> Section<'a> {
    pub fn root(ctx: &'a ReadContext, table: &'a Table) -> Self {
        Section {
            ctx,
            path: String::new(),
            table,
            read: RefCell::new(BTreeSet::new()),
        }
    }

    /// The dotted path of `key` in this section.
    pub fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    pub fn error(&self, key: &str, reason: impl Into<String>) -> ConfigError {
        let mut reason = reason.into();
        // A key the file lacks but nearly has: a misspelling (`vertical_damping_nm`).
        if !self.table.contains_key(key) {
            if let Some(near) = self.table.keys().find(|k| is_near(k, key)) {
                reason.push_str(&format!(" (the file has `{near}`: did you mean `{key}`?)"));
            }
        }
        self.ctx.error(&self.key_path(key), reason)
    }

    fn get(&self, key: &str) -> Option<&'a Value> {
        self.read.borrow_mut().insert(key.to_string());
        self.table.get(key)
    }

    /// The value at `key` as written, without reading it (a reader that looks before it reads).
    pub fn raw(&self, key: &str) -> Option<&'a Value> {
        self.table.get(key)
    }

    /// The file this section is read from.
    pub fn file(&self) -> &Path {
        &self.ctx.file
    }

    pub fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    pub fn opt_f64(&self, key: &str) -> Result<Option<f64>, ConfigError> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => match as_number(v) {
                Some(x) if x.is_finite() => Ok(Some(x)),
                Some(x) => Err(self.error(key, format!("expected a finite number, got {x}"))),
                None => Err(self.error(key, format!("expected a number, got {}", type_name(v)))),
            },
        }
    }

    /// A fixed number that must lie in `domain`, with a default when absent.
    pub fn f64_in(
        &self,
        key: &str,
        default: Option<f64>,
        domain: Domain,
    ) -> Result<f64, ConfigError> {
        let x = match (self.opt_f64(key)?, default) {
            (Some(x), _) => x,
            (None, Some(d)) => d,
            (None, None) => return Err(self.error(key, "missing; expected a number")),
        };
        if !domain.contains(x) {
            return Err(self.error(
                key,
                format!("expected a value {}, got {x}", domain.describe()),
            ));
        }
        Ok(x)
    }

    pub fn opt_u64(&self, key: &str) -> Result<Option<u64>, ConfigError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Integer(i)) if *i >= 0 => Ok(Some(*i as u64)),
            Some(v) => Err(self.error(key, format!("expected a non-negative integer, got {v}"))),
        }
    }

    pub fn opt_bool(&self, key: &str) -> Result<Option<bool>, ConfigError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => {
                Err(self.error(key, format!("expected true or false, got {}", type_name(v))))
            }
        }
    }

    pub fn opt_str(&self, key: &str) -> Result<Option<&'a str>, ConfigError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => Err(self.error(key, format!("expected a string, got {}", type_name(v)))),
        }
    }

    /// A string that must be one of `choices`; returns its index.
    pub fn choice(
        &self,
        key: &str,
        choices: &[&str],
        default: Option<usize>,
    ) -> Result<usize, ConfigError> {
        match (self.opt_str(key)?, default) {
            (Some(s), _) => choices.iter().position(|c| *c == s).ok_or_else(|| {
                self.error(
                    key,
                    format!("expected one of {}, got \"{s}\"", quoted_list(choices)),
                )
            }),
            (None, Some(d)) => Ok(d),
            (None, None) => Err(self.error(
                key,
                format!("missing; expected one of {}", quoted_list(choices)),
            )),
        }
    }

    pub fn opt_section(&self, key: &str) -> Result<Option<Section<'a>>, ConfigError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(Section {
                ctx: self.ctx,
                path: self.key_path(key),
                table: t,
                read: RefCell::new(BTreeSet::new()),
            })),
            Some(v) => Err(self.error(key, format!("expected a table, got {}", type_name(v)))),
        }
    }

    /// A list of strings at `key` (None when absent).
    pub fn opt_strings(&self, key: &str) -> Result<Option<Vec<String>>, ConfigError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::String(s) => Ok(s.clone()),
                    v => Err(self.error(
                        &format!("{key}[{i}]"),
                        format!("expected a string, got {}", type_name(v)),
                    )),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(v) => Err(self.error(
                key,
                format!("expected a list of strings, got {}", type_name(v)),
            )),
        }
    }

    /// A list of numbers at `key` (required).
    pub fn f64_list(&self, key: &str) -> Result<Vec<f64>, ConfigError> {
        match self.get(key) {
            None => Err(self.error(key, "missing; expected a list of numbers")),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match as_number(v) {
                    Some(x) if x.is_finite() => Ok(x),
                    _ => Err(self.error(
                        &format!("{key}[{i}]"),
                        format!("expected a finite number, got {}", type_name(v)),
                    )),
                })
                .collect(),
            Some(v) => Err(self.error(
                key,
                format!("expected a list of numbers, got {}", type_name(v)),
            )),
        }
    }

    /// A list of lists of numbers at `key` (a matrix, row by row; required).
    pub fn f64_matrix(&self, key: &str) -> Result<Vec<Vec<f64>>, ConfigError> {
        match self.get(key) {
            None => Err(self.error(
                key,
                "missing; expected a list of rows, e.g. [[1.0, 0.5], [0.5, 1.0]]",
            )),
            Some(Value::Array(rows)) => rows
                .iter()
                .enumerate()
                .map(|(i, row)| match row {
                    Value::Array(items) => items
                        .iter()
                        .enumerate()
                        .map(|(j, v)| {
                            as_number(v).filter(|x| x.is_finite()).ok_or_else(|| {
                                self.error(
                                    &format!("{key}[{i}][{j}]"),
                                    format!("expected a finite number, got {}", type_name(v)),
                                )
                            })
                        })
                        .collect(),
                    v => Err(self.error(
                        &format!("{key}[{i}]"),
                        format!("expected a row (a list of numbers), got {}", type_name(v)),
                    )),
                })
                .collect(),
            Some(v) => Err(self.error(
                key,
                format!("expected a list of rows, got {}", type_name(v)),
            )),
        }
    }

    /// The sub-table `key`; a "missing section" error when it is absent.
    pub fn required_section(&self, key: &str) -> Result<Section<'a>, ConfigError> {
        self.opt_section(key)?
            .ok_or_else(|| self.error(key, "missing section"))
    }

    /// The sub-table `key`, or (when absent) `empty` at the same path, so that defaults
    /// still get their parameter paths.
    pub fn section_or_empty<'b>(
        &self,
        key: &str,
        empty: &'b Table,
    ) -> Result<Section<'b>, ConfigError>
    where
        'a: 'b,
    {
        Ok(match self.opt_section(key)? {
            Some(s) => s,
            None => Section {
                ctx: self.ctx,
                path: self.key_path(key),
                table: empty,
                read: RefCell::new(BTreeSet::new()),
            },
        })
    }

    /// An array of tables (`[[key]]`), each a section with path `key[i]`.
    pub fn array_of_sections(&self, key: &str) -> Result<Vec<Section<'a>>, ConfigError> {
        match self.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, item)| match item {
                    Value::Table(t) => Ok(Section {
                        ctx: self.ctx,
                        path: format!("{}[{i}]", self.key_path(key)),
                        table: t,
                        read: RefCell::new(BTreeSet::new()),
                    }),
                    v => Err(self.error(
                        &format!("{key}[{i}]"),
                        format!("expected a table, got {}", type_name(v)),
                    )),
                })
                .collect(),
            Some(v) => Err(self.error(
                key,
                format!("expected an array of tables, got {}", type_name(v)),
            )),
        }
    }

    /// `[key]` (one table) or `[[key]]` (an array of tables), both read as a list of sections
    /// (empty when absent): a key that may be given once or several times.
    pub fn table_or_array_of_sections(&self, key: &str) -> Result<Vec<Section<'a>>, ConfigError> {
        match self.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Table(_)) => Ok(self.opt_section(key)?.into_iter().collect()),
            Some(Value::Array(_)) => self.array_of_sections(key),
            Some(v) => Err(self.error(
                key,
                format!(
                    "expected a table ([{0}]) or an array of tables ([[{0}]]), got {1}",
                    self.key_path(key),
                    type_name(v)
                ),
            )),
        }
    }

    /// A numeric parameter: a number, or a distribution table in the parameter's unit:
    /// `{ dist = "normal", mean, std }`, `{ dist = "uniform", low, high }`,
    /// `{ dist = "truncated_normal", mean, std, low, high }`, `{ dist = "lognormal", median, sigma_ln }`,
    /// or the tolerance form `{ nominal, tol_pct | tol_abs }` (uniform over ±tol, or with
    /// `dist = "normal"` a normal with σ = tol/3 truncated at ±tol).
    pub fn param(
        &self,
        key: &str,
        default: Option<f64>,
        to_si: f64,
        domain: Domain,
    ) -> Result<Param, ConfigError> {
        let path = self.key_path(key);
        // The tolerance form as the file writes it (`{ nominal = 1.5, tol_pct = 2 }`), for
        // messages: it resolves to a uniform or truncated normal.
        let written = match self.table.get(key) {
            Some(Value::Table(t)) if t.contains_key("nominal") => Some(format!(
                "{{ {} }}",
                t.iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
            _ => None,
        };
        let dist = match self.get(key) {
            None => match default {
                Some(value) => Dist::Fixed { value },
                None => return Err(self.error(key, "missing; expected a number or a distribution table")),
            },
            Some(Value::Table(t)) => {
                let sub = Section { ctx: self.ctx, path: path.clone(), table: t, read: RefCell::new(BTreeSet::new()) };
                let d = sub.dist_table()?;
                sub.finish()?;
                d
            }
            Some(v) => match as_number(v) {
                Some(value) => Dist::Fixed { value },
                None => {
                    return Err(self.error(
                        key,
                        format!("expected a number or a distribution table such as {{ dist = \"normal\", mean = 1.0, std = 0.1 }}, got {}", type_name(v)),
                    ))
                }
            },
        };
        dist.validate().map_err(|r| self.ctx.error(&path, r))?;
        let nominal = dist.nominal();
        if !domain.contains(nominal) {
            return Err(self.ctx.error(
                &path,
                format!("expected a value {}, got {nominal}", domain.describe()),
            ));
        }
        // A bounded distribution must stay inside the domain; unbounded tails are checked per draw.
        let (lo, hi) = dist.support();
        if lo.is_finite() && hi.is_finite() && !(domain.contains(lo) && domain.contains(hi)) {
            return Err(self.ctx.error(
                &path,
                format!(
                    "distribution reaches [{lo}, {hi}], outside the allowed values ({})",
                    domain.describe()
                ),
            ));
        }
        let mut params = self.ctx.params.borrow_mut();
        let p = Param {
            id: params.len(),
            path,
            dist,
            to_si,
            domain,
            written,
        };
        params.push(p.clone());
        Ok(p)
    }

    fn dist_table(&self) -> Result<Dist, ConfigError> {
        let req = |k: &str| -> Result<f64, ConfigError> {
            self.opt_f64(k)?
                .ok_or_else(|| self.error(k, "missing; required by this distribution"))
        };
        if self.has("nominal") {
            let nominal = req("nominal")?;
            let tol = match (self.opt_f64("tol_pct")?, self.opt_f64("tol_abs")?) {
                (Some(p), None) if p < 0.0 => {
                    return Err(
                        self.error("tol_pct", format!("expected a tolerance ≥ 0 %, got {p}"))
                    )
                }
                (Some(p), None) => (p / 100.0 * nominal).abs(),
                (None, Some(a)) => a,
                _ => {
                    return Err(self.error(
                        "tol_pct",
                        "the tolerance form needs exactly one of `tol_pct` or `tol_abs`",
                    ))
                }
            };
            if tol < 0.0 {
                return Err(self.error("tol_abs", format!("expected a tolerance ≥ 0, got {tol}")));
            }
            let shape = self.choice("dist", &["uniform", "normal"], Some(0))?;
            return Ok(if shape == 0 {
                Dist::Uniform {
                    low: nominal - tol,
                    high: nominal + tol,
                }
            } else {
                Dist::TruncatedNormal {
                    mean: nominal,
                    std: tol / 3.0,
                    low: nominal - tol,
                    high: nominal + tol,
                }
            });
        }
        let kinds = [
            "normal",
            "uniform",
            "truncated_normal",
            "lognormal",
            "fixed",
        ];
        Ok(match self.choice("dist", &kinds, None)? {
            0 => Dist::Normal {
                mean: req("mean")?,
                std: req("std")?,
            },
            1 => Dist::Uniform {
                low: req("low")?,
                high: req("high")?,
            },
            2 => Dist::TruncatedNormal {
                mean: req("mean")?,
                std: req("std")?,
                low: req("low")?,
                high: req("high")?,
            },
            3 => Dist::Lognormal {
                median: req("median")?,
                sigma_ln: req("sigma_ln")?,
            },
            _ => Dist::Fixed {
                value: req("value")?,
            },
        })
    }

    /// Errors on the first key this section has but never read.
    pub fn finish(&self) -> Result<(), ConfigError> {
        let read = self.read.borrow();
        for key in self.table.keys() {
            if !read.contains(key) {
                let known: Vec<&str> = read.iter().map(String::as_str).collect();
                let hint = known
                    .iter()
                    .find(|k| is_near(k, key))
                    .map(|k| format!("did you mean `{k}`? "))
                    .unwrap_or_default();
                return Err(self.error(
                    key,
                    format!("unknown key; {hint}expected one of {}", quoted_list(&known)),
                ));
            }
        }
        Ok(())
    }
}

/// Two keys a typing slip apart: equal but for underscores and case, or at most two edits
/// (insert, delete, substitute) apart when both are longer than four characters.
pub fn is_near(a: &str, b: &str) -> bool {
    if a == b {
        return false;
    }
    let squash = |s: &str| s.replace('_', "").to_ascii_lowercase();
    if squash(a) == squash(b) {
        return true;
    }
    if a.len() <= 4 || b.len() <= 4 {
        return false;
    }
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()] <= 2
}

fn quoted_list(items: &[&str]) -> String {
    items
        .iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod near_tests {
    use super::is_near;

    #[test]
    fn typing_slips_are_near_other_keys_are_not() {
        assert!(is_near("vertical_damping_nm", "vertical_damping_n_m"));
        assert!(is_near("pendulosty_n_m", "pendulosity_n_m"));
        assert!(is_near("Step_S", "step_s"));
        assert!(!is_near("runs", "seed"));
        assert!(!is_near("bias_kn", "noise_std_kn"));
    }
}
