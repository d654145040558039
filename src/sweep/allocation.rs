//! Tolerance allocation: for a specification — a per-run quantity, a limit and a required pass
//! probability — the largest level of each swept variable that still meets the requirement
//! with 95 % confidence (lower Clopper–Pearson bound ≥ required), along each line of cells
//! where only that variable changes.
//!
//! ```toml
//! [sweep.specification]
//! quantity = "settle_point_error_deg"   # a per-run quantity (or a pass_* flag, without a limit)
//! abs_below = 1.5                       # per run: |value| ≤ 1.5 (or `below`, `above`)
//! required_probability = 0.95
//! ```
//!
//! A variable over strings (designs) has no order: it is not allocated, but its lines are (the
//! largest tolerance per design).
//!
//! Between the last level that meets it and the first that does not, the level is
//! interpolated linearly in the lower bound. A level whose point estimate meets the
//! requirement but whose lower bound does not is undecided at this number of runs; the row
//! says how many runs per cell would decide it if the estimate held.

pub use super::spec::{read_specifications, SpecLimit, Specification};
use super::variables::{CellCoords, SweepConfig};
use crate::stats::binomial::clopper_pearson;
use crate::stats::estimate::LEVEL;

/// One cell's result against the specification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellVerdict {
    pub passed: usize,
    pub runs: usize,
    pub probability: f64,
    pub lo: f64,
    pub hi: f64,
}

/// Passes among all runs of a cell (a failed run does not pass).
pub fn cell_verdict(spec: &Specification, values: &[f64]) -> CellVerdict {
    let flags: Vec<bool> = values.iter().map(|v| spec.limit.passes(*v)).collect();
    verdict_of(&flags)
}

/// A cell's verdict from its runs' pass flags (one specification's, or the joint flag of
/// several): passes, the pass fraction and its 95 % Clopper–Pearson interval.
pub fn verdict_of(flags: &[bool]) -> CellVerdict {
    let passed = flags.iter().filter(|p| **p).count();
    let runs = flags.len();
    let (lo, hi) = clopper_pearson(passed as u64, runs as u64, LEVEL);
    CellVerdict {
        passed,
        runs,
        probability: passed as f64 / runs.max(1) as f64,
        lo,
        hi,
    }
}

/// Runs per cell at which the lower bound would reach `required` if the pass fraction stayed
/// `p` (None when p ≤ required: no number of runs would).
pub fn runs_to_decide(p: f64, required: f64) -> Option<usize> {
    if p <= required {
        return None;
    }
    let mut n = 10usize;
    while n < 100_000_000 {
        let k = (p * n as f64).floor() as u64;
        if clopper_pearson(k, n as u64, LEVEL).0 >= required {
            // Refine down by bisection between n/2 and n.
            let (mut lo, mut hi) = (n / 2, n);
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                let k = (p * mid as f64).floor() as u64;
                if clopper_pearson(k, mid as u64, LEVEL).0 >= required {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(hi);
        }
        n *= 2;
    }
    None
}

/// One row of `allocation.parquet`: a variable along one line of cells.
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationRow {
    pub variable: String,
    /// The other variables' values on this line ("a = 1, b = 2"; empty for one variable).
    pub fixed: String,
    /// Largest level meeting the requirement (interpolated); NaN when none does.
    pub level_max: f64,
    /// `all_levels_meet`, `interpolated`, `no_level_meets`, `undecided`.
    pub status: &'static str,
    /// Runs per cell that would decide the first undecided level (None if none is undecided).
    pub runs_needed: Option<usize>,
    pub explanation: String,
}

/// The lines of variable `j`: groups of cells equal in every other coordinate (one at a time:
/// the cells varying j), each in ascending order of j's level.
pub fn lines(cells: &[CellCoords], j: usize) -> Vec<Vec<usize>> {
    let mut lines: Vec<Vec<usize>> = Vec::new();
    for c in cells {
        if c.varied.is_some() && c.varied != Some(j) {
            continue;
        }
        let same = |a: &CellCoords, b: &CellCoords| {
            a.values
                .iter()
                .zip(&b.values)
                .enumerate()
                .all(|(k, (x, y))| k == j || x == y || (x.is_nan() && y.is_nan()))
        };
        match lines.iter_mut().find(|l| same(&cells[l[0]], c)) {
            Some(l) => l.push(c.cell),
            None => lines.push(vec![c.cell]),
        }
    }
    for line in &mut lines {
        line.sort_by(|a, b| cells[*a].values[j].total_cmp(&cells[*b].values[j]));
    }
    lines
}

/// "a = 1, b = 2": the other variables' values on a line of variable `j` (empty for one).
pub fn fixed_label(sweep: &SweepConfig, cells: &[CellCoords], line: &[usize], j: usize) -> String {
    sweep
        .variables
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != j)
        .map(|(k, o)| format!("{} = {}", o.path, o.label(cells[line[0]].values[k])))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The allocation of every variable along every line of cells.
pub fn allocate(
    spec: &Specification,
    sweep: &SweepConfig,
    cells: &[CellCoords],
    verdicts: &[CellVerdict],
) -> Vec<AllocationRow> {
    let req = spec.required_probability;
    let mut out = Vec::new();
    for (j, v) in sweep.variables.iter().enumerate() {
        // Strings (designs) have no order: no largest level to look for along them.
        if v.is_categorical() {
            continue;
        }
        for line in lines(cells, j) {
            let fixed = fixed_label(sweep, cells, &line, j);
            let levels: Vec<f64> = line.iter().map(|c| cells[*c].values[j]).collect();
            let lb: Vec<f64> = line.iter().map(|c| verdicts[*c].lo).collect();
            let first_fail = lb.iter().position(|l| *l < req);
            let undecided = line
                .iter()
                .find(|c| verdicts[**c].lo < req && verdicts[**c].probability > req)
                .copied();
            let runs_needed = undecided.and_then(|c| runs_to_decide(verdicts[c].probability, req));
            let (level_max, status, explanation) = match first_fail {
                None => (
                    *levels.last().unwrap(),
                    "all_levels_meet",
                    format!(
                        "every level up to {} meets P ≥ {req} with 95 % confidence; the largest allowed may be higher",
                        levels.last().unwrap()
                    ),
                ),
                Some(0) if undecided == Some(line[0]) => (
                    f64::NAN,
                    "undecided",
                    format!(
                        "at {} the estimate {:.3} meets {req} but its lower bound {:.3} does not: too few runs per cell",
                        levels[0], verdicts[line[0]].probability, lb[0]
                    ),
                ),
                Some(0) => (
                    f64::NAN,
                    "no_level_meets",
                    format!(
                        "no level meets P ≥ {req}: at the smallest, {}, the lower bound is {:.3}",
                        levels[0], lb[0]
                    ),
                ),
                Some(f) => {
                    let (a, b) = (f - 1, f);
                    let x = levels[a]
                        + (levels[b] - levels[a]) * (lb[a] - req) / (lb[a] - lb[b]);
                    (
                        x,
                        "interpolated",
                        format!(
                            "meets at {} (lower bound {:.3}), not at {} ({:.3}); interpolated {:.4}",
                            levels[a], lb[a], levels[b], lb[b], x
                        ),
                    )
                }
            };
            out.push(AllocationRow {
                variable: v.path.clone(),
                fixed,
                level_max,
                status,
                runs_needed,
                explanation,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::variables::{DesignKind, Variable};

    fn one_variable(levels: &[f64]) -> (SweepConfig, Vec<CellCoords>) {
        let s = SweepConfig {
            design: DesignKind::FullFactorial,
            variables: vec![Variable {
                path: "x.tol_pct".into(),
                levels: levels.to_vec(),
                as_written: None,
                strings: None,
                cost_per_unit: None,
            }],
            file: std::path::PathBuf::new(),
        };
        let c = s.cells();
        (s, c)
    }

    fn verdict(p: f64, lo: f64) -> CellVerdict {
        CellVerdict {
            passed: 0,
            runs: 1000,
            probability: p,
            lo,
            hi: 1.0,
        }
    }

    fn spec() -> Specification {
        Specification {
            key: "sweep.specification".into(),
            name: "x".into(),
            quantity: "pass_x".into(),
            limit: SpecLimit::Flag,
            required_probability: 0.95,
            resolution: None,
            run_budget: None,
            confirmation_runs: None,
        }
    }

    #[test]
    fn allocation_interpolates_the_lower_bound_to_the_requirement_on_a_monotone_case() {
        // Lower bounds 0.99, 0.97, 0.93, 0.80 at levels 1..4: the requirement 0.95 is crossed
        // between 2 and 3, at 2 + (0.97 − 0.95)/(0.97 − 0.93) = 2.5.
        let (s, c) = one_variable(&[1.0, 2.0, 3.0, 4.0]);
        let v = [
            verdict(0.995, 0.99),
            verdict(0.98, 0.97),
            verdict(0.94, 0.93),
            verdict(0.85, 0.80),
        ];
        let a = allocate(&spec(), &s, &c, &v);
        assert_eq!(a.len(), 1);
        assert_eq!(a[0].status, "interpolated");
        assert!((a[0].level_max - 2.5).abs() < 1e-12, "{}", a[0].level_max);
        assert_eq!(a[0].runs_needed, None);
    }

    #[test]
    fn allocation_says_when_no_level_meets_when_all_do_and_when_runs_are_too_few() {
        let (s, c) = one_variable(&[1.0, 2.0]);
        let none = allocate(&spec(), &s, &c, &[verdict(0.90, 0.88), verdict(0.8, 0.7)]);
        assert_eq!(none[0].status, "no_level_meets");
        assert!(none[0].level_max.is_nan());
        let all = allocate(&spec(), &s, &c, &[verdict(0.99, 0.98), verdict(0.98, 0.96)]);
        assert_eq!((all[0].status, all[0].level_max), ("all_levels_meet", 2.0));
        // 0.96 observed but lower bound 0.94 < 0.95: undecided, more runs would decide it.
        let few = allocate(&spec(), &s, &c, &[verdict(0.96, 0.94), verdict(0.9, 0.85)]);
        assert_eq!(few[0].status, "undecided");
        let n = few[0].runs_needed.unwrap();
        let k = |n: usize| (0.96 * n as f64).floor() as u64;
        assert!(clopper_pearson(k(n), n as u64, LEVEL).0 >= 0.95);
        assert!(clopper_pearson(k(n - 1), (n - 1) as u64, LEVEL).0 < 0.95 || n < 20);
        assert!(n > 1000, "{n}");
    }

    #[test]
    fn cell_verdict_counts_passes_and_failed_runs_as_failures() {
        let s = Specification {
            key: "sweep.specification".into(),
            name: "e".into(),
            quantity: "e".into(),
            limit: SpecLimit::AbsBelow(1.5),
            required_probability: 0.9,
            resolution: None,
            run_budget: None,
            confirmation_runs: None,
        };
        let v = cell_verdict(&s, &[0.2, -1.4, 1.6, f64::NAN, -2.0, 1.5]);
        assert_eq!((v.passed, v.runs), (3, 6));
        let (lo, hi) = clopper_pearson(3, 6, LEVEL);
        assert_eq!((v.lo, v.hi), (lo, hi));
    }
}
