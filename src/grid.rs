//! The study's time grid and Earth, validated by the study reader: what a system needs to know
//! of the study to simulate one run.

use crate::earth::Earth;
use serde::{Deserialize, Serialize};

/// Fewest RK4 steps per period of any sampled sea-state, swing or lag motion.
pub const STEPS_PER_SHORTEST_PERIOD: f64 = 40.0;

/// Output times t = 0, Δ, 2Δ, …, duration; RK4 steps of `step_s`, a whole number per output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StudyGrid {
    pub duration_s: f64,
    pub step_s: f64,
    pub output_interval_s: f64,
    /// The random processes (gyro drifts, log noise, pick-off noise) are drawn at multiples of
    /// this interval and held in between, whatever `step_s` is: the same seed gives the same
    /// noise paths at any step, so halving the step changes only the integration error.
    /// Steps end on these times ([`StudyGrid::noise_knot_index`]).
    #[serde(default = "default_noise_interval_s")]
    pub noise_interval_s: f64,
    /// Per-run summaries and growth rates use the series from this time on.
    pub settling_window_s: f64,
    pub earth: Earth,
}

/// One piece of a step split at breakpoints and noise knots ([`StudyGrid::substep_end`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Substep {
    pub end_s: f64,
    pub h_s: f64,
    pub at_breakpoint: bool,
}

/// `study.noise_interval_s` when the file does not set it.
pub const DEFAULT_NOISE_INTERVAL_S: f64 = 5.0;

fn default_noise_interval_s() -> f64 {
    DEFAULT_NOISE_INTERVAL_S
}

/// Relative slack when deciding which noise interval a time is in: a time within this fraction
/// of an interval below a knot counts as on it, so that k·step_s landing a rounding error short of
/// a knot does not make a step of a few ulps.
const KNOT_SLACK: f64 = 1e-9;

impl StudyGrid {
    /// Index j of the noise interval [j·Δn, (j+1)·Δn) holding `t_s` (Δn = `noise_interval_s`).
    #[inline]
    pub fn noise_knot_index(&self, t_s: f64) -> u64 {
        (t_s / self.noise_interval_s + KNOT_SLACK).floor().max(0.0) as u64
    }

    /// The first noise knot after `t_s` (strictly inside the interval it starts), if it falls
    /// before `end_s` by more than the slack: a step from `t_s` to `end_s` must end there.
    #[inline]
    pub fn noise_knot_between(&self, t_s: f64, end_s: f64) -> Option<f64> {
        let knot = (self.noise_knot_index(t_s) + 1) as f64 * self.noise_interval_s;
        (knot < end_s - KNOT_SLACK * self.noise_interval_s).then_some(knot)
    }

    /// Output times t = 0, Δ, 2Δ, …, duration.
    pub fn output_times_s(&self) -> Vec<f64> {
        let n = self.output_count();
        (0..n).map(|i| i as f64 * self.output_interval_s).collect()
    }

    /// Where a (sub-)step from `from_s` inside the step [`step_start_s`, `step_start_s` + `h_s`
    /// = `step_end_s`] ends: at the next breakpoint of the run's inputs if it is ≤ `step_end_s`,
    /// at the next noise knot inside the step when the run has noise (`noisy`), whichever comes
    /// first, else at the step's end. Returns the end, the sub-step's length (exactly `h_s` for
    /// an unsplit step) and whether it ends on the breakpoint (whose last stage then takes the
    /// limit from below).
    #[inline]
    pub fn substep_end(
        &self,
        from_s: f64,
        step_start_s: f64,
        h_s: f64,
        step_end_s: f64,
        next_breakpoint_s: Option<f64>,
        noisy: bool,
    ) -> Substep {
        let breakpoint = next_breakpoint_s.filter(|&b| b <= step_end_s);
        let knot = if noisy {
            self.noise_knot_between(from_s, step_end_s)
        } else {
            None
        };
        let (end_s, at_breakpoint) = match (breakpoint, knot) {
            (Some(b), Some(q)) if q < b => (q, false),
            (Some(b), _) => (b, true),
            (None, Some(q)) => (q, false),
            (None, None) => (step_end_s, false),
        };
        let h = if end_s == step_end_s && from_s == step_start_s {
            h_s
        } else {
            end_s - from_s
        };
        Substep {
            end_s,
            h_s: h,
            at_breakpoint,
        }
    }

    pub fn output_count(&self) -> usize {
        (self.duration_s / self.output_interval_s).round() as usize + 1
    }

    pub fn steps_per_output(&self) -> usize {
        (self.output_interval_s / self.step_s).round() as usize
    }

    pub fn total_steps(&self) -> usize {
        (self.duration_s / self.step_s).round() as usize
    }
}

/// A config error at `key` unless `step_s` gives a period of `period_s` at least
/// [`STEPS_PER_SHORTEST_PERIOD`] steps.
pub fn check_period_resolved(
    s: &crate::config::Section,
    key: &str,
    period_s: f64,
    step_s: f64,
) -> Result<(), crate::config::ConfigError> {
    if step_s * STEPS_PER_SHORTEST_PERIOD > period_s {
        return Err(s.error(
            key,
            format!(
                "a period of {period_s} s needs study.step_s ≤ {:.4} s ({STEPS_PER_SHORTEST_PERIOD} steps per period); got step_s = {step_s} s",
                period_s / STEPS_PER_SHORTEST_PERIOD
            ),
        ));
    }
    Ok(())
}
