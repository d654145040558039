//! The report's compliance section: pass probabilities of the `pass_*` verdict columns with
//! Clopper–Pearson intervals (summary.parquet) and the `[[check]]` outcomes (checks.parquet).

use super::doc::{interval, num, opt, Block};
use super::load::{f64s, strs, Results, Row};
use super::options::ReportOptions;
use crate::sampling::dist::display_number;
use crate::stats::order::runs_for_half_width;

/// What a verdict column judges: a `[[specification]]`'s quantity and limit, or a
/// `[compliance]` criterion with its limit as configured.
pub fn criterion(r: &Results, column: &str) -> String {
    let c = &r.manifest["resolved_config"];
    if let Some(s) = c["specifications"].as_array().and_then(|a| {
        a.iter()
            .find(|s| s["name"].as_str().map(|n| format!("pass_{n}")).as_deref() == Some(column))
    }) {
        return super::simulated::spec_text(s)
            .trim_end_matches(&format!(" (column `{column}`)"))
            .to_string();
    }
    let k = &c["system"]["compliance"];
    let x = |key: &str| k[key].as_f64().map(display_number);
    let text = match column {
        "pass_settle_time" => x("settle_time_max_h").map(|l| format!("`settled_time_h` ≤ {l}")),
        "pass_settle_point_error" => x("settle_point_error_max_deg_sec_lat")
            .map(|l| format!("|`settle_point_error_deg`| ≤ {l}° sec φ")),
        "pass_settle_point_rms" => x("settle_point_rms_max_deg_sec_lat")
            .map(|l| format!("`settle_point_rms_deg` < {l}° sec φ")),
        "pass_dynamic_error" => {
            let parts: Vec<String> = [
                x("dynamic_error_max_deg").map(|l| format!("{l}°")),
                x("dynamic_error_max_deg_sec_lat").map(|l| format!("{l}° sec φ")),
            ]
            .into_iter()
            .flatten()
            .collect();
            (!parts.is_empty()).then(|| {
                format!(
                    "`dynamic_error_max_deg` ≤ {} (from {} h)",
                    parts.join(" and "),
                    x("dynamic_window_start_h").unwrap_or_else(|| "0".into())
                )
            })
        }
        "pass_all" => Some("every `[compliance]` criterion passes".into()),
        _ => None,
    };
    text.unwrap_or_else(|| "—".into())
}

pub fn compliance_section(
    r: &Results,
    rows: &[Row],
    opts: &ReportOptions,
    blocks: &mut Vec<Block>,
) {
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
                    criterion(r, &p.quantity),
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
                "a run passes when",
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
