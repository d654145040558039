//! Draws the parameters of one run: each random parameter from its own stream (plain Monte
//! Carlo) or through the study's sampling plan (designs, correlated groups), remembering each
//! drawn value for the run's row.

use super::param::{ImpossibleDraw, Param};
use super::plan::SamplingPlan;
use super::streams::stream_rng;

/// Draws the parameters of one run and remembers each drawn value (config units) for the
/// run's row. Each parameter has its own stream, keyed by its path.
pub struct Sampler<'a> {
    study_seed: u64,
    run: u64,
    drawn: &'a mut [f64],
    /// A design or correlation; None: plain Monte Carlo.
    plan: Option<&'a SamplingPlan>,
}

impl<'a> Sampler<'a> {
    /// `drawn` has one slot per registry parameter; slots of parameters never drawn stay NaN.
    pub fn new(study_seed: u64, run: u64, drawn: &'a mut [f64]) -> Self {
        drawn.fill(f64::NAN);
        Sampler {
            study_seed,
            run,
            drawn,
            plan: None,
        }
    }

    /// A sampler that draws random parameters through `plan` (a Latin hypercube or Sobol
    /// design, correlated groups). A plain plan draws as [`Sampler::new`] does.
    pub fn with_plan(
        study_seed: u64,
        run: u64,
        drawn: &'a mut [f64],
        plan: &'a SamplingPlan,
    ) -> Self {
        let mut s = Sampler::new(study_seed, run, drawn);
        if !plan.is_plain() {
            s.plan = Some(plan);
        }
        s
    }

    /// The parameter's value for this run, in SI. A draw outside the domain is an error
    /// that becomes the run's failure.
    pub fn draw(&mut self, p: &Param) -> Result<f64, ImpossibleDraw> {
        let x = if p.is_random() {
            match self.plan {
                Some(plan) => plan.value(p, self.run),
                None => {
                    let mut rng = stream_rng(self.study_seed, &p.path, self.run);
                    p.dist.sample(&mut rng)
                }
            }
        } else {
            p.dist.nominal()
        };
        self.drawn[p.id] = x;
        if !p.domain.contains(x) {
            return Err(ImpossibleDraw(format!(
                "sampled `{}` = {x} is outside its domain ({})",
                p.path,
                p.domain.describe()
            )));
        }
        Ok(x * p.to_si)
    }

    pub fn study_seed(&self) -> u64 {
        self.study_seed
    }
    pub fn run(&self) -> u64 {
        self.run
    }
}
