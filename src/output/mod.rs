//! Study output in the results directory: `runs.parquet`, `stats.parquet`, the analysis
//! tables (`stats_ci`, `position_stats`, `heading_stats`, `summary`, `convergence`,
//! `sensitivity`, and `checks` when the study has checks) and, last, `manifest.json`.
pub mod csv;
pub mod frames;
pub mod manifest;
pub mod owned;
pub mod safe;
pub mod series;
pub mod shell;
pub mod space;
pub mod tables;
pub mod write;

use crate::analysis::checks::CheckResult;
use crate::analysis::{self, per_run_ids, StudyData, SummaryRow};
use crate::record::{failures_by_kind, RunFailure};
use crate::runner::StudyRun;
use crate::study::Study;
use manifest::{Manifest, Quantities, TableInfo};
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

/// Every table of a finished study as frames (file name, frame), in writing order, with what
/// the command line prints and the manifest records.
pub struct StudyTables {
    pub frames: Vec<(String, DataFrame)>,
    pub quantities: Quantities,
    pub summary: Vec<SummaryRow>,
    pub checks: Vec<CheckResult>,
}

/// Every table of a finished study but `runs.parquet` ([`write_runs_table`] writes it a batch
/// of rows at a time; a sweep, which joins its cells' tables, takes [`tables::runs_frame`]):
/// its statistics ([`analysis::results::study_results`]) as frames (no I/O but reading series
/// from the chunk files); errors name the file in `dir` they are about.
pub fn study_tables(
    study: &Study,
    data: &StudyData,
    dir: &Path,
) -> Result<StudyTables, OutputError> {
    let view = study.view();
    let results = analysis::results::study_results(
        &view,
        data,
        &study.checks,
        &periodic_inputs(study),
        study.sampling.saltelli().map(|(n, _)| n),
    )
    .map_err(|source| OutputError::Io {
        path: data.series.path().unwrap_or(dir).to_path_buf(),
        source,
    })?;
    let mut frames = Vec::new();
    let mut put = |name: &str, df: PolarsResult<DataFrame>| -> Result<(), OutputError> {
        let df = df.map_err(|source| OutputError::Polars {
            path: dir.join(name),
            source,
        })?;
        frames.push((name.to_string(), df));
        Ok(())
    };
    let per_time = &results.per_time;
    put("stats.parquet", tables::stats_frame(&per_time.stats))?;
    put(
        "example_runs.parquet",
        tables::examples_frame(&view, data, &per_time.examples),
    )?;
    put("stats_ci.parquet", frames::ci_frame(&per_time.ci))?;
    put(
        "position_stats.parquet",
        frames::position_frame(&per_time.position),
    )?;
    put(
        "heading_stats.parquet",
        frames::heading_frame(&per_time.heading),
    )?;
    put("summary.parquet", frames::summary_frame(&results.summary))?;
    put(
        "convergence.parquet",
        frames::summary_frame(&results.convergence),
    )?;
    put(
        "sensitivity.parquet",
        frames::sensitivity_frame(&results.sensitivity),
    )?;
    if let Some(sobol) = &results.sobol {
        put("sobol_indices.parquet", frames::sobol_frame(sobol))?;
    }
    if !results.checks.is_empty() {
        put("checks.parquet", checks_frame(&results.checks))?;
    }
    Ok(StudyTables {
        frames,
        quantities: quantities(study),
        summary: results.summary,
        checks: results.checks,
    })
}

/// The study's quantities: per-time metrics and per-run columns with units and roles.
pub fn quantities(study: &Study) -> Quantities {
    let view = study.view();
    Quantities {
        per_run: per_run_ids(&view),
        metrics: view.metrics,
    }
}

/// The study's config hash ([`manifest::config_hash`] of its resolved config).
pub fn config_hash(study: &Study) -> String {
    manifest::config_hash(&serde_json::to_value(study).expect("study serialises"))
}

/// Key-value metadata every Parquet file of a study carries: what it is and where from.
pub fn provenance(study: &Study, quantities: &Quantities) -> Vec<(String, String)> {
    vec![
        ("gyromc:study".to_string(), study.name.clone()),
        ("gyromc:config_hash".to_string(), config_hash(study)),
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
    ]
}

/// Writes frames as Parquet files into `dir` (atomically each), with `metadata` plus the
/// columns' units; removes a stale `checks.parquet` when there is none. Returns what the
/// manifest lists.
pub fn write_frames(
    dir: &Path,
    frames: &mut [(String, DataFrame)],
    metadata: &[(String, String)],
    quantities: &Quantities,
) -> Result<BTreeMap<String, TableInfo>, OutputError> {
    use rayon::prelude::*;
    // Claimed before they are created: a run killed while writing leaves only names its
    // directory's marker lists.
    owned::claim(
        dir,
        frames
            .iter()
            .map(|(n, _)| n.as_str())
            .chain(["manifest.json"]),
    )?;
    // The tables are independent files (each written under a temporary name, then renamed):
    // encoded and compressed on the thread pool rather than one after another.
    let written: Vec<(String, TableInfo)> = frames
        .par_iter_mut()
        .map(|(name, df)| {
            let path = dir.join(name.as_str());
            let info = tables::table_info(df, quantities);
            let mut kv = metadata.to_vec();
            kv.push(column_units_entry(&info));
            write::write_parquet(&path, df, kv)?;
            Ok((name.clone(), info))
        })
        .collect::<Result<_, OutputError>>()?;
    let tables: BTreeMap<String, TableInfo> = written.into_iter().collect();
    if !frames.iter().any(|(n, _)| n == "checks.parquet") {
        // A stale table from an earlier run of a study that had checks would mislead.
        let _ = safe::remove_name(&dir.join("checks.parquet"));
    }
    Ok(tables)
}

/// The per-run table's file name.
pub const RUNS_FILE: &str = "runs.parquet";

/// Writes `runs.parquet` ([`tables::runs_frame`]) into `dir`, [`crate::study::RUNS_BATCH_ROWS`] rows at a
/// time, with the provenance and column units every table carries; returns what the manifest
/// lists for it.
pub fn write_runs_table(
    dir: &Path,
    study: &Study,
    data: &StudyData,
    metadata: &[(String, String)],
    quantities: &Quantities,
) -> Result<TableInfo, OutputError> {
    let path = dir.join(RUNS_FILE);
    let polars = |source| OutputError::Polars {
        path: path.clone(),
        source,
    };
    owned::claim(dir, [RUNS_FILE])?;
    // The columns and their types do not depend on the rows: an empty batch has the schema.
    let empty = tables::runs_frame_of(study, data, 0..0).map_err(polars)?;
    let mut info = tables::table_info(&empty, quantities);
    info.rows = data.rows.len();
    let mut kv = metadata.to_vec();
    kv.push(column_units_entry(&info));
    write::write_parquet_batched(
        &path,
        empty.schema(),
        data.rows.len(),
        crate::study::RUNS_BATCH_ROWS,
        kv,
        |rows| tables::runs_frame_of(study, data, rows),
    )?;
    Ok(info)
}

/// The `gyromc:column_units` key-value entry of a table: its columns' unit symbols.
fn column_units_entry(info: &TableInfo) -> (String, String) {
    let units: BTreeMap<&str, &str> = info
        .columns
        .iter()
        .filter_map(|c| c.unit.as_deref().map(|u| (c.name.as_str(), u)))
        .collect();
    (
        "gyromc:column_units".to_string(),
        serde_json::to_string(&units).expect("units serialise"),
    )
}

/// How a finished study was computed: threads, computing time, and the time taken to read
/// its chunk files back (0 for runs held in memory); writing excluded.
#[derive(Debug, Clone, Copy)]
pub struct Computation {
    pub threads: usize,
    pub wall_s: f64,
    pub read_s: f64,
}

impl Computation {
    pub fn of(run: &StudyRun) -> Computation {
        Computation {
            threads: run.threads,
            wall_s: run.wall_s,
            read_s: 0.0,
        }
    }
}

/// The manifest of a finished study (tables as written); `failures` are its failed runs'.
pub fn manifest(
    study: &Study,
    failures: &[&RunFailure],
    computed: Computation,
    quantities: Quantities,
    tables: BTreeMap<String, TableInfo>,
) -> Manifest {
    let created_unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    Manifest {
        tool: "gyromc".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: GIT_COMMIT.map(String::from),
        config_file: study.source.display().to_string(),
        study: study.name.clone(),
        seed: study.seed,
        runs: study.runs,
        runs_failed: failures.len(),
        failures_by_kind: failures_by_kind(failures.iter().copied())
            .into_iter()
            .map(|(k, n)| (k.name().to_string(), n))
            .collect(),
        threads: computed.threads,
        wall_time_s: computed.wall_s + computed.read_s,
        phases_s: None,
        created_unix_s,
        resolved_config: serde_json::to_value(study).expect("study serialises"),
        inputs_as_written: study.inputs_as_written(),
        config_hash: Some(config_hash(study)),
        quantities,
        tables,
        sweep: None,
        numerical_error: None,
    }
}

/// Writes every table of a finished study into `dir`, the manifest last. Each Parquet file
/// carries its provenance (study, seed, gyromc version) and its columns' units as key-value
/// metadata, so a table copied out of its directory still says what it is. `series`, when
/// the study writes per-run series, is completed after the tables, before the manifest.
pub fn write_study(
    dir: &Path,
    study: &Study,
    data: &StudyData,
    computed: Computation,
    series: Option<series::SeriesWriter>,
) -> Result<Written, OutputError> {
    let started = std::time::Instant::now();
    write::clear_for_tables(dir)?;
    let StudyTables {
        mut frames,
        quantities,
        summary,
        checks,
    } = study_tables(study, data, dir)?;
    let statistics_s = started.elapsed().as_secs_f64();
    let metadata = provenance(study, &quantities);
    let mut tables = write_frames(dir, &mut frames, &metadata, &quantities)?;
    tables.insert(
        RUNS_FILE.to_string(),
        write_runs_table(dir, study, data, &metadata, &quantities)?,
    );
    if let Some(w) = series {
        tables.insert(series::SERIES_FILE.to_string(), w.finish(&quantities)?);
    }
    let failures: Vec<&RunFailure> = data.failures().map(|(_, f)| f).collect();
    let mut manifest = manifest(study, &failures, computed, quantities, tables);
    // The whole run: computing, reading back, statistics and writing (the manifest's own
    // write, a few ms, is the one thing left out).
    let phases = manifest::Phases {
        simulate_s: computed.wall_s,
        read_chunks_s: computed.read_s,
        statistics_s,
        write_s: started.elapsed().as_secs_f64() - statistics_s,
    };
    manifest.wall_time_s =
        phases.simulate_s + phases.read_chunks_s + phases.statistics_s + phases.write_s;
    manifest.phases_s = Some(phases);
    let json = serde_json::to_value(&manifest).expect("manifest serialises");
    write::write_json(&dir.join("manifest.json"), &json)?;
    Ok(Written {
        manifest,
        summary,
        checks,
    })
}

/// [`write_study`] of runs held in memory ([`runner::run_study`](crate::runner::run_study)).
pub fn write_records(dir: &Path, study: &Study, run: &StudyRun) -> Result<Written, OutputError> {
    let data = StudyData::from_records(&study.view(), &run.records);
    write_study(dir, study, &data, Computation::of(run), None)
}
