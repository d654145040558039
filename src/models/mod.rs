//! Instrument models. Each exposes its parameters, state and right-hand side; none knows about
//! threads, files or progress.
pub mod config;
pub mod dead_reckoning;
pub mod gyrocompass;
pub mod sensors;
pub mod spatial_gyrocompass;
