//! What one run hands to the rest of the engine: its quantities' identities ([`MetricId`]: name,
//! unit, role), its series and summaries ([`RunSeries`]), or why it failed ([`RunFailure`]).
//!
//! Statistics, checks, output and the report decide what to compute from a quantity's
//! [`Role`], never from the spelling of its name.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Unit of a quantity as it appears in the tables (the last part of its name, by convention).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unit {
    Deg,
    Arcmin,
    Arcsec,
    Nmi,
    NmiPerH,
    S,
    H,
    Ppm,
    /// A pass/fail verdict: 1 pass, 0 fail.
    Flag,
}

impl Unit {
    /// The unit's symbol in column names and tables.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Deg => "deg",
            Unit::Arcmin => "arcmin",
            Unit::Arcsec => "arcsec",
            Unit::Nmi => "nmi",
            Unit::NmiPerH => "nmi_h",
            Unit::S => "s",
            Unit::H => "h",
            Unit::Ppm => "ppm",
            Unit::Flag => "1",
        }
    }

    /// The unit as a reader writes it (`nmi/h`; the symbol that ends column names otherwise).
    pub fn display(self) -> &'static str {
        match self {
            Unit::NmiPerH => "nmi/h",
            other => other.symbol(),
        }
    }

    /// Radians per unit for an angle unit; None otherwise.
    pub fn rad_per_unit(self) -> Option<f64> {
        match self {
            Unit::Deg => Some(std::f64::consts::PI / 180.0),
            Unit::Arcmin => Some(std::f64::consts::PI / (180.0 * 60.0)),
            Unit::Arcsec => Some(std::f64::consts::PI / (180.0 * 3600.0)),
            _ => None,
        }
    }

    /// An angle unit by its symbol (`deg`, `arcmin`, `arcsec`), as statistics name them.
    pub fn angle(symbol: &str) -> Option<Unit> {
        match symbol {
            "deg" => Some(Unit::Deg),
            "arcmin" => Some(Unit::Arcmin),
            "arcsec" => Some(Unit::Arcsec),
            _ => None,
        }
    }
}

/// What a quantity is, which decides the statistics it gets.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Role {
    /// A signed angle error (heading, azimuth): wrap-aware (circular) statistics and |error|
    /// percentiles besides the linear ones.
    AngleError,
    /// A signed angle that is not an error about a true value (spin-axis azimuth, tilt, a
    /// reading): small, linear statistics only.
    Angle,
    /// A magnitude or spread of an angle (max |error|, RMS): linear statistics.
    AngleMagnitude,
    /// North (or latitude) component of the horizontal position error `position`.
    PositionNorth { position: String },
    /// East (or longitude) component of the horizontal position error `position`.
    PositionEast { position: String },
    /// A radial distance (≥ 0).
    Distance,
    /// A pass verdict (1/0): a probability with its Clopper–Pearson interval.
    PassFlag,
    /// Any other scalar (a time, a speed ratio, a rate): linear statistics.
    Scalar,
}

/// The identity of a per-time metric or a per-run quantity.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MetricId {
    /// Column name, unit last (`heading_error_deg`).
    pub name: String,
    pub unit: Unit,
    pub role: Role,
}

impl MetricId {
    pub fn new(name: impl Into<String>, unit: Unit, role: Role) -> MetricId {
        MetricId {
            name: name.into(),
            unit,
            role,
        }
    }

    /// Radians per unit when the quantity is a signed angle error (wrap-aware statistics).
    pub fn angle_error_rad_per_unit(&self) -> Option<f64> {
        match self.role {
            Role::AngleError => self.unit.rad_per_unit(),
            _ => None,
        }
    }

    pub fn is_pass_flag(&self) -> bool {
        self.role == Role::PassFlag
    }
}

/// North/east metrics of one horizontal position error, paired by their roles. `label` is the
/// radial error's name (`position_error_nmi`, `ishlinsky_position_error_nmi`).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionPair {
    pub label: String,
    pub north: usize,
    pub east: usize,
}

/// The position pairs among `metrics` (indices into it), in the order of their north parts.
pub fn position_pairs(metrics: &[MetricId]) -> Vec<PositionPair> {
    let mut out = Vec::new();
    for (i, m) in metrics.iter().enumerate() {
        if let Role::PositionNorth { position } = &m.role {
            let east = metrics.iter().position(
                |e| matches!(&e.role, Role::PositionEast { position: p } if p == position),
            );
            if let Some(j) = east {
                out.push(PositionPair {
                    label: position.clone(),
                    north: i,
                    east: j,
                });
            }
        }
    }
    out
}

/// What one run produced when it succeeded.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSeries {
    /// `metrics[m][k]`: the system's metric m at output time k.
    pub metrics: Vec<Vec<f64>>,
    /// The system's per-run summaries, in order.
    pub summary: Vec<f64>,
}

/// Why a run failed: the kind (a `runs.parquet` column of its own, counted in the run summary)
/// and the detail a user reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFailure {
    pub kind: FailureKind,
    pub detail: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// A sampled value outside its parameter's domain (e.g. H ≤ 0).
    ImpossibleDraw,
    /// The study's step cannot resolve a period of the sampled system.
    StepTooLong,
    /// The state became NaN or infinite.
    NonFiniteState,
    /// The state left the model's domain (toppled element, pole, saturated sensor, …).
    DomainLeft,
    /// The run cannot produce what the system measures (no swing to observe, an event not
    /// found, an iteration that did not converge).
    NoMeasurement,
}

impl FailureKind {
    pub const ALL: [FailureKind; 5] = [
        FailureKind::ImpossibleDraw,
        FailureKind::StepTooLong,
        FailureKind::NonFiniteState,
        FailureKind::DomainLeft,
        FailureKind::NoMeasurement,
    ];

    /// The `error_kind` column's value.
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::ImpossibleDraw => "impossible_draw",
            FailureKind::StepTooLong => "step_too_long",
            FailureKind::NonFiniteState => "non_finite_state",
            FailureKind::DomainLeft => "domain_left",
            FailureKind::NoMeasurement => "no_measurement",
        }
    }

    /// What usually avoids a failure of this kind (the report's failures section).
    pub fn remedy(self) -> &'static str {
        match self {
            FailureKind::ImpossibleDraw => "a distribution reaches outside its parameter's domain (e.g. a normal H whose tail goes below 0): truncate it (`truncated_normal`, or `tol_abs`/`tol_pct`) or narrow it; `gyromc check` names the parameter and predicts the fraction of runs lost",
            FailureKind::StepTooLong => "the RK4 step resolves fewer than 50 steps of a natural period of the sampled instrument: lower `study.step_s` (or keep the sampled K, H away from the short-period end)",
            FailureKind::NonFiniteState => "the state became NaN or infinite: lower `study.step_s`, and check the magnitudes of the sampled parameters",
            FailureKind::DomainLeft => "the state left the model's domain (an element toppled, the vessel too near a pole, a sensor saturated; the reason says which): keep the voyage below |φ| = 88°, or the initial offsets and sea state within the linear model's range",
            FailureKind::NoMeasurement => "the run could not produce what the system measures (no swing to observe, an event not found): lengthen the run or the observation, or widen what is searched",
        }
    }
}

impl RunFailure {
    pub fn new(kind: FailureKind, detail: impl Into<String>) -> RunFailure {
        RunFailure {
            kind,
            detail: detail.into(),
        }
    }
    pub fn impossible_draw(detail: impl Into<String>) -> RunFailure {
        RunFailure::new(FailureKind::ImpossibleDraw, detail)
    }
    pub fn step_too_long(detail: impl Into<String>) -> RunFailure {
        RunFailure::new(FailureKind::StepTooLong, detail)
    }
    pub fn non_finite(detail: impl Into<String>) -> RunFailure {
        RunFailure::new(FailureKind::NonFiniteState, detail)
    }
    pub fn domain_left(detail: impl Into<String>) -> RunFailure {
        RunFailure::new(FailureKind::DomainLeft, detail)
    }
    pub fn no_measurement(detail: impl Into<String>) -> RunFailure {
        RunFailure::new(FailureKind::NoMeasurement, detail)
    }
}

impl From<crate::sampling::ImpossibleDraw> for RunFailure {
    fn from(e: crate::sampling::ImpossibleDraw) -> RunFailure {
        RunFailure::impossible_draw(e.0)
    }
}

impl fmt::Display for RunFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.detail)
    }
}

impl std::error::Error for RunFailure {}

/// One run's row: the values drawn (config units, one per study parameter; NaN if never drawn)
/// and either its series or the reason it failed.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub run: usize,
    pub drawn: Vec<f64>,
    pub outcome: Result<RunSeries, RunFailure>,
}

/// Runs 0..n of a study already made at `step_s` (the automatic step's pilot at the chosen
/// step), which the runner takes instead of simulating them again: every record is what
/// simulating its run at that step gives, bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptRuns {
    pub step_s: f64,
    /// Runs 0..records.len(), in run order.
    pub records: Vec<RunRecord>,
}

impl KeptRuns {
    /// The kept records of `runs` at `step_s`: a prefix of the range (empty when the step
    /// differs or the range starts past the kept runs).
    pub fn prefix_of(&self, runs: &std::ops::Range<usize>, step_s: f64) -> &[RunRecord] {
        if step_s != self.step_s || runs.start >= self.records.len() {
            return &[];
        }
        &self.records[runs.start..runs.end.min(self.records.len())]
    }
}

/// Failures counted by kind, in [`FailureKind::ALL`] order, kinds with none left out.
pub fn failures_by_kind<'a>(
    failures: impl IntoIterator<Item = &'a RunFailure>,
) -> Vec<(FailureKind, usize)> {
    let mut count = [0usize; FailureKind::ALL.len()];
    for f in failures {
        let i = FailureKind::ALL
            .iter()
            .position(|k| *k == f.kind)
            .expect("every kind listed");
        count[i] += 1;
    }
    FailureKind::ALL
        .iter()
        .zip(count)
        .map(|(k, n)| (*k, n))
        .filter(|(_, n)| *n > 0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn position_pairs_by_role() {
        let north = |n: &str, p: &str| {
            MetricId::new(n, Unit::Nmi, Role::PositionNorth { position: p.into() })
        };
        let east = |n: &str, p: &str| {
            MetricId::new(n, Unit::Nmi, Role::PositionEast { position: p.into() })
        };
        let m = vec![
            MetricId::new("heading_error_deg", Unit::Deg, Role::AngleError),
            north("a_north_nmi", "a_nmi"),
            east("b_east_nmi", "b_nmi"),
            east("a_east_nmi", "a_nmi"),
            north("b_north_nmi", "b_nmi"),
        ];
        let p = position_pairs(&m);
        assert_eq!(p.len(), 2);
        assert_eq!(
            (p[0].label.as_str(), p[0].north, p[0].east),
            ("a_nmi", 1, 3)
        );
        assert_eq!(
            (p[1].label.as_str(), p[1].north, p[1].east),
            ("b_nmi", 4, 2)
        );
    }
}
