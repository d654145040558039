//! What `report.md` and `report.html` say, built from a results directory's tables: the study,
//! key statistics with intervals, position and heading statistics, compliance, sensitivity,
//! convergence and the figures.

use super::doc::{interval, num, opt, Block};
use super::load::{get, summary_rows, value, Results, Row};
use super::options::ReportOptions;
use super::simulated::{mark_swept, param_text, params, simulated_rows, SWEPT};
use crate::sampling::dist::display_number;
use std::collections::BTreeMap;
use std::path::Path;

fn ci(rows: &[Row], q: &str, stat: &str) -> String {
    get(rows, q, stat).map_or("—".into(), |r| interval(r.lo, r.hi))
}

fn s(x: &serde_json::Value) -> String {
    match x {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => "—".into(),
        other => other.to_string(),
    }
}

fn study_section(r: &Results, blocks: &mut Vec<Block>) {
    let m = &r.manifest;
    let c = &m["resolved_config"];
    let h = |k: &str| c[k].as_f64().map_or("—".into(), |x| num(x / 3600.0));
    blocks.push(Block::Heading(2, "Study".into()));
    let rows = vec![
        vec!["study".into(), s(&m["study"])],
        vec!["system".into(), s(&c["system"]["system"])],
        vec!["config file".into(), format!("`{}`", s(&m["config_file"]))],
        vec![
            "runs (failed)".into(),
            format!("{} ({})", s(&m["runs"]), s(&m["runs_failed"])),
        ],
        vec!["seed".into(), s(&m["seed"])],
        vec!["duration (h)".into(), h("duration_s")],
        vec!["RK4 step (s)".into(), s(&c["step_s"])],
        vec!["output interval (s)".into(), s(&c["output_interval_s"])],
        vec!["settling window (h)".into(), h("settling_window_s")],
        vec![
            "gyromc version (commit)".into(),
            format!("{} ({})", s(&m["version"]), s(&m["git_commit"])),
        ],
        vec![
            "wall time (s), threads".into(),
            format!(
                "{}, {}",
                m["wall_time_s"].as_f64().map_or("—".into(), num),
                s(&m["threads"])
            ),
        ],
    ];
    blocks.push(Block::Table {
        header: vec!["item".into(), "value".into()],
        rows,
    });
    let swept = swept_variables(&m["sweep"]);
    let as_written: BTreeMap<String, String> = mark_swept(
        c,
        &serde_json::from_value(m["inputs_as_written"].clone()).unwrap_or_default(),
        &swept,
    );
    blocks.push(Block::Heading(3, "What was simulated".into()));
    blocks.push(Block::Table {
        header: vec!["item".into(), "value (config units)".into()],
        rows: simulated_rows(c, &as_written)
            .into_iter()
            .map(|r| r.to_vec())
            .collect(),
    });
    let mut all = Vec::new();
    params(c, &mut all);
    let inputs: Vec<Vec<String>> = all
        .iter()
        .filter_map(|p| {
            let path = p["path"].as_str()?;
            let swept = as_written.get(path).is_some_and(|w| w.starts_with(SWEPT));
            (swept || p["dist"] != "fixed")
                .then(|| vec![format!("`{path}`"), param_text(p, &as_written)])
        })
        .collect();
    if !inputs.is_empty() {
        blocks.push(Block::Heading(
            3,
            format!("Sampled inputs ({})", inputs.len()),
        ));
        blocks.push(Block::Table {
            header: vec!["parameter".into(), "distribution (config units)".into()],
            rows: inputs,
        });
    }
}

/// A sweep's variables (path, levels as text) from the manifest's `sweep` (none for a study).
fn swept_variables(sweep: &serde_json::Value) -> Vec<(String, String)> {
    sweep["variables"]
        .as_array()
        .map(|vs| {
            vs.iter()
                .filter_map(|v| {
                    let levels: Vec<String> = v["levels"]
                        .as_array()?
                        .iter()
                        .filter_map(|x| x.as_f64().map(display_number))
                        .collect();
                    Some((v["path"].as_str()?.to_string(), levels.join(", ")))
                })
                .collect()
        })
        .unwrap_or_default()
}

fn key_statistics(r: &Results, rows: &[Row], opts: &ReportOptions, blocks: &mut Vec<Block>) {
    blocks.push(Block::Heading(
        2,
        "Key statistics of the per-run quantities".into(),
    ));
    blocks.push(Block::Paragraph(
        "Over the runs that succeeded. Mean intervals are mean ± 1.96 s/√n; percentile intervals are distribution-free, from order statistics (the number of runs below the true p-quantile is Binomial(n, p)); **95/95 bound** is the Wilks one-sided tolerance bound: at least 95 % of all runs lie below it with 95 % confidence (the largest of 59 runs already is one). **Runs for ±X %** is how many runs would make the p95's 95 % interval ±X % of p95, from the estimator's variance p(1 − p)/(n f²) with the density f at p95 estimated from these runs (Hall–Sheather bandwidth), and never fewer than 72, the fewest runs for which the p95 has a distribution-free interval. The estimate is itself uncertain (by up to a factor of 2 at 200 runs).".into(),
    ));
    let mut quantities: Vec<&str> = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.t_s.is_none() && r.statistic == "mean")
    {
        if !quantities.contains(&r.quantity.as_str()) {
            quantities.push(&r.quantity);
        }
    }
    // Two tables side by side in content, so that each fits the text column: centre and
    // spread, then the tails.
    let centre: Vec<String> = [
        "quantity",
        "n",
        "mean",
        "mean 95 % CI",
        "std",
        "p50",
        "p50 95 % CI",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let tails: Vec<String> = [
        "quantity",
        "p95",
        "p95 95 % CI",
        "p99",
        "max",
        "95/95 bound",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("runs for p95 ±{} %", 100.0 * opts.rel_half_width)])
    .collect();
    let centre_rows = quantities
        .iter()
        .map(|q| {
            vec![
                format!("`{q}`"),
                get(rows, q, "mean").map_or("—".into(), |r| r.n.to_string()),
                opt(value(rows, q, "mean")),
                ci(rows, q, "mean"),
                opt(value(rows, q, "std")),
                opt(value(rows, q, "p50")),
                ci(rows, q, "p50"),
            ]
        })
        .collect();
    let tail_rows = quantities
        .iter()
        .map(|q| {
            let needed = super::ranking::runs_for_p95(r, q, opts.rel_half_width);
            vec![
                format!("`{q}`"),
                opt(value(rows, q, "p95")),
                ci(rows, q, "p95"),
                opt(value(rows, q, "p99")),
                opt(value(rows, q, "max")),
                opt(value(rows, q, "tol95_95")),
                needed.map_or("—".into(), |n| n.to_string()),
            ]
        })
        .collect();
    blocks.push(Block::Table {
        header: centre,
        rows: centre_rows,
    });
    blocks.push(Block::Heading(3, "Tails of the per-run quantities".into()));
    blocks.push(Block::Table {
        header: tails,
        rows: tail_rows,
    });
}

fn heading_section(rows: &[Row], blocks: &mut Vec<Block>) {
    let qs: Vec<&Row> = rows
        .iter()
        .filter(|r| r.statistic == "circular_std")
        .collect();
    if qs.is_empty() {
        return;
    }
    blocks.push(Block::Heading(2, "Heading (wrap-aware)".into()));
    blocks.push(Block::Paragraph(
        "Circular mean atan2(S̄, C̄) with interval ± 1.96 √(δ̂/n) (Fisher), circular standard deviation √(−2 ln R̄), and percentiles of |error| with order-statistic intervals.".into(),
    ));
    let header = [
        "quantity",
        "circular mean",
        "95 % CI",
        "circular std",
        "circular std (arcmin)",
        "|err| p50",
        "|err| p95",
        "|err| p95 95 % CI",
        "|err| p95 (arcmin)",
        "|err| p99",
        "|err| 95/95 bound",
    ];
    let table = qs
        .iter()
        .map(|r| {
            let q = r.quantity.as_str();
            vec![
                format!("`{q}`"),
                opt(value(rows, q, "circular_mean")),
                ci(rows, q, "circular_mean"),
                opt(value(rows, q, "circular_std")),
                opt(value(rows, q, "circular_std_arcmin")),
                opt(value(rows, q, "abs_p50")),
                opt(value(rows, q, "abs_p95")),
                ci(rows, q, "abs_p95"),
                opt(value(rows, q, "abs_p95_arcmin")),
                opt(value(rows, q, "abs_p99")),
                opt(value(rows, q, "abs_tol95_95")),
            ]
        })
        .collect();
    blocks.push(Block::Table {
        header: header.iter().map(|s| s.to_string()).collect(),
        rows: table,
    });
}

fn position_section(results: &Results, rows: &[Row], blocks: &mut Vec<Block>) {
    let mut labels: Vec<(String, f64)> = Vec::new();
    for r in rows.iter().filter(|r| r.statistic == "cep") {
        if let Some(t) = r.t_s {
            if super::figures::position_moves(rows, &r.quantity) {
                labels.push((r.quantity.clone(), t));
            }
        }
    }
    if labels.is_empty() {
        return;
    }
    blocks.push(Block::Heading(
        2,
        "Horizontal position error at the end".into(),
    ));
    blocks.push(Block::Paragraph(
        "Empirical radii from the radial errors r = √(N² + E²) of the runs; fitted radii from the bivariate normal N(μ, Σ) of (N, E) about the true position. They differ when the errors are not circular or carry a bias. A circular normal has CEP = 1.1774σ, R95 = 2.4477σ, DRMS = 1.4142σ.".into(),
    ));
    for (label, t) in labels {
        let (name, unit) = results.split_name(&label);
        let q = label.as_str();
        blocks.push(Block::Heading(
            3,
            format!("{name} at t = {} h ({unit})", num(t / 3600.0)),
        ));
        let stat = |e: &str, f: &str, title: &str| {
            vec![
                title.to_string(),
                opt(value(rows, q, e)),
                ci(rows, q, e),
                opt(value(rows, q, f)),
            ]
        };
        blocks.push(Block::Table {
            header: vec![
                "statistic".into(),
                "empirical".into(),
                "95 % CI".into(),
                "fitted normal".into(),
            ],
            rows: vec![
                stat("cep", "cep_normal", "CEP (50 %)"),
                stat("r95", "r95_normal", "R95"),
                stat("drms", "drms_normal", "DRMS"),
                stat("two_drms", "two_drms_normal", "2DRMS"),
            ],
        });
        blocks.push(Block::Paragraph(format!(
            "Error ellipse (fitted normal): 1σ semi-axes {} and {} {unit}, major axis at {}° from north towards east; bias (mean error) north {} {unit}, east {} {unit}. The 95 % ellipse is 2.4477 times the 1σ one.",
            opt(value(rows, q, "ellipse_major_1sigma")),
            opt(value(rows, q, "ellipse_minor_1sigma")),
            opt(value(rows, q, "ellipse_orientation_deg")),
            opt(value(rows, q, "mean_north")),
            opt(value(rows, q, "mean_east")),
        )));
        let growth = format!("{}_growth_nmi_h", label.trim_end_matches("_nmi"));
        if let Some(g) = get(rows, &growth, "mean") {
            blocks.push(Block::Paragraph(format!(
                "Error growth rate (least-squares slope of each run's radial error after the settling window): mean {} nmi/h {}, p95 {} nmi/h.",
                opt(g.value),
                interval(g.lo, g.hi),
                opt(value(rows, &growth, "p95"))
            )));
        }
    }
}

/// The report's opening paragraph: how many runs, how many failed, and every verdict's pass
/// probability with its interval and what it judges.
fn summary_paragraph(r: &Results, rows: &[Row]) -> String {
    let m = &r.manifest;
    let c = &m["resolved_config"];
    let mut text = format!(
        "{} runs of {} h of the `{}` system (config `{}`), {} failed.",
        s(&m["runs"]),
        c["duration_s"]
            .as_f64()
            .map_or("—".into(), |x| num(x / 3600.0)),
        s(&c["system"]["system"]),
        s(&m["config_file"]),
        s(&m["runs_failed"]),
    );
    let verdicts: Vec<String> = rows
        .iter()
        .filter(|x| x.statistic == "pass_probability")
        .map(|x| {
            format!(
                "`{}` ({}): {} {}",
                x.quantity,
                super::compliance::criterion(r, &x.quantity),
                opt(x.value),
                interval(x.lo, x.hi)
            )
        })
        .collect();
    // A sweep's verdicts are per cell, in its design sections.
    if !verdicts.is_empty() && !m["sweep"].is_object() {
        text.push_str(&format!(
            " Pass probabilities with their 95 % Clopper–Pearson intervals: {}.",
            verdicts.join("; ")
        ));
    }
    text.push_str(" What was simulated is in the next section; every table is listed at the end.");
    text
}

/// The whole document; draws the figures into `plots_dir` on the way.
use super::figures::Place;

pub fn build(r: &Results, opts: &ReportOptions, plots_dir: &Path) -> Result<Vec<Block>, String> {
    let rows = summary_rows(&r.summary);
    let mut b = vec![Block::Heading(
        1,
        format!("gyromc report: {}", s(&r.manifest["study"])),
    )];
    b.push(Block::Paragraph(summary_paragraph(r, &rows)));
    study_section(r, &mut b);
    super::failures::failures_section(r, &mut b);
    if let Some(t) = super::sweep::SweepTables::load(&r.dir).map_err(|e| e.to_string())? {
        b.extend(super::sweep::sections(r, &t, plots_dir)?);
        return Ok(b);
    }
    // The figures are drawn first and placed beside the section they illustrate.
    let sens = super::ranking::sensitivity_by_output(r);
    let figs = super::figures::figures(r, &rows, &sens, plots_dir)?;
    let place = |b: &mut Vec<Block>, p: Place| {
        b.extend(figs.iter().filter(|(q, _)| *q == p).map(|(_, f)| f.clone()))
    };
    key_statistics(r, &rows, opts, &mut b);
    place(&mut b, Place::Quantities);
    position_section(r, &rows, &mut b);
    place(&mut b, Place::Position);
    heading_section(&rows, &mut b);
    place(&mut b, Place::Heading);
    super::compliance::compliance_section(r, &rows, opts, &mut b);
    place(&mut b, Place::Compliance);
    super::ranking::sensitivity_section(r, &mut b);
    place(&mut b, Place::Sensitivity);
    super::ranking::convergence_section(r, &mut b);
    b.push(Block::Heading(2, "Tables".into()));
    b.push(Block::List(
        r.tables()
            .iter()
            .map(|(n, df)| format!("`{n}`: {} rows × {} columns", df.height(), df.width()))
            .collect(),
    ));
    Ok(b)
}
