//! Options of `gyromc report` (a leaf: the report's sections read them, nothing else).

/// Options of `gyromc report`.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// Target half-width of the p95 interval, relative to p95, for the "runs needed" column.
    pub rel_half_width: f64,
    /// Target half-width of a pass-probability interval (absolute).
    pub pass_half_width: f64,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            rel_half_width: 0.05,
            pass_half_width: 0.01,
        }
    }
}
