//! One statistic of one sample, with its 95 % interval where one is defined: the vocabulary
//! shared by `summary.parquet`, `convergence.parquet` and the `[[check]]` gates.
//!
//! | statistic | value | interval |
//! |---|---|---|
//! | `mean` | sample mean | mean ± z s/√n |
//! | `mean_se` | s/√n | — |
//! | `std`, `rms`, `min`, `max` | sample std (n − 1), RMS, extremes | — |
//! | `pNN` (e.g. `p95`, `p99.9`) | type-7 percentile | order statistics (distribution-free) |
//! | `abs_pNN` | percentile of \|x\| (wrapped for angles) | order statistics |
//! | `tolGG_CC` (e.g. `tol95_95`), `abs_tolGG_CC` | Wilks upper bound: GG % of runs below it with CC % confidence | — |
//! | `circular_mean`, `circular_std` | wrap-aware mean and √(−2 ln R̄) | mean ± z SE (Fisher) |
//! | `pass_probability` | k/n of a 1/0 column | Clopper–Pearson |
//!
//! `abs_pNN`, `circular_*` and `abs_tol*` accept a unit suffix (`_deg`, `_arcmin`, `_arcsec`)
//! to convert an angle; without one the value is in the quantity's own unit.

use super::binomial::clopper_pearson;
use super::circular::{circular_stats, sorted_abs_wrapped};
use super::normal::two_sided_z;
use super::order::{mean_ci, percentile_ci_sorted, upper_tolerance_bound_sorted};
use super::percentile_sorted;
use serde::Serialize;

/// Confidence level of every interval the tables report.
pub const LEVEL: f64 = 0.95;

/// Radians per unit of an angle-unit suffix.
pub fn angle_unit_rad(suffix: &str) -> Option<f64> {
    match suffix {
        "deg" => Some(std::f64::consts::PI / 180.0),
        "arcmin" => Some(std::f64::consts::PI / (180.0 * 60.0)),
        "arcsec" => Some(std::f64::consts::PI / (180.0 * 3600.0)),
        _ => None,
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Statistic {
    Mean,
    MeanSe,
    Std,
    Rms,
    Min,
    Max,
    /// Percentile, p in (0, 1).
    Percentile {
        p: f64,
    },
    AbsPercentile {
        p: f64,
        unit: Option<String>,
    },
    Tolerance {
        coverage: f64,
        confidence: f64,
        abs: bool,
        unit: Option<String>,
    },
    CircularMean {
        unit: Option<String>,
    },
    CircularStd {
        unit: Option<String>,
    },
    PassProbability,
}

/// "95" → 0.95 for a percentage in (0, 100).
fn pct(s: &str) -> Option<f64> {
    let v: f64 = s.parse().ok()?;
    (v > 0.0 && v < 100.0).then_some(v / 100.0)
}

fn split_unit(s: &str) -> (&str, Option<String>) {
    for u in ["_deg", "_arcmin", "_arcsec"] {
        if let Some(head) = s.strip_suffix(u) {
            return (head, Some(u[1..].to_string()));
        }
    }
    (s, None)
}

impl Statistic {
    /// Parses a statistic name of the table above.
    pub fn parse(name: &str) -> Option<Statistic> {
        Some(match name {
            "mean" => Statistic::Mean,
            "mean_se" => Statistic::MeanSe,
            "std" => Statistic::Std,
            "rms" => Statistic::Rms,
            "min" => Statistic::Min,
            "max" => Statistic::Max,
            "pass_probability" => Statistic::PassProbability,
            _ => {
                let (head, unit) = split_unit(name);
                let (abs, head) = match head.strip_prefix("abs_") {
                    Some(h) => (true, h),
                    None => (false, head),
                };
                if head == "circular_mean" && !abs {
                    Statistic::CircularMean { unit }
                } else if head == "circular_std" && !abs {
                    Statistic::CircularStd { unit }
                } else if let Some(t) = head.strip_prefix("tol") {
                    let (g, c) = t.split_once('_')?;
                    Statistic::Tolerance {
                        coverage: pct(g)?,
                        confidence: pct(c)?,
                        abs,
                        unit,
                    }
                } else if let Some(p) = head.strip_prefix('p') {
                    let p = pct(p)?;
                    if abs {
                        Statistic::AbsPercentile { p, unit }
                    } else if unit.is_none() {
                        Statistic::Percentile { p }
                    } else {
                        return None;
                    }
                } else {
                    return None;
                }
            }
        })
    }

    /// Whether it needs an angle quantity (wrap-aware or converted).
    pub fn needs_angle(&self) -> bool {
        match self {
            Statistic::CircularMean { .. } | Statistic::CircularStd { .. } => true,
            Statistic::AbsPercentile { unit, .. } | Statistic::Tolerance { unit, .. } => {
                unit.is_some()
            }
            _ => false,
        }
    }
}

/// A value with its interval (NaN where none is defined).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub n: usize,
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Estimate {
    fn point(n: usize, value: f64) -> Self {
        Estimate {
            n,
            value,
            lo: f64::NAN,
            hi: f64::NAN,
        }
    }
}

/// A sample prepared once for many statistics: its finite values sorted, and (for an angle
/// quantity, `angle_rad` = radians per unit) the sorted |wrapped| values in the same unit.
pub struct Sample {
    pub sorted: Vec<f64>,
    angle_rad: Option<f64>,
    abs_sorted: Vec<f64>,
}

impl Sample {
    pub fn new(values: impl Iterator<Item = f64>, angle_rad: Option<f64>) -> Sample {
        let mut sorted: Vec<f64> = values.filter(|v| v.is_finite()).collect();
        crate::stats::sort_total(&mut sorted);
        let abs_sorted = match angle_rad {
            Some(f) => {
                let rad: Vec<f64> = sorted.iter().map(|v| v * f).collect();
                sorted_abs_wrapped(&rad)
                    .into_iter()
                    .map(|v| v / f)
                    .collect()
            }
            None => {
                let mut a: Vec<f64> = sorted.iter().map(|v| v.abs()).collect();
                a.sort_unstable_by(f64::total_cmp);
                a
            }
        };
        Sample {
            sorted,
            angle_rad,
            abs_sorted,
        }
    }

    pub fn n(&self) -> usize {
        self.sorted.len()
    }

    /// Factor from the quantity's unit to `unit` (None: keep the quantity's unit); None if a
    /// conversion is asked of a non-angle.
    fn factor(&self, unit: &Option<String>) -> Option<f64> {
        match unit {
            None => Some(1.0),
            Some(u) => Some(self.angle_rad? / angle_unit_rad(u)?),
        }
    }

    /// The statistic, or None when it does not apply to this quantity (a circular statistic
    /// of a non-angle). NaN values where the sample is too small.
    pub fn estimate(&self, stat: &Statistic) -> Option<Estimate> {
        let v = &self.sorted;
        let n = v.len();
        if n == 0 {
            return Some(Estimate::point(0, f64::NAN));
        }
        let nf = n as f64;
        Some(match stat {
            Statistic::Mean => {
                let (m, _, lo, hi) = mean_ci(v, LEVEL);
                Estimate {
                    n,
                    value: m,
                    lo,
                    hi,
                }
            }
            Statistic::MeanSe => Estimate::point(n, mean_ci(v, LEVEL).1),
            Statistic::Std => {
                let m = v.iter().sum::<f64>() / nf;
                let ss = v.iter().map(|x| (x - m).powi(2)).sum::<f64>();
                Estimate::point(
                    n,
                    if n > 1 {
                        (ss / (nf - 1.0)).sqrt()
                    } else {
                        f64::NAN
                    },
                )
            }
            Statistic::Rms => {
                Estimate::point(n, (v.iter().map(|x| x * x).sum::<f64>() / nf).sqrt())
            }
            Statistic::Min => Estimate::point(n, v[0]),
            Statistic::Max => Estimate::point(n, v[n - 1]),
            Statistic::Percentile { p } => {
                let (lo, hi) = percentile_ci_sorted(v, *p, LEVEL);
                Estimate {
                    n,
                    value: percentile_sorted(v, *p),
                    lo,
                    hi,
                }
            }
            Statistic::AbsPercentile { p, unit } => {
                let f = self.factor(unit)?;
                let (lo, hi) = percentile_ci_sorted(&self.abs_sorted, *p, LEVEL);
                Estimate {
                    n,
                    value: percentile_sorted(&self.abs_sorted, *p) * f,
                    lo: lo * f,
                    hi: hi * f,
                }
            }
            Statistic::Tolerance {
                coverage,
                confidence,
                abs,
                unit,
            } => {
                let f = self.factor(unit)?;
                let data = if *abs { &self.abs_sorted } else { v };
                Estimate::point(
                    n,
                    upper_tolerance_bound_sorted(data, *coverage, *confidence) * f,
                )
            }
            Statistic::CircularMean { unit } | Statistic::CircularStd { unit } => {
                let rad = self.angle_rad?;
                let f = self.factor(unit)?;
                let a: Vec<f64> = v.iter().map(|x| x * rad).collect();
                let c = circular_stats(&a);
                let to = f / rad; // radians → requested unit
                if matches!(stat, Statistic::CircularMean { .. }) {
                    let z = two_sided_z(LEVEL);
                    Estimate {
                        n,
                        value: c.mean_rad * to,
                        lo: (c.mean_rad - z * c.mean_se_rad) * to,
                        hi: (c.mean_rad + z * c.mean_se_rad) * to,
                    }
                } else {
                    Estimate::point(n, c.std_rad * to)
                }
            }
            Statistic::PassProbability => {
                let k = v.iter().filter(|x| **x >= 0.5).count();
                let (lo, hi) = clopper_pearson(k as u64, n as u64, LEVEL);
                Estimate {
                    n,
                    value: k as f64 / nf,
                    lo,
                    hi,
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistic_names_parse() {
        assert_eq!(
            Statistic::parse("p95"),
            Some(Statistic::Percentile { p: 0.95 })
        );
        assert_eq!(
            Statistic::parse("abs_p99.5_arcmin"),
            Some(Statistic::AbsPercentile {
                p: 0.995,
                unit: Some("arcmin".into())
            })
        );
        assert_eq!(
            Statistic::parse("abs_tol95_95"),
            Some(Statistic::Tolerance {
                coverage: 0.95,
                confidence: 0.95,
                abs: true,
                unit: None
            })
        );
        assert_eq!(
            Statistic::parse("circular_std_arcmin"),
            Some(Statistic::CircularStd {
                unit: Some("arcmin".into())
            })
        );
        assert_eq!(Statistic::parse("p100"), None);
        assert_eq!(Statistic::parse("p95_deg"), None);
        assert_eq!(Statistic::parse("median"), None);
    }

    #[test]
    fn arcmin_is_sixty_times_deg() {
        let s = Sample::new([0.1, -0.2, 0.3, 0.05].into_iter(), angle_unit_rad("deg"));
        let d = s
            .estimate(&Statistic::parse("circular_std").unwrap())
            .unwrap()
            .value;
        let m = s
            .estimate(&Statistic::parse("circular_std_arcmin").unwrap())
            .unwrap()
            .value;
        assert!((m - 60.0 * d).abs() < 1e-9);
        let a = s
            .estimate(&Statistic::parse("abs_p50_arcmin").unwrap())
            .unwrap()
            .value;
        assert!((a - 60.0 * 0.15).abs() < 1e-9);
    }
}
