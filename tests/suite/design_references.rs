//! Designs by reference (`[compass] design = "…"`) and sweeps over strings (designs,
//! variants): a named design reads exactly as its `[compass]` table written out, keys after it
//! override it, errors name the file that wrote the key, the manifest records what was
//! included, and a sweep over designs gives each cell the rows of the study of that design
//! with the same random streams (common random numbers).

use crate::common::{gyromc, read_parquet, tmp};
use gyromc::study::{parse_study, Overrides, Study};
use gyromc::sweep::{self, Loaded};
use polars::prelude::*;
use std::path::{Path, PathBuf};

const STUDY: &str = r#"[study]
name = "design_ref"
runs = 12
seed = 7
duration_h = 1.0
step_s = 10.0
output_interval_s = 600.0
"#;

const VESSEL: &str = r#"
[vessel]
start_latitude_deg = 45.0
[[vessel.legs]]
course_deg = 30.0
speed_kn = 12.0
duration_h = 1.0
"#;

/// Design A: a liquid-damped compass with two tolerances and a random initial heading error.
const COMPASS_A: &str = r#"[compass]
variant = "horizontal_damping"
spin_momentum_n_m_s = 5.0
pendulosity_n_m = { nominal = 0.1493, tol_pct = 2.0 }
horizontal_damping_n_m_s = { nominal = 96.0, tol_pct = 10.0 }
damping_lag_s = 60.0
initial_state = "settled"
alpha0_deg = { dist = "normal", mean = 0.0, std = 0.5 }
"#;

/// Design B: A with a wider damping tolerance and a longer oil lag.
const COMPASS_B: &str = r#"[compass]
variant = "horizontal_damping"
spin_momentum_n_m_s = 5.0
pendulosity_n_m = { nominal = 0.1493, tol_pct = 2.0 }
horizontal_damping_n_m_s = { nominal = 96.0, tol_pct = 20.0 }
damping_lag_s = 120.0
initial_state = "settled"
alpha0_deg = { dist = "normal", mean = 0.0, std = 0.5 }
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

/// A folder with designs/a.toml and designs/b.toml (each a study of its own, as the shipped
/// designs are).
fn designs(tag: &str) -> PathBuf {
    let d = tmp(tag);
    for (name, compass) in [("a", COMPASS_A), ("b", COMPASS_B)] {
        write(
            &d,
            &format!("designs/{name}.toml"),
            &format!("# design {name}\n{STUDY}\n{compass}{VESSEL}"),
        );
    }
    d
}

fn parse(dir: &Path, name: &str, text: &str) -> Result<Study, String> {
    let file = write(dir, name, text);
    parse_study(text, &file, &Overrides::default()).map_err(|e| e.to_string())
}

/// The resolved config a study's manifest records, without the record of its designs.
fn resolved(s: &Study) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap();
    v.as_object_mut().unwrap().remove("designs");
    v.as_object_mut().unwrap().remove("source");
    v
}

#[test]
fn a_named_design_reads_as_its_compass_table_written_out_and_keys_after_it_override_it() {
    let d = designs("design_ref_equal");
    // Oracle: the same study with the design's [compass] table written out.
    let written = parse(&d, "written.toml", &format!("{STUDY}\n{COMPASS_A}{VESSEL}")).unwrap();
    let named = parse(
        &d,
        "named.toml",
        &format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\n{VESSEL}"),
    )
    .unwrap();
    assert_eq!(resolved(&named), resolved(&written));
    assert!(written.designs.is_empty());
    assert_eq!(named.designs.len(), 1);
    assert_eq!(named.designs[0].design, "designs/a.toml");
    assert!(named.designs[0].content.contains("# design a"));
    // A key after the design overrides it; the others stay the design's.
    let over = parse(
        &d,
        "over.toml",
        &format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\ndamping_lag_s = 120.0\nhorizontal_damping_n_m_s = {{ nominal = 96.0, tol_pct = 20.0 }}\n{VESSEL}"),
    )
    .unwrap();
    let b = parse(
        &d,
        "b_written.toml",
        &format!("{STUDY}\n{COMPASS_B}{VESSEL}"),
    )
    .unwrap();
    assert_eq!(resolved(&over), resolved(&b));
    assert_ne!(resolved(&over), resolved(&written));
}

#[test]
fn design_errors_name_the_file_the_key_and_what_was_expected() {
    let d = designs("design_ref_errors");
    let named = |design: &str| format!("{STUDY}\n[compass]\ndesign = {design}\n{VESSEL}");
    // A missing design file: the study's key, the path looked for and where it is relative to.
    let e = parse(&d, "missing.toml", &named("\"designs/none.toml\"")).unwrap_err();
    assert!(
        e.contains("missing.toml:")
            && e.contains("`compass.design`")
            && e.contains("designs/none.toml")
            && e.contains("relative to the folder"),
        "{e}"
    );
    // Not a string.
    let e = parse(&d, "number.toml", &named("3")).unwrap_err();
    assert!(
        e.contains("`compass.design`") && e.contains("expected the path of a design file"),
        "{e}"
    );
    // An unknown key in the design: the design file, its line, the key and the keys expected.
    write(
        &d,
        "designs/bad.toml",
        &format!("{}damping_lagg_s = 60.0\n", COMPASS_A),
    );
    let e = parse(&d, "bad.toml", &named("\"designs/bad.toml\"")).unwrap_err();
    let line = COMPASS_A.lines().count() + 1;
    assert!(
        e.contains(&format!(
            "designs/bad.toml:{line}:1: `compass.damping_lagg_s`"
        )) && e.contains("unknown key")
            && e.contains("did you mean `damping_lag_s`"),
        "{e}"
    );
    // A value out of range in the design is the design's; the same key overridden in the
    // study is the study's.
    write(
        &d,
        "designs/negative.toml",
        &COMPASS_A.replace("damping_lag_s = 60.0", "damping_lag_s = -1.0"),
    );
    let e = parse(&d, "neg.toml", &named("\"designs/negative.toml\"")).unwrap_err();
    assert!(
        e.contains("designs/negative.toml:") && e.contains("compass.damping_lag_s"),
        "{e}"
    );
    let fixed = format!(
        "{STUDY}\n[compass]\ndesign = \"designs/negative.toml\"\ndamping_lag_s = 60.0\n{VESSEL}"
    );
    parse(&d, "fixed.toml", &fixed).unwrap();
    // A cycle: a → c → a.
    write(&d, "designs/c1.toml", "[compass]\ndesign = \"c2.toml\"\n");
    write(&d, "designs/c2.toml", "[compass]\ndesign = \"c1.toml\"\n");
    let e = parse(&d, "cycle.toml", &named("\"designs/c1.toml\"")).unwrap_err();
    assert!(
        e.contains("cycle") && e.contains("c1.toml") && e.contains("c2.toml"),
        "{e}"
    );
}

fn run(cfg: &Path, out: &Path) {
    let o = gyromc(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The rows of `runs.parquet` of one cell, without the sweep's columns.
fn cell_rows(runs: &DataFrame, cell: u32, drop: &[&str]) -> DataFrame {
    let mask = runs.column("cell").unwrap().u32().unwrap().equal(cell);
    let mut names = vec!["cell"];
    names.extend_from_slice(drop);
    runs.filter(&mask).unwrap().drop_many(names)
}

#[test]
fn a_sweep_over_designs_gives_each_cell_the_rows_of_its_designs_study_with_common_random_numbers() {
    let d = designs("design_ref_sweep");
    let sweep = write(
        &d,
        "sweep.toml",
        &format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\n{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.design\"\nlevels = [\"designs/a.toml\", \"designs/b.toml\"]\n"),
    );
    run(&sweep, &d.join("out"));
    let mut singles = Vec::new();
    for name in ["a", "b"] {
        let cfg = write(
            &d,
            &format!("single_{name}.toml"),
            &format!("{STUDY}\n[compass]\ndesign = \"designs/{name}.toml\"\n{VESSEL}"),
        );
        let out = d.join(format!("single_{name}"));
        run(&cfg, &out);
        singles.push(read_parquet(&out.join("runs.parquet")));
    }
    // The cells are labelled by the design's file stem.
    let cells = read_parquet(&d.join("out/cells.parquet"));
    let labels = cells
        .column("compass.design")
        .unwrap()
        .str()
        .unwrap()
        .clone();
    let labels: Vec<&str> = (0..labels.len()).map(|i| labels.get(i).unwrap()).collect();
    assert_eq!(labels, ["a", "b"]);
    // Oracle: each cell's rows are those of the study of its design, run on its own.
    let runs = read_parquet(&d.join("out/runs.parquet"));
    for (k, single) in singles.iter().enumerate() {
        let rows = cell_rows(&runs, k as u32, &["compass.design"]);
        assert_eq!(rows.get_column_names(), single.get_column_names());
        assert!(
            rows.equals_missing(single),
            "cell {k} differs from its design's study"
        );
    }
    // Common random numbers across the designs: the same initial heading error draws, and
    // design B's damping draws (±20 %) are design A's (±10 %) scaled about the nominal.
    let col = |f: &DataFrame, c: &str| -> Vec<f64> {
        f.column(c)
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect()
    };
    assert_eq!(
        col(&singles[0], "compass.alpha0_deg"),
        col(&singles[1], "compass.alpha0_deg")
    );
    for (a, b) in col(&singles[0], "compass.horizontal_damping_n_m_s")
        .iter()
        .zip(col(&singles[1], "compass.horizontal_damping_n_m_s"))
    {
        assert!(((b - 96.0) - 2.0 * (a - 96.0)).abs() < 1e-9, "{a} {b}");
    }
    // The neighbouring-cell differences are labelled a → b.
    let diffs = read_parquet(&d.join("out/cell_differences.parquet"));
    let la = diffs
        .column("label_a")
        .unwrap()
        .str()
        .unwrap()
        .get(0)
        .unwrap()
        .to_string();
    let lb = diffs
        .column("label_b")
        .unwrap()
        .str()
        .unwrap()
        .get(0)
        .unwrap()
        .to_string();
    assert_eq!((la.as_str(), lb.as_str()), ("a", "b"));
    // The manifest records every cell's design, path and text.
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/manifest.json")).unwrap())
            .unwrap();
    let cd = &m["sweep"]["cell_designs"];
    assert_eq!(cd[0][0]["design"], "designs/a.toml");
    assert_eq!(cd[1][0]["design"], "designs/b.toml");
    assert!(cd[1][0]["content"]
        .as_str()
        .unwrap()
        .contains("tol_pct = 20.0"));
    assert_eq!(
        m["sweep"]["variables"][0]["strings"][1], "designs/b.toml",
        "{}",
        m["sweep"]
    );
    // A single study's manifest records its design too.
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("single_b/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        m["resolved_config"]["designs"][0]["design"],
        "designs/b.toml"
    );
}

#[test]
fn a_sweep_over_strings_sets_each_string_and_a_numeric_variable_sets_a_key_its_design_writes() {
    let d = designs("design_ref_strings");
    let load = |name: &str, text: String| match sweep::load(
        &write(&d, name, &text),
        &Overrides::default(),
    ) {
        Ok(Loaded::Sweep(x)) => Ok(x),
        Ok(Loaded::Study(_)) => panic!("not a sweep"),
        Err(e) => Err(e.to_string()),
    };
    // Strings other than designs: each cell reads its own.
    let x = load(
        "initial.toml",
        format!("{STUDY}\n{}{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.initial_state\"\nlevels = [\"settled\", \"absolute\"]\n", COMPASS_A),
    )
    .unwrap();
    let described: Vec<String> = x.cells.iter().map(|c| x.describe_cell(c)).collect();
    assert_eq!(
        described,
        [
            "compass.initial_state = settled",
            "compass.initial_state = absolute"
        ]
    );
    let state =
        |s: &Study| serde_json::to_value(s).unwrap()["system"]["compass"]["initial_state"].clone();
    assert_ne!(state(&x.studies[0]), state(&x.studies[1]));
    // A string the design writes and the study does not: taken from the design, then set.
    let x = load(
        "initial_named.toml",
        format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\n{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.initial_state\"\nlevels = [\"settled\", \"absolute\"]\n"),
    )
    .unwrap();
    assert_ne!(state(&x.studies[0]), state(&x.studies[1]));
    // Designs × a tolerance both designs write: each cell takes the key from its own design
    // (B's oil lag stays 120 s) and sets the level.
    let x = load(
        "both.toml",
        format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\n{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.design\"\nlevels = [\"designs/a.toml\", \"designs/b.toml\"]\n[[sweep.variable]]\npath = \"compass.pendulosity_n_m.tol_pct\"\nlevels = [1.0, 4.0]\n"),
    )
    .unwrap();
    assert_eq!(x.cells.len(), 4);
    let compass =
        |k: usize| serde_json::to_value(&x.studies[k]).unwrap()["system"]["compass"].clone();
    let text = |k: usize| compass(k).to_string();
    assert!(text(3).contains("120"), "{}", text(3));
    assert_ne!(compass(0), compass(1), "the tolerance level is set");
    assert_ne!(compass(1), compass(3), "the design differs");
    // A string level at a key the file writes as a number, and repeated strings, are errors.
    let e = load(
        "num.toml",
        format!("{STUDY}\n{}{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.damping_lag_s\"\nlevels = [\"a\", \"b\"]\n", COMPASS_A),
    )
    .unwrap_err();
    assert!(
        e.contains("sweep.variable[0].path") && e.contains("string levels need a string"),
        "{e}"
    );
    let e = load(
        "twice.toml",
        format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\n{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.design\"\nlevels = [\"designs/a.toml\", \"designs/a.toml\"]\n"),
    )
    .unwrap_err();
    assert!(
        e.contains("expected distinct levels") && e.contains("designs/a.toml"),
        "{e}"
    );
    // A missing design among the levels names the cell.
    let e = load(
        "gone.toml",
        format!("{STUDY}\n[compass]\ndesign = \"designs/a.toml\"\n{VESSEL}\n[sweep]\n[[sweep.variable]]\npath = \"compass.design\"\nlevels = [\"designs/a.toml\", \"designs/gone.toml\"]\n"),
    )
    .unwrap_err();
    assert!(
        e.contains("designs/gone.toml") && e.contains("compass.design"),
        "{e}"
    );
}
