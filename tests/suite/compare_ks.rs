//! `gyromc compare`: the two-sample KS test and the difference intervals against samples with
//! a known shift, and the binary on two smoke results (same study, other seed: no difference
//! detected; a stronger current: a larger position error detected).

use crate::common::{gyromc, tmp};

use gyromc::report::compare::compare_samples;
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
    // A missing directory is named.
    let o = gyromc(&["compare", a.to_str().unwrap(), "results/none_such"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("results/none_such"));
}
