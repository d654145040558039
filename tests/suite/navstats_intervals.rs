//! Confidence statements by simulation against their nominal levels: the order-statistic
//! percentile interval's coverage, Wilks's 59 runs for 95 %/95 %, and the run count an
//! interval width needs.

use gyromc::stats::order::{
    mean_ci, percentile_ci_sorted, percentile_ranks, runs_for_half_width, upper_tolerance_rank,
    wilks_min_runs,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Exponential(1) quantile: −ln(1 − p).
fn exp_quantile(p: f64) -> f64 {
    -(1.0 - p).ln()
}

#[test]
fn percentile_interval_coverage_by_simulation_is_close_to_nominal() {
    // 4 000 studies of n = 200 skewed (exponential) runs each, for p50 and p95. The interval is
    // distribution-free: its exact coverage B(u − 1) − B(l − 1) is ≥ 95 % and, for n = 200,
    // at most 97 %; the simulated coverage must match the exact one within 3 binomial SE.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (n, studies) = (200, 4000);
    for p in [0.5, 0.95] {
        let exact = percentile_ranks(n, p, 0.95).coverage;
        assert!(
            (0.95..0.97).contains(&exact),
            "p = {p}: exact coverage {exact}"
        );
        let truth = exp_quantile(p);
        let mut hits = 0;
        for _ in 0..studies {
            let mut v: Vec<f64> = (0..n).map(|_| exp_quantile(rng.random::<f64>())).collect();
            v.sort_unstable_by(f64::total_cmp);
            let (lo, hi) = percentile_ci_sorted(&v, p, 0.95);
            if lo <= truth && truth <= hi {
                hits += 1;
            }
        }
        let cov = hits as f64 / studies as f64;
        let se = (exact * (1.0 - exact) / studies as f64).sqrt();
        eprintln!("p = {p}: simulated coverage {cov}, exact {exact}, SE {se:.4}");
        assert!(
            (cov - exact).abs() < 3.0 * se,
            "p = {p}: simulated {cov}, exact {exact}"
        );
    }
}

#[test]
fn wilks_needs_59_runs_for_95_95_and_its_bound_covers_by_simulation() {
    assert_eq!(wilks_min_runs(0.95, 0.95, 1), 59);
    assert_eq!(wilks_min_runs(0.99, 0.95, 1), 299);
    assert_eq!(upper_tolerance_rank(58, 0.95, 0.95), None);
    assert_eq!(upper_tolerance_rank(59, 0.95, 0.95), Some(59));
    // With 59 runs the largest exceeds the population's 95th percentile with probability
    // 1 − 0.95⁵⁹ = 0.9515; simulate 20 000 sets of 59 uniform values.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let trials = 20_000;
    let hits = (0..trials)
        .filter(|_| (0..59).map(|_| rng.random::<f64>()).fold(0.0, f64::max) >= 0.95)
        .count();
    let cov = hits as f64 / trials as f64;
    let exact = 1.0 - 0.95_f64.powi(59);
    eprintln!("Wilks 59 runs: simulated {cov}, exact {exact}");
    assert!(
        (cov - exact).abs() < 3.0 * (exact * (1.0 - exact) / trials as f64).sqrt(),
        "{cov}"
    );
}

#[test]
fn runs_for_a_requested_width_scale_as_one_over_root_n() {
    // Mean of 400 standard normals: half-width ≈ 1.96/√400 = 0.098; halving it needs 4×.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let v: Vec<f64> = (0..400)
        .map(|_| {
            // Box–Muller.
            let (a, b): (f64, f64) = (rng.random(), rng.random());
            (-2.0 * (1.0 - a).ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        })
        .collect();
    let (_, se, lo, hi) = mean_ci(&v, 0.95);
    assert!((se - 0.05).abs() < 0.005, "{se}");
    let half = 0.5 * (hi - lo);
    assert_eq!(runs_for_half_width(400, half, half / 2.0), Some(1600));
    // From the textbook formula N = (z s / h)² with s ≈ 1, h = 0.01: about 38 400.
    let n = runs_for_half_width(400, half, 0.01).unwrap() as f64;
    assert!((n / 38_415.0 - 1.0).abs() < 0.1, "{n}");
}
