//! `gyromc compare`: the two-sample KS test and the difference intervals against samples with
//! a known shift, and the binary on two smoke results (same study, other seed: no difference
//! detected; a stronger current: a larger position error detected).

use crate::common::{gyromc, tmp};

use gyromc::report::compare::{compare_paired, compare_samples, Design};
use gyromc::stats::ks::ks_two_sample;
use polars::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn normal(n: usize, mean: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = Normal::new(mean, 1.0).unwrap();
    (0..n).map(|_| d.sample(&mut rng)).collect()
}

#[test]
fn ks_p_values_are_uniform_under_the_null_and_small_for_a_shift() {
    // Under H0 the asymptotic p-value is (nearly) uniform: about 5 % of 400 pairs of n = 300
    // samples fall below 0.05 (binomial SE 1.1 %; the asymptotic form is slightly
    // conservative).
    let rejections = (0..400)
        .filter(|&i| ks_two_sample(&normal(300, 0.0, 2 * i), &normal(300, 0.0, 2 * i + 1)).1 < 0.05)
        .count();
    let rate = rejections as f64 / 400.0;
    eprintln!("KS null rejection rate {rate}");
    assert!((0.02..=0.08).contains(&rate), "{rate}");
    // A shift of 0.5σ with n = 300 each: D ≈ Φ(0.25) − Φ(−0.25) = 0.197, p ≪ 0.001.
    let (d, p) = ks_two_sample(&normal(300, 0.0, 9001), &normal(300, 0.5, 9002));
    assert!((d - 0.197).abs() < 0.06 && p < 1e-4, "D {d}, p {p}");
}

#[test]
fn mean_and_p95_difference_intervals_hold_a_known_shift() {
    let (a, b) = (normal(2000, 0.0, 1), normal(2000, 1.0, 2));
    let c = compare_samples("x", &a, &b, 7);
    eprintln!("{c:?}");
    assert!(
        c.diff_mean.1 < 1.0 && 1.0 < c.diff_mean.2,
        "{:?}",
        c.diff_mean
    );
    assert!((c.diff_mean.2 - c.diff_mean.1 - 2.0 * 1.96 * (2.0 / 2000.0_f64).sqrt()).abs() < 0.01);
    assert!(c.diff_p95.1 < 1.0 && 1.0 < c.diff_p95.2, "{:?}", c.diff_p95);
    // Same seed, same bootstrap: reproducible.
    assert_eq!(c, compare_samples("x", &a, &b, 7));
}

#[test]
fn paired_interval_of_a_known_shift_has_the_width_of_the_differences_sd_over_root_n() {
    // b_i = a_i + 1 + 0.1 e_i: the paired interval is 1 ± 1.96·0.1/√n (the spread of a_i,
    // σ = 1, cancels), the unpaired one 1 ± 1.96·√(2/n).
    let n = 2000;
    let a = normal(n, 0.0, 11);
    let e = normal(n, 0.0, 12);
    let pairs: Vec<(f64, f64)> = a
        .iter()
        .zip(&e)
        .map(|(x, e)| (*x, x + 1.0 + 0.1 * e))
        .collect();
    let c = compare_paired("x", &pairs, 3);
    assert_eq!(c.design, Design::Paired);
    assert_eq!(c.n_pairs, n);
    let (d, lo, hi) = c.diff_mean;
    assert!(lo < 1.0 && 1.0 < hi, "{:?}", c.diff_mean);
    let expect = 2.0 * 1.96 * 0.1 / (n as f64).sqrt();
    assert!(
        ((hi - lo) / expect - 1.0).abs() < 0.05,
        "{} vs {expect}",
        hi - lo
    );
    assert!((d - 1.0).abs() < 0.01);
    let b: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    let u = compare_samples("x", &a, &b, 3);
    assert!((u.diff_mean.2 - u.diff_mean.1) > 10.0 * (hi - lo));
    // The paired p95 bootstrap holds the true shift of the p95 (≈ 1) and is narrower too.
    assert!(c.diff_p95.1 < 1.0 && 1.0 < c.diff_p95.2, "{:?}", c.diff_p95);
    assert!(c.diff_p95.2 - c.diff_p95.1 < 0.5 * (u.diff_p95.2 - u.diff_p95.1));
    // One value (pair) gives no interval, not a zero-width one that excludes 0.
    let one = compare_paired("x", &[(1.0, 2.0)], 3);
    assert!(one.diff_mean.1.is_nan() && one.diff_p95.1.is_nan());
    let one = compare_samples("x", &[1.0], &[2.0], 3);
    assert!(one.diff_mean.1.is_nan() && one.diff_p95.1.is_nan());
}

#[test]
fn compare_binary_finds_no_difference_between_seeds_and_finds_a_stronger_current() {
    let dir = tmp("compare_smoke");
    let run = |cfg: &str, seed: &str, name: &str| {
        let out = dir.join(name);
        let o = gyromc(&[
            "run",
            cfg,
            "--runs",
            "150",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let a = run("configs/smoke.toml", "1", "a");
    let b = run("configs/smoke.toml", "2", "b");
    let strong = dir.join("strong.toml");
    std::fs::write(
        &strong,
        std::fs::read_to_string("configs/smoke.toml")
            .unwrap()
            .replace(
                "drift_kn = { dist = \"uniform\", low = 0.0, high = 1.0 }",
                "drift_kn = { dist = \"uniform\", low = 1.0, high = 2.0 }",
            ),
    )
    .unwrap();
    let c = run(strong.to_str().unwrap(), "1", "c");

    let table = dir.join("cmp");
    let o = gyromc(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(md.contains("| `position_error_final_nmi` |"), "{md}");
    // Seeds 1 and 2: independent samples, and the table says so.
    assert!(
        md.contains("Design: unpaired: seeds differ (1 and 2)"),
        "{md}"
    );
    assert_eq!(
        std::fs::read_to_string(table.join("compare.md")).unwrap(),
        md
    );
    let df = ParquetReader::new(std::fs::File::open(table.join("compare.parquet")).unwrap())
        .finish()
        .unwrap();
    let q = df.column("quantity").unwrap().str().unwrap().clone();
    let f = |c: &str| df.column(c).unwrap().f64().unwrap().clone();
    let (ks_p, lo, hi) = (f("ks_p"), f("diff_mean_lo"), f("diff_mean_hi"));
    let i = (0..df.height())
        .find(|&i| q.get(i) == Some("position_error_final_nmi"))
        .unwrap();
    // Same study, independent seeds: the position error's mean difference interval holds 0
    // and KS does not reject.
    assert!(lo.get(i).unwrap() < 0.0 && 0.0 < hi.get(i).unwrap());
    assert!(ks_p.get(i).unwrap() > 0.05, "{}", ks_p.get(i).unwrap());

    // Current 1–2 kn instead of 0–1 kn over 12 h: about 6 nmi more error on average.
    let o = gyromc(&[
        "compare",
        a.to_str().unwrap(),
        c.to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let df = ParquetReader::new(std::fs::File::open(table.join("compare.parquet")).unwrap())
        .finish()
        .unwrap();
    let f = |c: &str| df.column(c).unwrap().f64().unwrap().get(i).unwrap();
    assert!(
        f("diff_mean_lo") > 3.0 && f("diff_p95_lo") > 3.0,
        "{} {}",
        f("diff_mean_lo"),
        f("diff_p95_lo")
    );
    assert!(f("ks_p") < 1e-6);
    // Same seed and runs: paired, and the table says so.
    let design = df.column("design").unwrap().str().unwrap().clone();
    assert!((0..df.height()).all(|i| design.get(i) == Some("paired")));
    // A missing directory is named.
    let o = gyromc(&["compare", a.to_str().unwrap(), "results/none_such"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("results/none_such"));
}

fn run_smoke(
    dir: &std::path::Path,
    name: &str,
    cfg: &str,
    runs: &str,
    seed: &str,
) -> std::path::PathBuf {
    let out = dir.join(name);
    let o = gyromc(&[
        "run",
        cfg,
        "--runs",
        runs,
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        o.status.code() == Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

#[test]
fn compare_paired_interval_is_narrower_than_welch_on_the_same_voyages_and_zero_for_untouched_quantities(
) {
    // Damping +15 % on the same seed: the paired interval of the heading-RMS difference is
    // several times narrower than Welch's on an other-seed B; the distance run, which the
    // damping does not touch, differs by exactly 0 with interval [0, 0].
    let dir = tmp("compare_paired");
    let damped = dir.join("damped.toml");
    std::fs::write(
        &damped,
        std::fs::read_to_string("configs/smoke.toml")
            .unwrap()
            .replace(
                "nominal = 96.0, tol_pct = 10.0",
                "nominal = 110.0, tol_pct = 10.0",
            ),
    )
    .unwrap();
    let a = run_smoke(&dir, "a", "configs/smoke.toml", "200", "5");
    let b = run_smoke(&dir, "b", damped.to_str().unwrap(), "200", "5");
    let b2 = run_smoke(&dir, "b2", damped.to_str().unwrap(), "200", "6");
    let paired = gyromc::report::compare::compare_dirs(&a, &b).unwrap();
    let unpaired = gyromc::report::compare::compare_dirs(&a, &b2).unwrap();
    assert_eq!(paired.design, Design::Paired);
    assert_eq!(unpaired.design, Design::Unpaired);
    let row = |c: &gyromc::report::compare::CompareResult, q: &str| {
        c.rows.iter().find(|r| r.quantity == q).unwrap().clone()
    };
    let width = |c: &gyromc::report::compare::Comparison| c.diff_mean.2 - c.diff_mean.1;
    let (p, u) = (
        row(&paired, "heading_error_rms_deg"),
        row(&unpaired, "heading_error_rms_deg"),
    );
    eprintln!(
        "heading rms: paired ±{} unpaired ±{}",
        width(&p) / 2.0,
        width(&u) / 2.0
    );
    assert!(width(&p) < 0.5 * width(&u));
    assert!(
        p.diff_mean.1 > 0.0,
        "more damping, more RMS: {:?}",
        p.diff_mean
    );
    let dist = row(&paired, "distance_run_nmi");
    assert_eq!(dist.diff_mean, (0.0, 0.0, 0.0));
    let d2 = row(&unpaired, "distance_run_nmi").diff_mean;
    assert!(d2.1 < 0.0 && 0.0 < d2.2, "{d2:?}");
}

#[test]
fn compare_refuses_other_systems_incomplete_dirs_and_nothing_in_common_and_gives_no_interval_for_one_run(
) {
    let dir = tmp("compare_refuse");
    let a = run_smoke(&dir, "a", "configs/smoke.toml", "1", "1");
    let b = run_smoke(&dir, "b", "configs/smoke.toml", "1", "2");
    // One run each: no interval ("—"), and exit 0.
    let o = gyromc(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0));
    let md = String::from_utf8_lossy(&o.stdout).to_string();
    let line = md
        .lines()
        .find(|l| l.starts_with("| `heading_error_rms_deg`"))
        .unwrap();
    let cells: Vec<&str> = line.split('|').map(str::trim).collect();
    assert_eq!(cells[6], "—", "{line}");
    assert_eq!(cells[10], "—", "{line}");
    // Another system: exit 2 with both named.
    let t = run_smoke(&dir, "t", "configs/gyrotheodolite.toml", "20", "1");
    let o = gyromc(&["compare", a.to_str().unwrap(), t.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("marine_gyrocompass") && err.contains("gyro_theodolite"),
        "{err}"
    );
    // No per-run quantity in common (a manifest whose per-run list is edited away): exit 2.
    let c = dir.join("c");
    std::fs::create_dir_all(&c).unwrap();
    for f in std::fs::read_dir(&b).unwrap() {
        let f = f.unwrap().path();
        if f.is_file() {
            std::fs::copy(&f, c.join(f.file_name().unwrap())).unwrap();
        }
    }
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(c.join("manifest.json")).unwrap()).unwrap();
    m["quantities"]["per_run"] = serde_json::json!([]);
    std::fs::write(c.join("manifest.json"), m.to_string()).unwrap();
    let o = gyromc(&["compare", a.to_str().unwrap(), c.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no per-run quantity in common"), "{err}");
    // Without its manifest the directory is incomplete: refused, exit 1, the file named.
    std::fs::remove_file(c.join("manifest.json")).unwrap();
    let o = gyromc(&["compare", a.to_str().unwrap(), c.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("manifest.json"), "{err}");
}
