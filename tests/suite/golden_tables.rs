//! Golden tables: a few small shipped studies run by the real binary, and every row of their
//! `summary.parquet` (each quantity's headline statistics with their intervals) compared with
//! the values committed in `tests/golden/<config stem>.csv`. An unintended numeric change in
//! the models, the kernel, the sampling or the statistics fails here.
//!
//! Tolerance: a value, `lo` or `hi` may differ from the golden one by at most
//! 1e-9 × the larger magnitude of the two, plus 1e-12 × the largest |value| of its quantity
//! (so a statistic that is zero up to rounding does not fail on its last bits); `n`, the row
//! set and NaN/empty cells must match exactly.
//!
//! After an intended numeric change, rewrite the golden files (and review their diff):
//!
//! ```text
//! GYROMC_UPDATE_GOLDEN=1 cargo test --release --locked golden
//! ```

use crate::common::{gyromc, read_parquet, tmp};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Relative tolerance of a value against the golden one.
const REL: f64 = 1e-9;
/// Absolute tolerance, as a fraction of the largest |value| of the row's quantity.
const ABS_OF_QUANTITY: f64 = 1e-12;

/// (config, run count). Studies whose numbers describe settled models: smoke (the marine
/// compass with dead reckoning), the gyro-theodolite and Ishlinsky's navigator, each a few
/// seconds in release.
const STUDIES: &[(&str, &str)] = &[
    ("configs/smoke.toml", "200"),
    ("configs/gyrotheodolite.toml", "400"),
    ("configs/ishlinsky.toml", "32"),
];

/// One summary row: key (quantity, t_s, statistic) → (n, value, lo, hi), cells as text.
type Rows = BTreeMap<(String, String, String), [String; 4]>;

const HEADER: &str = "quantity,t_s,statistic,n,value,lo,hi";

/// A float cell: the shortest text that reads back to the same bits; empty for null.
fn cell(v: Option<f64>) -> String {
    v.map(|x| format!("{x:?}")).unwrap_or_default()
}

fn summary_rows(dir: &Path) -> Rows {
    let df = read_parquet(&dir.join("summary.parquet"));
    let text = |c: &str| df.column(c).unwrap().str().unwrap().clone();
    let float = |c: &str| df.column(c).unwrap().f64().unwrap().clone();
    let (quantity, statistic) = (text("quantity"), text("statistic"));
    let (t_s, value, lo, hi) = (float("t_s"), float("value"), float("lo"), float("hi"));
    let n = df.column("n").unwrap().u32().unwrap().clone();
    (0..df.height())
        .map(|i| {
            let key = (
                quantity.get(i).unwrap().to_string(),
                cell(t_s.get(i)),
                statistic.get(i).unwrap().to_string(),
            );
            let n = n.get(i).map(|n| n.to_string()).unwrap_or_default();
            (
                key,
                [n, cell(value.get(i)), cell(lo.get(i)), cell(hi.get(i))],
            )
        })
        .collect()
}

fn to_csv(rows: &Rows) -> String {
    let mut s = format!("{HEADER}\n");
    for ((q, t, st), [n, v, lo, hi]) in rows {
        s += &format!("{q},{t},{st},{n},{v},{lo},{hi}\n");
    }
    s
}

fn from_csv(text: &str, path: &Path) -> Rows {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER), "{}: header", path.display());
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 7, "{}: {l}", path.display());
            let s = |i: usize| c[i].to_string();
            ((s(0), s(1), s(2)), [s(3), s(4), s(5), s(6)])
        })
        .collect()
}

fn parse(c: &str) -> Option<f64> {
    (!c.is_empty()).then(|| c.parse::<f64>().unwrap())
}

/// Whether `got` is within the tolerance of `want` (both empty, both NaN, or close).
fn close(want: &str, got: &str, scale: f64) -> bool {
    match (parse(want), parse(got)) {
        (None, None) => true,
        (Some(a), Some(b)) if a.is_nan() || b.is_nan() => a.is_nan() && b.is_nan(),
        (Some(a), Some(b)) if a.is_infinite() || b.is_infinite() => a == b,
        (Some(a), Some(b)) => (a - b).abs() <= REL * a.abs().max(b.abs()) + ABS_OF_QUANTITY * scale,
        _ => false,
    }
}

/// Every difference between the golden rows and this run's, one line each.
fn differences(want: &Rows, got: &Rows) -> Vec<String> {
    let mut scale: BTreeMap<&str, f64> = BTreeMap::new();
    for ((q, _, _), cells) in want {
        if let Some(v) = parse(&cells[1]).filter(|v| v.is_finite()) {
            let s = scale.entry(q.as_str()).or_insert(0.0);
            *s = s.max(v.abs());
        }
    }
    let mut out = Vec::new();
    for (key, w) in want {
        let Some(g) = got.get(key) else {
            out.push(format!("{key:?}: missing"));
            continue;
        };
        if w[0] != g[0] {
            out.push(format!("{key:?}: n {} -> {}", w[0], g[0]));
        }
        let s = scale.get(key.0.as_str()).copied().unwrap_or(0.0);
        for (name, i) in [("value", 1), ("lo", 2), ("hi", 3)] {
            if !close(&w[i], &g[i], s) {
                out.push(format!("{key:?}: {name} {} -> {}", w[i], g[i]));
            }
        }
    }
    out.extend(
        got.keys()
            .filter(|k| !want.contains_key(*k))
            .map(|k| format!("{k:?}: not in the golden file")),
    );
    out
}

fn golden_path(config: &str) -> PathBuf {
    let stem = Path::new(config).file_stem().unwrap().to_str().unwrap();
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{stem}.csv"))
}

#[test]
fn golden_tables_of_small_shipped_studies_are_unchanged() {
    let update = std::env::var_os("GYROMC_UPDATE_GOLDEN").is_some();
    let mut failures = Vec::new();
    for (config, runs) in STUDIES {
        let stem = Path::new(config).file_stem().unwrap().to_str().unwrap();
        let out = tmp(&format!("golden_{stem}"));
        let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join(config);
        let o = gyromc(&[
            "run",
            cfg.to_str().unwrap(),
            "--runs",
            runs,
            "--threads",
            "2",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        // 0, or 3 when a [[check]] of the study is violated: the tables are written either way.
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{config}: {:?}\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        let got = summary_rows(&out);
        assert!(!got.is_empty(), "{config}: empty summary");
        let path = golden_path(config);
        if update {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, to_csv(&got)).unwrap();
            eprintln!("wrote {}", path.display());
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; write it with GYROMC_UPDATE_GOLDEN=1 cargo test --release golden",
                path.display()
            )
        });
        let diff = differences(&from_csv(&text, &path), &got);
        if !diff.is_empty() {
            failures.push(format!(
                "{config} ({} of {} rows compared differ):\n  {}",
                diff.len(),
                got.len(),
                diff.join("\n  ")
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "summary tables differ from tests/golden (if intended: GYROMC_UPDATE_GOLDEN=1 cargo \
         test --release --locked golden, then review the diff):\n{}",
        failures.join("\n")
    );
}

#[test]
fn golden_comparison_passes_rounding_and_fails_a_real_change() {
    let row = |v: &str| {
        let key = ("q".to_string(), String::new(), "mean".to_string());
        Rows::from([(key, ["200".into(), v.into(), String::new(), "NaN".into()])])
    };
    assert!(differences(&row("1.0"), &row("1.0000000000001")).is_empty());
    assert_eq!(differences(&row("1.0"), &row("1.000001")).len(), 1);
    assert_eq!(differences(&row("1.0"), &row("")).len(), 1);
}
