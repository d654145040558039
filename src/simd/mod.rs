//! Numbers one run or a block of runs wide, and the vector units they run on.
//!
//! The marine kernel is written once over [`Real`] and compiled per kernel path
//! ([`dispatch()`]): a run stepped in a block does exactly the arithmetic it does alone and
//! gives the same bits on every path. Here are the block types ([`Lanes`], and the AVX-512
//! register type private to [`mod@dispatch`]), angles with their sin and cos ([`Angle`]), the
//! branch-free polynomial sin and cos ([`poly_trig`], [`fast_trig`]), a number type that counts
//! its operations ([`flop_count`], for `gyromc bench`), and the choice of path
//! (`GYROMC_KERNEL`).
#[cfg(target_arch = "x86_64")]
mod avx512;
pub mod dispatch;
pub mod fast_trig;
pub mod flop_count;
pub mod lanes;
pub mod poly_trig;

pub use dispatch::{dispatch, KernelPath, PerPath};
pub use lanes::{Angle, Lanes, Real, LANES};
