//! Reports and comparisons of results directories: `gyromc report` (Markdown, HTML, plots,
//! CSV) and `gyromc compare`. They read what `output` wrote, never the engine's records.
pub mod compare;
pub mod compare_proportions;
pub mod compare_times;
pub mod compliance;
pub mod content;
pub mod doc;
pub mod failures;
pub mod figures;
pub mod load;
pub mod options;
pub mod plots;
pub mod ranking;
pub mod simulated;
pub mod sweep;

pub use load::{ReportError, Results};
pub use options::ReportOptions;
use std::path::{Path, PathBuf};

/// Writes `report.md`, `report.html`, `plots/*.{png,svg}` and (with `csv`) every table as
/// CSV into the results directory `dir`; returns the files written.
pub fn write_report(
    dir: &Path,
    opts: &ReportOptions,
    csv: bool,
) -> Result<Vec<PathBuf>, ReportError> {
    let results = Results::load(dir)?;
    // Every name claimed in the directory's marker before it is written, so that a later run
    // removes these files and only these; `plots/` must be gyromc's own folder, not a link.
    let csv_names: Vec<String> = results
        .tables()
        .iter()
        .map(|(name, _)| name.replace(".parquet", ".csv"))
        .collect();
    let mut claims = vec!["report.md", "report.html", "plots"];
    if csv {
        claims.extend(csv_names.iter().map(String::as_str));
    }
    crate::output::owned::claim(dir, claims)?;
    let plots_dir = dir.join("plots");
    crate::output::safe::real_dir(&plots_dir).map_err(|e| ReportError::Bad {
        path: plots_dir.clone(),
        message: e.to_string(),
    })?;
    let blocks =
        content::build(&results, opts, &plots_dir).map_err(|message| ReportError::Bad {
            path: plots_dir.clone(),
            message,
        })?;
    let mut written = Vec::new();
    for b in &blocks {
        if let doc::Block::Figure { png, svg, .. } = b {
            written.push(dir.join(png));
            written.push(dir.join(svg));
        }
    }
    let figures: Vec<String> = written
        .iter()
        .filter_map(|p| p.strip_prefix(dir).ok())
        .map(|p| p.to_string_lossy().replace('\\', "/"))
        .collect();
    crate::output::owned::claim_written(dir, figures.iter().map(String::as_str))?;
    let title = format!(
        "gyromc report: {}",
        results.manifest["study"].as_str().unwrap_or("")
    );
    let md = dir.join("report.md");
    crate::output::write::write_text(&md, &doc::to_markdown(&blocks))?;
    let html = dir.join("report.html");
    crate::output::write::write_text(&html, &doc::to_html(&title, &blocks, dir))?;
    written.push(md);
    written.push(html);
    if csv {
        for (name, df) in results.tables() {
            let path = dir.join(name.replace(".parquet", ".csv"));
            crate::output::write::write_text(&path, &crate::output::csv::to_csv(df))?;
            written.push(path);
        }
    }
    Ok(written)
}
