//! The report's sensitivity ranking (sensitivity.parquet) and convergence table
//! (convergence.parquet).

use super::doc::{interval, num, opt, Block};
use super::load::{f64s, strs, summary_rows, Results};

/// One input's sensitivity to one output, with the 95 % intervals (NaN where undefined).
#[derive(Debug, Clone, PartialEq)]
pub struct RankedInput {
    pub input: String,
    pub src: f64,
    pub src_ci: (f64, f64),
    pub rho: f64,
    pub rho_ci: (f64, f64),
    /// Both intervals cover 0: not distinguishable from noise at this number of runs.
    pub noise: bool,
}

/// One output's sensitivities: (output, R², inputs in rank order).
pub type Sensitivity = (String, f64, Vec<RankedInput>);

/// Every output's [`Sensitivity`] from sensitivity.parquet.
pub fn sensitivity_by_output(r: &Results) -> Vec<Sensitivity> {
    let df = &r.sensitivity;
    let (out, inp, src, rho, r2) = (
        strs(df, "output"),
        strs(df, "input"),
        f64s(df, "src"),
        f64s(df, "spearman"),
        f64s(df, "r2"),
    );
    let (src_lo, src_hi, rho_lo, rho_hi) = (
        f64s(df, "src_lo"),
        f64s(df, "src_hi"),
        f64s(df, "spearman_lo"),
        f64s(df, "spearman_hi"),
    );
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let mut res: Vec<Sensitivity> = Vec::new();
    for i in 0..df.height() {
        if res.last().is_none_or(|l| l.0 != out[i]) {
            res.push((out[i].clone(), r2[i].unwrap_or(f64::NAN), Vec::new()));
        }
        let (src_ci, rho_ci) = (
            (nan(src_lo[i]), nan(src_hi[i])),
            (nan(rho_lo[i]), nan(rho_hi[i])),
        );
        res.last_mut().unwrap().2.push(RankedInput {
            input: inp[i].clone(),
            src: nan(src[i]),
            src_ci,
            rho: nan(rho[i]),
            rho_ci,
            noise: crate::stats::sensitivity::is_noise(src_ci, rho_ci),
        });
    }
    res
}

pub fn sensitivity_section(r: &Results, blocks: &mut Vec<Block>) -> Vec<Sensitivity> {
    let by = sensitivity_by_output(r);
    blocks.push(Block::Heading(2, "Sensitivity ranking".into()));
    if by.is_empty() {
        blocks.push(Block::Paragraph(
            "No sampled inputs: nothing to rank.".into(),
        ));
        return by;
    }
    blocks.push(Block::Paragraph(
        "Inputs in tornado order (largest |SRC| first) for each per-run output: standardised regression coefficient SRC (least squares on z-scores; SRC² is the input's linear share of the variance when R² is near 1) and Spearman rank correlation ρ (monotone effects). A low R² says the output is not linear in the inputs: read ρ then. Each measure has its 95 % interval (SRC ± 1.96 heteroskedasticity-consistent HC3 standard errors, MacKinnon & White 1985; ρ by Fisher's z with variance 1.06/(n − 3), Fieller, Hartley & Pearson 1957). An input both of whose intervals cover 0 is **not distinguishable from noise** at this number of runs: its rank says nothing, and its tornado bar is drawn hollow. Outputs that do not vary have no row. The full table, intervals included, is `sensitivity.parquet`.".into(),
    ));
    let df = &r.sensitivity;
    let (param, transform) = (strs(df, "parameter"), strs(df, "transform"));
    let mut periodic: Vec<String> = (0..df.height())
        .filter(|&i| !transform[i].is_empty())
        .map(|i| format!("`{}`", param[i]))
        .collect();
    // Each periodic input once (the table has its rows per output, interleaved).
    periodic.sort();
    periodic.dedup();
    if !periodic.is_empty() {
        blocks.push(Block::Paragraph(format!(
            "Periodic inputs ({}: angles in degrees spread over at least a quarter circle) enter as the sine and cosine of the angle, each with its own row: a linear term in an angle that wraps at 360° would measure where the circle is cut, not the input's effect. Their joint linear share of the variance is SRC(sin)² + SRC(cos)².",
            periodic.join(", ")
        )));
    }
    let ci = |c: (f64, f64)| {
        let f = |x: f64| Some(x).filter(|v| v.is_finite());
        interval(f(c.0), f(c.1))
    };
    let cell = |x: Option<&RankedInput>| {
        x.map_or("—".into(), |i| {
            format!(
                "`{}` (SRC {} {}, ρ {} {}){}",
                i.input,
                num(i.src),
                ci(i.src_ci),
                num(i.rho),
                ci(i.rho_ci),
                if i.noise {
                    ": not distinguishable from noise"
                } else {
                    ""
                }
            )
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
        header: ["output", "R²", "1st (SRC, ρ, 95 % CI)", "2nd", "3rd"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows: table,
    });
    by
}

/// Runs for which the p95 of the per-run quantity `q` would have a 95 % interval of ±`rel`
/// · p95 ([`crate::stats::order::runs_for_quantile_precision`] on the runs that succeeded).
pub fn runs_for_p95(r: &Results, q: &str, rel: f64) -> Option<usize> {
    let status = strs(&r.runs, "status");
    let mut v: Vec<f64> = f64s(&r.runs, q)
        .into_iter()
        .zip(status)
        .filter_map(|(x, s)| x.filter(|x| x.is_finite() && s == "ok"))
        .collect();
    v.sort_unstable_by(f64::total_cmp);
    crate::stats::order::runs_for_quantile_precision(&v, 0.95, rel, crate::stats::estimate::LEVEL)
}

pub fn convergence_section(r: &Results, blocks: &mut Vec<Block>) {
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
