//! Study-level `[[specification]]`s: each gives a Boolean `pass_<name>` column that is true
//! exactly when the run's quantity meets the limit, its pass probability with the
//! Clopper–Pearson interval in `summary.parquet`, the run's printout and the report; bad
//! entries are refused naming the file, the key and what was expected.

use crate::common::{gyromc, read_parquet, run_quiet, tmp};
use gyromc::stats::binomial::clopper_pearson;
use gyromc::study::{parse_study, Overrides};
use polars::prelude::*;
use std::path::Path;

fn smoke_with(extra: &str) -> String {
    let text = std::fs::read_to_string("configs/smoke.toml").unwrap();
    format!("{text}\n{extra}")
}

// Limits near the smoke study's medians (max |error| ≈ 6.6°, |final error| ≈ 0.05°), so that
// each splits the runs.
const DYNAMIC: &str = r#"
[[specification]]
name = "heading_within_6_6"
quantity = "heading_error_max_abs_deg"
below = 6.6

[[specification]]
name = "final_within_0_05"
quantity = "heading_error_final_deg"
abs_below = 0.05
"#;

fn bools(df: &DataFrame, name: &str) -> Vec<Option<bool>> {
    let ca = df
        .column(name)
        .unwrap_or_else(|_| panic!("no column {name}"))
        .bool()
        .unwrap_or_else(|_| panic!("{name} is not Boolean"))
        .clone();
    (0..ca.len()).map(|i| ca.get(i)).collect()
}

fn f64s(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    let ca = df.column(name).unwrap().f64().unwrap().clone();
    (0..ca.len()).map(|i| ca.get(i)).collect()
}

#[test]
fn pass_column_is_true_exactly_when_the_quantity_meets_its_limit_and_its_probability_is_clopper_pearson(
) {
    // Oracle: the inequality applied by hand to runs.parquet's quantity column, and
    // stats::binomial::clopper_pearson of the count.
    let dir = tmp("specifications_run");
    let config = dir.join("spec.toml");
    std::fs::write(&config, smoke_with(DYNAMIC)).unwrap();
    let out = dir.join("out");
    let o = run_quiet(&config, 40, &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let runs = read_parquet(&out.join("runs.parquet"));
    let summary = read_parquet(&out.join("summary.parquet"));
    for (column, quantity, passes) in [
        (
            "pass_heading_within_6_6",
            "heading_error_max_abs_deg",
            (|v: f64| v <= 6.6) as fn(f64) -> bool,
        ),
        (
            "pass_final_within_0_05",
            "heading_error_final_deg",
            (|v: f64| v.abs() <= 0.05) as fn(f64) -> bool,
        ),
    ] {
        let flags = bools(&runs, column);
        let values = f64s(&runs, quantity);
        let mut k = 0u64;
        for (f, v) in flags.iter().zip(&values) {
            let v = v.expect("no run fails in the smoke study");
            assert_eq!(*f, Some(passes(v)), "{column}: {quantity} = {v}");
            k += u64::from(passes(v));
        }
        assert!(
            0 < k && k < 40,
            "{column}: {k} of 40 pass; the limit should split the runs"
        );
        let q = summary.column("quantity").unwrap().str().unwrap().clone();
        let s = summary.column("statistic").unwrap().str().unwrap().clone();
        let i = (0..summary.height())
            .find(|&i| q.get(i) == Some(column) && s.get(i) == Some("pass_probability"))
            .unwrap_or_else(|| panic!("no pass_probability of {column}"));
        let (lo, hi) = clopper_pearson(k, 40, 0.95);
        let get = |c: &str| summary.column(c).unwrap().f64().unwrap().get(i).unwrap();
        assert!((get("value") - k as f64 / 40.0).abs() < 1e-12);
        assert!((get("lo") - lo).abs() < 1e-12 && (get("hi") - hi).abs() < 1e-12);
        assert!(
            stdout.lines().any(|l| l
                .trim_start()
                .starts_with(&format!("{column}: pass probability"))),
            "{stdout}"
        );
    }
    assert!(
        stdout
            .contains("specification heading_within_6_6: per run heading_error_max_abs_deg ≤ 6.6"),
        "{stdout}"
    );
    let o = gyromc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("`pass_heading_within_6_6`")
            && md.contains("|`heading_error_final_deg`| ≤ 0.05"),
        "{md}"
    );
}

/// (what the specification says, key the error must name, words the reason must contain)
const REFUSED: &[(&str, &str, &str)] = &[
    (
        "name = \"a\"\nquantity = \"heading_error_max_abs_dg\"\nbelow = 1.0",
        "specification[0].quantity",
        "did you mean \"heading_error_max_abs_deg\"? expected a per-run quantity of this study",
    ),
    (
        "name = \"a\"\nquantity = \"heading_error_max_abs_deg\"",
        "specification[0].below",
        "missing; expected a limit `below = x`, `above = x` or `abs_below = x`",
    ),
    (
        "name = \"a\"\nquantity = \"heading_error_max_abs_deg\"\nbelow = 1.0\nabove = 0.0",
        "specification[0]",
        "give one of `below`, `above`, `abs_below`, not several",
    ),
    (
        "name = \"Heading OK\"\nquantity = \"heading_error_max_abs_deg\"\nbelow = 1.0",
        "specification[0].name",
        "expected up to 64 lower-case letters, digits and _",
    ),
    (
        "quantity = \"heading_error_max_abs_deg\"\nbelow = 1.0",
        "specification[0].name",
        "missing",
    ),
    (
        "name = \"a\"\nquantity = \"heading_error_max_abs_deg\"\nbelow = 1.0\nlimit = 2.0",
        "specification[0].limit",
        "unknown key",
    ),
];

#[test]
fn bad_specifications_name_file_key_and_expected_value() {
    for (body, key, reason) in REFUSED {
        let text = smoke_with(&format!("[[specification]]\n{body}\n"));
        let e = parse_study(&text, Path::new("configs/x.toml"), &Overrides::default())
            .expect_err(body)
            .to_string();
        assert!(
            e.starts_with("configs/x.toml:")
                && e.contains(&format!("`{key}"))
                && e.contains(reason),
            "{body}\n→ {e}"
        );
    }
    // Two specifications of one name, and a name whose column exists already.
    let twice =
        "[[specification]]\nname = \"a\"\nquantity = \"heading_error_final_deg\"\nbelow = 1.0\n";
    let e = parse_study(
        &smoke_with(&format!("{twice}{twice}")),
        Path::new("x.toml"),
        &Overrides::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`specification[1].name`") && e.contains("specification[0] is also \"a\""),
        "{e}"
    );
}

#[test]
fn a_specification_on_a_pass_flag_or_clashing_with_a_column_is_refused() {
    let a424 = std::fs::read_to_string("configs/compliance_a424_settling.toml").unwrap();
    let with = |body: &str| {
        parse_study(
            &format!("{a424}\n[[specification]]\n{body}\n"),
            Path::new("a424.toml"),
            &Overrides::default(),
        )
        .unwrap_err()
        .to_string()
    };
    let e = with("name = \"x\"\nquantity = \"pass_all\"\nbelow = 1.0");
    assert!(
        e.contains("`specification[0].quantity`") && e.contains("already a pass flag"),
        "{e}"
    );
    let e = with("name = \"all\"\nquantity = \"settled_time_h\"\nbelow = 6.0");
    assert!(
        e.contains("`specification[0].name`") && e.contains("already has \"pass_all\""),
        "{e}"
    );
}

#[test]
fn flagship_study_judges_settle_point_and_dynamic_error_and_check_says_what_it_simulates() {
    let o = gyromc(&["check", "configs/tolerance_study.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for words in [
        "specification voyage_dynamic_error: per run heading_error_max_abs_deg ≤ 3 (column pass_voyage_dynamic_error)",
        "instrument: marine gyrocompass, horizontal_damping",
        "Schuler-tuned at 60°",
        "leg 1: course",
        "then random legs: exponential durations of mean 4 h",
        "settled within 6 h, |settle-point error| ≤ 0.75° sec φ",
        "compass.pendulosity_n_m ~ { nominal = 0.2111, tol_pct = 2.0 }",
    ] {
        assert!(out.contains(words), "missing \"{words}\" in\n{out}");
    }
    let dir = tmp("specifications_flagship");
    run_quiet(Path::new("configs/tolerance_study.toml"), 24, &dir);
    let runs = read_parquet(&dir.join("runs.parquet"));
    for c in [
        "pass_settle_time",
        "pass_settle_point_error",
        "pass_voyage_dynamic_error",
    ] {
        assert_eq!(bools(&runs, c).len(), 24, "{c}");
    }
    // The settle point is judged on the steady first leg: every run settles before it ends
    // (10 h) and its settle point is found.
    for v in f64s(&runs, "settled_time_h") {
        let v = v.unwrap();
        assert!(v.is_finite() && v < 10.0 - 3.0, "settled at {v} h");
    }
    // The report shows each judged quantity's distribution with its limits, in the
    // compliance section: ±0.75° sec 60° = ±1.5° for the settle point, 3° for the voyage.
    let o = gyromc(&["report", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let compliance = &md[md.find("## Compliance").unwrap()..md.find("## Sensitivity").unwrap()];
    for (plot, limits) in [
        ("hist_settle_point_error_deg", "(-1.5, 1.5)"),
        ("hist_heading_error_max_abs_deg", "(3)"),
        ("hist_settled_time_h", "(6)"),
    ] {
        let at = compliance
            .find(&format!("](plots/{plot}.png)"))
            .unwrap_or_else(|| panic!("no {plot} in the compliance section:\n{compliance}"));
        let caption = &compliance[at..compliance[at..].find("([SVG]").unwrap() + at];
        assert!(
            caption.contains(&format!("judged against {limits}")),
            "{caption}"
        );
        let svg = std::fs::read_to_string(dir.join(format!("plots/{plot}.svg"))).unwrap();
        assert!(
            svg.contains("% of runs ≤ it"),
            "{plot}: no limit in the legend"
        );
    }
}
