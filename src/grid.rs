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
    /// How the step was set, which decides how many steps per period the period checks ask
    /// ([`StudyGrid::steps_per_period_min`]).
    #[serde(skip)]
    pub step_rule: StepRule,
}

/// How a study's step was set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepRule {
    /// Given in seconds (`step_s = 5.0`).
    #[default]
    Given,
    /// Chosen by the accuracy it reaches (`step_s = "auto"`).
    ByAccuracy,
    /// The automatic step's pilot at twice the chosen step, run only for the observed order.
    OrderProbe,
}

/// `study.step_s = "auto"`: the step is the largest of `largest_s`, `largest_s`/2, `largest_s`/4,
/// … down to `smallest_s` at which the study's first `pilot_runs` runs agree with half the
/// step, run by run, within the per-unit tolerances of `gyromc verify-step` (chosen before
/// the study runs: [`crate::verify::auto_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AutoStep {
    /// The first step tried: a whole fraction of the output interval no longer than the
    /// noise interval (or `study.auto_step_largest_s`), and no longer than the system's
    /// periods admit ([`STEPS_PER_SHORTEST_PERIOD`] steps per period).
    pub largest_s: f64,
    /// The last step tried (`study.auto_step_smallest_s`, default `largest_s`/1024); a study
    /// not converged there runs at it, with a warning.
    pub smallest_s: f64,
    /// Runs 0..`pilot_runs` decide (`study.auto_step_runs`).
    pub pilot_runs: usize,
}

impl AutoStep {
    /// The steps tried, longest first, each half the one before.
    pub fn ladder(&self) -> Vec<f64> {
        let mut out = vec![self.largest_s];
        loop {
            let next = out[out.len() - 1] / 2.0;
            if next < self.smallest_s * (1.0 - 1e-9) {
                return out;
            }
            out.push(next);
        }
    }
}

/// Whether `ratio` (of two intervals) is a whole number ≥ 1 up to rounding (1e-9 relative):
/// an interval a whole multiple of another.
pub fn is_whole_multiple(ratio: f64) -> bool {
    ratio.round() >= 1.0 && (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0)
}

/// The longest whole fraction output_interval_s/m (m = 1, 2, …) that is at most `at_most_s`.
pub fn whole_fraction_at_most(output_interval_s: f64, at_most_s: f64) -> f64 {
    let m = (output_interval_s / at_most_s * (1.0 - 1e-12))
        .ceil()
        .max(1.0);
    output_interval_s / m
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
    /// The fewest steps per period a check asks: `given` (e.g. [`STEPS_PER_SHORTEST_PERIOD`])
    /// for a step given in seconds, a rule of thumb for accuracy; a fifth of it when the step is
    /// chosen by the accuracy it measurably reaches, which leaves the rule only to keep RK4 well
    /// inside its stability limit (ωh < 2√2 for an undamped oscillator, 2.2 steps per period);
    /// a tenth of it (still ≥ 4 for the checks' 40) for the pilot's runs at twice the chosen
    /// step, which only measure the observed order.
    pub fn steps_per_period_min(&self, given: f64) -> f64 {
        match self.step_rule {
            StepRule::Given => given,
            StepRule::ByAccuracy => given / 5.0,
            StepRule::OrderProbe => given / 10.0,
        }
    }

    /// Index j of the noise interval [j·Δn, (j+1)·Δn) holding `t_s` (Δn = `noise_interval_s`).
    /// A time within the slack of a knot counts as on it: k·step_s may land a rounding error
    /// either side of j·Δn, and t/Δn itself rounds (beyond 2²⁴ knots by more than a fixed slack
    /// would cover), so the nearest knot is taken when it is that close.
    #[inline]
    pub fn noise_knot_index(&self, t_s: f64) -> u64 {
        let q = t_s / self.noise_interval_s;
        let nearest = q.round();
        let knot_slack_s = self.knot_slack_s(t_s);
        let j = if (nearest * self.noise_interval_s - t_s).abs() <= knot_slack_s {
            nearest
        } else {
            q.floor()
        };
        j.max(0.0) as u64
    }

    /// How close to a knot a time counts as on it: a billionth of the interval, or a few
    /// rounding errors of the time itself, whichever is larger.
    #[inline]
    fn knot_slack_s(&self, t_s: f64) -> f64 {
        (KNOT_SLACK * self.noise_interval_s).max(8.0 * f64::EPSILON * t_s.abs())
    }

    /// The first noise knot after `t_s` (strictly inside the interval it starts), if it falls
    /// before `end_s` by more than the slack: a step from `t_s` to `end_s` must end there.
    #[inline]
    pub fn noise_knot_between(&self, t_s: f64, end_s: f64) -> Option<f64> {
        let knot = (self.noise_knot_index(t_s) + 1) as f64 * self.noise_interval_s;
        (knot > t_s && knot < end_s - self.knot_slack_s(end_s)).then_some(knot)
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

/// A config error at `key` unless the grid's step gives a period of `period_s` at least
/// [`STEPS_PER_SHORTEST_PERIOD`] steps ([`StudyGrid::steps_per_period_min`]).
pub fn check_period_resolved(
    s: &crate::config::Section,
    key: &str,
    period_s: f64,
    grid: &StudyGrid,
) -> Result<(), crate::config::ConfigError> {
    let (step_s, steps) = (
        grid.step_s,
        grid.steps_per_period_min(STEPS_PER_SHORTEST_PERIOD),
    );
    if step_s * steps > period_s {
        return Err(s.error(
            key,
            format!(
                "a period of {period_s} s needs study.step_s ≤ {:.4} s ({steps} steps per period); got step_s = {step_s} s",
                period_s / steps
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_step_ladder_halves_from_the_largest_to_the_smallest() {
        let plan = AutoStep {
            largest_s: 5.0,
            smallest_s: 0.625,
            pilot_runs: 16,
        };
        assert_eq!(plan.ladder(), vec![5.0, 2.5, 1.25, 0.625]);
    }

    #[test]
    fn whole_multiples_are_whole_numbers_from_one_up_to_rounding() {
        assert!(is_whole_multiple(1.0) && is_whole_multiple(12.0));
        assert!(is_whole_multiple(60.0 / (60.0 / 7.0)));
        assert!(!is_whole_multiple(1.5) && !is_whole_multiple(0.0) && !is_whole_multiple(1e-12));
        assert!(!is_whole_multiple(0.999) && !is_whole_multiple(f64::NAN));
    }

    #[test]
    fn whole_fraction_divides_the_output_interval() {
        assert_eq!(whole_fraction_at_most(60.0, 5.0), 5.0);
        assert_eq!(whole_fraction_at_most(60.0, 7.0), 60.0 / 9.0); // 60/8 = 7.5 is too long
        assert_eq!(whole_fraction_at_most(60.0, 100.0), 60.0);
        assert_eq!(whole_fraction_at_most(2.0, 0.3), 2.0 / 7.0);
    }

    fn grid(step_s: f64, noise_interval_s: f64) -> StudyGrid {
        StudyGrid {
            duration_s: 1e8,
            step_s,
            output_interval_s: step_s,
            noise_interval_s,
            settling_window_s: 0.0,
            earth: Earth::default(),
            step_rule: StepRule::Given,
        }
    }

    /// Every knot time K·Δn is in interval K, and a step from it to the next knot finds no knot
    /// between (the case that made a zero-length sub-step: Δn = 0.1 s, K = 20 975 724, where
    /// t/Δn rounds to 20 975 723.999999996).
    #[test]
    fn knot_times_are_in_their_own_interval_up_to_1e8_knots() {
        for dn in [0.01, 0.05, 0.075, 0.1, 0.2, 0.25, 0.3, 1.0, 3.0, 5.0, 7.0] {
            let g = grid(dn, dn);
            let mut k: u64 = 20_975_724;
            let mut lcg: u64 = 1;
            for _ in 0..20_000 {
                let t = k as f64 * dn;
                assert_eq!(g.noise_knot_index(t), k, "Δn = {dn}, knot {k}");
                let next = (k + 1) as f64 * dn;
                assert_eq!(g.noise_knot_between(t, next), None, "Δn = {dn}, knot {k}");
                let half = g.noise_knot_between(t - 0.5 * dn, next);
                assert_eq!(half, Some(t), "Δn = {dn}, knot {k}");
                lcg = lcg
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                k = 1 + (lcg >> 11) % 100_000_000;
            }
        }
    }

    /// k·step_s a rounding error short of a knot counts as on it (0.3 s steps, 0.1-s knots).
    #[test]
    fn a_step_end_a_rounding_error_from_a_knot_is_on_it() {
        let g = grid(0.1, 0.3);
        let t = 3.0 * 0.1; // 0.30000000000000004
        assert_eq!(g.noise_knot_index(t), 1);
        assert_eq!(g.noise_knot_index(0.29999999999999993), 1);
        assert_eq!(g.noise_knot_between(0.2, t), None);
    }
}
