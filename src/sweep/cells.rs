//! Per-cell results of a sweep: `cells.parquet` (one row per cell: its coordinates, each
//! per-run quantity's mean and p95 with their 95 % intervals, each pass flag's probability with
//! its Clopper–Pearson interval, each check's verdict) and `cell_differences.parquet` (each
//! quantity's difference between neighbouring cells, paired run by run: common random numbers
//! make run i of both cells draw the same random inputs).

use super::spec::Specification;
use super::variables::{CellCoords, DesignKind, SweepConfig};
use crate::analysis::checks::CheckResult;
use crate::analysis::{per_run_columns, StudyData, StudyView};
use crate::record::{MetricId, Role};
use crate::stats::estimate::{Estimate, Sample, Statistic, LEVEL};
use crate::stats::order::mean_ci;

/// One cell's per-run quantities (values per run, NaN for a failed run).
pub struct CellQuantities {
    pub columns: Vec<(MetricId, Vec<f64>)>,
}

impl CellQuantities {
    /// The per-run values of the column a specification judges (its quantity, checked to be
    /// one of the cell's columns when the sweep was loaded).
    pub fn specified(&self, quantity: &str) -> &[f64] {
        &self
            .columns
            .iter()
            .find(|(id, _)| id.name == quantity)
            .expect("specification quantity checked at load")
            .1
    }

    /// Run by run, whether the run passes every specification of `specs`: one
    /// specification's own verdict, or the joint flag of several that the allocation, the
    /// refinement and the frontier judge. A failed run (NaN) passes none.
    pub fn joint_passes(&self, specs: &[Specification]) -> Vec<bool> {
        let runs = self.columns.first().map_or(0, |(_, v)| v.len());
        let mut out = vec![true; runs];
        for s in specs {
            for (pass, v) in out.iter_mut().zip(self.specified(&s.quantity)) {
                *pass &= s.limit.passes(*v);
            }
        }
        out
    }

    pub fn of(view: &StudyView, data: &StudyData) -> CellQuantities {
        CellQuantities {
            columns: per_run_columns(view, data),
        }
    }
}

/// One value of `cells.parquet`: column name and value.
pub type CellValue = (String, f64);

/// The headline statistics of one cell, in column order.
pub fn cell_statistics(q: &CellQuantities) -> Vec<CellValue> {
    let mut out = Vec::new();
    let mut push3 = |name: &str, stat: &str, e: Estimate| {
        out.push((format!("{name}.{stat}"), e.value));
        out.push((format!("{name}.{stat}_lo"), e.lo));
        out.push((format!("{name}.{stat}_hi"), e.hi));
    };
    for (id, values) in &q.columns {
        let sample = Sample::new(values.iter().copied(), id.angle_error_rad_per_unit());
        let nan = Estimate {
            n: 0,
            value: f64::NAN,
            lo: f64::NAN,
            hi: f64::NAN,
        };
        if id.role == Role::PassFlag {
            let e = sample.estimate(&Statistic::PassProbability).unwrap_or(nan);
            push3(&id.name, "probability", e);
        } else {
            push3(
                &id.name,
                "mean",
                sample.estimate(&Statistic::Mean).unwrap_or(nan),
            );
            push3(
                &id.name,
                "p95",
                sample
                    .estimate(&Statistic::Percentile { p: 0.95 })
                    .unwrap_or(nan),
            );
        }
    }
    out
}

/// One check's verdict in `cells.parquet`: (`check.<label>.verdict`, "pass"/"FAIL", value).
pub type CellCheck = (String, String, f64);

/// One cell's row of `cells.parquet`: its statistics and its checks' verdicts.
pub type CellRow = (Vec<CellValue>, Vec<CellCheck>);

/// Check verdicts of one cell: (`check.<label>.verdict`, "pass"/"FAIL"), and the value.
pub fn cell_checks(results: &[CheckResult]) -> Vec<CellCheck> {
    results
        .iter()
        .map(|r| {
            (
                format!("check.{}", r.check.label()),
                r.verdict().to_string(),
                r.estimate.value,
            )
        })
        .collect()
}

/// One row of `cell_differences.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct CellDifference {
    pub cell_a: usize,
    pub cell_b: usize,
    pub variable: String,
    /// The two levels (NaN for a variable over strings, whose levels are in the labels).
    pub level_a: f64,
    pub level_b: f64,
    /// The two levels as the tables label them (`hsc_electric` for a design file).
    pub label_a: String,
    pub label_b: String,
    pub quantity: String,
    /// `mean` (of the quantity) or `probability` (of a pass flag).
    pub statistic: &'static str,
    /// Runs that succeeded in both cells.
    pub n_pairs: usize,
    /// B − A, with its 95 % paired interval (mean ± z s_d/√n over the run-by-run differences).
    pub difference: Estimate,
}

/// Neighbouring cells along each variable: pairs (a, b, variable) whose coordinates differ
/// only in that variable, at adjacent levels.
pub fn neighbours(sweep: &SweepConfig, cells: &[CellCoords]) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    for (j, v) in sweep.variables.iter().enumerate() {
        for w in v.levels.windows(2) {
            for a in cells {
                if a.values[j] != w[0] {
                    continue;
                }
                if sweep.design == DesignKind::OneAtATime && a.varied != Some(j) {
                    continue;
                }
                let b = cells.iter().find(|b| {
                    b.values[j] == w[1]
                        && (sweep.design == DesignKind::FullFactorial || b.varied == Some(j))
                        && b.values
                            .iter()
                            .zip(&a.values)
                            .enumerate()
                            .all(|(k, (x, y))| k == j || x == y || (x.is_nan() && y.is_nan()))
                });
                if let Some(b) = b {
                    out.push((a.cell, b.cell, j));
                }
            }
        }
    }
    out
}

/// Paired differences of every quantity between each pair of neighbouring cells.
pub fn differences(
    sweep: &SweepConfig,
    cells: &[CellCoords],
    per_cell: &[CellQuantities],
) -> Vec<CellDifference> {
    let mut out = Vec::new();
    for (a, b, j) in neighbours(sweep, cells) {
        for ((id, ya), (_, yb)) in per_cell[a].columns.iter().zip(&per_cell[b].columns) {
            let d: Vec<f64> = ya
                .iter()
                .zip(yb)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| y - x)
                .collect();
            let (m, _, lo, hi) = mean_ci(&d, LEVEL);
            let var = &sweep.variables[j];
            let level = |c: usize| match var.is_categorical() {
                true => f64::NAN,
                false => cells[c].values[j],
            };
            out.push(CellDifference {
                cell_a: a,
                cell_b: b,
                variable: sweep.variables[j].path.clone(),
                level_a: level(a),
                level_b: level(b),
                label_a: var.label(cells[a].values[j]),
                label_b: var.label(cells[b].values[j]),
                quantity: id.name.clone(),
                statistic: if id.role == Role::PassFlag {
                    "probability"
                } else {
                    "mean"
                },
                n_pairs: d.len(),
                difference: Estimate {
                    n: d.len(),
                    value: m,
                    lo,
                    hi,
                },
            });
        }
    }
    out
}
