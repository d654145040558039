//! `gyromc report` on real results: every file is written (Markdown, standalone HTML, PNG and
//! SVG plots, CSV tables), the Markdown's numbers are the Parquet's to the 4 significant figures
//! printed, pass probabilities appear in the run output and the report, and a missing results
//! directory is named.

use crate::common::{gyromc, read_parquet as read, tmp};

use polars::prelude::*;

/// (quantity, t_s?, statistic) → value of summary.parquet.
fn summary_value(df: &DataFrame, quantity: &str, statistic: &str) -> f64 {
    let q = df.column("quantity").unwrap().str().unwrap().clone();
    let s = df.column("statistic").unwrap().str().unwrap().clone();
    let v = df.column("value").unwrap().f64().unwrap().clone();
    let i = (0..df.height())
        .find(|&i| q.get(i) == Some(quantity) && s.get(i) == Some(statistic))
        .unwrap_or_else(|| panic!("no {quantity} {statistic}"));
    v.get(i).unwrap()
}

/// Rows of the Markdown table that follows `heading`, as cells.
fn md_table(md: &str, heading: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let after = &md[md.find(heading).unwrap_or_else(|| panic!("no {heading}"))..];
    let lines: Vec<&str> = after
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .collect();
    let cells = |l: &str| {
        l.trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().to_string())
            .collect::<Vec<_>>()
    };
    (
        cells(lines[0]),
        lines[2..].iter().map(|l| cells(l)).collect(),
    )
}

/// The printed number equals the Parquet value to its 4 significant figures.
fn same(printed: &str, value: f64) {
    let x: f64 = printed
        .parse()
        .unwrap_or_else(|_| panic!("not a number: {printed}"));
    assert!(
        (x - value).abs() <= 5e-4 * value.abs() + 1e-12,
        "printed {printed}, parquet {value}"
    );
}

#[test]
fn report_on_the_smoke_study_writes_every_file_and_its_tables_match_the_parquet() {
    let dir = tmp("report_smoke");
    let out = dir.join("smoke");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "120",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let start = std::time::Instant::now();
    let o = gyromc(&["report", out.to_str().unwrap(), "--format", "csv"]);
    eprintln!("report wall time {:.2} s", start.elapsed().as_secs_f64());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Every file.
    let mut files = vec!["report.md".to_string(), "report.html".to_string()];
    for t in [
        "runs",
        "stats",
        "stats_ci",
        "position_stats",
        "heading_stats",
        "summary",
        "convergence",
        "sensitivity",
    ] {
        files.push(format!("{t}.csv"));
        let csv = std::fs::read_to_string(out.join(format!("{t}.csv"))).unwrap();
        let df = read(&out.join(format!("{t}.parquet")));
        assert_eq!(csv.lines().count(), df.height() + 1, "{t}.csv rows");
        assert_eq!(
            csv.lines().next().unwrap().split(',').count(),
            df.width(),
            "{t}.csv columns"
        );
    }
    let metrics = [
        "heading_error_deg",
        "position_error_north_nmi",
        "position_error_east_nmi",
        "position_error_nmi",
    ];
    for m in metrics {
        files.push(format!("plots/envelope_{m}.png"));
        files.push(format!("plots/final_{m}.png"));
    }
    files.push("plots/scatter_position_error_nmi.png".into());
    files.push("plots/tornado_position_error_final_nmi.png".into());
    files.push("plots/tornado_heading_error_final_deg.png".into());
    for f in &files {
        let bytes = std::fs::read(out.join(f)).unwrap_or_else(|_| panic!("missing {f}"));
        assert!(bytes.len() > 1000, "{f} is {} bytes", bytes.len());
        if let Some(stem) = f.strip_suffix(".png") {
            assert_eq!(&bytes[1..4], b"PNG", "{f}");
            let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
            assert!(svg.contains("<svg") && svg.contains("</svg>"), "{stem}.svg");
        }
    }
    for entry in std::fs::read_dir(out.join("plots")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("partial"), "left over: {name}");
    }
    // Standalone HTML: the figures are inlined.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("data:image/png;base64,") && !html.contains("src=\"plots/"));

    // The Markdown's numbers are the Parquet's.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let summary = read(&out.join("summary.parquet"));
    // Key statistics in two tables (centre and spread; tails), one row per quantity in each.
    let (header, rows) = md_table(&md, "## Key statistics");
    let (t_header, t_rows) = md_table(&md, "### Tails of the per-run quantities");
    let col = |h: &[String], name: &str| h.iter().position(|x| x == name).unwrap();
    assert!(rows.len() >= 8);
    assert_eq!(rows.len(), t_rows.len());
    for (r, t) in rows.iter().zip(&t_rows) {
        let q = r[0].trim_matches('`');
        assert_eq!(r[0], t[0]);
        for (c, stat) in [("mean", "mean"), ("std", "std"), ("p50", "p50")] {
            same(&r[col(&header, c)], summary_value(&summary, q, stat));
        }
        for (c, stat) in [
            ("p95", "p95"),
            ("p99", "p99"),
            ("max", "max"),
            ("95/95 bound", "tol95_95"),
        ] {
            same(&t[col(&t_header, c)], summary_value(&summary, q, stat));
        }
        assert_eq!(r[col(&header, "n")], "120");
    }
    let (_, rows) = md_table(&md, "### position error at t = 12.00 h");
    same(
        &rows[0][1],
        summary_value(&summary, "position_error_nmi", "cep"),
    );
    same(
        &rows[0][3],
        summary_value(&summary, "position_error_nmi", "cep_normal"),
    );
    same(
        &rows[1][1],
        summary_value(&summary, "position_error_nmi", "r95"),
    );
    same(
        &rows[2][1],
        summary_value(&summary, "position_error_nmi", "drms"),
    );
    let (header, rows) = md_table(&md, "## Heading (wrap-aware)");
    let c = header
        .iter()
        .position(|h| h == "circular std (arcmin)")
        .unwrap();
    let r = rows
        .iter()
        .find(|r| r[0] == "`heading_error_final_deg`")
        .unwrap();
    same(
        &r[c],
        summary_value(&summary, "heading_error_final_deg", "circular_std_arcmin"),
    );
    // The sensitivity ranking is sensitivity.parquet's rank 1.
    let sens = read(&out.join("sensitivity.parquet"));
    let (o, i, rank) = (
        sens.column("output").unwrap().str().unwrap().clone(),
        sens.column("input").unwrap().str().unwrap().clone(),
        sens.column("rank").unwrap().u32().unwrap().clone(),
    );
    let first = (0..sens.height())
        .find(|&k| o.get(k) == Some("position_error_final_nmi") && rank.get(k) == Some(1))
        .unwrap();
    let (_, rows) = md_table(&md, "## Sensitivity ranking");
    let r = rows
        .iter()
        .find(|r| r[0] == "`position_error_final_nmi`")
        .unwrap();
    assert!(
        r[2].starts_with(&format!("`{}`", i.get(first).unwrap())),
        "{}",
        r[2]
    );
}

#[test]
fn pass_probabilities_are_printed_by_run_and_tabled_by_report() {
    let dir = tmp("report_compliance");
    let out = dir.join("a424");
    let o = gyromc(&[
        "run",
        "configs/compliance_a424_settling.toml",
        "--runs",
        "40",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let summary = read(&out.join("summary.parquet"));
    let q = summary.column("quantity").unwrap().str().unwrap().clone();
    let s = summary.column("statistic").unwrap().str().unwrap().clone();
    let pass: Vec<String> = (0..summary.height())
        .filter(|&i| s.get(i) == Some("pass_probability"))
        .map(|i| q.get(i).unwrap().to_string())
        .collect();
    assert!(!pass.is_empty(), "no pass_* columns");
    for p in &pass {
        assert!(
            stdout.lines().any(|l| l
                .trim_start()
                .starts_with(&format!("{p}: pass probability"))
                && l.contains("95 % CI")),
            "{p}\n{stdout}"
        );
    }
    let o = gyromc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let (header, rows) = md_table(&md, "## Compliance");
    assert_eq!(header[1], "a run passes when");
    assert_eq!(rows.len(), pass.len());
    for r in rows {
        let p = r[0].trim_matches('`');
        // What the verdict judges, from the study's [compliance] limits.
        let judged = match p {
            "pass_settle_time" => "`settled_time_h` ≤ 6",
            "pass_settle_point_error" => "\\|`settle_point_error_deg`\\| ≤ 0.75° sec φ",
            "pass_settle_point_rms" => "`settle_point_rms_deg` < 0.25° sec φ",
            "pass_all" => "every `[compliance]` criterion passes",
            other => panic!("unexpected verdict {other}"),
        };
        assert_eq!(r[1], judged);
        same(&r[2], summary_value(&summary, p, "pass_probability"));
        assert!(r[3].starts_with('['), "{}", r[3]);
    }
}

/// A.424 has no dynamic-error criterion: neither the run's printout nor the report shows the
/// switch-on transient as a quantity, criterion or figure.
#[test]
fn a424_printout_and_report_show_only_a424_criteria_no_dynamic_error() {
    let dir = tmp("report_a424_criteria");
    let out = dir.join("a424");
    let o = gyromc(&[
        "run",
        "configs/compliance_a424_settling.toml",
        "--runs",
        "12",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("settle_point_error_deg: mean"), "{stdout}");
    assert!(!stdout.contains("dynamic"), "{stdout}");
    let runs = read(&out.join("runs.parquet"));
    assert!(runs.column("settle_point_rms_deg").is_ok());
    assert!(runs.column("dynamic_error_max_deg").is_err());
    let o = gyromc(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(!md.contains("dynamic"), "{md}");
    assert!(md.contains("`pass_settle_point_rms`"));
}

#[test]
fn report_on_a_missing_directory_names_it_and_exits_1() {
    let o = gyromc(&["report", "results/no_such_study_here"]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("results/no_such_study_here") && e.contains("no such results directory"),
        "{e}"
    );
    // A directory without the tables names the missing file.
    let dir = tmp("report_empty");
    let o = gyromc(&["report", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("manifest.json: missing"));
}
