//! Study output in the results directory: `runs.parquet`, `stats.parquet`, the analysis
//! tables (`stats_ci`, `position_stats`, `heading_stats`, `summary`, `convergence`,
//! `sensitivity`, and `checks` when the study has checks) and, last, `manifest.json`.
pub mod csv;
pub mod frames;
pub mod manifest;
pub mod tables;
pub mod write;

use crate::analysis::{self, per_run_ids, stats_over_runs, SummaryRow};
use crate::checks::{evaluate_checks, CheckResult};
use crate::runner::StudyRun;
use crate::study::Study;
use manifest::{Manifest, Quantities};
use polars::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;
pub use write::OutputError;

/// Git commit of the build when known (captured by build.rs).
pub const GIT_COMMIT: Option<&str> = option_env!("GYROMC_GIT_COMMIT");

/// What a finished study wrote, for the command line to print.
pub struct Written {
    pub manifest: Manifest,
    pub summary: Vec<SummaryRow>,
    pub checks: Vec<CheckResult>,
}

/// `checks.parquet`: key, name, metric, statistic, t_s, limit_kind, limit, n, value, lo, hi,
/// verdict (pass/FAIL), conclusive, strict, gate_passed (what the exit code follows).
pub fn checks_frame(results: &[CheckResult]) -> PolarsResult<DataFrame> {
    let f = |g: &dyn Fn(&CheckResult) -> f64| -> Vec<Option<f64>> {
        results
            .iter()
            .map(|r| Some(g(r)).filter(|v| v.is_finite()))
            .collect()
    };
    let s = |g: &dyn Fn(&CheckResult) -> String| -> Vec<String> { results.iter().map(g).collect() };
    DataFrame::new(
        results.len(),
        vec![
            Column::new("key".into(), s(&|r| r.check.key.clone())),
            Column::new("name".into(), s(&|r| r.check.label())),
            Column::new("metric".into(), s(&|r| r.check.metric.clone())),
            Column::new("statistic".into(), s(&|r| r.check.statistic_name.clone())),
            Column::new(
                "t_s".into(),
                results.iter().map(|r| r.check.time_s).collect::<Vec<_>>(),
            ),
            Column::new(
                "limit_kind".into(),
                s(&|r| r.check.limit.kind().to_string()),
            ),
            Column::new("limit".into(), f(&|r| r.check.limit.value())),
            Column::new(
                "n".into(),
                results
                    .iter()
                    .map(|r| r.estimate.n as u32)
                    .collect::<Vec<_>>(),
            ),
            Column::new("value".into(), f(&|r| r.estimate.value)),
            Column::new("lo".into(), f(&|r| r.estimate.lo)),
            Column::new("hi".into(), f(&|r| r.estimate.hi)),
            Column::new("verdict".into(), s(&|r| r.verdict().to_string())),
            Column::new(
                "conclusive".into(),
                results.iter().map(|r| r.conclusive).collect::<Vec<_>>(),
            ),
            Column::new(
                "strict".into(),
                results.iter().map(|r| r.check.strict).collect::<Vec<_>>(),
            ),
            Column::new(
                "gate_passed".into(),
                results.iter().map(|r| r.gate_passed()).collect::<Vec<_>>(),
            ),
        ],
    )
}

/// The sampled inputs that enter sensitivity as sin and cos ([`analysis::is_periodic_input`]).
pub fn periodic_inputs(study: &Study) -> Vec<String> {
    study
        .sampled_params()
        .iter()
        .filter(|p| analysis::is_periodic_input(&p.path, &p.dist))
        .map(|p| p.path.clone())
        .collect()
}

/// Writes every table of a finished study into `dir`, the manifest last. Each Parquet file
/// carries its provenance (study, config hash, seed, gyromc version, config file) and its columns' units as key-value
/// metadata, so a table copied out of its directory still says what it is.
pub fn write_study(dir: &Path, study: &Study, run: &StudyRun) -> Result<Written, OutputError> {
    let polars_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError::Polars { path, source }
    };
    write::prepare_dir(dir)?;
    let view = study.view();
    let quantities = Quantities {
        metrics: view.metrics.clone(),
        per_run: per_run_ids(&view),
    };
    let resolved_config = serde_json::to_value(study).expect("study serialises");
    let config_hash = manifest::config_hash(&resolved_config);
    let provenance = vec![
        ("gyromc:study".to_string(), study.name.clone()),
        ("gyromc:config_hash".to_string(), config_hash.clone()),
        ("gyromc:seed".to_string(), study.seed.to_string()),
        (
            "gyromc:version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        (
            "gyromc:config_file".to_string(),
            study.source.display().to_string(),
        ),
        (
            "gyromc:metric_units".to_string(),
            serde_json::to_string(
                &quantities
                    .metrics
                    .iter()
                    .map(|m| (m.name.clone(), m.unit.symbol()))
                    .collect::<BTreeMap<_, _>>(),
            )
            .expect("units serialise"),
        ),
    ];
    let mut tables = BTreeMap::new();
    let mut put = |name: &str, df: PolarsResult<DataFrame>| -> Result<(), OutputError> {
        let path = dir.join(name);
        let mut df = df.map_err(polars_err(&path))?;
        let info = tables::table_info(&df, &quantities);
        let units: BTreeMap<&str, &str> = info
            .columns
            .iter()
            .filter_map(|c| c.unit.as_deref().map(|u| (c.name.as_str(), u)))
            .collect();
        let mut metadata = provenance.clone();
        metadata.push((
            "gyromc:column_units".to_string(),
            serde_json::to_string(&units).expect("units serialise"),
        ));
        write::write_parquet(&path, &mut df, metadata)?;
        tables.insert(name.to_string(), info);
        Ok(())
    };
    put("runs.parquet", tables::runs_frame(study, &run.records))?;
    let rows = stats_over_runs(&run.records, &view.times_s, &view.metric_names());
    put("stats.parquet", tables::stats_frame(&rows))?;

    let records = &run.records;
    put(
        "stats_ci.parquet",
        frames::ci_frame(&analysis::ci_over_runs(&view, records)),
    )?;
    put(
        "position_stats.parquet",
        frames::position_frame(&analysis::position_over_runs(&view, records)),
    )?;
    put(
        "heading_stats.parquet",
        frames::heading_frame(&analysis::heading_over_runs(&view, records)),
    )?;
    let summary = analysis::study_summary(&view, records);
    put("summary.parquet", frames::summary_frame(&summary))?;
    put(
        "convergence.parquet",
        frames::summary_frame(&analysis::convergence(&view, records)),
    )?;
    put(
        "sensitivity.parquet",
        frames::sensitivity_frame(&analysis::sensitivity_table(
            &view,
            records,
            &periodic_inputs(study),
        )),
    )?;
    let checks = evaluate_checks(&view, &study.checks, records);
    if !checks.is_empty() {
        put("checks.parquet", checks_frame(&checks))?;
    } else {
        // A stale table from an earlier run of a study that had checks would mislead.
        let _ = std::fs::remove_file(dir.join("checks.parquet"));
    }

    let created_unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let manifest = Manifest {
        tool: "gyromc".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: GIT_COMMIT.map(String::from),
        config_file: study.source.display().to_string(),
        study: study.name.clone(),
        seed: study.seed,
        runs: study.runs,
        runs_failed: run.failed(),
        failures_by_kind: run
            .failures_by_kind()
            .into_iter()
            .map(|(k, n)| (k.name().to_string(), n))
            .collect(),
        threads: run.threads,
        wall_time_s: run.wall_s,
        created_unix_s,
        resolved_config,
        config_hash: Some(config_hash),
        quantities,
        tables,
    };
    let json = serde_json::to_value(&manifest).expect("manifest serialises");
    write::write_json(&dir.join("manifest.json"), &json)?;
    Ok(Written {
        manifest,
        summary,
        checks,
    })
}
