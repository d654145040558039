//! Instrument models. Each exposes its parameters, state and right-hand side; none knows about
//! threads, files or progress.
pub mod config;
pub mod dead_reckoning;
pub mod fast_trig;
pub mod frame;
pub mod gyrocompass;
pub mod lanes;
#[cfg(target_arch = "x86_64")]
pub mod lanes_avx512;
pub mod sensors;
pub mod spatial_gyrocompass;
