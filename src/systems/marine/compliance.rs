//! Type-approval quantities of a gyrocompass computed from its heading-error readings
//! (IMO A.424(XI)/ISO 8728, IMO A.821(19), ISO 22090-1; see docs/models.md, "Performance
//! standards").
//! Readings are the heading error sampled every `dt_s` from t = 0.

use crate::config::{ConfigError, Section};
use crate::record::{MetricId, Role, Unit};
use crate::sampling::Domain;
use serde::Serialize;

/// Type-approval criteria evaluated on each run's heading-error series (`[compliance]`; IMO
/// A.424(XI)/ISO 8728, IMO A.821(19), ISO 22090-1). Each limit that is
/// given becomes a `pass_*` column; limits "sec_lat" are multiplied by sec φ of the start.
///
/// Each standard judges its own criteria: a quantity is computed only when a criterion of its
/// group is given or its window is written — the settle quantities (`settled_time_h`,
/// `settle_point_error_deg`, `settle_point_rms_deg`) for a settle-time, settle-point or RMS
/// limit or `settle_search_start_h`; `dynamic_error_max_deg` for a dynamic limit or
/// `dynamic_window_start_h`. An A.424 settling test so has no dynamic error (its switch-on
/// transient is no criterion of A.424), an A.821 turn no settle point.
#[derive(Debug, Clone, Serialize)]
pub struct ComplianceConfig {
    /// Settling is looked for from this time on (after a change of condition; default 0).
    pub settle_search_start_h: f64,
    /// Settled = three readings `settle_reading_interval_min` apart within `settle_band_deg`.
    pub settle_band_deg: f64,
    pub settle_reading_interval_min: f64,
    /// Settle-point heading = mean of `settle_point_readings` readings `settle_point_interval_min` apart.
    pub settle_point_readings: usize,
    pub settle_point_interval_min: f64,
    pub settle_time_max_h: Option<f64>,
    pub settle_point_error_max_deg_sec_lat: Option<f64>,
    pub settle_point_rms_max_deg_sec_lat: Option<f64>,
    /// Dynamic error: max |heading error| from `dynamic_window_start_h` to the end.
    pub dynamic_window_start_h: f64,
    pub dynamic_error_max_deg: Option<f64>,
    pub dynamic_error_max_deg_sec_lat: Option<f64>,
    /// Whether the file writes `settle_search_start_h` (asks for the settle quantities
    /// without a limit on them).
    #[serde(skip)]
    pub settle_window_written: bool,
    /// Whether the file writes `dynamic_window_start_h` (asks for the dynamic error without a
    /// limit on it).
    #[serde(skip)]
    pub dynamic_window_written: bool,
}

impl ComplianceConfig {
    /// Whether the settle quantities are computed (see the type's documentation).
    pub fn settle_quantities(&self) -> bool {
        self.settle_window_written
            || self.settle_time_max_h.is_some()
            || self.settle_point_error_max_deg_sec_lat.is_some()
            || self.settle_point_rms_max_deg_sec_lat.is_some()
    }

    /// Whether `dynamic_error_max_deg` is computed.
    pub fn dynamic_quantity(&self) -> bool {
        self.dynamic_window_written
            || self.dynamic_error_max_deg.is_some()
            || self.dynamic_error_max_deg_sec_lat.is_some()
    }
}

/// `[compliance]`: which type-approval criteria to evaluate per run.
pub(crate) fn read_compliance(
    root: &Section,
    grid_output_interval_s: f64,
) -> Result<Option<ComplianceConfig>, ConfigError> {
    let Some(c) = root.opt_section("compliance")? else {
        return Ok(None);
    };
    let opt = |key: &str| -> Result<Option<f64>, ConfigError> {
        match c.opt_f64(key)? {
            Some(v) if v <= 0.0 => Err(c.error(key, format!("expected a limit > 0, got {v}"))),
            v => Ok(v),
        }
    };
    let cfg = ComplianceConfig {
        settle_search_start_h: c.f64_in(
            "settle_search_start_h",
            Some(0.0),
            Domain::NON_NEGATIVE,
        )?,
        settle_band_deg: c.f64_in("settle_band_deg", Some(0.7), Domain::POSITIVE)?,
        settle_reading_interval_min: c.f64_in(
            "settle_reading_interval_min",
            Some(30.0),
            Domain::POSITIVE,
        )?,
        settle_point_readings: c.opt_u64("settle_point_readings")?.unwrap_or(10) as usize,
        settle_point_interval_min: c.f64_in(
            "settle_point_interval_min",
            Some(20.0),
            Domain::POSITIVE,
        )?,
        settle_time_max_h: opt("settle_time_max_h")?,
        settle_point_error_max_deg_sec_lat: opt("settle_point_error_max_deg_sec_lat")?,
        settle_point_rms_max_deg_sec_lat: opt("settle_point_rms_max_deg_sec_lat")?,
        dynamic_window_start_h: c.f64_in(
            "dynamic_window_start_h",
            Some(0.0),
            Domain::NON_NEGATIVE,
        )?,
        dynamic_error_max_deg: opt("dynamic_error_max_deg")?,
        dynamic_error_max_deg_sec_lat: opt("dynamic_error_max_deg_sec_lat")?,
        settle_window_written: c.has("settle_search_start_h"),
        dynamic_window_written: c.has("dynamic_window_start_h"),
    };
    for (key, minutes) in [
        (
            "settle_reading_interval_min",
            cfg.settle_reading_interval_min,
        ),
        ("settle_point_interval_min", cfg.settle_point_interval_min),
    ] {
        if !crate::grid::is_whole_multiple(minutes * 60.0 / grid_output_interval_s) {
            return Err(c.error(key, format!("expected a whole multiple of study.output_interval_s = {grid_output_interval_s} s, got {minutes} min")));
        }
    }
    if cfg.settle_point_readings < 2 {
        return Err(c.error("settle_point_readings", "expected at least 2 readings"));
    }
    c.finish()?;
    Ok(Some(cfg))
}

/// Time (s) of the third of three readings `interval_s` apart that lie within `band_deg`
/// (max − min), the first of them at or after `from_s`: the first moment an observer can call
/// the compass settled.
pub fn settled_time_s(
    errors_deg: &[f64],
    dt_s: f64,
    from_s: f64,
    interval_s: f64,
    band_deg: f64,
) -> Option<f64> {
    let lag = (interval_s / dt_s).round() as usize;
    let first = (from_s / dt_s).ceil() as usize;
    (first + 2 * lag..errors_deg.len()).find_map(|k| {
        let r = [errors_deg[k - 2 * lag], errors_deg[k - lag], errors_deg[k]];
        let (lo, hi) = r
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(*v), hi.max(*v))
            });
        (hi - lo <= band_deg).then_some(k as f64 * dt_s)
    })
}

/// Settle-point error and RMS about it: the mean of `readings` readings `interval_s` apart
/// starting at `from_s`, and the RMS of those readings about their mean. None when the run ends
/// before the last reading.
pub fn settle_point(
    errors_deg: &[f64],
    dt_s: f64,
    from_s: f64,
    readings: usize,
    interval_s: f64,
) -> Option<(f64, f64)> {
    let first = (from_s / dt_s).round() as usize;
    let lag = (interval_s / dt_s).round() as usize;
    let idx: Vec<usize> = (0..readings).map(|i| first + i * lag).collect();
    if *idx.last()? >= errors_deg.len() {
        return None;
    }
    let n = readings as f64;
    let mean = idx.iter().map(|&i| errors_deg[i]).sum::<f64>() / n;
    let rms = (idx
        .iter()
        .map(|&i| (errors_deg[i] - mean).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    Some((mean, rms))
}

/// Largest |error| from `from_s` to the end.
pub fn dynamic_error_max_deg(errors_deg: &[f64], dt_s: f64, from_s: f64) -> f64 {
    let first = ((from_s / dt_s).ceil() as usize).min(errors_deg.len().saturating_sub(1));
    errors_deg[first..]
        .iter()
        .fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// Per-run columns: the quantities computed, then one `pass_*` per configured limit and
/// `pass_all`.
pub fn column_names(cfg: &ComplianceConfig) -> Vec<String> {
    columns(cfg).into_iter().map(|m| m.name).collect()
}

/// The compliance columns of `runs.parquet`: the quantities its criteria judge (see
/// [`ComplianceConfig`]), then a pass flag per criterion given and `pass_all`.
pub fn columns(cfg: &ComplianceConfig) -> Vec<MetricId> {
    let mut v = Vec::new();
    if cfg.settle_quantities() {
        v.extend([
            MetricId::new("settled_time_h", Unit::H, Role::Scalar),
            // A settle-point error about the mean of readings: small, linear statistics.
            MetricId::new("settle_point_error_deg", Unit::Deg, Role::Angle),
            MetricId::new("settle_point_rms_deg", Unit::Deg, Role::AngleMagnitude),
        ]);
    }
    if cfg.dynamic_quantity() {
        v.push(MetricId::new(
            "dynamic_error_max_deg",
            Unit::Deg,
            Role::AngleMagnitude,
        ));
    }
    for (name, on) in criteria(cfg) {
        if on {
            v.push(MetricId::new(
                format!("pass_{name}"),
                Unit::Flag,
                Role::PassFlag,
            ));
        }
    }
    v.push(MetricId::new("pass_all", Unit::Flag, Role::PassFlag));
    v
}

fn criteria(cfg: &ComplianceConfig) -> [(&'static str, bool); 4] {
    [
        ("settle_time", cfg.settle_time_max_h.is_some()),
        (
            "settle_point_error",
            cfg.settle_point_error_max_deg_sec_lat.is_some(),
        ),
        (
            "settle_point_rms",
            cfg.settle_point_rms_max_deg_sec_lat.is_some(),
        ),
        (
            "dynamic_error",
            cfg.dynamic_error_max_deg.is_some() || cfg.dynamic_error_max_deg_sec_lat.is_some(),
        ),
    ]
}

/// The values of [`column_names`] for one run; passes are 1.0 or 0.0. A quantity the run is too
/// short to show (no settling, too few settle-point readings) is NaN and fails its criterion.
pub fn evaluate(
    cfg: &ComplianceConfig,
    errors_deg: &[f64],
    dt_s: f64,
    start_latitude_rad: f64,
) -> Vec<f64> {
    let sec_lat = 1.0 / start_latitude_rad.cos();
    let settled = settled_time_s(
        errors_deg,
        dt_s,
        cfg.settle_search_start_h * 3600.0,
        cfg.settle_reading_interval_min * 60.0,
        cfg.settle_band_deg,
    );
    let point = settled.and_then(|t| {
        settle_point(
            errors_deg,
            dt_s,
            t,
            cfg.settle_point_readings,
            cfg.settle_point_interval_min * 60.0,
        )
    });
    let dynamic = dynamic_error_max_deg(errors_deg, dt_s, cfg.dynamic_window_start_h * 3600.0);
    let (sp_err, sp_rms) = point.unwrap_or((f64::NAN, f64::NAN));
    let settled_h = settled.map(|t| t / 3600.0).unwrap_or(f64::NAN);
    let dynamic_limit = cfg
        .dynamic_error_max_deg
        .into_iter()
        .chain(cfg.dynamic_error_max_deg_sec_lat.map(|l| l * sec_lat))
        .fold(f64::INFINITY, f64::min);
    // NaN compares false: an unshown quantity fails.
    let checks = [
        cfg.settle_time_max_h.map(|l| settled_h <= l),
        cfg.settle_point_error_max_deg_sec_lat
            .map(|l| sp_err.abs() <= l * sec_lat),
        cfg.settle_point_rms_max_deg_sec_lat
            .map(|l| sp_rms < l * sec_lat),
        criteria(cfg)[3].1.then_some(dynamic <= dynamic_limit),
    ];
    let mut v = Vec::with_capacity(8);
    if cfg.settle_quantities() {
        v.extend([settled_h, sp_err, sp_rms]);
    }
    if cfg.dynamic_quantity() {
        v.push(dynamic);
    }
    let mut all = true;
    for pass in checks.into_iter().flatten() {
        v.push(if pass { 1.0 } else { 0.0 });
        all &= pass;
    }
    v.push(if all { 1.0 } else { 0.0 });
    v
}
