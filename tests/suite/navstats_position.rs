//! Position and heading statistics against closed forms: a circular normal's CEP, R95 and DRMS
//! (1.1774σ, 2.4477σ, 1.4142σ), a biased elliptical normal's fitted radii against a large
//! sample, the error ellipse, and wrap-aware heading statistics across ±180°.

use gyromc::stats::circular::circular_stats;
use gyromc::stats::estimate::{angle_unit_rad, Sample, Statistic};
use gyromc::stats::position::{growth_rate, position_stats};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn normals(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = Normal::new(0.0, 1.0).unwrap();
    (0..n).map(|_| d.sample(&mut rng)).collect()
}

#[test]
fn circular_normal_cep_r95_drms_match_1_1774_2_4477_1_4142_sigma() {
    // σ = 2 nmi per axis, 200 000 fixes: the empirical CEP's standard error is ≈ 0.2 %.
    let sigma = 2.0;
    let north: Vec<f64> = normals(200_000, 1).iter().map(|x| sigma * x).collect();
    let east: Vec<f64> = normals(200_000, 2).iter().map(|x| sigma * x).collect();
    let s = position_stats(&north, &east, 0.95).unwrap();
    let rel = |got: f64, want: f64| (got / (want * sigma) - 1.0).abs();
    eprintln!(
        "CEP/σ {:.5} (fit {:.5}), R95/σ {:.5} (fit {:.5}), DRMS/σ {:.5} (fit {:.5})",
        s.cep.value / sigma,
        s.cep_normal / sigma,
        s.r95.value / sigma,
        s.r95_normal / sigma,
        s.drms.value / sigma,
        s.drms_normal / sigma
    );
    // Empirical: within 1 % (5 standard errors).
    assert!(rel(s.cep.value, 1.1774) < 0.01, "CEP {}", s.cep.value);
    assert!(rel(s.r95.value, 2.4477) < 0.01, "R95 {}", s.r95.value);
    assert!(
        rel(s.drms.value, std::f64::consts::SQRT_2) < 0.01,
        "DRMS {}",
        s.drms.value
    );
    // Fitted normal: the covariance is estimated to 0.3 %, so the radii to 0.5 %.
    assert!(
        rel(s.cep_normal, 1.1774) < 0.005,
        "CEP fit {}",
        s.cep_normal
    );
    assert!(
        rel(s.r95_normal, 2.4477) < 0.005,
        "R95 fit {}",
        s.r95_normal
    );
    assert!(
        rel(s.drms_normal, std::f64::consts::SQRT_2) < 0.005,
        "DRMS fit {}",
        s.drms_normal
    );
    // The intervals hold the true values.
    assert!(s.cep.lo < 1.1774 * sigma && 1.1774 * sigma < s.cep.hi);
    assert!(s.r95.lo < 2.4477 * sigma && 2.4477 * sigma < s.r95.hi);
    // Circular: axes equal within 1 %.
    assert!((s.ellipse.major_1sigma / s.ellipse.minor_1sigma - 1.0) < 0.01);
}

#[test]
fn elliptical_biased_normal_fitted_radii_match_a_large_sample_and_its_ellipse() {
    // σ₁ = 3 along azimuth 30°, σ₂ = 1, bias (north 1, east −0.5): not circular, so CEP is
    // not 1.1774·σ of anything; the fitted normal must agree with the sample itself.
    let (u, v) = (normals(200_000, 3), normals(200_000, 4));
    let th = 30f64.to_radians();
    let (st, ct) = th.sin_cos();
    let north: Vec<f64> = u
        .iter()
        .zip(&v)
        .map(|(a, b)| 1.0 + 3.0 * a * ct - b * st)
        .collect();
    let east: Vec<f64> = u
        .iter()
        .zip(&v)
        .map(|(a, b)| -0.5 + 3.0 * a * st + b * ct)
        .collect();
    let s = position_stats(&north, &east, 0.95).unwrap();
    eprintln!(
        "fit/empirical: CEP {:.5}, R95 {:.5}; {:?}",
        s.cep_normal / s.cep.value,
        s.r95_normal / s.r95.value,
        s.ellipse
    );
    assert!(
        (s.cep_normal / s.cep.value - 1.0).abs() < 0.01,
        "{} {}",
        s.cep_normal,
        s.cep.value
    );
    assert!(
        (s.r95_normal / s.r95.value - 1.0).abs() < 0.01,
        "{} {}",
        s.r95_normal,
        s.r95.value
    );
    assert!((s.drms_normal / s.drms.value - 1.0).abs() < 0.002);
    assert!(
        (s.ellipse.major_1sigma - 3.0).abs() < 0.03,
        "{:?}",
        s.ellipse
    );
    assert!(
        (s.ellipse.minor_1sigma - 1.0).abs() < 0.01,
        "{:?}",
        s.ellipse
    );
    assert!(
        (s.ellipse.orientation_deg - 30.0).abs() < 0.5,
        "{:?}",
        s.ellipse
    );
    assert!((s.fit.mean_north - 1.0).abs() < 0.02 && (s.fit.mean_east + 0.5).abs() < 0.02);
    // Empirical and fitted differ from the circular-normal rule: CEP/DRMS is not 1.1774/1.4142.
    assert!(
        (s.cep.value / s.drms.value - 1.1774 / std::f64::consts::SQRT_2).abs() > 0.02,
        "{}",
        s.cep.value / s.drms.value
    );
}

#[test]
fn growth_rate_is_the_least_squares_slope() {
    let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.25).collect();
    let y: Vec<f64> = t.iter().map(|t| 0.8 * t + 3.0).collect();
    assert!((growth_rate(&t, &y) - 0.8).abs() < 1e-12);
}

#[test]
fn heading_statistics_are_wrap_aware_across_180_degrees() {
    // Heading errors N(179.5°, 1°) wrapped to (−180°, 180°]: about half are near −180°.
    let deg: Vec<f64> = normals(50_000, 5)
        .iter()
        .map(|x| {
            let d = 179.5 + x;
            if d > 180.0 {
                d - 360.0
            } else {
                d
            }
        })
        .collect();
    let rad: Vec<f64> = deg.iter().map(|d| d.to_radians()).collect();
    let c = circular_stats(&rad);
    assert!(
        (c.mean_rad.to_degrees() - 179.5).abs() < 0.05,
        "{}",
        c.mean_rad.to_degrees()
    );
    // √(−2 ln R̄) = σ exactly for a wrapped normal: within 1 %.
    assert!(
        (c.std_rad.to_degrees() - 1.0).abs() < 0.01,
        "{}",
        c.std_rad.to_degrees()
    );
    // The linear mean is meaningless here.
    let linear = deg.iter().sum::<f64>() / deg.len() as f64;
    assert!(linear.abs() < 150.0);
    // Through the shared statistic vocabulary, in degrees and arcminutes.
    let s = Sample::new(deg.iter().copied(), angle_unit_rad("deg"));
    let std_deg = s
        .estimate(&Statistic::parse("circular_std").unwrap())
        .unwrap()
        .value;
    let std_arcmin = s
        .estimate(&Statistic::parse("circular_std_arcmin").unwrap())
        .unwrap()
        .value;
    assert!((std_arcmin - 60.0 * std_deg).abs() < 1e-9);
    // |error| ≤ 180°, and its p05 is near 180 − 0.5 − 1.645·1 … i.e. about 177.9°.
    let p05 = s
        .estimate(&Statistic::parse("abs_p05").unwrap())
        .unwrap()
        .value;
    assert!(p05 > 177.0 && p05 < 179.0, "{p05}");
}
