//! The numerical error of a study's answers (`gyromc verify-step`): a sample of its runs at the
//! study's step h, at h/2 and at h/4, compared run by run. The runs draw the same inputs and the
//! same noise paths at every step (the random processes are functions of the study seed, their
//! stream and time, held over the study's noise interval; steps end on the voyage's
//! breakpoints), so a difference between two steps is integration error and nothing else. With
//! RK4 it falls 16× per halving where the answer is smooth in the step; the ratio of the two
//! differences is the observed order.

pub mod auto_step;

use crate::record::{Role, RunRecord, Unit};
use crate::runner::{chunks, simulate_chunk, CHUNK_RUNS};
use crate::study::Study;
use rayon::prelude::*;

/// How far apart two steps' values of one per-run quantity are, over the sampled runs.
#[derive(Debug, Clone, PartialEq)]
pub struct QuantityStepError {
    /// The `runs.parquet` column.
    pub name: String,
    pub unit: Unit,
    /// max over runs of |q(h) − q(h/2)|, in the column's unit (for a pass flag: runs whose
    /// verdict differs).
    pub max_abs_h_vs_half: f64,
    /// The second difference the observed order is taken from: max over runs of
    /// |q(h/2) − q(h/4)| or of |q(2h) − q(h)| ([`OrderFrom`]).
    pub max_abs_other_pair: f64,
    pub order_from: OrderFrom,
    /// |p95(h) − p95(h/2)| over the sampled runs (the shift of a headline percentile).
    pub p95_shift: f64,
    /// What this report calls converged for the unit ([`tolerance`]).
    pub tolerance: f64,
}

impl QuantityStepError {
    /// log₂ of the fall of the largest difference from one halving to the next (4 for RK4 on a
    /// smooth problem); None when both are at rounding level.
    pub fn observed_order(&self) -> Option<f64> {
        // (the larger difference, the smaller): the coarser pair first.
        let (a, b) = match self.order_from {
            OrderFrom::HalfVsQuarter => (self.max_abs_h_vs_half, self.max_abs_other_pair),
            OrderFrom::DoubleVsH => (self.max_abs_other_pair, self.max_abs_h_vs_half),
        };
        (b > 0.0 && a > 1e-12 * self.tolerance.max(1.0)).then(|| (a / b).log2())
    }

    /// The step's error is within tolerance: Richardson's estimate of |q(h) − q(0)| is
    /// |q(h) − q(h/2)|·16/15 for a fourth-order method; the plain difference is reported.
    pub fn converged(&self) -> bool {
        self.max_abs_h_vs_half <= self.tolerance
    }
}

/// Which second pair of steps a [`QuantityStepError`] takes its observed order from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrderFrom {
    /// h/2 against h/4: `verify-step`, and a pilot whose first step was accepted.
    HalfVsQuarter,
    /// 2h against h: a pilot that rejected 2h already has those runs, so the order costs no
    /// runs at h/4 (four times the runs at h).
    DoubleVsH,
}

impl OrderFrom {
    /// The pair's name in tables and messages.
    pub fn label(self) -> &'static str {
        match self {
            OrderFrom::HalfVsQuarter => "h/2−h/4",
            OrderFrom::DoubleVsH => "2h−h",
        }
    }

    /// The three steps the runs were made at.
    pub fn steps(self) -> &'static str {
        match self {
            OrderFrom::HalfVsQuarter => "h, h/2, h/4",
            OrderFrom::DoubleVsH => "2h, h, h/2",
        }
    }
}

/// Largest per-run difference accepted as converged, per unit: 1e-3° of heading, 1e-3 nmi of
/// position, 0.01″ of a theodolite's azimuth, the same angle in arcmin; 0 flips of a verdict.
pub fn tolerance(unit: Unit) -> f64 {
    match unit {
        Unit::Deg => 1e-3,
        Unit::Arcmin => 0.06,
        Unit::Arcsec => 0.01,
        Unit::Nmi | Unit::NmiPerH => 1e-3,
        Unit::S => 0.1,
        Unit::H => 0.1 / 3600.0,
        Unit::Ppm => 0.1,
        Unit::Flag => 0.0,
    }
}

/// The study's numerical error: every summary column of its first `runs` runs at h, h/2, h/4.
#[derive(Debug, Clone)]
pub struct StepVerification {
    pub step_s: f64,
    pub runs: usize,
    /// Runs that failed at one of the steps (left out of the comparison).
    pub runs_failed: usize,
    pub quantities: Vec<QuantityStepError>,
}

/// Runs the study's first `runs` runs at its step, half and a quarter of it (the study is
/// given back as it came).
pub fn verify_step(study: &mut Study, runs: usize) -> StepVerification {
    let runs = runs.min(study.runs).max(1);
    let step_s = study.grid.step_s;
    let full = simulate_at(study, runs, step_s);
    let half = simulate_at(study, runs, step_s / 2.0);
    let quarter = simulate_at(study, runs, step_s / 4.0);
    compare_steps(study, step_s, [&full, &half, &quarter])
}

/// The study's first `runs` runs at `step_s` (same inputs and noise paths at any step; the
/// study's own step is given back as it came).
pub fn simulate_at(study: &mut Study, runs: usize, step_s: f64) -> Vec<RunRecord> {
    let own_step_s = study.grid.step_s;
    study.grid.step_s = step_s;
    let s = &*study;
    let records = chunks(0..runs, CHUNK_RUNS)
        .into_par_iter()
        .flat_map_iter(|c| simulate_chunk(s, c))
        .collect();
    study.grid.step_s = own_step_s;
    records
}

/// Every summary column of the same runs at `step_s`, half and a quarter of it
/// (`records` in that order), compared run by run.
pub fn compare_steps(study: &Study, step_s: f64, records: [&[RunRecord]; 3]) -> StepVerification {
    let [full, half, quarter] = records;
    compare_pairs(
        study,
        step_s,
        full,
        half,
        (OrderFrom::HalfVsQuarter, quarter),
    )
}

/// The same as [`compare_steps`] with the order taken from twice the step: `records` at
/// `2·step_s`, `step_s` and half of it.
pub fn compare_steps_from_double(
    study: &Study,
    step_s: f64,
    records: [&[RunRecord]; 3],
) -> StepVerification {
    let [double, full, half] = records;
    compare_pairs(study, step_s, full, half, (OrderFrom::DoubleVsH, double))
}

/// The runs at h and h/2 compared run by run, and the pair `other` names (its third step's
/// records) for the observed order.
fn compare_pairs(
    study: &Study,
    step_s: f64,
    full: &[RunRecord],
    half: &[RunRecord],
    other: (OrderFrom, &[RunRecord]),
) -> StepVerification {
    let (order_from, third) = other;
    let runs = full.len();
    let columns = study.system.summaries();
    // Each kept run's summaries at h, h/2 and the third step.
    let mut kept: Vec<[&[f64]; 3]> = Vec::with_capacity(runs);
    for ((a, b), c) in full.iter().zip(half).zip(third) {
        if let (Ok(a), Ok(b), Ok(c)) = (&a.outcome, &b.outcome, &c.outcome) {
            kept.push([&a.summary, &b.summary, &c.summary]);
        }
    }
    // The other pair's two members in `kept`'s rows: (h/2, h/4) or (2h, h).
    let (p, q) = match order_from {
        OrderFrom::HalfVsQuarter => (1, 2),
        OrderFrom::DoubleVsH => (2, 0),
    };
    let quantities = columns
        .iter()
        .enumerate()
        .map(|(j, col)| {
            // An angle's difference wrapped to (−180°, 180°] in the column's own unit.
            let per_deg = match col.unit {
                Unit::Arcmin => 60.0,
                Unit::Arcsec => 3600.0,
                _ => 1.0,
            };
            let diff = |x: f64, y: f64| match col.role {
                Role::AngleError => (crate::units::wrap_deg_180((x - y) / per_deg) * per_deg).abs(),
                _ if col.unit == Unit::Flag => ((x != y) as u8) as f64,
                _ => (x - y).abs(),
            };
            let sum_or_max = |v: &mut dyn Iterator<Item = f64>| -> f64 {
                if col.unit == Unit::Flag {
                    v.sum()
                } else {
                    v.fold(0.0, f64::max)
                }
            };
            let finite = |r: &[&[f64]; 3]| r.iter().all(|s| s[j].is_finite());
            let rows: Vec<&[&[f64]; 3]> = kept.iter().filter(|r| finite(r)).collect();
            let max_abs_h_vs_half = sum_or_max(&mut rows.iter().map(|r| diff(r[0][j], r[1][j])));
            let max_abs_other_pair = sum_or_max(&mut rows.iter().map(|r| diff(r[p][j], r[q][j])));
            let p95 = |k: usize| percentile_95(rows.iter().map(|r| r[k][j]).collect());
            QuantityStepError {
                name: col.name.clone(),
                unit: col.unit,
                max_abs_h_vs_half,
                max_abs_other_pair,
                order_from,
                p95_shift: (p95(0) - p95(1)).abs(),
                tolerance: tolerance(col.unit),
            }
        })
        .collect();
    StepVerification {
        step_s,
        runs,
        runs_failed: full.len() - kept.len(),
        quantities,
    }
}

/// The 95th percentile by linear interpolation between order statistics (NaN for none).
fn percentile_95(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = 0.95 * (v.len() - 1) as f64;
    let (lo, frac) = (pos.floor() as usize, pos.fract());
    let hi = (lo + 1).min(v.len() - 1);
    v[lo] + frac * (v[hi] - v[lo])
}

impl StepVerification {
    /// The pair every quantity's order is taken from (one for the whole verification).
    pub fn order_from(&self) -> OrderFrom {
        self.quantities
            .first()
            .map_or(OrderFrom::HalfVsQuarter, |q| q.order_from)
    }

    /// True when every quantity is within its tolerance at the study's step.
    pub fn converged(&self) -> bool {
        self.quantities.iter().all(QuantityStepError::converged)
    }

    /// The table `gyromc verify-step` prints.
    pub fn render(&self, study: &Study) -> String {
        let mut out = format!(
            "{}: numerical error of the per-run summaries at step_s = {} s ({} runs at {}, same inputs and noise paths{})\n\n",
            study.name,
            self.step_s,
            self.runs,
            self.order_from().steps(),
            if self.runs_failed > 0 {
                format!("; {} runs failed at some step and are left out", self.runs_failed)
            } else {
                String::new()
            }
        );
        out.push_str(&format!(
            "{:<44} {:>12} {:>12} {:>7} {:>12} {:>10}  verdict\n",
            "quantity",
            "max|h−h/2|",
            format!("max|{}|", self.order_from().label()),
            "order",
            "Δp95",
            "tolerance"
        ));
        for q in &self.quantities {
            let order = q
                .observed_order()
                .map_or("—".to_string(), |o| format!("{o:.1}"));
            let (a, b, p) = if q.unit == Unit::Flag {
                (
                    format!("{} runs", q.max_abs_h_vs_half),
                    format!("{} runs", q.max_abs_other_pair),
                    "—".to_string(),
                )
            } else {
                (
                    format!("{:.2e}", q.max_abs_h_vs_half),
                    format!("{:.2e}", q.max_abs_other_pair),
                    format!("{:.2e}", q.p95_shift),
                )
            };
            out.push_str(&format!(
                "{:<44} {:>12} {:>12} {:>7} {:>12} {:>10.0e}  {}\n",
                q.name,
                a,
                b,
                order,
                p,
                q.tolerance,
                if q.converged() {
                    "converged"
                } else {
                    "NOT converged: lower study.step_s"
                }
            ));
        }
        out.push_str(&format!(
            "\n{}\n",
            if self.converged() {
                format!(
                    "every quantity is converged at step_s = {} s (per-run |q(h) − q(h/2)| within tolerance)",
                    self.step_s
                )
            } else {
                "some quantities are not converged at this step (exit 3)".to_string()
            }
        ));
        out
    }
}

/// One quantity's numerical error set beside its statistical one (`gyromc run --verify-step`).
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorBeside {
    pub name: String,
    pub unit: Unit,
    /// The largest per-run |q(h) − q(h/2)| over the sample: no statistic of the column (a mean,
    /// any percentile) moves by more when every run moves by at most this. For a pass flag: the
    /// fraction of sampled runs whose verdict flips.
    pub numerical: f64,
    /// The narrowest 95 % confidence half-width among the column's statistics in `summary`,
    /// and which statistic it is (None: no interval, e.g. a constant column).
    pub narrowest_half_width: Option<(f64, String)>,
}

impl ErrorBeside {
    /// The numerical error is at most a tenth of the narrowest interval's half-width (or there
    /// is no interval to compare with and the error is within [`tolerance`]).
    pub fn negligible(&self) -> bool {
        match &self.narrowest_half_width {
            Some((w, _)) => self.numerical <= 0.1 * w,
            None => self.numerical <= tolerance(self.unit),
        }
    }
}

/// One 95 % interval of a per-run quantity's statistic (a `summary.parquet` row without t_s).
pub struct Interval<'a> {
    pub quantity: &'a str,
    pub statistic: &'a str,
    pub lo: f64,
    pub hi: f64,
}

/// Each verified quantity beside the narrowest of its statistics' 95 % intervals.
pub fn beside_statistics(v: &StepVerification, summary: &[Interval]) -> Vec<ErrorBeside> {
    let compared = (v.runs - v.runs_failed).max(1) as f64;
    v.quantities
        .iter()
        .map(|q| {
            let narrowest_half_width = summary
                .iter()
                .filter(|r| r.quantity == q.name)
                .filter_map(|r| {
                    let w = 0.5 * (r.hi - r.lo);
                    (w.is_finite() && w > 0.0).then(|| (w, r.statistic.to_string()))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let numerical = if q.unit == Unit::Flag {
                q.max_abs_h_vs_half / compared
            } else {
                q.max_abs_h_vs_half
            };
            ErrorBeside {
                name: q.name.clone(),
                unit: q.unit,
                numerical,
                narrowest_half_width,
            }
        })
        .collect()
}

/// The manifest's key for a quantity's second difference.
fn other_pair_key(order_from: OrderFrom) -> &'static str {
    match order_from {
        OrderFrom::HalfVsQuarter => "max_abs_half_vs_quarter",
        OrderFrom::DoubleVsH => "max_abs_double_vs_h",
    }
}

/// What `manifest.json` records as `numerical_error`.
pub fn manifest_record(v: &StepVerification, beside: &[ErrorBeside]) -> serde_json::Value {
    let quantities: Vec<serde_json::Value> = v
        .quantities
        .iter()
        .zip(beside)
        .map(|(q, b)| {
            let mut record = serde_json::json!({
                "name": q.name,
                "unit": q.unit.symbol(),
                "max_abs_h_vs_half": q.max_abs_h_vs_half,
                "observed_order": q.observed_order(),
                "tolerance": q.tolerance,
                "narrowest_ci95_half_width": b.narrowest_half_width.as_ref().map(|w| w.0),
                "narrowest_ci95_statistic": b.narrowest_half_width.as_ref().map(|w| w.1.clone()),
                "negligible": b.negligible(),
            });
            record[other_pair_key(q.order_from)] = q.max_abs_other_pair.into();
            record
        })
        .collect();
    serde_json::json!({
        "method": match v.order_from() {
            OrderFrom::HalfVsQuarter => "the first runs again at step_s/2 and step_s/4 with the same inputs and noise paths",
            OrderFrom::DoubleVsH => "the first runs at 2·step_s, step_s and step_s/2 with the same inputs and noise paths (the automatic step's pilot)",
        },
        "step_s": v.step_s,
        "runs_sampled": v.runs,
        "runs_failed": v.runs_failed,
        "quantities": quantities,
    })
}

/// The lines `gyromc run --verify-step` prints: one summary line, and a warning for each
/// quantity whose numerical error is more than a tenth of its narrowest interval.
pub fn beside_lines(v: &StepVerification, beside: &[ErrorBeside]) -> (Vec<String>, Vec<String>) {
    let loud: Vec<&ErrorBeside> = beside.iter().filter(|b| !b.negligible()).collect();
    if v.runs_failed >= v.runs {
        // Nothing was compared: no statement about the numerical error can be made.
        return (
            Vec::new(),
            vec![format!(
                "warning: numerical error not measured: every one of runs 0..{} failed at one of the steps compared (manifest.json: numerical_error, runs_failed)",
                v.runs
            )],
        );
    }
    let out = vec![format!(
        "numerical error (runs 0..{} at {}): {}",
        v.runs,
        match v.order_from() {
            OrderFrom::HalfVsQuarter => "step_s, step_s/2 and step_s/4",
            OrderFrom::DoubleVsH => "2·step_s, step_s and step_s/2",
        },
        if loud.is_empty() {
            "every quantity within a tenth of its narrowest 95 % interval (manifest.json: numerical_error)".to_string()
        } else {
            format!(
                "{} of {} quantities above a tenth of their 95 % interval",
                loud.len(),
                beside.len()
            )
        }
    )];
    // A quantity whose difference does not fall with the step is not helped by a smaller one.
    let advice = |name: &str| {
        match v
        .quantities
        .iter()
        .find(|q| q.name == name)
        .and_then(QuantityStepError::observed_order)
    {
        Some(order) if order < 1.0 => format!(
            "it does not fall with the step (observed order {order:.1}), so a smaller step_s does not reduce it (docs/numerics.md, \"Where it is not yet fourth order\")"
        ),
        _ => "lower step_s (gyromc verify-step shows the order)".to_string(),
    }
    };
    let err = loud
        .iter()
        .map(|b| match &b.narrowest_half_width {
            Some((w, stat)) => format!(
                "warning: {}: numerical error {:.2e} {} at step_s = {} s is more than a tenth of the 95 % half-width of its {stat} ({w:.2e}): {}",
                b.name,
                b.numerical,
                b.unit.symbol(),
                v.step_s,
                advice(&b.name)
            ),
            None => format!(
                "warning: {}: numerical error {:.2e} {} at step_s = {} s is above the tolerance {:.0e}: lower step_s",
                b.name,
                b.numerical,
                b.unit.symbol(),
                v.step_s,
                tolerance(b.unit)
            ),
        })
        .collect();
    (out, err)
}
