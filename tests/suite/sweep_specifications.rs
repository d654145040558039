//! Several specifications at once (`[[sweep.specification]]`) on the shipped pendulosity ×
//! damping sweep: each judged per cell, and the allocation, refinement and frontier of the
//! joint flag "every specification passes in this run". Oracles: a specification every run
//! passes leaves the joint equal to the other one (tables bit for bit); the joint count is
//! the runs of runs.parquet passing both columns; shards merge to the whole run. Also how a
//! refined line with nothing to bracket is printed.

use crate::common::{gyromc, read_parquet, tmp};
use gyromc::app::headline::refined_line;
use gyromc::study::Overrides;
use gyromc::sweep::load;
use gyromc::sweep::refine::LineRefinement;
use gyromc::sweep::refine_runs::LineResult;
use polars::prelude::*;
use std::path::{Path, PathBuf};

const SHIPPED: &str = "configs/pendulosity_damping_sweep.toml";

/// The shipped sweep with its `[sweep.specification]` replaced by `specs`.
fn with_specifications(name: &str, specs: &str) -> PathBuf {
    let text = std::fs::read_to_string(SHIPPED).unwrap();
    let at = text.find("[sweep.specification]").unwrap();
    let dir = tmp(name);
    let path = dir.join("sweep.toml");
    std::fs::write(&path, format!("{}\n{specs}\n", &text[..at])).unwrap();
    path
}

fn run(config: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "run",
        config.to_str().unwrap(),
        "--runs",
        "100",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = gyromc(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn column(df: &DataFrame, name: &str) -> Column {
    df.column(name)
        .unwrap_or_else(|_| panic!("no column {name}"))
        .clone()
}

fn bools(df: &DataFrame, name: &str) -> Vec<bool> {
    let c = column(df, name);
    let b = c.bool().unwrap();
    (0..b.len()).map(|i| b.get(i).unwrap()).collect()
}

fn u32s(df: &DataFrame, name: &str) -> Vec<u32> {
    column(df, name)
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect()
}

const SETTLE: &str = "[[sweep.specification]]\nname = \"settle\"\nquantity = \"pass_settle_point_error\"\nrequired_probability = 0.95\n";

#[test]
fn specification_every_run_passes_leaves_the_joint_allocation_refinement_and_frontier_the_others_and_shards_merge_alike(
) {
    // The single-table form, refined to a resolution of 2 points.
    let single = with_specifications(
        "specs_single",
        "[sweep.specification]\nquantity = \"pass_settle_point_error\"\nrequired_probability = 0.95\nresolution = 2.0\n",
    );
    // The same with a second specification no finite run fails.
    let both = with_specifications(
        "specs_both",
        &format!("{SETTLE}resolution = 2.0\n[[sweep.specification]]\nname = \"loose\"\nquantity = \"heading_error_max_abs_deg\"\nbelow = 1e9\nrequired_probability = 0.95\n"),
    );
    let (a, b) = (tmp("specs_single_out"), tmp("specs_both_out"));
    run(&single, &a, &["--quiet"]);
    let stdout = run(&both, &b, &[]);
    assert!(
        stdout.contains("2 specifications, judged together"),
        "{stdout}"
    );
    let (ca, cb) = (
        read_parquet(&a.join("cells.parquet")),
        read_parquet(&b.join("cells.parquet")),
    );
    for suffix in ["passed", "probability", "probability_lo", "probability_hi"] {
        let one = column(&ca, &format!("spec.pass_settle_point_error.{suffix}"));
        for key in ["settle", "joint"] {
            let c = column(&cb, &format!("spec.{key}.{suffix}"));
            assert!(
                one.as_materialized_series()
                    .equals_missing(c.as_materialized_series()),
                "spec.{key}.{suffix}"
            );
        }
    }
    assert!(u32s(&cb, "spec.loose.passed").iter().all(|n| *n == 100));
    assert_eq!(bools(&ca, "spec.meets"), bools(&cb, "spec.meets"));
    for t in [
        "allocation.parquet",
        "allocation_refined.parquet",
        "refinement_looks.parquet",
        "frontier.parquet",
    ] {
        let (x, y) = (read_parquet(&a.join(t)), read_parquet(&b.join(t)));
        assert!(x.height() > 0, "{t} empty");
        assert!(x.equals_missing(&y), "{t} differs");
    }
    // In two shards, merged: the same tables as the whole run.
    let sharded = tmp("specs_both_sharded");
    for i in [1, 0] {
        run(&both, &sharded, &["--quiet", "--shard", &format!("{i}/2")]);
    }
    let o = gyromc(&["merge", sharded.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in [
        "runs.parquet",
        "cells.parquet",
        "allocation.parquet",
        "allocation_refined.parquet",
        "frontier.parquet",
    ] {
        let (x, y) = (read_parquet(&b.join(t)), read_parquet(&sharded.join(t)));
        assert!(x.equals_missing(&y), "{t} differs after the merge");
    }
}

#[test]
fn joint_verdict_counts_the_runs_passing_every_specification_in_runs_parquet() {
    // A second specification at the median of a quantity, so that it binds in some runs.
    let first = with_specifications("specs_probe", &SETTLE.replace("[[", "[").replace("]]", "]"));
    let probe = tmp("specs_probe_out");
    run(&first, &probe, &["--quiet"]);
    let runs = read_parquet(&probe.join("runs.parquet"));
    let mut q: Vec<f64> = column(&runs, "heading_error_max_abs_deg")
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    q.sort_by(f64::total_cmp);
    let median = q[q.len() / 2];
    let cfg = with_specifications(
        "specs_tight",
        &format!("{SETTLE}[[sweep.specification]]\nname = \"tight\"\nquantity = \"heading_error_max_abs_deg\"\nbelow = {median}\nrequired_probability = 0.95\n"),
    );
    let out = tmp("specs_tight_out");
    run(&cfg, &out, &["--quiet"]);
    let runs = read_parquet(&out.join("runs.parquet"));
    let (settle, tight, cell) = (
        bools(&runs, "pass_settle_point_error"),
        bools(&runs, "pass_tight"),
        u32s(&runs, "cell"),
    );
    let cells = read_parquet(&out.join("cells.parquet"));
    let (joint, each_settle, each_tight) = (
        u32s(&cells, "spec.joint.passed"),
        u32s(&cells, "spec.settle.passed"),
        u32s(&cells, "spec.tight.passed"),
    );
    let mut binds = false;
    for c in 0..joint.len() {
        let count = |f: &dyn Fn(usize) -> bool| {
            (0..cell.len())
                .filter(|i| cell[*i] == c as u32 && f(*i))
                .count() as u32
        };
        assert_eq!(joint[c], count(&|i| settle[i] && tight[i]), "cell {c}");
        assert_eq!(each_settle[c], count(&|i| settle[i]), "cell {c}");
        assert_eq!(each_tight[c], count(&|i| tight[i]), "cell {c}");
        binds |= joint[c] < each_settle[c];
    }
    assert!(binds, "the second specification never binds: {joint:?}");
    // The allocation judges the joint flag: spec.meets is the joint bound against 0.95.
    let lo: Vec<f64> = column(&cells, "spec.joint.probability_lo")
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let meets = bools(&cells, "spec.meets");
    assert!(lo.iter().zip(&meets).all(|(l, m)| (*l >= 0.95) == *m));
}

#[test]
fn several_specifications_misgiven_are_config_errors_naming_file_field_and_expectation() {
    let cases = [
        (
            "[sweep]\nspecification = 3",
            "sweep.specification",
            "expected a table ([sweep.specification]) or an array of tables",
        ),
        (
            &format!("{SETTLE}[[sweep.specification]]\nname = \"b\"\nquantity = \"settle_point_error_deg\"\nabs_below = 1.5\nrequired_probability = 0.9\n")[..],
            "sweep.specification[1].required_probability",
            "expected 0.95 as in sweep.specification[0]",
        ),
        (
            &format!("{SETTLE}[[sweep.specification]]\nname = \"settle\"\nquantity = \"settle_point_error_deg\"\nabs_below = 1.5\nrequired_probability = 0.95\n")[..],
            "sweep.specification[1].name",
            "already named \"settle\"",
        ),
        (
            &format!("{SETTLE}[[sweep.specification]]\nname = \"b\"\nquantity = \"settle_point_error_deg\"\nabs_below = 1.5\nrequired_probability = 0.95\nresolution = 1.0\n")[..],
            "sweep.specification[1].resolution",
            "expected it on the first specification",
        ),
        (
            &format!("{SETTLE}[[sweep.specification]]\nname = \"b\"\nquantity = \"settle_point_eror_deg\"\nabs_below = 1.5\nrequired_probability = 0.95\n")[..],
            "sweep.specification[1].quantity",
            "did you mean \"settle_point_error_deg\"",
        ),
    ];
    for (k, (specs, key, reason)) in cases.iter().enumerate() {
        let path = if specs.starts_with("[sweep]") {
            let text = std::fs::read_to_string(SHIPPED).unwrap();
            let at = text.find("[sweep]").unwrap();
            let dir = tmp(&format!("specs_error_{k}"));
            let p = dir.join("sweep.toml");
            let rest = text[at..].replace("[sweep]\n", "");
            let rest = &rest[..rest.find("[sweep.specification]").unwrap()];
            std::fs::write(&p, format!("{}{specs}\n{rest}", &text[..at])).unwrap();
            p
        } else {
            with_specifications(&format!("specs_error_{k}"), specs)
        };
        let e = match load(&path, &Overrides::default()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{specs}: accepted"),
        };
        assert!(
            e.contains(key) && e.contains(reason) && e.contains("sweep.toml"),
            "{specs}: {e}"
        );
    }
}

fn line(status: &'static str, bracket: [f64; 2], runs: [usize; 2]) -> LineResult {
    LineResult {
        variable: "compass.vertical_damping_n_m.tol_pct".into(),
        variable_index: 1,
        line_cell: 0,
        fixed: "compass.pendulosity_n_m.tol_pct = 1".into(),
        refinement: LineRefinement {
            status,
            level: bracket[0],
            bracket,
            estimate: f64::NAN,
            threshold: 0.9603,
            runs_search: runs[0],
            runs_confirmation: runs[1],
            confirmation_range: 0..0,
            looks: Vec::new(),
        },
    }
}

#[test]
fn refined_line_with_nothing_to_bracket_says_so_and_why_instead_of_a_nan_bracket() {
    let nan = [f64::NAN; 2];
    for (status, why) in [
        (
            "all_levels_meet",
            "no bracket (every level meets the requirement)",
        ),
        (
            "no_level_meets",
            "no bracket (no level meets the requirement)",
        ),
    ] {
        let text = refined_line(&line(status, nan, [0, 0]), 0.95, 0.25);
        assert!(text.contains(why), "{text}");
        assert!(text.contains("no runs beyond the grid's"), "{text}");
        assert!(
            !text.contains("NaN") && !text.contains("search 0 runs"),
            "{text}"
        );
    }
    // A bracketed line keeps its bracket and runs.
    let text = refined_line(&line("refined", [12.25, 12.5], [5000, 14000]), 0.95, 0.25);
    assert!(
        text.contains("[12.25 … 12.5]") && text.contains("search 5000 runs, confirmation 14000"),
        "{text}"
    );
    assert!(!text.contains("no bracket"), "{text}");
}
