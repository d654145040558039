//! The 95 % intervals of SRC and Spearman's ρ and the "runs for p95 ±X %" estimate against
//! simulation: many studies drawn from a model with a known answer, the intervals' coverage
//! and the achieved precision measured.

use gyromc::stats::order::{min_runs_for_closed_interval, runs_for_quantile_precision};
use gyromc::stats::percentile_sorted;
use gyromc::stats::sensitivity::analyse;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal, Normal};

/// One study of `n` runs of y = 0.5 x₁ + 0·x₂ + (1 + |x₁|) ε/2 (heteroskedastic, so the
/// textbook σ²(XᵀX)⁻¹ would be wrong): the true SRC of x₁ is 0.5/σ_y, of x₂ 0.
fn study(n: usize, seed: u64) -> (Vec<String>, Vec<Vec<f64>>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let std = Normal::new(0.0, 1.0).unwrap();
    let x1: Vec<f64> = (0..n).map(|_| std.sample(&mut rng)).collect();
    let x2: Vec<f64> = (0..n).map(|_| std.sample(&mut rng)).collect();
    let y: Vec<f64> = (0..n)
        .map(|i| 0.5 * x1[i] + 0.5 * (1.0 + x1[i].abs()) * std.sample(&mut rng))
        .collect();
    (vec!["x1".into(), "x2".into()], vec![x1, x2], y)
}

#[test]
fn src_and_spearman_intervals_cover_the_truth_about_95_percent_of_the_time() {
    // Var((1 + |x|) ε/2) = E(1 + |x|)²/4 = (1 + 2√(2/π) + 1)/4; σ_y² = 0.25 + that.
    let noise_var = (2.0 + 2.0 * (2.0 / std::f64::consts::PI).sqrt()) / 4.0;
    let src_true = 0.5 / (0.25 + noise_var).sqrt();
    // 400 studies of 200 runs: coverage of a 95 % interval is 0.95 ± 0.011 (binomial SE).
    let (mut src_hits, mut zero_hits, mut noise) = (0, 0, 0);
    let studies = 400;
    let mut rho1 = Vec::new();
    for s in 0..studies {
        let (names, x, y) = study(200, 1000 + s);
        let (rows, _) = analyse(&names, &x, &y);
        let r1 = rows.iter().find(|r| r.input == "x1").unwrap();
        let r2 = rows.iter().find(|r| r.input == "x2").unwrap();
        src_hits += usize::from(r1.src_ci.0 <= src_true && src_true <= r1.src_ci.1);
        zero_hits += usize::from(r2.src_ci.0 <= 0.0 && 0.0 <= r2.src_ci.1);
        noise += usize::from(r2.is_noise());
        assert!(!r1.is_noise(), "x1's effect is 6 standard errors: {r1:?}");
        rho1.push((r1.spearman, r1.spearman_ci));
    }
    let rate = |k: usize| k as f64 / studies as f64;
    eprintln!(
        "SRC coverage {} (x1), {} (x2 = 0); x2 marked noise {}",
        rate(src_hits),
        rate(zero_hits),
        rate(noise)
    );
    assert!(
        (0.92..=0.98).contains(&rate(src_hits)),
        "{}",
        rate(src_hits)
    );
    assert!(
        (0.92..=0.98).contains(&rate(zero_hits)),
        "{}",
        rate(zero_hits)
    );
    // x2 has no effect: marked noise unless an interval excludes 0 by chance (≤ ~10 %).
    assert!(rate(noise) > 0.88, "{}", rate(noise));
    // ρ's true value is the mean over the studies to within its Monte Carlo error. The
    // Fisher-z variance 1.06/(n − 3) is that of a bivariate normal: with the spread of y
    // growing with |x₁| the intervals hold ρ less often (about 90 %), which the docs say.
    let rho_true = rho1.iter().map(|r| r.0).sum::<f64>() / studies as f64;
    let covered = rho1
        .iter()
        .filter(|(_, ci)| ci.0 <= rho_true && rho_true <= ci.1)
        .count();
    eprintln!(
        "heteroskedastic: rho {rho_true}, coverage {}",
        rate(covered)
    );
    assert!((0.85..=0.985).contains(&rate(covered)), "{}", rate(covered));
    // Bivariate normal (y = 0.5 x₁ + ε): Pearson r = 0.5/√1.25, Spearman's ρ =
    // (6/π) asin(r/2) = 0.4303; the intervals hold it about 95 % of the time.
    let r = 0.5 / 1.25_f64.sqrt();
    let rho_normal = 6.0 / std::f64::consts::PI * (r / 2.0).asin();
    let std = Normal::new(0.0, 1.0).unwrap();
    let covered = (0..studies)
        .filter(|s| {
            let mut rng = ChaCha8Rng::seed_from_u64(5000 + s);
            let x1: Vec<f64> = (0..200).map(|_| std.sample(&mut rng)).collect();
            let y: Vec<f64> = x1.iter().map(|x| 0.5 * x + std.sample(&mut rng)).collect();
            let (rows, _) = analyse(&["x1".to_string()], &[x1], &y);
            let ci = rows[0].spearman_ci;
            ci.0 <= rho_normal && rho_normal <= ci.1
        })
        .count();
    eprintln!(
        "bivariate normal: rho {rho_normal}, coverage {}",
        rate(covered)
    );
    assert!((0.92..=0.98).contains(&rate(covered)), "{}", rate(covered));
}

#[test]
fn runs_for_p95_within_5_percent_achieve_that_precision_in_simulated_studies() {
    // Lognormal(0, σ = 0.5): p95 = exp(0.5 · 1.6449). From a pilot of 2 000 runs, the runs
    // for a 95 % half-width of 5 % of p95; then 2 000 studies of that many runs: 1.96 times
    // the spread of their p95 over the true p95 is the half-width achieved.
    let d = LogNormal::new(0.0, 0.5).unwrap();
    let truth = (0.5_f64 * 1.644_853_626_951_472_2).exp();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut pilot: Vec<f64> = (0..2000).map(|_| d.sample(&mut rng)).collect();
    pilot.sort_unstable_by(f64::total_cmp);
    let m = runs_for_quantile_precision(&pilot, 0.95, 0.05, 0.95).unwrap();
    // Asymptotic value: 1.96² · 0.05 · 0.95 / (0.05² f(ξ)² ξ²) with f(ξ) = φ(1.645)/(0.5 ξ):
    // 1.96² · 0.0475 · 0.25 / (0.05² · 0.10314²) = 1716.
    eprintln!("runs for p95 ±5 %: {m}");
    assert!((1200..=2600).contains(&m), "{m}");
    let estimates: Vec<f64> = (0..2000)
        .map(|_| {
            let mut s: Vec<f64> = (0..m).map(|_| d.sample(&mut rng)).collect();
            s.sort_unstable_by(f64::total_cmp);
            percentile_sorted(&s, 0.95)
        })
        .collect();
    let mean = estimates.iter().sum::<f64>() / estimates.len() as f64;
    let sd = (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>()
        / (estimates.len() - 1) as f64)
        .sqrt();
    let achieved = 1.96 * sd / truth;
    eprintln!("achieved relative half-width {achieved}");
    assert!((0.04..=0.06).contains(&achieved), "{achieved}");
    // An output that hardly varies (1000 ± 0.1) does not get "3 runs": no run count below
    // the fewest for which the p95's distribution-free interval is closed (72).
    assert_eq!(min_runs_for_closed_interval(0.95, 0.95), 72);
    let narrow = Normal::new(1000.0, 0.1).unwrap();
    let mut s: Vec<f64> = (0..200).map(|_| narrow.sample(&mut rng)).collect();
    s.sort_unstable_by(f64::total_cmp);
    assert_eq!(runs_for_quantile_precision(&s, 0.95, 0.05, 0.95), Some(72));
}
