//! Systems under test. A system is one folder that owns its config schema and reader, its run
//! and its compliance quantities; it implements [`System`] and is listed once in [`REGISTRY`].
//! The runner, statistics, checks and output only see this interface, and a system sees only
//! what it needs of the study: the time grid and Earth ([`StudyGrid`]) and the run's
//! [`Sampler`].
//!
//! Adding an instrument: a folder with a `KIND: SystemKind` (name, description, reader) and a
//! type implementing [`System`], plus one line in [`REGISTRY`]. A study reader can also be
//! given its own registry (`study::parse_study_with`), which is how the tests add a fourth,
//! test-only system.

pub mod ishlinsky;
pub mod marine;
pub mod theodolite;

use crate::config::{ConfigError, Section};
use crate::grid::StudyGrid;
use crate::record::{MetricId, RunFailure, RunSeries};
use crate::sampling::{Param, Sampler};

/// A system under test, read and validated from its config sections.
pub trait System: std::fmt::Debug + Send + Sync {
    /// Its `study.system` name.
    fn name(&self) -> &'static str;

    /// Per-output-time metrics, in table order.
    fn metrics(&self) -> Vec<MetricId>;

    /// Per-run summary columns of `runs.parquet`, in order.
    fn summaries(&self) -> Vec<MetricId>;

    /// Parameters that are always `runs.parquet` columns, sampled or not.
    fn initial_conditions(&self) -> Vec<&Param>;

    /// Integration steps of one run (for throughput figures).
    fn steps_per_run(&self, grid: &StudyGrid) -> usize;

    /// One run: draw its inputs from `sampler`, integrate on `grid`, return the metric series
    /// on the output grid and the summaries, or why the run failed. Never panics on bad
    /// physics.
    fn simulate(&self, grid: &StudyGrid, sampler: &mut Sampler) -> Result<RunSeries, RunFailure>;

    /// Runs one after another, each from its own sampler, outcomes in the same order. A
    /// system that can step runs together (the marine system's lanes) overrides this; every
    /// outcome must equal what [`System::simulate`] gives for its sampler.
    fn simulate_block(
        &self,
        grid: &StudyGrid,
        samplers: &mut [Sampler],
    ) -> Vec<Result<RunSeries, RunFailure>> {
        samplers
            .iter_mut()
            .map(|s| self.simulate(grid, s))
            .collect()
    }

    /// The resolved config of its sections, for the manifest.
    fn config_json(&self) -> serde_json::Value;

    /// The kernel's floating-point operations over the run drawn from `sampler`, counted on a
    /// counting number type (for `gyromc bench`'s share of the CPU's peak), and what the count
    /// covers. None (the default) for a system whose kernel is not written over that type.
    fn count_flops(
        &self,
        _grid: &StudyGrid,
        _sampler: &mut Sampler,
    ) -> Option<Result<FlopCount, RunFailure>> {
        None
    }

    /// The system as `Any`, so callers that know the concrete system (tests, a system that
    /// wraps another) can reach its config.
    fn as_any(&self) -> &dyn std::any::Any;

    /// Names of [`System::metrics`], in order.
    fn metric_names(&self) -> Vec<String> {
        self.metrics().into_iter().map(|m| m.name).collect()
    }

    /// Names of [`System::summaries`], in order.
    fn summary_names(&self) -> Vec<String> {
        self.summaries().into_iter().map(|m| m.name).collect()
    }
}

/// [`System::count_flops`]'s count over one run and what it covers.
#[derive(Debug, Clone, Copy)]
pub struct FlopCount {
    pub counts: crate::simd::flop_count::FlopCounts,
    /// What is counted and what is not, for the benchmark's printout.
    pub scope: &'static str,
}

/// Reads a system's sections from the study file's root.
pub type ReadSystem = fn(&Section, &StudyGrid) -> Result<Box<dyn System>, ConfigError>;

/// One entry of a registry: the `study.system` name, a line for `gyromc check`, the reader.
#[derive(Clone, Copy)]
pub struct SystemKind {
    pub name: &'static str,
    pub description: &'static str,
    pub read: ReadSystem,
}

/// The systems `study.system` can name; the first is the default.
pub const REGISTRY: &[SystemKind] = &[marine::KIND, theodolite::KIND, ishlinsky::KIND];

/// A system's config as JSON with its name under `"system"` (the manifest's shape).
pub fn tagged_json(name: &str, config: &impl serde::Serialize) -> serde_json::Value {
    let mut v = serde_json::to_value(config).expect("configs serialise");
    if let serde_json::Value::Object(m) = &mut v {
        m.insert("system".into(), serde_json::Value::String(name.into()));
    }
    v
}

/// The marine gyrocompass config of a study's system: its own for `marine_gyrocompass`, the
/// DR navigator's for `ishlinsky`; None for the others.
pub fn marine_config(system: &dyn System) -> Option<&marine::MarineConfig> {
    let any = system.as_any();
    any.downcast_ref::<marine::MarineGyrocompass>()
        .map(|m| &m.0)
        .or_else(|| {
            any.downcast_ref::<ishlinsky::IshlinskyConfig>()
                .map(|i| &i.marine)
        })
}
