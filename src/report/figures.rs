//! The report's figures from the results tables: error envelopes (stats.parquet), histogram
//! and CDF of final errors and the position scatter (runs.parquet, summary.parquet), tornado
//! charts (sensitivity.parquet). Each is drawn by `plots` as PNG and SVG into `plots/`.

use super::doc::{num, Block};
use super::load::{f64s, strs, value, Results, Row};
use super::plots;
use crate::record::{position_pairs, Role};
use std::path::Path;

/// The report section a figure belongs beside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// After the key statistics (quantities that are neither positions nor angle errors).
    Quantities,
    /// In the horizontal-position section.
    Position,
    /// In the heading (angle-error) section.
    Heading,
    /// In the compliance section: the quantities runs are judged on, with their limits.
    Compliance,
    /// In the sensitivity ranking.
    Sensitivity,
}

/// Where a quantity's figures go, by its role.
fn place_of(r: &Results, name: &str) -> Place {
    match r.quantities.find(name).map(|id| &id.role) {
        Some(Role::AngleError) => Place::Heading,
        Some(Role::PositionNorth { .. } | Role::PositionEast { .. } | Role::Distance) => {
            Place::Position
        }
        _ => Place::Quantities,
    }
}

/// `alt` says what the image shows (for a reader who cannot see it); `caption` says how to
/// read it. They differ on purpose.
fn figure(files: (String, String), alt: String, caption: String) -> Block {
    Block::Figure {
        png: format!("plots/{}", files.0),
        svg: format!("plots/{}", files.1),
        alt,
        caption,
    }
}

/// Draws every figure into `<dir>/plots/` and returns the figure blocks with the section each
/// belongs to.
pub fn figures(
    r: &Results,
    rows: &[Row],
    sens: &[super::ranking::Sensitivity],
    plots_dir: &Path,
) -> Result<Vec<(Place, Block)>, String> {
    let mut out = Vec::new();
    let st = &r.stats;
    let metric = strs(st, "metric");
    let mut metrics: Vec<String> = Vec::new();
    for m in &metric {
        if !metrics.contains(m) {
            metrics.push(m.clone());
        }
    }
    let t = f64s(st, "t_s");
    let cols: Vec<Vec<Option<f64>>> = ["mean", "p01", "p05", "p50", "p95", "p99"]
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
        let runs = example_runs(r, m);
        let legs = leg_changes_h(&r.manifest["resolved_config"]);
        let limits = limits_over_time(r, m);
        let e = plots::Envelope {
            t_h: &t_h,
            mean: &v[0],
            p01: &v[1],
            p05: &v[2],
            p50: &v[3],
            p95: &v[4],
            p99: &v[5],
            runs: &runs,
            leg_changes_h: &legs,
            limits: &limits,
        };
        let over = overlay_caption(&runs, &legs, &limits);
        let files = plots::envelope(
            plots_dir,
            &format!("envelope_{m}"),
            &format!("{name} over time"),
            &format!("{name} ({unit})"),
            &e,
        )?;
        out.push((
            place_of(r, m),
            figure(
                files,
                format!("Line chart of {name} ({unit}) against time in hours"),
                format!("`{m}` over the runs at every output time: the shaded band holds the middle 90 % (p05–p95), the grey lines p01 and p99, the black line the median and the dashed red line the mean{over}."),
            ),
        ));
    }
    // Histograms: the final value of every per-time metric, and every per-run angle error
    // that is no metric's final value (the gyro-theodolite's azimuth_error_arcsec).
    let mut hist: Vec<String> = metrics.iter().filter_map(|m| r.final_column(m)).collect();
    for q in &r.quantities.per_run {
        if q.role == Role::AngleError && !hist.contains(&q.name) {
            hist.push(q.name.clone());
        }
    }
    // And every quantity a run is judged on, with its limits drawn.
    let judged = judged_limits(r);
    for (q, _) in &judged {
        if !hist.contains(q) {
            hist.push(q.clone());
        }
    }
    for col in &hist {
        if r.runs.column(col).is_err() {
            continue;
        }
        let mut v: Vec<f64> = f64s(&r.runs, col)
            .into_iter()
            .flatten()
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_unstable_by(f64::total_cmp);
        let (name, unit) = r.split_name(col);
        // The file keeps the metric's name for a final value (final_heading_error_deg).
        let stem = match metrics
            .iter()
            .find(|m| r.final_column(m).as_deref() == Some(col))
        {
            Some(m) => format!("final_{m}"),
            None => format!("hist_{col}"),
        };
        let limits: Vec<f64> = judged
            .iter()
            .filter(|(q, _)| q == col)
            .flat_map(|(_, l)| l.iter().copied())
            .collect();
        let files = plots::hist_cdf(
            plots_dir,
            &stem,
            &format!("{name}: distribution over runs"),
            &format!("{name} ({unit})"),
            &v,
            &limits,
        )?;
        out.push((
            if limits.is_empty() {
                place_of(r, col)
            } else {
                Place::Compliance
            },
            figure(
                files,
                format!("Histogram and cumulative distribution of {name} ({unit}) over {} runs", v.len()),
                format!(
                    "`{col}` (runs.parquet): runs per bin on the left; on the right the fraction of runs at or below each value, with the median and p95 marked{}.",
                    if limits.is_empty() {
                        String::new()
                    } else {
                        format!(
                            ", and in orange the limit{} a run is judged against ({})",
                            if limits.len() == 1 { "" } else { "s" },
                            limits
                                .iter()
                                .map(|l| crate::sampling::dist::display_number(*l))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    }
                ),
            ),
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
        // A vessel that does not move has no position error to show.
        if north.is_empty() || !g("cep").is_finite() || !position_moves(rows, q) {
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
        out.push((
            Place::Position,
            figure(
                files,
                format!("Scatter plot of the final north against east error ({unit}) of {} runs", north.len()),
                format!("Final north/east errors of every run (`{q}`) with the empirical CEP and R95 circles about the true position and the fitted 95 % error ellipse about the mean error."),
            ),
        ));
    }
    for (o, r2, v) in sens {
        let bars: Vec<plots::TornadoBar> = v
            .iter()
            .take(10)
            .map(|x| plots::TornadoBar {
                name: x.input.clone(),
                src: (x.src, x.src_ci.0, x.src_ci.1),
                rho: (x.rho, x.rho_ci.0, x.rho_ci.1),
            })
            .collect();
        let (name, unit) = r.split_name(o);
        let label = if unit.is_empty() {
            name
        } else {
            format!("{name} ({unit})")
        };
        let files = plots::tornado(
            plots_dir,
            &format!("tornado_{o}"),
            &format!("Sensitivity of {label}, R² = {}", num(*r2)),
            &bars,
        )?;
        out.push((
            Place::Sensitivity,
            figure(
                files,
                format!("Bar chart of the {} inputs with the largest effect on {label}", bars.len()),
                format!("`{o}`: bars are the standardised regression coefficients (SRC), dots Spearman ρ, whiskers their 95 % intervals; inputs by |SRC|, largest at the top. Hollow bars and rings: the interval covers 0, not distinguishable from noise."),
            ),
        ));
    }
    Ok(out)
}

/// Whether a position's errors are not all zero at the end (its R95 is above 0): a study on a
/// vessel at rest has none, and the report leaves its position section and scatter out.
pub fn position_moves(rows: &[Row], label: &str) -> bool {
    value(rows, label, "r95").is_some_and(|r| r > 0.0)
}

/// The per-run quantities a run is judged on and their limits, in the quantity's unit: each
/// `[[specification]]`'s, and the `[compliance]` limits (those per sec φ at the start latitude).
pub fn judged_limits(r: &Results) -> Vec<(String, Vec<f64>)> {
    let c = &r.manifest["resolved_config"];
    let mut out = Vec::new();
    for s in c["specifications"].as_array().into_iter().flatten() {
        let (Some(q), l) = (s["quantity"].as_str(), &s["limit"]) else {
            continue;
        };
        let limits = if let Some(x) = l["abs_below"].as_f64() {
            vec![-x, x]
        } else {
            l["below"]
                .as_f64()
                .or(l["above"].as_f64())
                .into_iter()
                .collect()
        };
        out.push((q.to_string(), limits));
    }
    let k = &c["system"]["compliance"];
    if k.is_object() {
        let lat = super::simulated::nominal(&c["system"]["vessel"]["start_latitude_deg"]);
        let sec = lat.map_or(f64::NAN, |l| 1.0 / l.to_radians().cos());
        let x = |key: &str| k[key].as_f64();
        if let Some(l) = x("settle_time_max_h") {
            out.push(("settled_time_h".into(), vec![l]));
        }
        if let Some(l) = x("settle_point_error_max_deg_sec_lat") {
            out.push(("settle_point_error_deg".into(), vec![-l * sec, l * sec]));
        }
        if let Some(l) = x("settle_point_rms_max_deg_sec_lat") {
            out.push(("settle_point_rms_deg".into(), vec![l * sec]));
        }
        let dynamic = [
            x("dynamic_error_max_deg"),
            x("dynamic_error_max_deg_sec_lat").map(|l| l * sec),
        ]
        .into_iter()
        .flatten()
        .fold(f64::INFINITY, f64::min);
        if dynamic.is_finite() {
            out.push(("dynamic_error_max_deg".into(), vec![dynamic]));
        }
    }
    out
}

/// The caption's words for what is drawn over an envelope: individual runs, leg changes and
/// limits (each only when drawn).
fn overlay_caption(
    runs: &[(u32, Vec<(f64, f64)>)],
    legs: &[f64],
    limits: &[(f64, Vec<f64>)],
) -> String {
    let mut parts = Vec::new();
    if !runs.is_empty() {
        parts.push(format!(
            "thin purple lines {} individual runs (`example_runs.parquet`)",
            runs.len()
        ));
    }
    if !legs.is_empty() {
        parts.push(format!(
            "dotted green lines the voyage's leg changes (at {} h)",
            legs.iter()
                .map(|t| super::doc::tick(*t))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for (from, values) in limits {
        parts.push(format!(
            "orange lines the limit {} that applies from {} h on",
            values
                .iter()
                .map(|v| super::doc::tick(*v))
                .collect::<Vec<_>>()
                .join(" and "),
            super::doc::tick(*from)
        ));
    }
    match parts.len() {
        0 => String::new(),
        _ => format!("; {}", parts.join("; ")),
    }
}

/// Each example run's (run, points (t_h, value)) of metric `m`, from `example_runs.parquet`.
pub fn example_runs(r: &Results, m: &str) -> Vec<(u32, Vec<(f64, f64)>)> {
    let Some(df) = &r.examples else {
        return Vec::new();
    };
    if df.column(m).is_err() {
        return Vec::new();
    }
    let (run, t, v) = (f64s(df, "run"), f64s(df, "t_s"), f64s(df, m));
    let mut out: Vec<(u32, Vec<(f64, f64)>)> = Vec::new();
    for i in 0..df.height() {
        let (Some(run), Some(t), Some(v)) = (run[i], t[i], v[i]) else {
            continue;
        };
        let run = run as u32;
        match out.last_mut() {
            Some((r0, pts)) if *r0 == run => pts.push((t / 3600.0, v)),
            _ => out.push((run, vec![(t / 3600.0, v)])),
        }
    }
    out
}

/// The times (h) at which the voyage the file gives changes leg: the end of each given leg
/// whose duration (and every one before it) is fixed. A random voyage's later legs differ from
/// run to run and are not marked; a system without a vessel has none.
pub fn leg_changes_h(config: &serde_json::Value) -> Vec<f64> {
    let sys = &config["system"];
    let vessel = if sys["vessel"].is_object() {
        &sys["vessel"]
    } else {
        &sys["marine"]["vessel"]
    };
    let mut t = 0.0;
    let mut out = Vec::new();
    for leg in vessel["legs"].as_array().into_iter().flatten() {
        let d = &leg["duration_h"];
        match (d["dist"].as_str(), d["value"].as_f64()) {
            (Some("fixed"), Some(h)) => t += h,
            _ => break,
        }
        out.push(t);
    }
    out
}

/// Limits that apply over time to per-time metric `m`, each (from t_h, values): the
/// `[compliance]` dynamic-error limit on the heading error (± the limit from
/// `dynamic_window_start_h`), and a `[[specification]]` on a metric's largest |value| after the
/// settling window (`<name>_max_abs_<unit>` of metric `<name>_<unit>`: ± the limit from the
/// settling window).
pub fn limits_over_time(r: &Results, m: &str) -> Vec<(f64, Vec<f64>)> {
    let c = &r.manifest["resolved_config"];
    let mut out = Vec::new();
    let id = r.quantities.metrics.iter().find(|q| q.name == m);
    let Some(id) = id else {
        return out;
    };
    let unit = id.unit.symbol();
    let Some(stem) = m.strip_suffix(unit).and_then(|h| h.strip_suffix('_')) else {
        return out;
    };
    let max_abs = format!("{stem}_max_abs_{unit}");
    let settling_h = c["settling_window_s"].as_f64().unwrap_or(0.0) / 3600.0;
    for s in c["specifications"].as_array().into_iter().flatten() {
        if s["quantity"].as_str() == Some(max_abs.as_str()) {
            if let Some(x) = s["limit"]["below"].as_f64() {
                out.push((settling_h, vec![-x, x]));
            }
        }
    }
    // The compliance criteria read the first angle-error metric, the heading error.
    let first_angle = r
        .quantities
        .metrics
        .iter()
        .find(|q| q.role == Role::AngleError)
        .map(|q| q.name.as_str());
    let k = &c["system"]["compliance"];
    if k.is_object() && first_angle == Some(m) {
        if let Some((_, l)) = judged_limits(r)
            .into_iter()
            .find(|(q, _)| q == "dynamic_error_max_deg")
        {
            let from = k["dynamic_window_start_h"].as_f64().unwrap_or(0.0);
            let x = l[0];
            out.push((from, vec![-x, x]));
        }
    }
    out
}
