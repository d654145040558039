//! Instrument models. Each exposes its parameters, state and right-hand side; none knows about
//! threads, files or progress. They compute in [`crate::simd`]'s numbers (one run or a block).
pub mod compass_figures;
pub mod config;
pub mod dead_reckoning;
pub mod frame;
pub mod gyrocompass;
pub mod sensors;
pub mod spatial_gyrocompass;
