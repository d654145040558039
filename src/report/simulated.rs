//! "What was simulated": the instrument, its derived figures, the voyage, the sea state, the
//! numerics and what each run is judged against, read from a study's resolved config (the
//! manifest's `resolved_config`, or a loaded study serialised the same way). The report shows
//! it as a table and `gyromc check` prints it, so both say the same.

use super::doc::num;
use crate::earth::Earth;
use crate::models::compass_figures::{CompassFigures, Damping, SCHULER_FLAG_FRACTION};
use crate::sampling::dist::display_number;
use serde_json::Value;
use std::collections::BTreeMap;

/// A parameter of the resolved config (`{ path, dist, … }`) as a reader wants it: a fixed
/// value, or its distribution (and the tolerance as the file writes it, when it does).
pub fn param_text(p: &Value, as_written: &BTreeMap<String, String>) -> String {
    let f = |k: &str| p[k].as_f64().map_or("?".into(), display_number);
    let dist = p["dist"].as_str().unwrap_or("");
    let text = match dist {
        "fixed" => return f("value"),
        "normal" => format!("normal, mean {}, σ {}", f("mean"), f("std")),
        "uniform" => format!("uniform on [{}, {}]", f("low"), f("high")),
        "truncated_normal" => format!(
            "normal, mean {}, σ {}, truncated to [{}, {}]",
            f("mean"),
            f("std"),
            f("low"),
            f("high")
        ),
        "lognormal" => format!("lognormal, median {}, σ_ln {}", f("median"), f("sigma_ln")),
        "" => return "—".into(),
        other => other.to_string(),
    };
    match p["path"].as_str().and_then(|path| as_written.get(path)) {
        Some(w) if w.starts_with(SWEPT) => w.clone(),
        Some(w) => format!("{w} = {text}"),
        None => text,
    }
}

/// How a swept parameter's entry of `as_written` begins: it stands for the parameter's value
/// (which differs by cell) instead of the first cell's distribution.
pub const SWEPT: &str = "swept by cell: ";

/// `as_written` with every parameter a sweep variable sets marked [`SWEPT`] with the levels
/// (`variables`: path and levels as text).
pub fn mark_swept(
    config: &Value,
    as_written: &BTreeMap<String, String>,
    variables: &[(String, String)],
) -> BTreeMap<String, String> {
    let mut out = as_written.clone();
    let mut all = Vec::new();
    params(config, &mut all);
    for p in &all {
        let Some(path) = p["path"].as_str() else {
            continue;
        };
        let by_cell: Vec<String> = variables
            .iter()
            .filter(|(v, _)| v == path || v.starts_with(&format!("{path}.")))
            .map(|(v, levels)| format!("`{v}` ∈ {{{levels}}}"))
            .collect();
        if !by_cell.is_empty() {
            out.insert(path.to_string(), format!("{SWEPT}{}", by_cell.join("; ")));
        }
    }
    out
}

/// The centre of a parameter's distribution (its value when fixed), config units.
pub fn nominal(p: &Value) -> Option<f64> {
    let f = |k: &str| p[k].as_f64();
    match p["dist"].as_str()? {
        "fixed" => f("value"),
        "normal" | "truncated_normal" => f("mean"),
        "uniform" => Some(0.5 * (f("low")? + f("high")?)),
        "lognormal" => f("median"),
        _ => None,
    }
}

/// Every parameter of the resolved config (objects with a `path` and a `dist`), in order.
pub fn params(v: &Value, out: &mut Vec<Value>) {
    match v {
        Value::Object(m) => {
            if m.get("path").is_some() && m.get("dist").and_then(|d| d.as_str()).is_some() {
                out.push(v.clone());
                return;
            }
            m.values().for_each(|x| params(x, out));
        }
        Value::Array(a) => a.iter().for_each(|x| params(x, out)),
        _ => {}
    }
}

fn on_off(x: &Value) -> &'static str {
    match x {
        Value::Null | Value::Bool(false) => "off",
        _ => "on",
    }
}

/// Rows (item, value) saying what the study simulates. `config` is the resolved config;
/// `as_written` the tolerances as the file writes them, by path. A sweep's resolved config is
/// its first cell's: a parameter that a swept variable sets (the variable's path is the
/// parameter's or begins with it) is entered in `as_written` as "swept: …" by the caller.
pub fn simulated_rows(config: &Value, as_written: &BTreeMap<String, String>) -> Vec<[String; 2]> {
    let sys = &config["system"];
    let mut rows: Vec<[String; 2]> = Vec::new();
    let mut row = |a: &str, b: String| rows.push([a.to_string(), b]);
    // The marine sections: the system's own, or those Ishlinsky's navigator runs beside.
    let name = sys["system"].as_str().unwrap_or("?");
    let marine = match name {
        "marine_gyrocompass" => Some(sys),
        _ if sys["marine"].is_object() => Some(&sys["marine"]),
        _ => None,
    };
    match marine {
        Some(m) => marine_rows(config, m, as_written, &mut row),
        None => row("system", format!("`{name}`")),
    }
    // Every other section of the system as written: the gyro-theodolite's, the navigator's.
    if let Some(sections) = sys.as_object() {
        for (key, section) in sections {
            if key != "marine" && marine.is_none_or(|m| !std::ptr::eq(m, sys)) {
                if let Some(text) = section_text(section, as_written) {
                    row(key, text);
                }
            }
        }
    }
    let sys = marine.unwrap_or(sys);
    let step = config["step_s"].as_f64().map_or("?".into(), display_number);
    let auto = &config["auto_step"];
    let step = match (auto["largest_s"].as_f64(), auto["smallest_s"].as_f64()) {
        // Before the run `step_s` is the first step to try; after it, the one chosen.
        (Some(largest), Some(smallest)) => format!(
            "{step} s (step_s = auto: the longest of {} s, its halves, … ≥ {} s at which runs 0..{} agree with half the step; before a run, the first to try)",
            display_number(largest),
            display_number(smallest),
            auto["pilot_runs"].as_u64().unwrap_or(0)
        ),
        _ => format!("{step} s"),
    };
    row(
        "numerics",
        format!(
            "RK4 step {}, outputs every {} s, noise drawn every {} s, {} h per run, settling window {} h",
            step,
            config["output_interval_s"].as_f64().map_or("?".into(), display_number),
            config["noise_interval_s"].as_f64().map_or("?".into(), display_number),
            config["duration_s"].as_f64().map_or("?".into(), |s| display_number(s / 3600.0)),
            config["settling_window_s"].as_f64().map_or("?".into(), |s| display_number(s / 3600.0)),
        ),
    );
    let c = &sys["compliance"];
    if c.is_object() {
        let lim = |k: &str, what: &dyn Fn(String) -> String| {
            c[k].as_f64().map(|x| what(display_number(x)))
        };
        let judged: Vec<String> = [
            lim("settle_time_max_h", &|x| format!("settled within {x} h")),
            lim("settle_point_error_max_deg_sec_lat", &|x| {
                format!("|settle-point error| ≤ {x}° sec φ")
            }),
            lim("settle_point_rms_max_deg_sec_lat", &|x| {
                format!("RMS about it < {x}° sec φ")
            }),
            lim("dynamic_error_max_deg", &|x| {
                format!("dynamic error ≤ {x}°")
            }),
            lim("dynamic_error_max_deg_sec_lat", &|x| {
                format!("dynamic error ≤ {x}° sec φ")
            }),
        ]
        .into_iter()
        .flatten()
        .collect();
        row(
            "compliance criteria",
            format!(
                "{}; settled = three readings {} min apart within {}°, searched from {} h; settle point = mean of {} readings {} min apart",
                if judged.is_empty() { "none (quantities only)".to_string() } else { judged.join(", ") },
                c["settle_reading_interval_min"].as_f64().map_or("?".into(), display_number),
                c["settle_band_deg"].as_f64().map_or("?".into(), display_number),
                c["settle_search_start_h"].as_f64().map_or("?".into(), display_number),
                c["settle_point_readings"],
                c["settle_point_interval_min"].as_f64().map_or("?".into(), display_number),
            ),
        );
    }
    if let Some(specs) = config["specifications"].as_array() {
        for s in specs {
            row(
                &format!("specification `{}`", s["name"].as_str().unwrap_or("?")),
                spec_text(s),
            );
        }
    }
    rows
}

/// "per run `heading_error_max_abs_deg` ≤ 3 (column `pass_dynamic_error`)".
pub fn spec_text(s: &Value) -> String {
    let q = s["quantity"].as_str().unwrap_or("?");
    let lim = &s["limit"];
    let cond = if let Some(x) = lim["below"].as_f64() {
        format!("`{q}` ≤ {}", display_number(x))
    } else if let Some(x) = lim["above"].as_f64() {
        format!("`{q}` ≥ {}", display_number(x))
    } else if let Some(x) = lim["abs_below"].as_f64() {
        format!("|`{q}`| ≤ {}", display_number(x))
    } else {
        format!("`{q}`")
    };
    format!(
        "per run {cond} (column `pass_{}`)",
        s["name"].as_str().unwrap_or("?")
    )
}

/// A section's entries, "key value" each: parameters as [`param_text`] gives them, settings
/// as written; absent (null) ones left out. None for a value that is not a section.
fn section_text(section: &Value, as_written: &BTreeMap<String, String>) -> Option<String> {
    let entries = section.as_object()?;
    let parts: Vec<String> = entries
        .iter()
        .filter_map(|(k, v)| match v {
            Value::Null => None,
            Value::Object(m) if m.contains_key("dist") => {
                Some(format!("{k} {}", param_text(v, as_written)))
            }
            Value::Object(_) => section_text(v, as_written).map(|s| format!("{k} ({s})")),
            Value::String(s) => Some(format!("{k} {s}")),
            other => Some(format!("{k} {other}")),
        })
        .collect();
    Some(parts.join(", "))
}

/// `sys`: the marine sections (`compass`, `vessel`, `current`, `log`, `sea`).
fn marine_rows(
    config: &Value,
    sys: &Value,
    as_written: &BTreeMap<String, String>,
    row: &mut dyn FnMut(&str, String),
) {
    let c = &sys["compass"];
    let v = &sys["vessel"];
    let p = |x: &Value| param_text(x, as_written);
    let variant = c["variant"].as_str().unwrap_or("?");
    let mut instrument = format!(
        "marine gyrocompass, `{variant}`: H = {} N·m·s",
        p(&c["spin_momentum_n_m_s"])
    );
    let mut add = |label: &str, key: &str, unit: &str| {
        if c[key].is_object() {
            instrument.push_str(&format!("; {label} = {} {unit}", p(&c[key])));
        }
    };
    match variant {
        "electric" => {
            add("K_h", "horizontal_gain_n_m", "N·m");
            add("K_v", "vertical_gain_n_m", "N·m");
        }
        _ => add("K", "pendulosity_n_m", "N·m"),
    }
    match variant {
        "horizontal_damping" => {
            add("C", "horizontal_damping_n_m_s", "N·m·s");
            add("τ", "damping_lag_s", "s");
        }
        "vertical_damping" => add("D", "vertical_damping_n_m", "N·m"),
        _ => {}
    }
    if variant == "electric" && !c["horizontal_gain_n_m"].is_object() {
        instrument.push_str("; K_h Schuler-tuned from the latitude input");
    }
    row("instrument", instrument);
    row(
        "control laws",
        format!(
            "speed-error correction {}, damping cut-out {}, acceleration compensation {}, twin-gyro element {}, element swing {}",
            on_off(&c["speed_error_correction"]),
            on_off(&c["damping_cutout"]),
            on_off(&c["acceleration_compensation"]),
            on_off(&c["twin_gyro"]),
            on_off(&c["element_swing"]),
        ),
    );
    let earth: Earth = serde_json::from_value(config["earth"].clone()).unwrap_or_default();
    let lat = nominal(&v["start_latitude_deg"]);
    let h = nominal(&c["spin_momentum_n_m_s"]);
    let k = match variant {
        "electric" => nominal(&c["horizontal_gain_n_m"])
            .or_else(|| Some(earth.schuler_pendulosity_n_m(h?, lat?.to_radians()))),
        _ => nominal(&c["pendulosity_n_m"]),
    };
    let damping = match variant {
        "horizontal_damping" => nominal(&c["horizontal_damping_n_m_s"]).map(Damping::Horizontal),
        "vertical_damping" => nominal(&c["vertical_damping_n_m"]).map(Damping::Vertical),
        "electric" => nominal(&c["vertical_gain_n_m"]).map(Damping::Vertical),
        _ => Some(Damping::None),
    };
    if let (Some(lat), Some(h), Some(k), Some(d)) = (lat, h, k, damping) {
        let f = CompassFigures::at(&earth, h, k, d, lat.to_radians());
        let tuning = if f.off_tuning() {
            format!(
                "⚠ not Schuler-tuned: K is {:+.1} % off H g/(R Ω cos φ) = {} N·m (more than {} %), so course and speed changes leave ballistic transients",
                100.0 * f.schuler_offset,
                num(f.schuler_pendulosity_n_m),
                100.0 * SCHULER_FLAG_FRACTION
            )
        } else {
            format!(
                "Schuler-tuned at {}° (K within {:+.1} % of H g/(R Ω cos φ) = {} N·m)",
                display_number(lat),
                100.0 * f.schuler_offset,
                num(f.schuler_pendulosity_n_m)
            )
        };
        row(
            "derived (nominal values, at rest)",
            format!(
                "at φ = {}°: undamped period {} min, ζ = {}, decrement {} (successive opposite-side swings); {tuning}",
                display_number(lat),
                num(f.period_s / 60.0),
                num(f.zeta),
                f.decrement.map_or("— (overdamped)".into(), num),
            ),
        );
    }
    row(
        "start",
        format!(
            "latitude {}°, longitude {}°",
            p(&v["start_latitude_deg"]),
            p(&v["start_longitude_deg"])
        ),
    );
    let legs: Vec<String> = v["legs"]
        .as_array()
        .map(|a| {
            a.iter()
                .enumerate()
                .map(|(i, l)| {
                    format!(
                        "leg {}: course {}°, speed {} kn, {} h",
                        i + 1,
                        p(&l["course_deg"]),
                        p(&l["speed_kn"]),
                        p(&l["duration_h"])
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let r = &v["random_voyage"];
    let random = r.is_object().then(|| {
        format!(
            "then random legs: exponential durations of mean {} h, course changes uniform within ±{}°, speeds uniform on [{}, {}] kn",
            r["mean_leg_h"].as_f64().map_or("?".into(), display_number),
            r["max_course_change_deg"].as_f64().map_or("?".into(), display_number),
            r["speed_min_kn"].as_f64().map_or("?".into(), display_number),
            r["speed_max_kn"].as_f64().map_or("?".into(), display_number),
        )
    });
    let voyage: Vec<String> = legs.into_iter().chain(random).collect();
    row(
        "voyage",
        if voyage.is_empty() {
            "at rest".into()
        } else {
            voyage.join("; ")
        },
    );
    row(
        "manoeuvres",
        format!(
            "turn rate {} °/s, acceleration {} m/s²",
            p(&v["turn_rate_deg_s"]),
            p(&v["acceleration_m_s2"])
        ),
    );
    let cur = &sys["current"];
    if cur.is_object() {
        row(
            "current (unknown to the navigator)",
            format!(
                "sets towards {}°, drift {} kn",
                p(&cur["set_deg"]),
                p(&cur["drift_kn"])
            ),
        );
    }
    let log = &sys["log"];
    if log.is_object() {
        row(
            "speed log",
            format!(
                "scale factor {} %, bias {} kn, noise σ {} kn (τ {} s)",
                p(&log["scale_factor_pct"]),
                p(&log["bias_kn"]),
                p(&log["noise_std_kn"]),
                p(&log["noise_tau_s"])
            ),
        );
    }
    for (axis, key) in [("azimuth", "drift_azimuth"), ("tilt", "drift_tilt")] {
        let d = &c[key];
        if d.is_object() {
            row(
                &format!("gyro drift, {axis}"),
                format!(
                    "bias {} °/h, random walk {} °/h/√h, Gauss–Markov σ {} °/h (τ {} h)",
                    p(&d["bias_deg_h"]),
                    p(&d["random_walk_deg_h_sqrt_h"]),
                    p(&d["markov_std_deg_h"]),
                    p(&d["markov_tau_h"])
                ),
            );
        }
    }
    let sea = &sys["sea"];
    row(
        "sea state",
        if sea.is_null() {
            "calm: no roll, pitch or yaw".into()
        } else {
            let mut ps = Vec::new();
            params(sea, &mut ps);
            let parts: Vec<String> = ps
                .iter()
                .filter(|x| nominal(x) != Some(0.0) || x["dist"] != "fixed")
                .map(|x| {
                    format!(
                        "{} {}",
                        x["path"].as_str().unwrap_or("?").trim_start_matches("sea."),
                        p(x)
                    )
                })
                .collect();
            format!("ship motion (non-zero terms): {}", parts.join(", "))
        },
    );
}
