//! `[[check]]` entries of a study (issue 6). PLACEHOLDER: being implemented.

use crate::config::reader::Section;
use crate::config::ConfigError;
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct Check {}

/// Reads the study's `[[check]]` array (none yet).
pub fn read_checks(_root: &Section) -> Result<Vec<Check>, ConfigError> {
    Ok(Vec::new())
}
