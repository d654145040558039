//! The marine gyrocompass + dead reckoning as a [`System`].

use super::{metrics, read_marine, simulate, simulate_block, summaries, MarineConfig};
use crate::grid::StudyGrid;
use crate::record::{MetricId, RunFailure, RunSeries};
use crate::sampling::{Param, Sampler};
use crate::systems::{System, SystemKind};

/// Marine pendulous gyrocompass + dead reckoning on a voyage (Guo Su-yun, *Gyroscope
/// principles and applications*, ch. 6).
#[derive(Debug, Clone)]
pub struct MarineGyrocompass(pub MarineConfig);

pub const KIND: SystemKind = SystemKind {
    name: "marine_gyrocompass",
    description: "marine pendulous gyrocompass + dead reckoning on a voyage",
    read: |root, grid| Ok(Box::new(MarineGyrocompass(read_marine(root, grid)?))),
};

impl System for MarineGyrocompass {
    fn name(&self) -> &'static str {
        KIND.name
    }
    fn metrics(&self) -> Vec<MetricId> {
        metrics()
    }
    fn summaries(&self) -> Vec<MetricId> {
        summaries(&self.0)
    }
    fn initial_conditions(&self) -> Vec<&Param> {
        self.0.initial_conditions()
    }
    fn steps_per_run(&self, grid: &StudyGrid) -> usize {
        grid.total_steps()
    }
    fn simulate(&self, grid: &StudyGrid, sampler: &mut Sampler) -> Result<RunSeries, RunFailure> {
        simulate(grid, &self.0, sampler)
    }
    fn simulate_block(
        &self,
        grid: &StudyGrid,
        samplers: &mut [Sampler],
    ) -> Vec<Result<RunSeries, RunFailure>> {
        simulate_block(grid, &self.0, samplers)
    }
    fn count_flops(
        &self,
        grid: &StudyGrid,
        sampler: &mut Sampler,
    ) -> Option<Result<crate::systems::FlopCount, RunFailure>> {
        let scope = "the lane kernel's arithmetic, the seaway's motion included (it runs on the lanes); the voyage's motion, computed per run in plain f64, not counted";
        Some(
            super::count_flops(grid, &self.0, sampler)
                .map(|(counts, _run)| crate::systems::FlopCount { counts, scope }),
        )
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn config_json(&self) -> serde_json::Value {
        crate::systems::tagged_json(self.name(), &self.0)
    }
}
