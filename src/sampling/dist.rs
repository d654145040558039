//! Distributions of a sampled parameter, in the parameter's own (config) unit.

use rand::Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use serde::Serialize;

/// What a numeric config value may be: a fixed value or one of the supported distributions.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "dist", rename_all = "snake_case")]
pub enum Dist {
    Fixed {
        value: f64,
    },
    Normal {
        mean: f64,
        std: f64,
    },
    Uniform {
        low: f64,
        high: f64,
    },
    /// Normal restricted to [low, high] (low ≤ mean ≤ high).
    TruncatedNormal {
        mean: f64,
        std: f64,
        low: f64,
        high: f64,
    },
    /// exp(N(ln median, sigma_ln²)): positive, right-skewed.
    Lognormal {
        median: f64,
        sigma_ln: f64,
    },
}

/// A number for display: 6 significant digits, trailing zeros dropped (`0.152286`, `96`,
/// `1.5e-5`), so binary noise such as 0.15228599999999998 does not show.
pub fn display_number(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return format!("{x}").replace("inf", "∞");
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        let s = format!("{x:.5e}");
        let (m, e) = s.split_once('e').expect("exponent");
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let decimals = (5 - mag).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// As a study file writes it, rounded: `{ dist = "uniform", low = 0.146314, high = 0.152286 }`.
impl std::fmt::Display for Dist {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = |x: f64| display_number(x);
        match *self {
            Dist::Fixed { value } => write!(f, "{}", n(value)),
            Dist::Normal { mean, std } => write!(
                f,
                "{{ dist = \"normal\", mean = {}, std = {} }}",
                n(mean),
                n(std)
            ),
            Dist::Uniform { low, high } => write!(
                f,
                "{{ dist = \"uniform\", low = {}, high = {} }}",
                n(low),
                n(high)
            ),
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => write!(
                f,
                "{{ dist = \"truncated_normal\", mean = {}, std = {}, low = {}, high = {} }}",
                n(mean),
                n(std),
                n(low),
                n(high)
            ),
            Dist::Lognormal { median, sigma_ln } => write!(
                f,
                "{{ dist = \"lognormal\", median = {}, sigma_ln = {} }}",
                n(median),
                n(sigma_ln)
            ),
        }
    }
}

impl Dist {
    pub fn is_random(&self) -> bool {
        match self {
            Dist::Fixed { .. } => false,
            Dist::Normal { std, .. } | Dist::TruncatedNormal { std, .. } => *std > 0.0,
            Dist::Uniform { low, high } => high > low,
            Dist::Lognormal { sigma_ln, .. } => *sigma_ln > 0.0,
        }
    }

    /// The value a study without dispersion would use: the mean, midpoint or median.
    pub fn nominal(&self) -> f64 {
        match *self {
            Dist::Fixed { value } => value,
            Dist::Normal { mean, .. } | Dist::TruncatedNormal { mean, .. } => mean,
            Dist::Uniform { low, high } => 0.5 * (low + high),
            Dist::Lognormal { median, .. } => median,
        }
    }

    /// Smallest and largest value the distribution can produce (infinite for unbounded tails).
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Dist::Fixed { value } => (value, value),
            Dist::Normal { std: 0.0, mean } => (mean, mean),
            Dist::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            Dist::Uniform { low, high } | Dist::TruncatedNormal { low, high, .. } => (low, high),
            Dist::Lognormal {
                median,
                sigma_ln: 0.0,
            } => (median, median),
            Dist::Lognormal { .. } => (0.0, f64::INFINITY),
        }
    }

    /// Checks the distribution's own parameters; the reason names what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(format!("`{name}` must be a finite number, got {v}"))
            }
        };
        match *self {
            Dist::Fixed { value } => finite("value", value),
            Dist::Normal { mean, std } => {
                finite("mean", mean)?;
                finite("std", std)?;
                if std < 0.0 {
                    return Err(format!("`std` must be ≥ 0, got {std}"));
                }
                Ok(())
            }
            Dist::Uniform { low, high } => {
                finite("low", low)?;
                finite("high", high)?;
                if low > high {
                    return Err(format!("`low` ({low}) must be ≤ `high` ({high})"));
                }
                Ok(())
            }
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                Dist::Normal { mean, std }.validate()?;
                Dist::Uniform { low, high }.validate()?;
                if !(low <= mean && mean <= high) {
                    return Err(format!(
                        "`mean` ({mean}) must lie within [low, high] = [{low}, {high}]"
                    ));
                }
                Ok(())
            }
            Dist::Lognormal { median, sigma_ln } => {
                finite("median", median)?;
                finite("sigma_ln", sigma_ln)?;
                if median <= 0.0 {
                    return Err(format!("`median` must be > 0, got {median}"));
                }
                if sigma_ln < 0.0 {
                    return Err(format!("`sigma_ln` must be ≥ 0, got {sigma_ln}"));
                }
                Ok(())
            }
        }
    }

    /// P(X ≤ x).
    pub fn cdf(&self, x: f64) -> f64 {
        use crate::stats::normal;
        match *self {
            Dist::Fixed { value } => f64::from(u8::from(x >= value)),
            Dist::Normal { mean, std } if std > 0.0 => normal::cdf((x - mean) / std),
            Dist::Normal { mean, .. } => f64::from(u8::from(x >= mean)),
            Dist::Uniform { low, high } if high > low => ((x - low) / (high - low)).clamp(0.0, 1.0),
            Dist::Uniform { low, .. } => f64::from(u8::from(x >= low)),
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                if x < low {
                    0.0
                } else if x >= high || std == 0.0 {
                    f64::from(u8::from(x >= mean.clamp(low, high)))
                } else {
                    let f = |v: f64| normal::cdf((v - mean) / std);
                    (f(x) - f(low)) / (f(high) - f(low))
                }
            }
            Dist::Lognormal { median, sigma_ln } => {
                if x <= 0.0 {
                    0.0
                } else if sigma_ln == 0.0 {
                    f64::from(u8::from(x >= median))
                } else {
                    normal::cdf((x / median).ln() / sigma_ln)
                }
            }
        }
    }

    /// The value at cumulative probability `u` in (0, 1): the inverse distribution function
    /// (designs and correlated draws map their uniforms through it).
    pub fn quantile(&self, u: f64) -> f64 {
        use crate::stats::normal;
        match *self {
            Dist::Fixed { value } => value,
            Dist::Normal { mean, std } => mean + std * normal::quantile(u),
            Dist::Uniform { low, high } => low + (high - low) * u,
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => {
                if std == 0.0 || low == high {
                    return mean.clamp(low, high);
                }
                let (a, b) = (
                    normal::cdf((low - mean) / std),
                    normal::cdf((high - mean) / std),
                );
                let p = (a + u * (b - a)).clamp(1e-16, 1.0 - 1e-16);
                (mean + std * normal::quantile(p)).clamp(low, high)
            }
            Dist::Lognormal { median, sigma_ln } => median * (sigma_ln * normal::quantile(u)).exp(),
        }
    }

    /// One draw. The distribution must have passed [`Dist::validate`].
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match *self {
            Dist::Fixed { value } => value,
            Dist::Normal { mean, std } => Normal::new(mean, std).expect("validated").sample(rng),
            Dist::Uniform { low, high } => low + (high - low) * rng.random::<f64>(),
            Dist::TruncatedNormal {
                mean,
                std,
                low,
                high,
            } => sample_truncated_normal(rng, mean, std, low, high),
            Dist::Lognormal { median, sigma_ln } => {
                let z: f64 = StandardNormal.sample(rng);
                median * (sigma_ln * z).exp()
            }
        }
    }
}

/// Rejection sampling of a normal truncated to [low, high] with low ≤ mean ≤ high.
/// Wide intervals (≥ σ) propose from the normal: acceptance ≥ P(0 < Z < 1) ≈ 0.34.
/// Narrow ones propose uniformly on the interval: acceptance ≥ exp(−½) ≈ 0.61.
fn sample_truncated_normal<R: Rng + ?Sized>(
    rng: &mut R,
    mean: f64,
    std: f64,
    low: f64,
    high: f64,
) -> f64 {
    if std == 0.0 || low == high {
        return mean.clamp(low, high);
    }
    if high - low >= std {
        loop {
            let z: f64 = StandardNormal.sample(rng);
            let x = mean + std * z;
            if (low..=high).contains(&x) {
                return x;
            }
        }
    }
    loop {
        let x = low + (high - low) * rng.random::<f64>();
        let u: f64 = rng.random();
        let d = (x - mean) / std;
        if u <= (-0.5 * d * d).exp() {
            return x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::streams::stream_rng;

    fn moments(d: &Dist, n: usize) -> (f64, f64, f64, f64) {
        let mut rng = stream_rng(1, "t", 0);
        let xs: Vec<f64> = (0..n).map(|_| d.sample(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (mean, var.sqrt(), lo, hi)
    }

    #[test]
    fn normal_and_uniform_moments_match_their_definitions() {
        let (m, s, _, _) = moments(
            &Dist::Normal {
                mean: 2.0,
                std: 0.5,
            },
            200_000,
        );
        assert!((m - 2.0).abs() < 0.005 && (s - 0.5).abs() < 0.005);
        let (m, s, lo, hi) = moments(
            &Dist::Uniform {
                low: -1.0,
                high: 3.0,
            },
            200_000,
        );
        assert!((m - 1.0).abs() < 0.01 && (s - 4.0 / 12f64.sqrt()).abs() < 0.01);
        assert!(lo >= -1.0 && hi <= 3.0);
    }

    #[test]
    fn truncated_normal_stays_in_bounds_and_symmetric_truncation_keeps_mean() {
        for (low, high) in [(-1.0, 1.0), (-0.1, 0.1)] {
            let (m, _, lo, hi) = moments(
                &Dist::TruncatedNormal {
                    mean: 0.0,
                    std: 1.0,
                    low,
                    high,
                },
                100_000,
            );
            assert!(lo >= low && hi <= high);
            assert!(m.abs() < 0.01 * (high - low));
        }
        // ±1σ truncation: std of a standard normal truncated at ±1 is 0.5377.
        let (_, s, _, _) = moments(
            &Dist::TruncatedNormal {
                mean: 0.0,
                std: 1.0,
                low: -1.0,
                high: 1.0,
            },
            200_000,
        );
        assert!((s - 0.5377).abs() < 0.005, "{s}");
    }

    #[test]
    fn lognormal_median_is_its_median() {
        let d = Dist::Lognormal {
            median: 3.0,
            sigma_ln: 0.2,
        };
        let mut rng = stream_rng(1, "ln", 0);
        let mut xs: Vec<f64> = (0..100_001).map(|_| d.sample(&mut rng)).collect();
        xs.sort_by(f64::total_cmp);
        assert!((xs[50_000] - 3.0).abs() < 0.01);
    }

    #[test]
    fn invalid_parameters_are_rejected_with_their_name() {
        assert!(Dist::Normal {
            mean: 0.0,
            std: -1.0
        }
        .validate()
        .unwrap_err()
        .contains("std"));
        assert!(Dist::Uniform {
            low: 2.0,
            high: 1.0
        }
        .validate()
        .unwrap_err()
        .contains("low"));
        assert!(Dist::Lognormal {
            median: -1.0,
            sigma_ln: 0.1
        }
        .validate()
        .unwrap_err()
        .contains("median"));
    }
}
