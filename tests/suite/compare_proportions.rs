//! `gyromc compare` on pass flags: Newcombe's intervals against the worked examples of his two
//! 1998 papers, McNemar's and Fisher's exact tests against binomial and hypergeometric sums by
//! hand, Holm's adjustment against a hand-worked example, and the binary on A.424 studies
//! (pass flags shown as proportions with a non-degenerate interval; the multiplicity note).

use crate::common::{gyromc, tmp};

use gyromc::stats::multiplicity::holm;
use gyromc::stats::proportions::{
    fisher_exact, mcnemar_exact, newcombe_paired, newcombe_unpaired, Counts, PairedCounts,
};
use polars::prelude::*;

const Z: f64 = 1.959_963_984_540_054;

fn close(got: (f64, f64), want: (f64, f64), tol: f64) -> bool {
    (got.0 - want.0).abs() < tol && (got.1 - want.1).abs() < tol
}

#[test]
fn newcombe_unpaired_interval_matches_newcombe_1998_table_ii() {
    // (k₁/n₁, k₂/n₂) → method 10 limits for p₁ − p₂, from Newcombe (1998), "Interval
    // estimation for the difference between independent proportions", Table II (cases a–h).
    // The function computes p_b − p_a, so sample 1 is b.
    let cases = [
        ((56, 70), (48, 80), (0.0524, 0.3339)),
        ((9, 10), (3, 10), (0.1705, 0.8090)),
        ((6, 7), (2, 7), (0.0582, 0.8062)),
        ((5, 56), (0, 29), (-0.0381, 0.1926)),
        ((0, 10), (0, 20), (-0.1611, 0.2775)),
        ((0, 10), (0, 10), (-0.2775, 0.2775)),
        ((10, 10), (0, 20), (0.6791, 1.0)),
        ((10, 10), (0, 10), (0.6075, 1.0)),
    ];
    for ((k1, n1), (k2, n2), want) in cases {
        let got = newcombe_unpaired(Counts { k: k2, n: n2 }, Counts { k: k1, n: n1 }, Z);
        assert!(
            close(got, want, 6e-5),
            "{k1}/{n1} − {k2}/{n2}: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn newcombe_paired_interval_matches_newcombe_1998_table_iii_and_altman() {
    // Newcombe's (a, b, c, d): a both, b only proportion 1, c only proportion 2, d neither;
    // θ = (b − c)/n. Newcombe (1998), "Improved confidence intervals for the difference
    // between binomial proportions based on paired data", Table III, method 10: positive
    // correlation with continuity correction, a boundary, and a perfectly concordant table.
    // Altman et al. (2000) Statistics with Confidence, table 6.2 (14, 5, 0, 22): 0.011–0.226.
    let cases = [
        ((36, 12, 2, 0), (0.0569, 0.3404)),
        ((0, 30, 0, 0), (0.8395, 1.0)),
        ((27, 0, 0, 27), (-0.0351, 0.0351)),
        ((14, 5, 0, 22), (0.0115, 0.2265)),
    ];
    for ((a, b, c, d), want) in cases {
        // Proportion 1 is B here.
        let t = PairedCounts {
            both: a,
            b_only: b,
            a_only: c,
            neither: d,
        };
        let got = newcombe_paired(t, Z);
        assert!(
            close(got, want, 6e-5),
            "{a},{b},{c},{d}: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn mcnemar_exact_is_twice_the_binomial_half_tail_of_the_discordant_pairs() {
    let t = |b_only, a_only| PairedCounts {
        both: 10,
        b_only,
        a_only,
        neither: 7,
    };
    // 5 discordant pairs all one way: 2 · (½)⁵ = 0.0625.
    assert!((mcnemar_exact(t(5, 0)) - 0.0625).abs() < 1e-12);
    // 12 against 2: 2 · (C(14,0) + C(14,1) + C(14,2)) / 2¹⁴ = 2 · 106 / 16384.
    assert!((mcnemar_exact(t(2, 12)) - 212.0 / 16384.0).abs() < 1e-12);
    // Balanced, and none at all: no evidence, p = 1.
    assert_eq!(mcnemar_exact(t(4, 4)), 1.0);
    assert_eq!(mcnemar_exact(t(0, 0)), 1.0);
}

#[test]
fn fisher_exact_matches_the_hypergeometric_sum_by_hand() {
    // Fisher's tea-tasting table (3 1 / 1 3): the tables at least as extreme are x = 0, 1, 3,
    // 4 of the 5 (probabilities 1, 16, 36, 16, 1 over 70): (1 + 16 + 16 + 1)/70 = 34/70.
    let p = fisher_exact(Counts { k: 3, n: 4 }, Counts { k: 1, n: 4 });
    assert!((p - 34.0 / 70.0).abs() < 1e-12, "{p}");
    // Every run passes on both sides: nothing to test, p = 1.
    assert!(
        (fisher_exact(Counts { k: 200, n: 200 }, Counts { k: 200, n: 200 }) - 1.0).abs() < 1e-12
    );
    // 4 of 4 against 0 of 4: only the observed table and its mirror, 2/70.
    let p = fisher_exact(Counts { k: 4, n: 4 }, Counts { k: 0, n: 4 });
    assert!((p - 2.0 / 70.0).abs() < 1e-12, "{p}");
}

#[test]
fn holm_adjustment_matches_a_hand_worked_example() {
    // m = 4: sorted 0.005, 0.01, 0.03, 0.04 → 4·0.005 = 0.02, 3·0.01 = 0.03, 2·0.03 = 0.06,
    // max(0.06, 1·0.04) = 0.06 (the running maximum keeps the order).
    let got = holm(&[0.01, 0.04, 0.03, 0.005]);
    let want = [0.03, 0.06, 0.06, 0.02];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{got:?}");
    }
    // Capped at 1; a missing test stays missing and does not count in m.
    let got = holm(&[0.6, f64::NAN, 0.3]);
    assert_eq!(got[0], 1.0_f64.min(0.6));
    assert!(got[1].is_nan());
    assert!((got[2] - 0.6).abs() < 1e-12, "{got:?}");
}

fn run(dir: &std::path::Path, name: &str, cfg: &str, seed: &str) -> std::path::PathBuf {
    let out = dir.join(name);
    let o = gyromc(&[
        "run",
        cfg,
        "--runs",
        "200",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn table_line<'a>(md: &'a str, q: &str) -> Vec<&'a str> {
    md.lines()
        .filter(|l| l.starts_with(&format!("| `{q}` |")))
        .collect()
}

#[test]
fn compare_binary_shows_pass_flags_as_proportions_with_newcombe_intervals_and_a_holm_note() {
    let dir = tmp("compare_proportions");
    let cfg = "configs/compliance_a424_settling.toml";
    let a = run(&dir, "a", cfg, "1");
    let b = run(&dir, "b", cfg, "2");
    let out = dir.join("cmp");
    let o = gyromc(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = String::from_utf8_lossy(&o.stdout).to_string();
    // Two independent studies, every run passing on both: Δ 0, but not "[0, 0]": 200 of 200
    // leaves p_A and p_B anywhere in [0.9812, 1], so Newcombe's interval is ±0.01885.
    assert!(md.contains("## Pass probabilities"), "{md}");
    let rows = table_line(&md, "pass_all");
    assert_eq!(
        rows.len(),
        1,
        "pass_all once, in the proportions table only: {md}"
    );
    assert!(rows[0].contains("[-0.01885, 0.01885]"), "{}", rows[0]);
    assert!(rows[0].contains("Fisher exact"), "{}", rows[0]);
    assert!(
        !md.contains("| `pass_all` | 200 / 200 | 1 |"),
        "no mean/p95/KS row: {md}"
    );
    // One config under two seeds: a dozen quantities tested, and the table says so.
    assert!(md.contains("quantities tested at once"), "{md}");
    assert!(md.contains("Holm"), "{md}");
    let df = ParquetReader::new(std::fs::File::open(out.join("compare.parquet")).unwrap())
        .finish()
        .unwrap();
    let q = df.column("quantity").unwrap().str().unwrap().clone();
    let kind = df.column("kind").unwrap().str().unwrap().clone();
    let i = (0..df.height())
        .find(|&i| q.get(i) == Some("pass_all"))
        .unwrap();
    assert_eq!(kind.get(i), Some("proportion"));
    let f = |c: &str| df.column(c).unwrap().f64().unwrap().get(i);
    assert!((f("diff_mean_lo").unwrap() + 0.018_845).abs() < 1e-5);
    assert!(f("p95_a").is_none() && f("ks_p").is_none());
    assert_eq!(f("p_value"), Some(1.0));
    // The adjusted p is never below the raw one.
    let (p, ph) = (
        df.column("p_value").unwrap().f64().unwrap().clone(),
        df.column("p_holm").unwrap().f64().unwrap().clone(),
    );
    for j in 0..df.height() {
        if let (Some(p), Some(ph)) = (p.get(j), ph.get(j)) {
            assert!(ph >= p, "{j}: {p} {ph}");
        }
    }
    // A quantity with one and the same value in both (a vessel at rest: distance run 0) has
    // no KS test, and the adjustment counts only the tests made.
    let cmp = gyromc::report::compare::compare_dirs(&a, &b).unwrap();
    let dist = cmp
        .rows
        .iter()
        .find(|r| r.quantity == "distance_run_nmi")
        .unwrap();
    assert!(dist.ks_p.is_nan() && dist.ks_p_holm.is_nan(), "{dist:?}");
    let made = cmp.rows.iter().filter(|r| r.ks_p.is_finite()).count() + cmp.proportions.len();
    assert_eq!(cmp.tests, made);
    assert!(made < cmp.rows.len() + cmp.proportions.len());
    assert!(
        md.contains(&format!("**{made} quantities tested at once**")),
        "{md}"
    );
    // The envelope and CEP over time: one row per (metric, time) both studies output.
    let times = ParquetReader::new(std::fs::File::open(out.join("compare_times.parquet")).unwrap())
        .finish()
        .unwrap();
    assert!(times.height() > 100, "{}", times.height());
    assert!(md.contains("## Differences over time"), "{md}");

    // The same seed with a tighter settle-point limit: paired runs; B can only fail more, so
    // every discordant pair is A-only and McNemar's p is 2 · ½ᵏ.
    let tight = dir.join("tight.toml");
    std::fs::write(
        &tight,
        std::fs::read_to_string(cfg).unwrap().replace(
            "settle_point_error_max_deg_sec_lat = 0.75",
            "settle_point_error_max_deg_sec_lat = 0.06",
        ),
    )
    .unwrap();
    let c = run(&dir, "c", tight.to_str().unwrap(), "1");
    let cmp = gyromc::report::compare::compare_dirs(&a, &c).unwrap();
    let p = cmp
        .proportions
        .iter()
        .find(|p| p.quantity == "pass_settle_point_error")
        .unwrap();
    assert!(p.paired);
    assert_eq!(p.b_only, 0);
    assert!(p.a_only > 5, "{p:?}");
    assert!((p.p_value - 2.0 * 0.5_f64.powi(p.a_only as i32)).abs() < 1e-12);
    assert!(p.diff.2 < 0.0, "a stricter limit passes fewer runs: {p:?}");
    assert!(cmp.rows.iter().all(|r| !r.quantity.starts_with("pass_")));
}
