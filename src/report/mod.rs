//! Reports, study checks and comparisons of results (issue 6): `[[check]]` gates, `gyromc
//! report` (Markdown, HTML, plots, CSV) and `gyromc compare`.
pub mod checks;
