//! Study output: `runs.parquet`, `stats.parquet` and `manifest.json` in the results directory.
pub mod tables;
pub mod write;

use crate::config::Study;
use crate::runner::StudyRun;
use crate::stats::stats_over_runs;
use std::path::Path;
pub use write::OutputError;

/// Git commit of the build when known (captured by build.rs).
pub const GIT_COMMIT: Option<&str> = option_env!("GYROMC_GIT_COMMIT");

/// Writes the three files of a finished study into `dir`; returns the manifest written.
pub fn write_study(
    dir: &Path,
    study: &Study,
    run: &StudyRun,
) -> Result<serde_json::Value, OutputError> {
    let polars_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError::Polars { path, source }
    };
    write::prepare_dir(dir)?;
    let runs_path = dir.join("runs.parquet");
    let mut runs = tables::runs_frame(study, &run.records).map_err(polars_err(&runs_path))?;
    write::write_parquet(&runs_path, &mut runs)?;
    let stats_path = dir.join("stats.parquet");
    let rows = stats_over_runs(
        &run.records,
        &study.output_times_s(),
        &study.system.metric_names(),
    );
    let mut stats = tables::stats_frame(&rows).map_err(polars_err(&stats_path))?;
    write::write_parquet(&stats_path, &mut stats)?;

    let created_unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let manifest = serde_json::json!({
        "tool": "gyromc",
        "version": env!("CARGO_PKG_VERSION"),
        "git_commit": GIT_COMMIT,
        "config_file": study.source.display().to_string(),
        "study": study.name,
        "seed": study.seed,
        "runs": study.runs,
        "runs_failed": run.failed(),
        "threads": run.threads,
        "wall_time_s": run.wall_s,
        "created_unix_s": created_unix_s,
        "resolved_config": serde_json::to_value(study).expect("study serialises"),
        "tables": {
            "runs.parquet": tables::schema_json(&runs),
            "stats.parquet": tables::schema_json(&stats),
        },
    });
    write::write_json(&dir.join("manifest.json"), &manifest)?;
    Ok(manifest)
}
