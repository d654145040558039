//! Instrument models. Each exposes its parameters, state and right-hand side; none knows about
//! threads, files or progress.
pub mod compass_figures;
pub mod config;
pub mod dead_reckoning;
pub mod fast_trig;
pub mod flop_count;
pub mod frame;
pub mod gyrocompass;
pub mod lanes;
// Crate-private: its arithmetic needs AVX-512, which only the kernel that uses it checks for.
#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes_avx512;
pub mod sensors;
pub mod spatial_gyrocompass;
