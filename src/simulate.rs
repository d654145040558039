//! One Monte Carlo run, whatever the system under test: draw its inputs from the run's streams,
//! let the system integrate, and keep the record (drawn values, series, summary or reason).

use crate::config::Study;
use crate::sampling::Sampler;

/// What one run produced when it succeeded.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSeries {
    /// `metrics[m][k]`: metric `study.system.metric_names()[m]` at output time k.
    pub metrics: Vec<Vec<f64>>,
    /// Values of `study.system.summary_names()`, in order.
    pub summary: Vec<f64>,
}

/// One run's row: the values drawn (config units, one per registry parameter; NaN if never
/// drawn) and either its series or the reason it failed.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub run: usize,
    pub drawn: Vec<f64>,
    pub outcome: Result<RunSeries, String>,
}

/// Runs one Monte Carlo sample. Never panics on bad physics: an impossible draw, a non-finite
/// or runaway state becomes a failed record with its reason.
pub fn simulate_run(study: &Study, run: usize) -> RunRecord {
    let mut drawn = vec![f64::NAN; study.params.len()];
    let mut sampler = Sampler::new(study.seed, run as u64, &mut drawn);
    let outcome = study.system.simulate(study, &mut sampler);
    RunRecord {
        run,
        drawn,
        outcome,
    }
}
