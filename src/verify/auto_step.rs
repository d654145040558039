//! `study.step_s = "auto"`: the step chosen by the accuracy it reaches. Before the study runs,
//! its first runs (the pilot) run at the longest step of the plan's ladder and at half of it,
//! with the same inputs and noise paths; the step is accepted when every per-run summary
//! agrees with the half step within its unit's tolerance ([`super::tolerance`]: 1e-3° of
//! heading, 1e-3 nmi of position, 0.01″ of a theodolite's azimuth, …) and the same runs fail at
//! both; otherwise the step is halved and the comparison repeated. RK4's error falls 16× per
//! halving where the answer is smooth in the step, so |q(h) − q(h/2)| is within 7 % of
//! |q(h) − q(0)| (Richardson). The pilot's runs at h and h/2 are then the study's
//! numerical-error record, as `gyromc run --verify-step` makes it, with the observed order from
//! runs at 2h: the ones the ladder rejected, or, when its first step was accepted, runs at 2h
//! made for it (half the cost of the runs at h, their period checks relaxed to RK4's
//! stability: [`StepRule::OrderProbe`]). Only where 2h is not a step of its own (longer than
//! the noise interval) or a run fails there is the order taken from runs at h/4, four times
//! the cost.
//!
//! Pass flags are reported, not judged: a run whose quantity lies within the tolerance of a
//! limit may flip at any step, and the quantity itself is judged.

use super::{compare_steps, compare_steps_from_double, simulate_at, StepVerification};
use crate::grid::StepRule;
use crate::record::{KeptRuns, RunRecord, Unit};
use crate::study::Study;

/// One step of the ladder as the pilot judged it.
#[derive(Debug, Clone, PartialEq)]
pub struct TriedStep {
    pub step_s: f64,
    /// The quantity farthest beyond (or nearest to) its tolerance: name, unit, largest
    /// per-run |q(h) − q(h/2)|, tolerance. None when no run gave a finite value.
    pub worst: Option<(String, Unit, f64, f64)>,
    /// Pilot runs that failed at one of h, h/2 but not at the other (a step too long for a
    /// sampled instrument).
    pub failures_differ: usize,
    pub accepted: bool,
}

/// The automatic step and how it was reached.
#[derive(Debug, Clone)]
pub struct StepChoice {
    pub chosen_s: f64,
    /// False when even the smallest step tried was not accepted (the study runs at it).
    pub converged: bool,
    pub pilot_runs: usize,
    pub tried: Vec<TriedStep>,
    /// The pilot's runs at the chosen step and half of it, with the order from twice the
    /// step or a quarter of it.
    pub verification: StepVerification,
    /// The pilot's runs at the chosen step: the study's runs 0..`pilot_runs`.
    pub at_chosen_step: Vec<RunRecord>,
}

/// Lets `study` take the pilot's runs at the chosen step as its runs 0..`pilot_runs` instead
/// of simulating them again (the same bits: the same runs at the same step); they are moved
/// out of `choice`, whose `at_chosen_step` is left empty. For `run` only: `bench`,
/// `verify-step` and `merge` simulate every run they time or compare, or none.
pub fn keep_pilot_runs(study: &mut Study, choice: &mut StepChoice) {
    study.kept_runs = Some(KeptRuns {
        step_s: choice.chosen_s,
        records: std::mem::take(&mut choice.at_chosen_step),
    });
}

/// Chooses the step of a study with `step_s = "auto"` and sets it (`study.grid.step_s`);
/// None (and nothing changed) for a study whose step is given.
pub fn choose_step(study: &mut Study) -> Option<StepChoice> {
    let plan = study.auto_step?;
    let runs = plan.pilot_runs.min(study.runs).max(1);
    let ladder = plan.ladder();
    // records[k]: the pilot at ladder[0] / 2^k (the ladder, then its halves).
    let mut records: Vec<Vec<RunRecord>> = vec![simulate_at(study, runs, ladder[0])];
    let step_at = |k: usize| ladder[0] / 2f64.powi(k as i32);
    let mut tried = Vec::new();
    let mut k = 0;
    loop {
        if records.len() < k + 2 {
            records.push(simulate_at(study, runs, step_at(k + 1)));
        }
        let judged = judge(study, step_at(k), &records[k], &records[k + 1]);
        let accepted = judged.accepted;
        tried.push(judged);
        if accepted || k + 1 >= ladder.len() {
            break;
        }
        k += 1;
    }
    let chosen_s = step_at(k);
    let verification = if k > 0 && !fails_only_at_double(&records[k - 1], &records[k]) {
        compare_steps_from_double(
            study,
            chosen_s,
            [&records[k - 1], &records[k], &records[k + 1]],
        )
    } else if let Some(double) = (k == 0)
        .then(|| order_probe(study, runs, chosen_s, &records[0]))
        .flatten()
    {
        compare_steps_from_double(study, chosen_s, [&double, &records[0], &records[1]])
    } else {
        records.push(simulate_at(study, runs, step_at(k + 2)));
        compare_steps(
            study,
            chosen_s,
            [&records[k], &records[k + 1], &records[k + 2]],
        )
    };
    study.grid.step_s = chosen_s;
    Some(StepChoice {
        chosen_s,
        converged: tried.last().is_some_and(|t| t.accepted),
        pilot_runs: runs,
        tried,
        verification,
        at_chosen_step: records.swap_remove(k),
    })
}

/// The pilot's runs at twice `step_s` (the ladder's first step, accepted), for the observed
/// order only: an eighth of the cost of runs at h/4. Their period checks ask half the steps
/// per period of the ladder's (the ladder's first step was often shortened to it for the
/// system's periods; 2h stays well inside RK4's stability limit). None where 2h is not a step
/// of its own, or where a run fails at 2h that did not at h (the order would leave it out).
fn order_probe(
    study: &mut Study,
    runs: usize,
    step_s: f64,
    at_step: &[RunRecord],
) -> Option<Vec<RunRecord>> {
    if !double_step_is_a_step_of_its_own(study, step_s) {
        return None;
    }
    let rule = study.grid.step_rule;
    study.grid.step_rule = StepRule::OrderProbe;
    let double = simulate_at(study, runs, 2.0 * step_s);
    study.grid.step_rule = rule;
    (!fails_only_at_double(&double, at_step)).then_some(double)
}

/// Some run failed at 2h that did not at h: a comparison over all three steps would leave it
/// out of h against h/2 too, so the order is taken from h/4 instead.
fn fails_only_at_double(at_double: &[RunRecord], at_step: &[RunRecord]) -> bool {
    at_double
        .iter()
        .zip(at_step)
        .any(|(d, h)| d.outcome.is_err() && h.outcome.is_ok())
}

/// Whether twice `step_s` is a step the study would take as one: no longer than the noise
/// interval (steps end on noise knots, so a longer one is split there and its answer is not
/// that of a longer step) and a whole fraction of the output interval.
fn double_step_is_a_step_of_its_own(study: &Study, step_s: f64) -> bool {
    let double_s = 2.0 * step_s;
    double_s <= study.grid.noise_interval_s * (1.0 + 1e-9)
        && crate::grid::is_whole_multiple(study.grid.output_interval_s / double_s)
}

/// Whether the pilot at `step_s` (`at_step`) agrees with it at half the step (`at_half`).
fn judge(study: &Study, step_s: f64, at_step: &[RunRecord], at_half: &[RunRecord]) -> TriedStep {
    let failures_differ = at_step
        .iter()
        .zip(at_half)
        .filter(|(a, b)| a.outcome.is_ok() != b.outcome.is_ok())
        .count();
    // The quarter step is not needed to judge: the half step stands in for it.
    let v = compare_steps(study, step_s, [at_step, at_half, at_half]);
    let worst = v
        .quantities
        .iter()
        .filter(|q| q.unit != Unit::Flag)
        .max_by(|a, b| {
            (a.max_abs_h_vs_half / a.tolerance).total_cmp(&(b.max_abs_h_vs_half / b.tolerance))
        })
        .map(|q| (q.name.clone(), q.unit, q.max_abs_h_vs_half, q.tolerance));
    let within = worst.as_ref().is_none_or(|w| w.2 <= w.3);
    TriedStep {
        step_s,
        worst,
        failures_differ,
        accepted: within && failures_differ == 0,
    }
}

impl TriedStep {
    /// "5 s (heading_error_final_deg 3.2e-4 ° ≤ 1e-3)".
    fn describe(&self) -> String {
        let mut out = format!("{} s", self.step_s);
        if let Some((name, unit, err, tol)) = &self.worst {
            out.push_str(&format!(
                " ({name} {err:.1e} {} {} {tol:.0e}",
                unit.symbol(),
                if err <= tol { "≤" } else { ">" }
            ));
            if self.failures_differ > 0 {
                out.push_str(&format!(
                    "; {} runs fail at one step only",
                    self.failures_differ
                ));
            }
            out.push(')');
        }
        out
    }
}

impl StepChoice {
    /// The line `run` prints (stdout), and a warning (stderr) when not converged.
    pub fn lines(&self, study_name: &str) -> (String, Option<String>) {
        let tried: Vec<String> = self.tried.iter().map(TriedStep::describe).collect();
        let line = format!(
            "{study_name}: step_s = auto → {} s, from runs 0..{} at h and h/2 (largest per-run difference against its tolerance): {}",
            self.chosen_s,
            self.pilot_runs,
            tried.join(", ")
        );
        let warning = (!self.converged).then(|| {
            format!(
                "warning: {study_name}: step_s = auto: not converged at the smallest step tried, {} s; the study runs at it (lower study.auto_step_smallest_s, or see gyromc verify-step)",
                self.chosen_s
            )
        });
        (line, warning)
    }

    /// What `manifest.json` records as `step_choice`.
    pub fn manifest_record(&self) -> serde_json::Value {
        let tried: Vec<serde_json::Value> = self
            .tried
            .iter()
            .map(|t| {
                serde_json::json!({
                    "step_s": t.step_s,
                    "worst_quantity": t.worst.as_ref().map(|w| w.0.clone()),
                    "unit": t.worst.as_ref().map(|w| w.1.symbol()),
                    "max_abs_h_vs_half": t.worst.as_ref().map(|w| w.2),
                    "tolerance": t.worst.as_ref().map(|w| w.3),
                    "runs_failing_at_one_step_only": t.failures_differ,
                    "accepted": t.accepted,
                })
            })
            .collect();
        serde_json::json!({
            "method": "the longest step of the ladder whose pilot runs agree with half of it, run by run, within each unit's tolerance",
            "step_s": self.chosen_s,
            "converged": self.converged,
            "pilot_runs": self.pilot_runs,
            "tried": tried,
        })
    }
}
