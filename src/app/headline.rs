//! What a finished run prints: the headline statistics of its per-run quantities, each pass
//! probability with its interval, each specification and check — for a study, and per cell
//! for a sweep (with its specification and allocation).

use super::console::ConsoleText;
use crate::analysis::{RunRow, StudyData, SummaryRow};
use crate::output::{Computation, Written};
use crate::record::failures_by_kind;
use crate::stats::SampleStats;
use crate::study::Study;
use crate::sweep::{Sweep, SweepWritten};
use std::path::Path;

/// A finished study's lines: runs and failures by kind, headline statistics, specifications,
/// pass probabilities and checks on stdout; the first failed runs' reasons on stderr.
pub fn study_lines(
    study: &Study,
    out: &Path,
    data: &StudyData,
    computed: Computation,
    written: &Written,
    con: &mut ConsoleText,
) {
    let by_kind: Vec<String> = failures_by_kind(data.failures().map(|(_, f)| f))
        .iter()
        .map(|(k, n)| format!("{n} {}", k.name()))
        .collect();
    let kinds = if by_kind.is_empty() {
        String::new()
    } else {
        format!(": {}", by_kind.join(", "))
    };
    con.out(format!(
        "{}: {} runs ({} failed{kinds}) in {:.1} s on {} threads -> {}",
        study.name,
        study.runs,
        data.failed(),
        computed.wall_s,
        computed.threads,
        out.display()
    ));
    for line in headline(study, &data.rows) {
        con.out(line);
    }
    for line in specification_lines(study) {
        con.out(line);
    }
    for line in pass_probabilities(&written.summary) {
        con.out(line);
    }
    if !written.checks.is_empty() {
        con.out("checks:");
    }
    for r in &written.checks {
        con.out(format!("  {}", r.line()));
    }
    for (run, e) in data.failures().take(5) {
        con.err(format!("  run {run} failed ({}): {e}", e.kind.name()));
    }
}

/// A finished sweep's lines: cells and failures, each cell's verdict (its specification's, or
/// without one its `pass_all`), the allocation, and any check that fails its gate.
pub fn sweep_lines(
    d: &Sweep,
    out: &Path,
    runs: &[(StudyData, Computation)],
    written: &SweepWritten,
    con: &mut ConsoleText,
) {
    let base = &d.studies[0];
    con.out(format!(
        "{}: {} cells × {} runs ({} failed) in {:.1} s on {} threads -> {}",
        base.name,
        d.cells.len(),
        base.runs,
        written.failed,
        runs.iter().map(|(_, c)| c.wall_s).sum::<f64>(),
        runs.first().map_or(0, |(_, c)| c.threads),
        out.display()
    ));
    if d.specifications.is_empty() {
        // Without a specification: each cell's overall verdict (a compliance scenario's
        // pass probability per design).
        for (c, v) in d.cells.iter().zip(&written.pass_all) {
            if let Some([p_all, lo, hi]) = v {
                con.out(format!(
                    "    cell {} ({}): pass_all P = {p_all:.4} (95 % CI {lo:.4} … {hi:.4})",
                    c.cell,
                    d.describe_cell(c)
                ));
            }
        }
    }
    if let Some(spec) = d.joint() {
        for line in sweep_specification_lines(d) {
            con.out(line);
        }
        for ((c, v), each) in d.cells.iter().zip(&written.verdicts).zip(&written.each) {
            if let Some(v) = v {
                let each: Vec<String> = d
                    .specifications
                    .iter()
                    .zip(each)
                    .map(|(s, e)| format!("{} {:.4}", s.name, e.probability))
                    .collect();
                con.out(format!(
                    "    cell {} ({}): P = {:.4} (95 % CI {:.4} … {:.4}){}{}",
                    c.cell,
                    d.describe_cell(c),
                    v.probability,
                    v.lo,
                    v.hi,
                    match each.is_empty() {
                        true => String::new(),
                        false => format!("; each: {}", each.join(", ")),
                    },
                    if v.lo >= spec.required_probability {
                        "  meets"
                    } else {
                        ""
                    }
                ));
            }
        }
        con.out("  allocation:");
        for a in &written.allocation {
            let on = if a.fixed.is_empty() {
                String::new()
            } else {
                format!(" at {}", a.fixed)
            };
            con.out(format!(
                "    {}{on}: {} — {}",
                a.variable, a.status, a.explanation
            ));
        }
        if let (Some(res), false) = (spec.resolution, written.refined.is_empty()) {
            let runs: usize = written
                .refined
                .iter()
                .map(|r| r.refinement.runs_search + r.refinement.runs_confirmation)
                .sum();
            con.out(format!(
                "  refined allocation (resolution {res}; {runs} runs beyond the grid's {}):",
                d.total_runs()
            ));
            for r in &written.refined {
                con.out(refined_line(r, spec.required_probability, res));
            }
        }
        if !written.frontier.is_empty() {
            con.out(format!(
                "  feasible frontier (the largest combinations meeting it; {}):",
                crate::sweep::FRONTIER_TABLE
            ));
            for p in &written.frontier {
                let at: Vec<String> = d
                    .sweep
                    .variables
                    .iter()
                    .zip(&p.values)
                    .filter(|(v, _)| !v.is_categorical())
                    .map(|(v, x)| format!("{} = {}", v.path, v.label(*x)))
                    .collect();
                let group = match p.group.is_empty() {
                    true => String::new(),
                    false => format!("{}: ", p.group),
                };
                let cost = match p.cost.is_finite() {
                    true => format!(", cost {}", p.cost),
                    false => String::new(),
                };
                con.out(format!(
                    "    {group}{} ({}, lower bound {:.4}{cost}){}",
                    at.join(", "),
                    p.source,
                    p.lower,
                    if p.cheapest { "  cheapest" } else { "" }
                ));
            }
        }
    }
    let failing: Vec<String> =
        d.cells
            .iter()
            .zip(&written.checks)
            .flat_map(|(c, checks)| {
                checks.iter().filter(|r| !r.gate_passed()).map(move |r| {
                    format!("    cell {} ({}): {}", c.cell, d.describe_cell(c), r.line())
                })
            })
            .collect();
    if !failing.is_empty() {
        con.out("  checks failing their gate:");
        failing.into_iter().for_each(|l| con.out(l));
    }
}

/// What a sweep's specifications ask (`run` and `check` print the same): the quantity and
/// limit of one, or each of several judged together, and the pass probability required of
/// the 95 % lower bound. Nothing without a specification.
pub fn sweep_specification_lines(d: &Sweep) -> Vec<String> {
    let Some(spec) = d.joint() else {
        return Vec::new();
    };
    let required = format!(
        "required: the pass probability's 95 % lower bound ≥ {}",
        spec.required_probability
    );
    match &d.specifications[..] {
        [one] => vec![format!(
            "  specification: {} {}; {required}",
            one.quantity, one.limit
        )],
        several => std::iter::once(format!(
            "  {} specifications, judged together (every one passes in a run); {required}",
            several.len()
        ))
        .chain(
            several
                .iter()
                .map(|s| format!("    {}: {} {}", s.name, s.quantity, s.limit)),
        )
        .collect(),
    }
}

/// One line per `[[specification]]`: its name, what a run must meet and its column.
fn specification_lines(s: &Study) -> Vec<String> {
    s.specifications
        .iter()
        .map(|sp| {
            format!(
                "  specification {}: per run {} (column {})",
                sp.name,
                sp.limit.describe(&sp.quantity),
                sp.column()
            )
        })
        .collect()
}

/// Headline numbers of the per-run summaries: what a user looks at first. Pass verdicts
/// (`Role::PassFlag`) are left to [`pass_probabilities`]: a percentile of 1/0 says nothing.
pub fn headline(study: &Study, rows: &[RunRow]) -> Vec<String> {
    study
        .system
        .summaries()
        .iter()
        .enumerate()
        .filter(|(_, id)| !id.is_pass_flag())
        .map(|(j, id)| {
            // The system's summaries come first among a row's per-run quantities.
            let mut v: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.outcome.as_ref().ok().map(|s| s[j]))
                .filter(|v| v.is_finite())
                .collect();
            let s = SampleStats::of(&mut v);
            format!(
                "  {}: mean {:.4}  p50 {:.4}  p95 {:.4}  max {:.4}",
                id.name, s.mean, s.p50, s.p95, s.max
            )
        })
        .collect()
}

/// Pass probability of every `pass_*` column with its 95 % Clopper–Pearson interval.
pub fn pass_probabilities(summary: &[SummaryRow]) -> Vec<String> {
    summary
        .iter()
        .filter(|r| r.statistic == "pass_probability")
        .map(|r| {
            let e = &r.estimate;
            format!(
                "  {}: pass probability {:.4} (95 % CI {:.4} … {:.4}, {} of {} runs)",
                r.quantity,
                e.value,
                e.lo,
                e.hi,
                (e.value * e.n as f64).round() as usize,
                e.n
            )
        })
        .collect()
}

/// One line's refined allocation as the console prints it: the status, the bracket and the
/// statement, with the runs spent. A line whose grid levels all reach the confirmation
/// threshold, or none does, has nothing between its levels to bracket: it says so and why,
/// instead of printing an empty bracket.
pub fn refined_line(r: &crate::sweep::refine_runs::LineResult, required: f64, res: f64) -> String {
    let on = if r.fixed.is_empty() {
        String::new()
    } else {
        format!(" at {}", r.fixed)
    };
    let x = &r.refinement;
    let statement = crate::sweep::refine::statement(x, required, res);
    match crate::sweep::refine::no_bracket_reason(x.status) {
        Some(why) => format!(
            "    {}{on}: {} — no bracket ({why}): {statement}; no runs beyond the grid's",
            r.variable, x.status
        ),
        None => format!(
            "    {}{on}: {} [{} … {}] — {statement} (search {} runs, confirmation {})",
            r.variable, x.status, x.bracket[0], x.bracket[1], x.runs_search, x.runs_confirmation
        ),
    }
}
