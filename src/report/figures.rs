//! The report's figures from the results tables: error envelopes (stats.parquet), histogram
//! and CDF of final errors and the position scatter (runs.parquet, summary.parquet), tornado
//! charts (sensitivity.parquet). Each is drawn by `plots` as PNG and SVG into `plots/`.

use super::doc::{num, Block};
use super::load::{f64s, strs, value, Results, Row};
use super::plots;
use crate::record::position_pairs;
use std::path::Path;

fn figure(files: (String, String), caption: String) -> Block {
    Block::Figure {
        png: format!("plots/{}", files.0),
        svg: format!("plots/{}", files.1),
        caption,
    }
}

/// Draws every figure into `<dir>/plots/` and returns the figure blocks.
pub fn figures(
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
        let (name, unit) = r.split_name(m);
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
        let Some(col) = r.final_column(m) else {
            continue;
        };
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
        let (name, unit) = r.split_name(&col);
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
    let ids = &r.quantities.metrics;
    for pair in position_pairs(ids) {
        let (Some(ncol), Some(ecol)) = (
            r.final_column(&ids[pair.north].name),
            r.final_column(&ids[pair.east].name),
        ) else {
            continue;
        };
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
        let (name, unit) = r.split_name(q);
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
