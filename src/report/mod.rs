//! Reports, study checks and comparisons of results (issue 6). PLACEHOLDER: being implemented.
pub mod checks;
