//! The tables of a sweep's answers beyond the grid: the refined allocation
//! (`allocation_refined.parquet`), every look of a refinement (`refinement_looks.parquet`) and
//! the feasible frontier (`frontier.parquet`).

use super::frontier::FrontierPoint;
use super::{refine, refine_runs, Sweep};
use crate::output::tables::nullable;
use polars::prelude::*;

pub fn refined_frame(d: &Sweep, rows: &[refine_runs::LineResult]) -> PolarsResult<DataFrame> {
    let spec = d.joint().expect("a refinement has a specification");
    let (req, res) = (
        spec.required_probability,
        spec.resolution.unwrap_or(f64::NAN),
    );
    let r = |f: fn(&refine::LineRefinement) -> f64| {
        nullable(rows.iter().map(move |x| f(&x.refinement)))
    };
    let u = |f: fn(&refine::LineRefinement) -> usize| {
        rows.iter()
            .map(|x| f(&x.refinement) as u64)
            .collect::<Vec<_>>()
    };
    DataFrame::new(
        rows.len(),
        vec![
            Column::new(
                "variable".into(),
                rows.iter().map(|x| x.variable.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "fixed".into(),
                rows.iter().map(|x| x.fixed.as_str()).collect::<Vec<_>>(),
            ),
            Column::new(
                "status".into(),
                rows.iter().map(|x| x.refinement.status).collect::<Vec<_>>(),
            ),
            Column::new("level".into(), r(|x| x.level)),
            Column::new("bracket_lo".into(), r(|x| x.bracket[0])),
            Column::new("bracket_hi".into(), r(|x| x.bracket[1])),
            Column::new("search_estimate".into(), r(|x| x.estimate)),
            Column::new("confirmation_threshold".into(), r(|x| x.threshold)),
            Column::new("runs_search".into(), u(|x| x.runs_search)),
            Column::new("runs_confirmation".into(), u(|x| x.runs_confirmation)),
            Column::new(
                "confirmation_first_run".into(),
                u(|x| x.confirmation_range.start),
            ),
            Column::new(
                "confirmation_runs_per_level".into(),
                u(|x| x.confirmation_range.len()),
            ),
            Column::new(
                "statement".into(),
                rows.iter()
                    .map(|x| refine::statement(&x.refinement, req, res))
                    .collect::<Vec<_>>(),
            ),
        ],
    )
}

pub fn looks_frame(_: &Sweep, rows: &[refine_runs::LineResult]) -> PolarsResult<DataFrame> {
    let looks: Vec<(&refine_runs::LineResult, &refine::Look)> = rows
        .iter()
        .flat_map(|x| x.refinement.looks.iter().map(move |l| (x, l)))
        .collect();
    DataFrame::new(
        looks.len(),
        vec![
            Column::new(
                "variable".into(),
                looks
                    .iter()
                    .map(|(x, _)| x.variable.as_str())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "fixed".into(),
                looks
                    .iter()
                    .map(|(x, _)| x.fixed.as_str())
                    .collect::<Vec<_>>(),
            ),
            Column::new("look".into(), (0..looks.len() as u32).collect::<Vec<_>>()),
            Column::new(
                "stage".into(),
                looks
                    .iter()
                    .map(|(_, l)| l.stage.name())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "level".into(),
                looks.iter().map(|(_, l)| l.level).collect::<Vec<_>>(),
            ),
            Column::new(
                "first_run".into(),
                looks
                    .iter()
                    .map(|(_, l)| l.first_run as u64)
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "runs".into(),
                looks.iter().map(|(_, l)| l.runs as u64).collect::<Vec<_>>(),
            ),
            Column::new(
                "passed".into(),
                looks
                    .iter()
                    .map(|(_, l)| l.passed as u64)
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "probability".into(),
                looks
                    .iter()
                    .map(|(_, l)| l.passed as f64 / l.runs.max(1) as f64)
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "lower_one_sided_95".into(),
                looks.iter().map(|(_, l)| l.lower).collect::<Vec<_>>(),
            ),
            Column::new(
                "meets".into(),
                looks.iter().map(|(_, l)| l.meets).collect::<Vec<_>>(),
            ),
        ],
    )
}

/// `frontier.parquet`: one row per frontier combination — group, each variable's level (a
/// string variable by its label), source, cell, passed, runs, probability, lower_95, cost,
/// cheapest.
pub fn frontier_frame(d: &Sweep, rows: &[FrontierPoint]) -> PolarsResult<DataFrame> {
    let mut cols = vec![Column::new(
        "group".into(),
        rows.iter().map(|p| p.group.as_str()).collect::<Vec<_>>(),
    )];
    for (j, v) in d.sweep.variables.iter().enumerate() {
        cols.push(match v.is_categorical() {
            true => Column::new(
                v.path.as_str().into(),
                rows.iter()
                    .map(|p| v.label(p.values[j]))
                    .collect::<Vec<_>>(),
            ),
            false => Column::new(
                v.path.as_str().into(),
                rows.iter().map(|p| p.values[j]).collect::<Vec<_>>(),
            ),
        });
    }
    cols.extend([
        Column::new(
            "source".into(),
            rows.iter().map(|p| p.source).collect::<Vec<_>>(),
        ),
        Column::new(
            "cell".into(),
            rows.iter().map(|p| p.cell as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            "passed".into(),
            rows.iter().map(|p| p.passed as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "runs".into(),
            rows.iter().map(|p| p.runs as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "probability".into(),
            rows.iter()
                .map(|p| p.passed as f64 / p.runs.max(1) as f64)
                .collect::<Vec<_>>(),
        ),
        Column::new("lower_95".into(), nullable(rows.iter().map(|p| p.lower))),
        Column::new("cost".into(), nullable(rows.iter().map(|p| p.cost))),
        Column::new(
            "cheapest".into(),
            rows.iter().map(|p| p.cheapest).collect::<Vec<_>>(),
        ),
    ]);
    DataFrame::new(rows.len(), cols)
}
