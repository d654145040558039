//! A parameter's identity (its config path, which is also its column name in `runs.parquet`),
//! its distribution in config units, the factor to SI, and the domain a drawn value must lie in.

use super::dist::Dist;
use serde::Serialize;

/// The values a parameter may physically take. A fixed value or a distribution's nominal
/// value outside it is a config error; a draw outside it fails that run with a reason.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Domain {
    pub low: f64,
    pub high: f64,
    pub low_open: bool,
    pub high_open: bool,
}

impl Domain {
    pub const ANY: Domain = Domain {
        low: f64::NEG_INFINITY,
        high: f64::INFINITY,
        low_open: true,
        high_open: true,
    };
    pub const POSITIVE: Domain = Domain {
        low: 0.0,
        high: f64::INFINITY,
        low_open: true,
        high_open: true,
    };
    pub const NON_NEGATIVE: Domain = Domain {
        low: 0.0,
        high: f64::INFINITY,
        low_open: false,
        high_open: true,
    };

    pub const fn open(low: f64, high: f64) -> Domain {
        Domain {
            low,
            high,
            low_open: true,
            high_open: true,
        }
    }
    pub const fn closed(low: f64, high: f64) -> Domain {
        Domain {
            low,
            high,
            low_open: false,
            high_open: false,
        }
    }

    pub fn contains(&self, x: f64) -> bool {
        let above = if self.low_open {
            x > self.low
        } else {
            x >= self.low
        };
        let below = if self.high_open {
            x < self.high
        } else {
            x <= self.high
        };
        x.is_finite() && above && below
    }

    /// Human-readable form, e.g. "> 0" or "in (-90, 90)".
    pub fn describe(&self) -> String {
        match (self.low.is_finite(), self.high.is_finite()) {
            (false, false) => "finite".to_string(),
            (true, false) => format!("{} {}", if self.low_open { ">" } else { "≥" }, self.low),
            (false, true) => format!("{} {}", if self.high_open { "<" } else { "≤" }, self.high),
            (true, true) => format!(
                "in {}{}, {}{}",
                if self.low_open { "(" } else { "[" },
                self.low,
                self.high,
                if self.high_open { ")" } else { "]" }
            ),
        }
    }
}

/// One numeric input of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Param {
    /// Index in the study's parameter registry.
    #[serde(skip)]
    pub id: usize,
    /// Config path with unit, e.g. `compass.pendulosity_n_m`; also the output column name.
    pub path: String,
    #[serde(flatten)]
    pub dist: Dist,
    /// Multiply a config-unit value by this to get SI.
    #[serde(skip)]
    pub to_si: f64,
    #[serde(skip)]
    pub domain: Domain,
    /// The tolerance form as the study file writes it, when it was written so (messages).
    #[serde(skip)]
    pub written: Option<String>,
}

impl Param {
    pub fn is_random(&self) -> bool {
        self.dist.is_random()
    }

    /// Nominal value in SI.
    pub fn nominal_si(&self) -> f64 {
        self.dist.nominal() * self.to_si
    }
}

/// A sampled value outside its parameter's domain (e.g. H ≤ 0), with the message a user reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImpossibleDraw(pub String);

impl std::fmt::Display for ImpossibleDraw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
