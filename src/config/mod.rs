//! The path-aware TOML reader and its errors: every error names the file, the key path and
//! what was expected; keys a section does not read are errors. No system's schema lives here:
//! each model, trajectory part and system reads its own sections with [`Section`]. A section may
//! name a design file whose keys it takes (`include`).

mod error;
pub mod include;
mod reader;

pub use error::ConfigError;
pub use include::{resolve_designs, DesignInclude};
pub use reader::{is_near, ReadContext, Section};
