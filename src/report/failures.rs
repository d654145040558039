//! The report's failures section: how many runs failed, by kind (the manifest's
//! `failures_by_kind`), the first reasons of each kind (`runs.parquet`'s `error`), and what
//! usually avoids them.

use super::doc::Block;
use super::load::{f64s, strs, Results};
use crate::record::FailureKind;

/// Reasons quoted per kind.
pub const REASONS_PER_KIND: usize = 3;

pub fn failures_section(r: &Results, blocks: &mut Vec<Block>) {
    let failed = r.manifest["runs_failed"].as_u64().unwrap_or(0);
    let runs = r.manifest["runs"].as_u64().unwrap_or(0);
    if failed == 0 {
        return;
    }
    blocks.push(Block::Heading(2, "Failed runs".into()));
    blocks.push(Block::Paragraph(format!(
        "{failed} of {runs} runs failed; their rows in `runs.parquet` have `status = \"failed\"`, the reason in `error` and its kind in `error_kind`, and every statistic of this report is over the {} runs that succeeded. A failure that depends on the drawn values (an impossible draw, a toppled element) removes runs selectively: the statistics then describe the compasses that work, not all that are built.",
        runs.saturating_sub(failed)
    )));
    let by_kind = r.manifest["failures_by_kind"].as_object();
    let kinds = strs(&r.runs, "error_kind");
    let errors = strs(&r.runs, "error");
    let run_ids = f64s(&r.runs, "run");
    let mut rows = Vec::new();
    for kind in FailureKind::ALL {
        let n = by_kind
            .and_then(|m| m.get(kind.name()))
            .and_then(|v| v.as_u64())
            .unwrap_or(0);
        if n == 0 {
            continue;
        }
        let reasons: Vec<String> = kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| k.as_str() == kind.name())
            .take(REASONS_PER_KIND)
            .map(|(i, _)| match run_ids[i] {
                Some(run) => format!("run {run}: {}", errors[i]),
                None => errors[i].clone(),
            })
            .collect();
        rows.push(vec![
            format!("`{}`", kind.name()),
            n.to_string(),
            reasons.join("; "),
            kind.remedy().to_string(),
        ]);
    }
    blocks.push(Block::Table {
        header: ["kind", "runs", "first reasons", "how to avoid it"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        rows,
    });
}
