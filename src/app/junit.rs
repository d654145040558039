//! `--junit FILE`: what a run judges, as a JUnit XML report that CI dashboards (GitHub
//! Actions, GitLab CI, Jenkins) display. One `<testsuite>` per study, or per cell of a sweep;
//! in it one `<testcase>` per judged item:
//!
//! - `runs`: the failed runs within `study.max_failed_fraction` (a `<failure>` when beyond it:
//!   exit 1);
//! - one per `[[check]]`: a `<failure>` when it fails its gate (exit 3), its message the value,
//!   the limit and the 95 % interval;
//! - one per pass flag (a compliance criterion, a `[[specification]]`, `pass_all`): its pass
//!   probability with the Clopper–Pearson interval in `<system-out>`. A pass probability has
//!   no limit of its own, so it never fails: a `[[check]]` with `statistic =
//!   "pass_probability"` makes it a gate;
//! - for a sweep with `[sweep.specification]`: one per cell, whether the cell meets it (in
//!   `<system-out>`; a cell that does not is the sweep's answer, not a failure).
//!
//! So the report fails exactly where the exit code does. The file is written atomically.

use crate::analysis::checks::CheckResult;
use crate::analysis::SummaryRow;
use crate::output;
use crate::study::Study;
use crate::sweep::Sweep;
use std::fmt::Write as _;
use std::path::Path;

/// One `<testcase>`.
#[derive(Debug, Clone, PartialEq)]
pub struct TestCase {
    /// `classname`: the study and the kind of item (`smoke_checks.check`).
    pub class: String,
    pub name: String,
    /// `<failure message=…>` and its text, when the item fails.
    pub failure: Option<(String, String)>,
    /// `<system-out>`: what was measured.
    pub output: Option<String>,
}

/// One `<testsuite>`: a study, or one cell of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct TestSuite {
    pub name: String,
    pub cases: Vec<TestCase>,
    /// `<properties>`: config, seed, runs, cell coordinates.
    pub properties: Vec<(String, String)>,
    pub time_s: f64,
}

impl TestSuite {
    fn failures(&self) -> usize {
        self.cases.iter().filter(|c| c.failure.is_some()).count()
    }
}

/// The suite of a finished study (or of one sweep cell, `cell` its label).
pub fn study_suite(
    study: &Study,
    cell: Option<&str>,
    failed_runs: usize,
    checks: &[CheckResult],
    summary: &[SummaryRow],
    time_s: f64,
) -> TestSuite {
    let name = match cell {
        Some(c) => format!("{} {c}", study.name),
        None => study.name.clone(),
    };
    let class = |kind: &str| format!("{}.{kind}", study.name);
    let allowed = (study.max_failed_fraction * study.runs as f64).floor() as usize;
    let mut cases = vec![runs_case(
        &study.name,
        failed_runs,
        study.runs,
        &format!(
            "study.max_failed_fraction = {} allows {allowed}",
            study.max_failed_fraction
        ),
        failed_runs > allowed,
    )];
    for r in checks {
        let line = r.line();
        let e = &r.estimate;
        let failure = (!r.gate_passed()).then(|| {
            let why = if r.passed {
                "passed, but not conclusively, and the check is strict"
            } else {
                "violated"
            };
            (
                format!(
                    "{}: value {} {} limit {}; 95 % CI {} … {}; n = {}: {why}",
                    r.check.label(),
                    number(e.value),
                    if r.passed { "within" } else { "beyond" },
                    format_args!("{} {}", r.check.limit.symbol(), r.check.limit.value()),
                    number(e.lo),
                    number(e.hi),
                    e.n
                ),
                line.clone(),
            )
        });
        cases.push(TestCase {
            class: class("check"),
            name: r.check.label(),
            failure,
            output: Some(line),
        });
    }
    for r in summary.iter().filter(|r| r.statistic == "pass_probability") {
        let e = &r.estimate;
        let what = study
            .specifications
            .iter()
            .find(|s| s.column() == r.quantity)
            .map(|s| format!("; per run {}", s.limit.describe(&s.quantity)))
            .unwrap_or_default();
        cases.push(TestCase {
            class: class("pass_probability"),
            name: r.quantity.clone(),
            failure: None,
            output: Some(format!(
                "pass probability {} (95 % CI {} … {}, {} of {} runs){what}",
                number(e.value),
                number(e.lo),
                number(e.hi),
                (e.value * e.n as f64).round() as usize,
                e.n
            )),
        });
    }
    let properties = properties(study, cell);
    TestSuite {
        name,
        cases,
        properties,
        time_s,
    }
}

/// The case of a study's failed runs against its allowance (`fails`: beyond it).
pub fn runs_case(
    study: &str,
    failed: usize,
    runs: usize,
    allowance: &str,
    fails: bool,
) -> TestCase {
    let line = format!("{failed} of {runs} runs failed; {allowance}");
    TestCase {
        class: format!("{study}.runs"),
        name: "failed runs within study.max_failed_fraction".into(),
        failure: fails.then(|| (line.clone(), line.clone())),
        output: Some(line),
    }
}

/// A suite's properties: the study's config, system, runs and seed, and the cell.
pub fn properties(study: &Study, cell: Option<&str>) -> Vec<(String, String)> {
    let mut p = vec![
        ("config".to_string(), study.source.display().to_string()),
        ("system".to_string(), study.system.name().to_string()),
        ("runs".to_string(), study.runs.to_string()),
        ("seed".to_string(), study.seed.to_string()),
    ];
    if let Some(c) = cell {
        p.push(("cell".into(), c.to_string()));
    }
    p
}

/// A sweep cell's `pass_all` probability (all of a compliance scenario's criteria) as a case.
pub fn pass_all_case(study: &Study, pass_all: Option<[f64; 3]>) -> Option<TestCase> {
    let [p, lo, hi] = pass_all?;
    Some(TestCase {
        class: format!("{}.pass_probability", study.name),
        name: "pass_all".into(),
        failure: None,
        output: Some(format!(
            "pass probability {} (95 % CI {} … {}, {} runs)",
            number(p),
            number(lo),
            number(hi),
            study.runs
        )),
    })
}

/// The sweep's specification verdict of one cell as a case (None without a specification).
pub fn specification_case(
    d: &Sweep,
    verdict: Option<&crate::sweep::allocation::CellVerdict>,
) -> Option<TestCase> {
    let (spec, v) = (d.joint()?, verdict?);
    let meets = v.lo >= spec.required_probability;
    Some(TestCase {
        class: format!("{}.sweep_specification", d.studies[0].name),
        name: format!(
            "{} with P ≥ {}",
            d.describe_specifications(),
            spec.required_probability
        ),
        failure: None,
        output: Some(format!(
            "P = {} (95 % CI {} … {}, {} of {} runs): {}",
            number(v.probability),
            number(v.lo),
            number(v.hi),
            v.passed,
            v.runs,
            if meets {
                "meets (95 % lower bound at or above the required probability)"
            } else {
                "does not meet"
            }
        )),
    })
}

/// A number as the report prints it; ±∞ and NaN spelled out.
fn number(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else if x.is_nan() {
        "NaN".into()
    } else if x > 0.0 {
        "+inf".into()
    } else {
        "-inf".into()
    }
}

/// The JUnit XML document of `suites` (`name` on `<testsuites>`).
pub fn render(name: &str, suites: &[TestSuite]) -> String {
    let tests: usize = suites.iter().map(|s| s.cases.len()).sum();
    let failures: usize = suites.iter().map(|s| s.failures()).sum();
    let time: f64 = suites.iter().map(|s| s.time_s).sum();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"{}\" tests=\"{tests}\" failures=\"{failures}\" errors=\"0\" time=\"{time:.3}\">",
        escape(name)
    );
    for s in suites {
        let _ = writeln!(
            x,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"0\" skipped=\"0\" time=\"{:.3}\">",
            escape(&s.name),
            s.cases.len(),
            s.failures(),
            s.time_s
        );
        x.push_str("    <properties>\n");
        for (k, v) in &s.properties {
            let _ = writeln!(
                x,
                "      <property name=\"{}\" value=\"{}\"/>",
                escape(k),
                escape(v)
            );
        }
        x.push_str("    </properties>\n");
        for c in &s.cases {
            let _ = write!(
                x,
                "    <testcase classname=\"{}\" name=\"{}\" time=\"0\"",
                escape(&c.class),
                escape(&c.name)
            );
            if c.failure.is_none() && c.output.is_none() {
                x.push_str("/>\n");
                continue;
            }
            x.push_str(">\n");
            if let Some((message, text)) = &c.failure {
                let _ = writeln!(
                    x,
                    "      <failure message=\"{}\" type=\"{}\">{}</failure>",
                    escape(message),
                    escape(&c.class),
                    escape(text)
                );
            }
            if let Some(out) = &c.output {
                let _ = writeln!(x, "      <system-out>{}</system-out>", escape(out));
            }
            x.push_str("    </testcase>\n");
        }
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

/// Text as XML character data or an attribute value: the five markup characters as entities,
/// line breaks and tabs as character references (kept inside attributes), and the control
/// characters XML 1.0 cannot hold at all replaced by U+FFFD.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            '\n' => s.push_str("&#10;"),
            '\r' => s.push_str("&#13;"),
            '\t' => s.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => s.push('\u{FFFD}'),
            c => s.push(c),
        }
    }
    s
}

/// Writes the report atomically (a temporary name renamed): a reader never sees half a file.
pub fn write(path: &Path, name: &str, suites: &[TestSuite]) -> Result<(), output::OutputError> {
    output::write::write_text(path, &render(name, suites))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_turns_markup_and_controls_into_entities() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>\n\u{1}"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;&#10;\u{FFFD}"
        );
    }

    #[test]
    fn render_counts_failures_per_suite_and_in_all() {
        let case = |fail: bool| TestCase {
            class: "s.check".into(),
            name: "c <1>".into(),
            failure: fail.then(|| ("m & n".into(), "t".into())),
            output: None,
        };
        let suite = TestSuite {
            name: "s".into(),
            cases: vec![case(true), case(false)],
            properties: vec![("seed".into(), "1".into())],
            time_s: 0.5,
        };
        let x = render("all", &[suite.clone(), suite]);
        assert!(x.contains("<testsuites name=\"all\" tests=\"4\" failures=\"2\""));
        assert!(x.contains("<testsuite name=\"s\" tests=\"2\" failures=\"1\""));
        assert!(x.contains("<failure message=\"m &amp; n\" type=\"s.check\">t</failure>"));
        assert!(x.contains("name=\"c &lt;1&gt;\" time=\"0\"/>"));
    }
}
