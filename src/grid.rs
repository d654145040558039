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
    /// Per-run summaries and growth rates use the series from this time on.
    pub settling_window_s: f64,
    pub earth: Earth,
}

impl StudyGrid {
    /// Output times t = 0, Δ, 2Δ, …, duration.
    pub fn output_times_s(&self) -> Vec<f64> {
        let n = self.output_count();
        (0..n).map(|i| i as f64 * self.output_interval_s).collect()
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
