//! Sampling: distributions, parameters with their identity, and per-run random streams.
pub mod dist;
pub mod param;
pub mod plan;
pub mod sampler;
pub mod streams;

pub use dist::Dist;
pub use param::{Domain, ImpossibleDraw, Param};
pub use plan::{Method, SamplingPlan};
pub use sampler::Sampler;
pub use streams::stream_rng;
