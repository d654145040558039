//! What `report.md` and `report.html` say, built from a results directory's tables: the study,
//! key statistics with intervals, position and heading statistics, compliance, sensitivity,
//! convergence and the figures.

use super::doc::{interval, num, opt, Block};
use super::load::{f64s, strs, summary_rows, Results, Row};
use super::plots;
use crate::stats::analysis::position_pairs;
use crate::stats::order::runs_for_half_width;
use std::path::Path;

/// Options of `gyromc report`.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// Target half-width of the p95 interval, relative to p95, for the "runs needed" column.
    pub rel_half_width: f64,
    /// Target half-width of a pass-probability interval (absolute).
    pub pass_half_width: f64,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            rel_half_width: 0.05,
            pass_half_width: 0.01,
        }
    }
}

/// "heading_error_deg" → ("heading error", "deg").
pub fn split_name(name: &str) -> (String, String) {
    match name.rsplit_once('_') {
        Some((head, unit))
            if ["deg", "nmi", "arcmin", "arcsec", "ppm", "h", "s"].contains(&unit) =>
        {
            (head.replace('_', " "), unit.to_string())
        }
        _ => (name.replace('_', " "), String::new()),
    }
}

/// The per-run column of a metric's final value: `<name without unit>_final_<unit>`.
pub fn final_column(metric: &str) -> String {
    match metric.rsplit_once('_') {
        Some((head, unit)) => format!("{head}_final_{unit}"),
        None => format!("{metric}_final"),
    }
}

fn get<'a>(rows: &'a [Row], q: &str, stat: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.quantity == q && r.statistic == stat)
}

fn value(rows: &[Row], q: &str, stat: &str) -> Option<f64> {
    get(rows, q, stat).and_then(|r| r.value)
}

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

/// Sampled inputs of the resolved config: every object with a `path` and a non-fixed `dist`.
fn sampled(v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            if let (Some(path), Some(dist)) =
                (m.get("path"), m.get("dist").and_then(|d| d.as_str()))
            {
                if dist != "fixed" {
                    let f = |k: &str| m.get(k).and_then(|x| x.as_f64()).map_or("?".into(), num);
                    let d = match dist {
                        "normal" => format!("normal, mean {}, σ {}", f("mean"), f("std")),
                        "uniform" => format!("uniform on [{}, {}]", f("low"), f("high")),
                        "truncated_normal" => format!(
                            "normal, mean {}, σ {}, truncated to [{}, {}]",
                            f("mean"),
                            f("std"),
                            f("low"),
                            f("high")
                        ),
                        "lognormal" => {
                            format!("lognormal, median {}, σ_ln {}", f("median"), f("sigma_ln"))
                        }
                        other => other.to_string(),
                    };
                    out.push((s(path), d));
                }
                return;
            }
            for x in m.values() {
                sampled(x, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| sampled(x, out)),
        _ => {}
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
    let mut inputs = Vec::new();
    sampled(c, &mut inputs);
    if !inputs.is_empty() {
        blocks.push(Block::Heading(
            3,
            format!("Sampled inputs ({})", inputs.len()),
        ));
        blocks.push(Block::Table {
            header: vec!["parameter".into(), "distribution (config units)".into()],
            rows: inputs
                .into_iter()
                .map(|(p, d)| vec![format!("`{p}`"), d])
                .collect(),
        });
    }
}

fn key_statistics(rows: &[Row], opts: &ReportOptions, blocks: &mut Vec<Block>) {
    blocks.push(Block::Heading(
        2,
        "Key statistics of the per-run quantities".into(),
    ));
    blocks.push(Block::Paragraph(
        "Over the runs that succeeded. Mean intervals are mean ± 1.96 s/√n; percentile intervals are distribution-free, from order statistics (the number of runs below the true p-quantile is Binomial(n, p)); **95/95 bound** is the Wilks one-sided tolerance bound: at least 95 % of all runs lie below it with 95 % confidence (the largest of 59 runs already is one). **Runs for ±X %** is how many runs would make the p95 interval's half-width X % of p95 (intervals narrow as 1/√n).".into(),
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
    let header = [
        "quantity",
        "n",
        "mean",
        "mean 95 % CI",
        "std",
        "p50",
        "p50 95 % CI",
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
    let table = quantities
        .iter()
        .map(|q| {
            let p95 = get(rows, q, "p95");
            let needed = p95.and_then(|r| match (r.value, r.lo, r.hi) {
                (Some(v), Some(lo), Some(hi)) => {
                    runs_for_half_width(r.n, 0.5 * (hi - lo), opts.rel_half_width * v.abs())
                }
                _ => None,
            });
            vec![
                format!("`{q}`"),
                get(rows, q, "mean").map_or("—".into(), |r| r.n.to_string()),
                opt(value(rows, q, "mean")),
                ci(rows, q, "mean"),
                opt(value(rows, q, "std")),
                opt(value(rows, q, "p50")),
                ci(rows, q, "p50"),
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
        header,
        rows: table,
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

fn position_section(rows: &[Row], blocks: &mut Vec<Block>) {
    let mut labels: Vec<(String, f64)> = Vec::new();
    for r in rows.iter().filter(|r| r.statistic == "cep") {
        if let Some(t) = r.t_s {
            labels.push((r.quantity.clone(), t));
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
        let (name, unit) = split_name(&label);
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

fn compliance_section(r: &Results, rows: &[Row], opts: &ReportOptions, blocks: &mut Vec<Block>) {
    blocks.push(Block::Heading(2, "Compliance".into()));
    let pass: Vec<&Row> = rows
        .iter()
        .filter(|r| r.statistic == "pass_probability")
        .collect();
    if pass.is_empty() && r.checks.is_none() {
        blocks.push(Block::Paragraph(
            "This study has no `pass_*` verdict columns and no `[[check]]` gates.".into(),
        ));
        return;
    }
    if !pass.is_empty() {
        blocks.push(Block::Paragraph(format!(
            "Pass probability of every per-run verdict with its exact (Clopper–Pearson) 95 % interval; the last column is how many runs would make the interval ±{} wide.",
            opts.pass_half_width
        )));
        let table = pass
            .iter()
            .map(|p| {
                let k = p.value.map(|v| (v * p.n as f64).round() as usize);
                let half = match (p.lo, p.hi) {
                    (Some(a), Some(b)) => 0.5 * (b - a),
                    _ => f64::NAN,
                };
                vec![
                    format!("`{}`", p.quantity),
                    opt(p.value),
                    interval(p.lo, p.hi),
                    format!("{} of {}", k.map_or("—".into(), |k| k.to_string()), p.n),
                    runs_for_half_width(p.n, half, opts.pass_half_width)
                        .map_or("—".into(), |n| n.to_string()),
                ]
            })
            .collect();
        blocks.push(Block::Table {
            header: [
                "verdict column",
                "pass probability",
                "95 % CI (Clopper–Pearson)",
                "passes",
            ]
            .iter()
            .map(|s| s.to_string())
            .chain([format!("runs for ±{}", opts.pass_half_width)])
            .collect(),
            rows: table,
        });
    }
    if let Some(c) = &r.checks {
        let (name, metric, stat, t, kind, lim) = (
            strs(c, "name"),
            strs(c, "metric"),
            strs(c, "statistic"),
            f64s(c, "t_s"),
            strs(c, "limit_kind"),
            f64s(c, "limit"),
        );
        let (n, v, lo, hi, verdict) = (
            f64s(c, "n"),
            f64s(c, "value"),
            f64s(c, "lo"),
            f64s(c, "hi"),
            strs(c, "verdict"),
        );
        let conclusive = c
            .column("conclusive")
            .ok()
            .and_then(|x| x.bool().ok().cloned());
        let table = (0..c.height())
            .map(|i| {
                let when = t[i].map_or("(per run)".into(), |t| format!("at {} h", num(t / 3600.0)));
                let sym = if kind[i] == "below" { "≤" } else { "≥" };
                let sure = conclusive.as_ref().and_then(|b| b.get(i)).unwrap_or(true);
                vec![
                    name[i].clone(),
                    format!(
                        "{} of `{}` at {when} {sym} {}",
                        stat[i],
                        metric[i],
                        opt(lim[i])
                    ),
                    opt(v[i]),
                    interval(lo[i], hi[i]),
                    n[i].map_or("—".into(), |x| format!("{x}")),
                    if sure {
                        verdict[i].clone()
                    } else {
                        format!("{} (not conclusive)", verdict[i])
                    },
                ]
            })
            .collect();
        blocks.push(Block::Heading(3, "Checks".into()));
        blocks.push(Block::Table {
            header: ["check", "condition", "value", "95 % CI", "n", "verdict"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            rows: table,
        });
    }
}

/// (output, R², [(input, SRC, ρ)] in rank order) from sensitivity.parquet.
pub fn sensitivity_by_output(r: &Results) -> Vec<(String, f64, Vec<(String, f64, f64)>)> {
    let df = &r.sensitivity;
    let (out, inp, src, rho, r2) = (
        strs(df, "output"),
        strs(df, "input"),
        f64s(df, "src"),
        f64s(df, "spearman"),
        f64s(df, "r2"),
    );
    let mut res: Vec<(String, f64, Vec<(String, f64, f64)>)> = Vec::new();
    for i in 0..df.height() {
        if res.last().is_none_or(|l| l.0 != out[i]) {
            res.push((out[i].clone(), r2[i].unwrap_or(f64::NAN), Vec::new()));
        }
        res.last_mut().unwrap().2.push((
            inp[i].clone(),
            src[i].unwrap_or(f64::NAN),
            rho[i].unwrap_or(f64::NAN),
        ));
    }
    res
}

fn sensitivity_section(
    r: &Results,
    blocks: &mut Vec<Block>,
) -> Vec<(String, f64, Vec<(String, f64, f64)>)> {
    let by = sensitivity_by_output(r);
    blocks.push(Block::Heading(2, "Sensitivity ranking".into()));
    if by.is_empty() {
        blocks.push(Block::Paragraph(
            "No sampled inputs: nothing to rank.".into(),
        ));
        return by;
    }
    blocks.push(Block::Paragraph(
        "Inputs in tornado order (largest |SRC| first) for each per-run output: standardised regression coefficient SRC (least squares on z-scores; SRC² is the input's linear share of the variance when R² is near 1) and Spearman rank correlation ρ (monotone effects). A low R² says the output is not linear in the inputs: read ρ then. The full table is `sensitivity.parquet`.".into(),
    ));
    let cell = |x: Option<&(String, f64, f64)>| {
        x.map_or("—".into(), |(n, s, rho)| {
            format!("`{n}` ({}, ρ {})", num(*s), num(*rho))
        })
    };
    let table = by
        .iter()
        .map(|(o, r2, v)| {
            vec![
                format!("`{o}`"),
                num(*r2),
                cell(v.first()),
                cell(v.get(1)),
                cell(v.get(2)),
            ]
        })
        .collect();
    blocks.push(Block::Table {
        header: ["output", "R²", "1st (SRC, ρ)", "2nd", "3rd"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: table,
    });
    by
}

fn convergence_section(r: &Results, blocks: &mut Vec<Block>) {
    let rows = summary_rows(&r.convergence);
    let mut ns: Vec<usize> = rows.iter().map(|r| r.n).collect();
    ns.sort_unstable();
    ns.dedup();
    if ns.is_empty() {
        return;
    }
    blocks.push(Block::Heading(2, "Convergence".into()));
    blocks.push(Block::Paragraph("Key statistics over the first N runs; the last column is every run, with its 95 % interval.".into()));
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in &rows {
        let k = (r.quantity.clone(), r.statistic.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let last = *ns.last().unwrap();
    let header = ["quantity".to_string(), "statistic".to_string()]
        .into_iter()
        .chain(ns.iter().map(|n| format!("N = {n}")))
        .chain(["95 % CI at N = ".to_string() + &last.to_string()])
        .collect();
    let table = keys
        .iter()
        .map(|(q, s)| {
            let mut row = vec![format!("`{q}`"), s.clone()];
            for n in &ns {
                row.push(opt(rows
                    .iter()
                    .find(|r| &r.quantity == q && &r.statistic == s && r.n == *n)
                    .and_then(|r| r.value)));
            }
            row.push(
                rows.iter()
                    .find(|r| &r.quantity == q && &r.statistic == s && r.n == last)
                    .map_or("—".into(), |r| interval(r.lo, r.hi)),
            );
            row
        })
        .collect();
    blocks.push(Block::Table {
        header,
        rows: table,
    });
}

fn figure(files: (String, String), caption: String) -> Block {
    Block::Figure {
        png: format!("plots/{}", files.0),
        svg: format!("plots/{}", files.1),
        caption,
    }
}

/// Draws every figure into `<dir>/plots/` and returns the figure blocks.
fn figures(
    r: &Results,
    rows: &[Row],
    sens: &[(String, f64, Vec<(String, f64, f64)>)],
    plots_dir: &Path,
) -> Result<Vec<Block>, String> {
    let mut out = vec![Block::Heading(2, "Figures".into())];
    let st = &r.stats;
    let metric = strs(st, "metric");
    let mut metrics: Vec<String> = Vec::new();
    for m in &metric {
        if !metrics.contains(m) {
            metrics.push(m.clone());
        }
    }
    let t = f64s(st, "t_s");
    let cols: Vec<Vec<Option<f64>>> = ["mean", "p05", "p50", "p95", "p99"]
        .iter()
        .map(|c| f64s(st, c))
        .collect();
    for m in &metrics {
        let idx: Vec<usize> = (0..st.height()).filter(|&i| &metric[i] == m).collect();
        let pick = |c: &Vec<Option<f64>>| {
            idx.iter()
                .map(|&i| c[i].unwrap_or(f64::NAN))
                .collect::<Vec<f64>>()
        };
        let t_h: Vec<f64> = idx
            .iter()
            .map(|&i| t[i].unwrap_or(f64::NAN) / 3600.0)
            .collect();
        let v: Vec<Vec<f64>> = cols.iter().map(pick).collect();
        let (name, unit) = split_name(m);
        let e = plots::Envelope {
            t_h: &t_h,
            mean: &v[0],
            p05: &v[1],
            p50: &v[2],
            p95: &v[3],
            p99: &v[4],
        };
        let files = plots::envelope(
            plots_dir,
            &format!("envelope_{m}"),
            &format!("{name} over time"),
            &format!("{name} ({unit})"),
            &e,
        )?;
        out.push(figure(files, format!("Error envelope of `{m}`: mean, median, p99 and the p05–p95 band over the runs, at every output time.")));
    }
    for m in &metrics {
        let col = final_column(m);
        if r.runs.column(&col).is_err() {
            continue;
        }
        let mut v: Vec<f64> = f64s(&r.runs, &col)
            .into_iter()
            .flatten()
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_unstable_by(f64::total_cmp);
        let (name, unit) = split_name(&col);
        let files = plots::hist_cdf(
            plots_dir,
            &format!("final_{m}"),
            &format!("{name}: distribution over runs"),
            &format!("{name} ({unit})"),
            &v,
        )?;
        out.push(figure(
            files,
            format!("Histogram and empirical CDF of `{col}` (runs.parquet)."),
        ));
    }
    for pair in position_pairs(&metrics) {
        let (ncol, ecol) = (
            final_column(&metrics[pair.north]),
            final_column(&metrics[pair.east]),
        );
        let (n, e) = (f64s(&r.runs, &ncol), f64s(&r.runs, &ecol));
        let (north, east): (Vec<f64>, Vec<f64>) = n
            .iter()
            .zip(&e)
            .filter_map(|(a, b)| Some((a.filter(|x| x.is_finite())?, b.filter(|x| x.is_finite())?)))
            .unzip();
        let q = pair.label.as_str();
        let g = |s: &str| value(rows, q, s).unwrap_or(f64::NAN);
        if north.is_empty() || !g("cep").is_finite() {
            continue;
        }
        let o = plots::ScatterOverlay {
            cep: g("cep"),
            r95: g("r95"),
            mean_north: g("mean_north"),
            mean_east: g("mean_east"),
            major_1sigma: g("ellipse_major_1sigma"),
            minor_1sigma: g("ellipse_minor_1sigma"),
            orientation_deg: g("ellipse_orientation_deg"),
        };
        let (name, unit) = split_name(q);
        let files = plots::scatter(
            plots_dir,
            &format!("scatter_{q}"),
            &format!("{name} at the end"),
            &unit,
            &north,
            &east,
            &o,
        )?;
        out.push(figure(files, format!("Final north/east errors of every run with the empirical CEP and R95 circles about the true position and the fitted 95 % error ellipse (`{q}`).")));
    }
    for (o, r2, v) in sens {
        let top: Vec<&(String, f64, f64)> = v.iter().take(10).collect();
        let names: Vec<String> = top.iter().map(|x| x.0.clone()).collect();
        let src: Vec<f64> = top.iter().map(|x| x.1).collect();
        let rho: Vec<f64> = top.iter().map(|x| x.2).collect();
        let files = plots::tornado(
            plots_dir,
            &format!("tornado_{o}"),
            &format!("Sensitivity of {o} (R² = {})", num(*r2)),
            &names,
            &src,
            &rho,
        )?;
        out.push(figure(
            files,
            format!(
                "Tornado chart of `{o}`: the {} largest inputs by |SRC|, with Spearman ρ.",
                names.len()
            ),
        ));
    }
    Ok(out)
}

/// The whole document; draws the figures into `plots_dir` on the way.
pub fn build(r: &Results, opts: &ReportOptions, plots_dir: &Path) -> Result<Vec<Block>, String> {
    let rows = summary_rows(&r.summary);
    let mut b = vec![Block::Heading(
        1,
        format!("gyromc report: {}", s(&r.manifest["study"])),
    )];
    study_section(r, &mut b);
    key_statistics(&rows, opts, &mut b);
    position_section(&rows, &mut b);
    heading_section(&rows, &mut b);
    compliance_section(r, &rows, opts, &mut b);
    let sens = sensitivity_section(r, &mut b);
    convergence_section(r, &mut b);
    b.extend(figures(r, &rows, &sens, plots_dir)?);
    b.push(Block::Heading(2, "Tables".into()));
    b.push(Block::List(
        r.tables()
            .iter()
            .map(|(n, df)| format!("`{n}`: {} rows × {} columns", df.height(), df.width()))
            .collect(),
    ));
    Ok(b)
}
