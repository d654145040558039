//! The observer's reduction: from the readings of the swing to the computed north.
//!
//! **Reversal-point method.** The observer reads turning points u₁, u₂, … of the gyro mark on
//! the theodolite scale (engine azimuth, east +), each with a reading error. A set is three
//! consecutive turning points; its Schuler mean N′ = (u₁ + 2u₂ + u₃)/4 is the centre of the
//! swing. Under geometric decay with opposite-side ratio f (u₁ = c + A, u₂ = c − A/f,
//! u₃ = c + A/f²) it is biased by exactly (A/4)(1 − 1/f)²; with f = 1 it is exact.
//!
//! **Transit method.** The telescope is fixed with its scale zero at A_s near north; the
//! observer times three successive passages t₁ < t₂ < t₃ of the mark through the scale zero
//! and reads the turning point between each pair (the amplitude). For α = N′ + a cos kt the
//! mark is on the + side (α > A_s) while cos kt > (A_s − N′)/a, so within one period
//! t₊ − t₋ = Δt = −(4/k) asin((A_s − N′)/a), i.e.
//!
//! ```text
//! N′ = A_s + a sin(π Δt / (2T))        ("sine", exact for an undamped sinusoid)
//! N′ ≈ A_s + (π / (2T)) a Δt           ("linear", the field formula; error ≈ a x³/6, x = πΔt/2T)
//! ```
//!
//! with T = t₃ − t₁ as timed and a = |u₊ − u₋|/2 from the two turning points read.
//!
//! **Sets.** `overlapping`: set j uses events j, j+1, j+2 (sets + 2 events; the usual field
//! practice of successive Schuler means of five reversal points); `disjoint`: set j uses
//! events 3j, 3j+1, 3j+2 (3·sets events; independent sets, so reading errors average as
//! 1/√sets). The centre estimate is the plain mean of the sets.
//!
//! **Torsion correction.** With the tape zero A₀ off north the swing centres on
//! α* = λA₀/(1 + λ), λ = D_B/(H Ω cos φ); the observer applies N = N′ + λ(N′ − A₀) with their
//! own λ and A₀ (each with its error). It is exact for the linear equilibrium.

use super::events::{Transit, TurningPoint};
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    Reversal,
    Transit,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SetLayout {
    Overlapping,
    Disjoint,
}

impl SetLayout {
    /// Index of the first event of set `j`.
    pub fn start(self, j: usize) -> usize {
        match self {
            SetLayout::Overlapping => j,
            SetLayout::Disjoint => 3 * j,
        }
    }

    /// Events (turning points or transits) that `sets` sets need.
    pub fn events(self, sets: usize) -> usize {
        self.start(sets - 1) + 3
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TransitFormula {
    Sine,
    Linear,
}

/// Schuler mean of three successive reversal points (docs/models.md,
/// gyro-theodolite, field practice).
pub fn schuler_mean(u1: f64, u2: f64, u3: f64) -> f64 {
    0.25 * (u1 + 2.0 * u2 + u3)
}

/// Mean of the Schuler means of the sets read from `readings_rad`.
pub fn reversal_centre(readings_rad: &[f64], layout: SetLayout, sets: usize) -> f64 {
    let sum: f64 = (0..sets)
        .map(|j| {
            let i = layout.start(j);
            schuler_mean(readings_rad[i], readings_rad[i + 1], readings_rad[i + 2])
        })
        .sum();
    sum / sets as f64
}

/// Centre of swing from one transit set: timed passages `t_s` (the first `rising` or not),
/// the two turning points `u_rad` read between them, and the scale zero `scale_zero_rad`.
/// Returns (N′, the period T = t₃ − t₁ used).
pub fn transit_centre(
    t_s: [f64; 3],
    first_rising: bool,
    u_rad: [f64; 2],
    scale_zero_rad: f64,
    formula: TransitFormula,
) -> (f64, f64) {
    let period_s = t_s[2] - t_s[0];
    let (first, second) = (t_s[1] - t_s[0], t_s[2] - t_s[1]);
    // Rising at t₁: the mark is east of the zero (+ side) until t₂.
    let dt_s = if first_rising {
        first - second
    } else {
        second - first
    };
    let amplitude = 0.5 * (u_rad[0] - u_rad[1]).abs();
    let x = std::f64::consts::PI * dt_s / (2.0 * period_s);
    let offset = match formula {
        TransitFormula::Sine => amplitude * x.sin(),
        TransitFormula::Linear => amplitude * x,
    };
    (scale_zero_rad + offset, period_s)
}

/// Readings of one transit observation, with the observer's errors applied.
pub struct TransitReadings<'a> {
    pub transits: &'a [Transit],
    /// Timing error of each transit (s).
    pub timing_errors_s: &'a [f64],
    /// Turning points between successive transits, read with `reading_errors_rad`.
    pub turning: &'a [TurningPoint],
    pub reading_errors_rad: &'a [f64],
}

/// Mean centre of swing and mean timed period over the transit sets.
pub fn transit_estimate(
    r: &TransitReadings,
    layout: SetLayout,
    sets: usize,
    scale_zero_rad: f64,
    formula: TransitFormula,
) -> (f64, f64) {
    let (mut centre, mut period) = (0.0, 0.0);
    for j in 0..sets {
        let i = layout.start(j);
        let t = |k: usize| r.transits[k].t_s + r.timing_errors_s[k];
        let u = |k: usize| r.turning[k].alpha_rad + r.reading_errors_rad[k];
        let (c, p) = transit_centre(
            [t(i), t(i + 1), t(i + 2)],
            r.transits[i].rising,
            [u(i), u(i + 1)],
            scale_zero_rad,
            formula,
        );
        centre += c;
        period += p;
    }
    (centre / sets as f64, period / sets as f64)
}

/// Torsion correction N = N′ + λ(N′ − A₀) with the observer's λ and A₀.
pub fn torsion_corrected(centre_rad: f64, lambda: f64, tape_zero_rad: f64) -> f64 {
    centre_rad + lambda * (centre_rad - tape_zero_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schuler_mean_bias_under_geometric_decay_is_a_over_4_times_one_minus_one_over_f_squared() {
        let (c, a, f) = (0.3, 2.0, 1.1);
        let bias = schuler_mean(c + a, c - a / f, c + a / (f * f)) - c;
        assert!((bias - 0.25 * a * (1.0 - 1.0 / f).powi(2)).abs() < 1e-15);
    }

    #[test]
    fn layouts_need_sets_plus_two_or_three_sets_events() {
        assert_eq!(SetLayout::Overlapping.events(3), 5);
        assert_eq!(SetLayout::Disjoint.events(3), 9);
        let u = [1.0, -1.0, 1.0, -1.0, 1.0];
        assert!(reversal_centre(&u, SetLayout::Overlapping, 3).abs() < 1e-15);
    }

    #[test]
    fn transit_sine_formula_inverts_a_sinusoid() {
        // α = N + a cos(kt), scale zero A_s; the passages follow from cos(kt) = (A_s − N)/a.
        let (n, a, zero, k) = (0.002_f64, 0.02_f64, -0.003_f64, 0.013_f64);
        let th = ((zero - n) / a).acos();
        // From θ = −θ₀ (rising through the zero) to θ₀ (falling) to 2π − θ₀ (rising).
        let t = [-th / k, th / k, (std::f64::consts::TAU - th) / k];
        let (c, p) = transit_centre(t, true, [n + a, n - a], zero, TransitFormula::Sine);
        assert!((c - n).abs() < 1e-15 && (p - std::f64::consts::TAU / k).abs() < 1e-9);
    }
}
