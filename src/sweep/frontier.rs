//! The feasible frontier of a full-factorial sweep over two or more numeric variables: the
//! largest level combinations that meet the specification with 95 % confidence — the
//! combinations no other feasible one is at least as large as in every variable and larger in
//! one — and, with a `cost_per_unit` on every numeric variable, the cheapest of them.
//!
//! ```toml
//! [[sweep.variable]]
//! path = "compass.pendulosity_n_m.tol_pct"
//! levels = [0.5, 1.0, 2.0, 5.0]
//! cost_per_unit = 40.0      # what tightening it by one unit (one % point) costs
//! ```
//!
//! **Candidates.** Every grid cell whose lower Clopper–Pearson bound meets the requirement
//! (`spec.meets` of `cells.parquet`), and, with a refinement (`resolution`), every line's
//! confirmed level L (the line's other coordinates, the refined variable at L) — a point
//! between the grid's levels. Within each combination of the string variables' levels (each
//! design its own frontier) the dominated candidates are dropped.
//!
//! **Cost.** Σⱼ cost_per_unitⱼ · (largest levelⱼ − xⱼ): the price of holding each variable
//! below its largest grid level. It falls as any level grows, so the cheapest feasible
//! combination is always on the frontier.
//!
//! **What a row states.** Each row's bound is its own 95 % statement (a grid cell's
//! Clopper–Pearson interval; a refined level's fixed-sequence confirmation). The frontier as a
//! whole is not a simultaneous statement, and the cheapest row is chosen among the rows by
//! their bounds; a claim about the chosen one alone on fresh runs is what a refinement's
//! confirmation makes.

use super::allocation::{CellVerdict, Specification};
use super::refine::Stage;
use super::refine_runs::LineResult;
use super::variables::{CellCoords, DesignKind, SweepConfig};

/// One frontier combination.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierPoint {
    /// The string variables' levels ("compass.design = hsc_electric"; empty for none).
    pub group: String,
    /// Every variable's value, in the sweep's order (a string variable's index).
    pub values: Vec<f64>,
    /// `grid` (a cell) or `refined` (a line's confirmed level).
    pub source: &'static str,
    /// The cell (grid) or the line's first cell (refined).
    pub cell: usize,
    pub passed: usize,
    pub runs: usize,
    /// The bound that makes it feasible: the cell's Clopper–Pearson lower end, or the
    /// confirmation's one-sided 95 % bound at L.
    pub lower: f64,
    /// Σ cost_per_unit · (largest level − level); NaN unless every numeric variable has one.
    pub cost: f64,
    /// The cheapest row of its group (false without costs).
    pub cheapest: bool,
}

/// Whether the sweep has a frontier: full factorial, at least two numeric variables.
pub fn applies(sweep: &SweepConfig) -> bool {
    sweep.design == DesignKind::FullFactorial
        && sweep
            .variables
            .iter()
            .filter(|v| !v.is_categorical())
            .count()
            >= 2
}

/// The frontier of `verdicts` (one per cell) and the refined lines `refined`, group by group in
/// the order the groups' first cells come, each group's rows in ascending order of the first
/// numeric variable.
pub fn frontier(
    spec: &Specification,
    sweep: &SweepConfig,
    cells: &[CellCoords],
    verdicts: &[CellVerdict],
    refined: &[LineResult],
) -> Vec<FrontierPoint> {
    if !applies(sweep) {
        return Vec::new();
    }
    let numeric: Vec<usize> = (0..sweep.variables.len())
        .filter(|j| !sweep.variables[*j].is_categorical())
        .collect();
    let group_of = |values: &[f64]| -> String {
        sweep
            .variables
            .iter()
            .zip(values)
            .filter(|(v, _)| v.is_categorical())
            .map(|(v, x)| format!("{} = {}", v.path, v.label(*x)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let costs: Option<Vec<(f64, f64)>> = numeric
        .iter()
        .map(|j| {
            let v = &sweep.variables[*j];
            let top = v.levels.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            v.cost_per_unit.map(|c| (c, top))
        })
        .collect();
    let cost = |values: &[f64]| -> f64 {
        costs.as_ref().map_or(f64::NAN, |c| {
            numeric
                .iter()
                .zip(c)
                .map(|(j, (per_unit, top))| per_unit * (top - values[*j]))
                .sum()
        })
    };
    let mut candidates: Vec<FrontierPoint> = Vec::new();
    for (c, v) in cells.iter().zip(verdicts) {
        if v.lo >= spec.required_probability {
            candidates.push(FrontierPoint {
                group: group_of(&c.values),
                values: c.values.clone(),
                source: "grid",
                cell: c.cell,
                passed: v.passed,
                runs: v.runs,
                lower: v.lo,
                cost: cost(&c.values),
                cheapest: false,
            });
        }
    }
    for r in refined {
        let x = &r.refinement;
        if !x.level.is_finite() {
            continue;
        }
        let Some(look) = x
            .looks
            .iter()
            .find(|l| l.stage == Stage::Confirmation && l.level == x.level)
        else {
            continue;
        };
        let mut values = cells[r.line_cell].values.clone();
        values[r.variable_index] = x.level;
        candidates.push(FrontierPoint {
            group: group_of(&values),
            cost: cost(&values),
            values,
            source: "refined",
            cell: r.line_cell,
            passed: look.passed,
            runs: look.runs,
            lower: look.lower,
            cheapest: false,
        });
    }
    // a is dominated by b: b at least as large in every numeric variable, larger in one (equal
    // points: the first listed stays).
    let dominates = |b: &FrontierPoint, a: &FrontierPoint| {
        b.group == a.group
            && numeric.iter().all(|j| b.values[*j] >= a.values[*j])
            && numeric.iter().any(|j| b.values[*j] > a.values[*j])
    };
    let mut out: Vec<FrontierPoint> = Vec::new();
    for (i, a) in candidates.iter().enumerate() {
        let dominated = candidates.iter().any(|b| dominates(b, a));
        let repeated = candidates[..i]
            .iter()
            .any(|b| b.group == a.group && numeric.iter().all(|j| b.values[*j] == a.values[*j]));
        if !dominated && !repeated {
            out.push(a.clone());
        }
    }
    let mut groups: Vec<String> = Vec::new();
    for c in cells {
        let g = group_of(&c.values);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let first = numeric[0];
    out.sort_by(|a, b| {
        let ga = groups.iter().position(|g| *g == a.group);
        let gb = groups.iter().position(|g| *g == b.group);
        ga.cmp(&gb)
            .then(a.values[first].total_cmp(&b.values[first]))
    });
    for g in &groups {
        let best = out
            .iter()
            .enumerate()
            .filter(|(_, p)| p.group == *g && p.cost.is_finite())
            .min_by(|(_, a), (_, b)| a.cost.total_cmp(&b.cost))
            .map(|(i, _)| i);
        if let Some(i) = best {
            out[i].cheapest = true;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::spec::SpecLimit;
    use crate::sweep::variables::Variable;

    fn variable(path: &str, levels: &[f64], cost: Option<f64>) -> Variable {
        Variable {
            path: path.into(),
            levels: levels.to_vec(),
            as_written: None,
            strings: None,
            cost_per_unit: cost,
        }
    }

    fn spec() -> Specification {
        Specification {
            key: "sweep.specification".into(),
            name: "s".into(),
            quantity: "pass_x".into(),
            limit: SpecLimit::Flag,
            required_probability: 0.95,
            resolution: None,
            run_budget: None,
            confirmation_runs: None,
        }
    }

    /// A 3 × 3 grid whose cell (a, b) is feasible exactly when a + b ≤ 4 (levels 1, 2, 3).
    fn staircase(
        cost_a: Option<f64>,
        cost_b: Option<f64>,
    ) -> (SweepConfig, Vec<CellCoords>, Vec<CellVerdict>) {
        let sweep = SweepConfig {
            design: DesignKind::FullFactorial,
            variables: vec![
                variable("a", &[1.0, 2.0, 3.0], cost_a),
                variable("b", &[1.0, 2.0, 3.0], cost_b),
            ],
            file: "s.toml".into(),
        };
        let cells = sweep.cells();
        let verdicts = cells
            .iter()
            .map(|c| {
                let ok = c.values[0] + c.values[1] <= 4.0;
                CellVerdict {
                    passed: if ok { 1000 } else { 900 },
                    runs: 1000,
                    probability: if ok { 1.0 } else { 0.9 },
                    lo: if ok { 0.996 } else { 0.88 },
                    hi: 1.0,
                }
            })
            .collect();
        (sweep, cells, verdicts)
    }

    #[test]
    fn frontier_of_a_staircase_is_its_antidiagonal_and_the_cheapest_follows_the_costs() {
        // Oracle: the feasible set {a + b ≤ 4} on levels 1..3 has the maximal points (1, 3),
        // (2, 2), (3, 1) by hand. Cost 10·(3 − a) + 1·(3 − b): 10·2 + 0 = 20, 10 + 1 = 11,
        // 0 + 2 = 2 → (3, 1) is cheapest; with the costs swapped, (1, 3).
        let (sweep, cells, verdicts) = staircase(Some(10.0), Some(1.0));
        let f = frontier(&spec(), &sweep, &cells, &verdicts, &[]);
        let points: Vec<(f64, f64)> = f.iter().map(|p| (p.values[0], p.values[1])).collect();
        assert_eq!(points, vec![(1.0, 3.0), (2.0, 2.0), (3.0, 1.0)]);
        assert_eq!(
            f.iter().map(|p| p.cost).collect::<Vec<_>>(),
            vec![20.0, 11.0, 2.0]
        );
        assert_eq!(
            f.iter().map(|p| p.cheapest).collect::<Vec<_>>(),
            vec![false, false, true]
        );
        let (sweep, cells, verdicts) = staircase(Some(1.0), Some(10.0));
        let f = frontier(&spec(), &sweep, &cells, &verdicts, &[]);
        assert!(f[0].cheapest && !f[2].cheapest);
        // Without a cost on every numeric variable: no cost, no cheapest.
        let (sweep, cells, verdicts) = staircase(Some(1.0), None);
        let f = frontier(&spec(), &sweep, &cells, &verdicts, &[]);
        assert!(f.iter().all(|p| p.cost.is_nan() && !p.cheapest));
    }

    #[test]
    fn refined_level_between_the_grids_replaces_the_grid_point_it_dominates() {
        // Line a = 2 of b refined to L = 2.5 (confirmed on 3000 fresh runs): (2, 2.5) dominates
        // the grid's (2, 2); (1, 3) and (3, 1) stay, and the row carries the confirmation's
        // counts and bound.
        use crate::sweep::refine::{LineRefinement, Look};
        let (sweep, cells, verdicts) = staircase(None, None);
        let line_cell = cells.iter().position(|c| c.values == [2.0, 1.0]).unwrap();
        let look = Look {
            level: 2.5,
            stage: Stage::Confirmation,
            first_run: 1000,
            runs: 3000,
            passed: 2900,
            lower: 0.961,
            meets: true,
        };
        let refined = LineResult {
            variable: "b".into(),
            variable_index: 1,
            line_cell,
            fixed: "a = 2".into(),
            refinement: LineRefinement {
                status: "refined",
                level: 2.5,
                bracket: [2.5, 2.75],
                estimate: 2.6,
                threshold: 0.957,
                runs_search: 2000,
                runs_confirmation: 6000,
                confirmation_range: 1000..4000,
                looks: vec![look],
            },
        };
        let f = frontier(&spec(), &sweep, &cells, &verdicts, &[refined]);
        let points: Vec<(f64, f64, &str)> = f
            .iter()
            .map(|p| (p.values[0], p.values[1], p.source))
            .collect();
        assert_eq!(
            points,
            vec![
                (1.0, 3.0, "grid"),
                (2.0, 2.5, "refined"),
                (3.0, 1.0, "grid")
            ]
        );
        assert_eq!((f[1].passed, f[1].runs, f[1].lower), (2900, 3000, 0.961));
    }

    #[test]
    fn frontier_needs_two_numeric_variables_of_a_full_factorial() {
        let (mut sweep, cells, verdicts) = staircase(None, None);
        sweep.design = DesignKind::OneAtATime;
        assert!(frontier(&spec(), &sweep, &cells, &verdicts, &[]).is_empty());
    }
}
