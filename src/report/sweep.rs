//! The report of a sweep (a results directory with `cells.parquet`): the study, the cells with
//! their specification verdicts, the allocation, the paired differences of neighbouring cells
//! for the specification's quantity, and pass probability against level. The per-time sections
//! of a single study would mix the cells, so a sweep's report leaves them out (every table
//! carries `cell` for a user who wants them per cell).

use super::doc::{interval, num, Block};
use super::load::{f64s, read_parquet, strs, ReportError, Results};
use super::plots::{self, LevelSeries};
use std::path::Path;

/// The sweep's extra tables, loaded when the directory has them.
pub struct SweepTables {
    pub cells: polars::prelude::DataFrame,
    pub allocation: Option<polars::prelude::DataFrame>,
    pub differences: polars::prelude::DataFrame,
    /// `allocation_refined.parquet` (a specification with `resolution`).
    pub refined: Option<polars::prelude::DataFrame>,
    /// `frontier.parquet` (two numeric variables or more, a specification).
    pub frontier: Option<polars::prelude::DataFrame>,
}

impl SweepTables {
    pub fn load(dir: &Path) -> Result<Option<SweepTables>, ReportError> {
        if !dir.join("cells.parquet").exists() {
            return Ok(None);
        }
        let optional = |name: &str| -> Result<Option<polars::prelude::DataFrame>, ReportError> {
            let path = dir.join(name);
            match path.exists() {
                true => read_parquet(&path).map(Some),
                false => Ok(None),
            }
        };
        Ok(Some(SweepTables {
            cells: read_parquet(&dir.join("cells.parquet"))?,
            allocation: optional("allocation.parquet")?,
            differences: read_parquet(&dir.join("cell_differences.parquet"))?,
            refined: optional(crate::sweep::REFINED_TABLE)?,
            frontier: optional(crate::sweep::FRONTIER_TABLE)?,
        }))
    }
}

/// The sweep's sections (after the study section).
pub fn sections(r: &Results, t: &SweepTables, plots_dir: &Path) -> Result<Vec<Block>, String> {
    let sweep = &r.manifest["sweep"];
    let variables: Vec<String> = sweep["variables"]
        .as_array()
        .map(|v| {
            v.iter()
                .filter_map(|x| x["path"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    // One specification: its quantity's columns. Several: the joint verdict's (every
    // specification passes in a run), `spec.joint.*`.
    let several = sweep["specifications"].as_array().filter(|a| a.len() > 1);
    let spec = several.map_or(&sweep["specification"], |a| &a[0]);
    let quantity = match several {
        Some(_) => Some(crate::sweep::spec::JOINT.to_string()),
        None => spec["quantity"].as_str().map(String::from),
    };
    let required = spec["required_probability"].as_f64();
    let mut b = vec![Block::Heading(2, "Design cells".into())];
    b.push(Block::Paragraph(format!(
        "{} design over {}: {} cells × {} runs. Run i of every cell draws the same random inputs (common random numbers), so differences between cells are the design's.",
        sweep["design"].as_str().unwrap_or("?").replace('_', " "),
        variables.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", "),
        t.cells.height(),
        sweep["runs_per_cell"]
    )));
    let cell = f64s(&t.cells, "cell");
    let coords: Vec<Vec<Option<f64>>> = variables.iter().map(|v| f64s(&t.cells, v)).collect();
    // A variable over strings (a design) is a string column: its labels as they are.
    let shown: Vec<Vec<String>> = variables
        .iter()
        .zip(&coords)
        .map(
            |(v, c)| match t.cells.column(v).map(|c| c.dtype().is_string()) {
                Ok(true) => strs(&t.cells, v),
                _ => c.iter().map(|x| num(x.unwrap_or(f64::NAN))).collect(),
            },
        )
        .collect();
    let mut header = vec!["cell".to_string()];
    header.extend(variables.iter().map(|v| format!("`{v}`")));
    let (p, lo, hi) = match &quantity {
        Some(q) => (
            f64s(&t.cells, &format!("spec.{q}.probability")),
            f64s(&t.cells, &format!("spec.{q}.probability_lo")),
            f64s(&t.cells, &format!("spec.{q}.probability_hi")),
        ),
        None => (Vec::new(), Vec::new(), Vec::new()),
    };
    let meets = strs(&t.cells, "spec.meets");
    if let Some(q) = &quantity {
        header.push(match several {
            Some(a) => format!(
                "P(every specification passes: {})",
                a.iter()
                    .filter_map(|x| x["name"].as_str())
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => format!("P(`{q}` passes)"),
        });
        header.push("95 % CI".into());
        header.push(format!("meets {}", required.map_or("—".into(), num)));
    }
    let rows = (0..t.cells.height())
        .map(|i| {
            let mut row = vec![cell[i].map_or("—".into(), |c| format!("{c:.0}"))];
            row.extend(shown.iter().map(|c| c[i].clone()));
            if quantity.is_some() {
                row.push(num(p[i].unwrap_or(f64::NAN)));
                row.push(interval(lo[i], hi[i]));
                row.push(
                    match (lo[i], required) {
                        (Some(l), Some(r)) if l >= r => "yes",
                        _ => "no",
                    }
                    .to_string(),
                );
            }
            let _ = &meets;
            row
        })
        .collect();
    b.push(Block::Table { header, rows });

    if let Some(a) = &t.allocation {
        b.push(Block::Heading(2, "Tolerance allocation".into()));
        b.push(Block::Paragraph(format!(
            "Largest level of each variable that still meets P ≥ {} with 95 % confidence (lower Clopper–Pearson bound), along each line of cells where only that variable changes; interpolated linearly in the lower bound.",
            required.map_or("—".into(), num)
        )));
        let (var, fixed, level, status, expl) = (
            strs(a, "variable"),
            strs(a, "fixed"),
            f64s(a, "level_max"),
            strs(a, "status"),
            strs(a, "explanation"),
        );
        b.push(Block::Table {
            header: [
                "variable",
                "other variables",
                "largest level",
                "status",
                "why",
            ]
            .map(String::from)
            .to_vec(),
            rows: (0..a.height())
                .map(|i| {
                    vec![
                        format!("`{}`", var[i]),
                        fixed[i].clone(),
                        num(level[i].unwrap_or(f64::NAN)),
                        status[i].replace('_', " "),
                        expl[i].clone(),
                    ]
                })
                .collect(),
        });
    }

    if let Some(a) = &t.refined {
        b.push(Block::Heading(2, "Refined allocation".into()));
        b.push(Block::Paragraph(format!(
            "Each line's largest level meeting P ≥ {} to the requested resolution: levels added between the grid's (a search on the grid's runs, common random numbers), then confirmed on fresh runs the search never used, tested upwards and stopping at the first that fails (fixed-sequence testing, one-sided 95 % Clopper–Pearson). The bracket is the last level confirmed and the first that failed.",
            required.map_or("—".into(), num)
        )));
        let (var, fixed, status, level, blo, bhi, rs, rc) = (
            strs(a, "variable"),
            strs(a, "fixed"),
            strs(a, "status"),
            f64s(a, "level"),
            f64s(a, "bracket_lo"),
            f64s(a, "bracket_hi"),
            f64s(a, "runs_search"),
            f64s(a, "runs_confirmation"),
        );
        let runs = |x: Option<f64>| x.map_or("—".into(), |r| format!("{r:.0}"));
        b.push(Block::Table {
            header: [
                "variable",
                "other variables",
                "largest level confirmed",
                "bracket",
                "status",
                "runs (search + confirmation)",
            ]
            .map(String::from)
            .to_vec(),
            rows: (0..a.height())
                .map(|i| {
                    vec![
                        format!("`{}`", var[i]),
                        fixed[i].clone(),
                        num(level[i].unwrap_or(f64::NAN)),
                        match crate::sweep::refine::no_bracket_reason(&status[i]) {
                            Some(why) => format!("none: {why}"),
                            None => interval(blo[i], bhi[i]),
                        },
                        status[i].replace('_', " "),
                        format!("{} + {}", runs(rs[i]), runs(rc[i])),
                    ]
                })
                .collect(),
        });
    }

    if let Some(f) = &t.frontier {
        b.push(Block::Heading(2, "Feasible frontier".into()));
        b.push(Block::Paragraph(
            "The largest level combinations that meet the specification: feasible combinations (a cell whose lower 95 % bound meets the requirement, or a line's confirmed refined level) that no other feasible combination matches or exceeds in every variable. Each row's bound is its own 95 % statement; the frontier as a whole is not a simultaneous one.".into(),
        ));
        let mut header = vec!["group".to_string()];
        header.extend(variables.iter().map(|v| format!("`{v}`")));
        header.extend(["source", "P", "lower 95 %", "cost", "cheapest"].map(String::from));
        let group = strs(f, "group");
        let values: Vec<Vec<String>> = variables
            .iter()
            .map(|v| match f.column(v).map(|c| c.dtype().is_string()) {
                Ok(true) => strs(f, v),
                _ => f64s(f, v)
                    .into_iter()
                    .map(|x| num(x.unwrap_or(f64::NAN)))
                    .collect(),
            })
            .collect();
        let (source, prob, lower, cost) = (
            strs(f, "source"),
            f64s(f, "probability"),
            f64s(f, "lower_95"),
            f64s(f, "cost"),
        );
        let cheapest: Vec<bool> = f
            .column("cheapest")
            .ok()
            .and_then(|c| c.bool().ok().cloned())
            .map(|c| (0..c.len()).map(|i| c.get(i) == Some(true)).collect())
            .unwrap_or_else(|| vec![false; f.height()]);
        b.push(Block::Table {
            header,
            rows: (0..f.height())
                .map(|i| {
                    let mut row = vec![match group[i].is_empty() {
                        true => "—".into(),
                        false => group[i].clone(),
                    }];
                    row.extend(values.iter().map(|c| c[i].clone()));
                    row.extend([
                        source[i].clone(),
                        num(prob[i].unwrap_or(f64::NAN)),
                        num(lower[i].unwrap_or(f64::NAN)),
                        cost[i].map_or("—".into(), num),
                        if cheapest[i] { "yes" } else { "" }.into(),
                    ]);
                    row
                })
                .collect(),
        });
    }

    if let Some(q) = &quantity {
        let d = &t.differences;
        let (qq, ca, cb, var, diff, dlo, dhi) = (
            strs(d, "quantity"),
            f64s(d, "cell_a"),
            f64s(d, "cell_b"),
            strs(d, "variable"),
            f64s(d, "difference"),
            f64s(d, "lo"),
            f64s(d, "hi"),
        );
        let rows: Vec<Vec<String>> = (0..d.height())
            .filter(|&i| qq[i] == *q)
            .map(|i| {
                vec![
                    format!(
                        "{:.0} → {:.0}",
                        ca[i].unwrap_or(f64::NAN),
                        cb[i].unwrap_or(f64::NAN)
                    ),
                    format!("`{}`", var[i]),
                    num(diff[i].unwrap_or(f64::NAN)),
                    interval(dlo[i], dhi[i]),
                ]
            })
            .collect();
        if !rows.is_empty() {
            b.push(Block::Heading(
                2,
                "Neighbouring cells (paired differences)".into(),
            ));
            b.push(Block::Table {
                header: [
                    "cells A → B",
                    "variable",
                    &format!("Δ P(`{q}`) (B − A)"),
                    "95 % paired CI",
                ]
                .map(String::from)
                .to_vec(),
                rows,
            });
        }
        // Pass probability against the first variable's level, a series per other cell line.
        // (Not over a variable of strings: its levels have no axis.)
        if !variables.is_empty() && !p.is_empty() && coords[0].iter().all(Option::is_some) {
            let mut series: Vec<LevelSeries> = Vec::new();
            for i in 0..t.cells.height() {
                let rest: Vec<String> = variables
                    .iter()
                    .enumerate()
                    .skip(1)
                    .map(|(k, v)| format!("{v} = {}", shown[k][i]))
                    .collect();
                let label = if rest.is_empty() {
                    q.clone()
                } else {
                    rest.join(", ")
                };
                let point = (
                    coords[0][i].unwrap_or(f64::NAN),
                    p[i].unwrap_or(f64::NAN),
                    lo[i].unwrap_or(f64::NAN),
                    hi[i].unwrap_or(f64::NAN),
                );
                match series.iter_mut().find(|s| s.label == label) {
                    Some(s) => s.points.push(point),
                    None => series.push(LevelSeries {
                        label,
                        points: vec![point],
                    }),
                }
            }
            for s in &mut series {
                s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            let files = plots::pass_probability_vs_level(
                plots_dir,
                "sweep_pass_probability",
                &variables[0],
                &series,
                required,
            )?;
            if variables.len() == 2 && coords[1].iter().all(Option::is_some) {
                let cells: Vec<(f64, f64, f64, f64)> = (0..t.cells.height())
                    .map(|i| {
                        (
                            coords[0][i].unwrap_or(f64::NAN),
                            coords[1][i].unwrap_or(f64::NAN),
                            p[i].unwrap_or(f64::NAN),
                            lo[i].unwrap_or(f64::NAN),
                        )
                    })
                    .collect();
                // The frontier over the map (two numeric variables: one group).
                let frontier: Vec<(f64, f64)> = t.frontier.as_ref().map_or(Vec::new(), |f| {
                    f64s(f, &variables[0])
                        .into_iter()
                        .zip(f64s(f, &variables[1]))
                        .filter_map(|(x, y)| Some((x?, y?)))
                        .collect()
                });
                let heat = plots::pass_probability_heat_map(
                    plots_dir,
                    "sweep_heat_map",
                    &variables[0],
                    &variables[1],
                    &cells,
                    required,
                    &frontier,
                )?;
                b.push(Block::Figure {
                    png: format!("plots/{}", heat.0),
                    svg: format!("plots/{}", heat.1),
                    alt: format!("Heat map of the pass probability of {q} over {} and {}", variables[0], variables[1]),
                    caption: format!(
                        "P(`{q}` passes) and its lower 95 % bound in every cell; blue cells meet the requirement with 95 % confidence, red ones do not.{}",
                        match frontier.is_empty() {
                            true => "",
                            false => " Black: the feasible frontier (dots: its combinations, a refined level placed between the grid's levels in proportion; the staircase bounds what they make feasible).",
                        }
                    ),
                });
            }
            b.push(Block::Figure {
                png: format!("plots/{}", files.0),
                svg: format!("plots/{}", files.1),
                alt: format!(
                    "Pass probability of {q} by cell against {} with interval bars",
                    variables[0]
                ),
                caption: format!(
                    "P(`{q}` passes) by cell against `{}`, with 95 % Clopper–Pearson bars; dashed: the required probability.",
                    variables[0]
                ),
            });
        }
    }
    Ok(b)
}
