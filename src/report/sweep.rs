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
}

impl SweepTables {
    pub fn load(dir: &Path) -> Result<Option<SweepTables>, ReportError> {
        if !dir.join("cells.parquet").exists() {
            return Ok(None);
        }
        let allocation = dir.join("allocation.parquet");
        Ok(Some(SweepTables {
            cells: read_parquet(&dir.join("cells.parquet"))?,
            allocation: if allocation.exists() {
                Some(read_parquet(&allocation)?)
            } else {
                None
            },
            differences: read_parquet(&dir.join("cell_differences.parquet"))?,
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
    let spec = &sweep["specification"];
    let quantity = spec["quantity"].as_str().map(String::from);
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
        header.push(format!("P(`{q}` passes)"));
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
                let heat = plots::pass_probability_heat_map(
                    plots_dir,
                    "sweep_heat_map",
                    &variables[0],
                    &variables[1],
                    &cells,
                    required,
                )?;
                b.push(Block::Figure {
                    png: format!("plots/{}", heat.0),
                    svg: format!("plots/{}", heat.1),
                    alt: format!("Heat map of the pass probability of {q} over {} and {}", variables[0], variables[1]),
                    caption: format!(
                        "P(`{q}` passes) and its lower 95 % bound in every cell; blue cells meet the requirement with 95 % confidence, red ones do not."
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
