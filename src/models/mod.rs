//! Instrument models. Each exposes its parameters, state and right-hand side; none knows about
//! threads, files or progress.
pub mod config;
pub mod dead_reckoning;
pub mod fast_trig;
pub mod frame;
pub mod gyrocompass;
pub mod lanes;
pub mod sensors;
pub mod spatial_gyrocompass;
