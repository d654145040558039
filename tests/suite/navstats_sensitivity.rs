//! Sensitivity measures against models with known answers: Spearman and standardised
//! regression coefficients on a linear model, Sobol indices on the Ishigami function.

use gyromc::stats::sensitivity::{analyse, spearman};
use gyromc::stats::sobol::sobol_indices;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Uniform};

#[test]
fn src_and_spearman_of_a_linear_model_match_its_coefficients() {
    // y = 3 x₁ + 2 x₂ − x₃ + 0·x₄ + ε, x₁ ~ N(0, 1), x₂ ~ U(0, 2), x₃ ~ N(0, 2²), x₄ ~ N(0, 1),
    // ε ~ N(0, 0.5²). σ_y² = 9 + 4/3 + 4 + 0.25; SRCᵢ = bᵢ σᵢ/σ_y; R² = 1 − 0.25/σ_y².
    let n = 20_000;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let std = Normal::new(0.0, 1.0).unwrap();
    let uni = Uniform::new(0.0, 2.0).unwrap();
    let x1: Vec<f64> = (0..n).map(|_| std.sample(&mut rng)).collect();
    let x2: Vec<f64> = (0..n).map(|_| uni.sample(&mut rng)).collect();
    let x3: Vec<f64> = (0..n).map(|_| 2.0 * std.sample(&mut rng)).collect();
    let x4: Vec<f64> = (0..n).map(|_| std.sample(&mut rng)).collect();
    let y: Vec<f64> = (0..n)
        .map(|i| 3.0 * x1[i] + 2.0 * x2[i] - x3[i] + 0.5 * std.sample(&mut rng))
        .collect();
    let var_y: f64 = 9.0 + 4.0 / 3.0 + 4.0 + 0.25;
    let sy = var_y.sqrt();
    let want = [3.0 / sy, 2.0 * (1.0 / 3.0_f64).sqrt() / sy, -2.0 / sy, 0.0];
    let names: Vec<String> = ["x1", "x2", "x3", "x4"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let (rows, r2) = analyse(&names, &[x1.clone(), x2, x3.clone(), x4], &y);
    eprintln!("R² {r2}; {rows:?}");
    assert!((r2 - (1.0 - 0.25 / var_y)).abs() < 0.003, "R² {r2}");
    for r in &rows {
        let i = names.iter().position(|n| *n == r.input).unwrap();
        assert!(
            (r.src - want[i]).abs() < 0.01,
            "{}: SRC {} want {}",
            r.input,
            r.src,
            want[i]
        );
    }
    // Tornado order: |SRC| 0.786 (x1), 0.524 (x3), 0.302 (x2), 0 (x4).
    let order: Vec<&str> = rows.iter().map(|r| r.input.as_str()).collect();
    assert_eq!(order, ["x1", "x3", "x2", "x4"]);
    // Spearman of jointly normal pairs: (6/π) asin(r/2) (Pearson 1907); y is nearly normal.
    let rho_want = |r: f64| 6.0 / std::f64::consts::PI * (r / 2.0).asin();
    assert!((spearman(&x1, &y) - rho_want(want[0])).abs() < 0.02);
    assert!((spearman(&x3, &y) - rho_want(want[2])).abs() < 0.02);
    let x4_rho = rows.iter().find(|r| r.input == "x4").unwrap().spearman;
    assert!(x4_rho.abs() < 0.03, "{x4_rho}");
}

#[test]
fn sobol_indices_of_ishigami_match_the_analytic_values() {
    // f = sin x₁ + a sin² x₂ + b x₃⁴ sin x₁, xᵢ ~ U(−π, π), a = 7, b = 0.1 (Ishigami & Homma
    // 1990): S = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
    let pi = std::f64::consts::PI;
    let f = |u: &[f64]| {
        let x: Vec<f64> = u.iter().map(|v| -pi + 2.0 * pi * v).collect();
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    };
    let s = sobol_indices(f, 3, 50_000, 2024);
    let first = [0.3139, 0.4424, 0.0];
    let total = [0.5576, 0.4424, 0.2437];
    eprintln!("Ishigami S {:?} ST {:?}", s.first_order, s.total);
    for i in 0..3 {
        assert!(
            (s.first_order[i] - first[i]).abs() < 0.03,
            "S{}: {}",
            i + 1,
            s.first_order[i]
        );
        assert!(
            (s.total[i] - total[i]).abs() < 0.03,
            "ST{}: {}",
            i + 1,
            s.total[i]
        );
    }
}

#[test]
fn a_full_circle_angle_enters_as_sin_and_cos_and_recovers_src_of_a_cosine_model() {
    // y = cos θ + 0.3 x, θ ~ U(0°, 360°), x ~ N(0, 1): σ_y² = 0.5 + 0.09. Linear in θ, the
    // correlation is 0 (cos θ is even about 180°): θ ranks last and R² ≈ 0.09/0.59. As sin and
    // cos, SRC(cos θ) = √0.5/σ_y = 0.921, SRC(x) = 0.3/σ_y = 0.391, SRC(sin θ) = 0, R² = 1.
    use gyromc::analysis::{is_periodic_input, sensitivity_table, StudyView};
    use gyromc::record::{MetricId, Role, RunRecord, RunSeries, Unit};
    use gyromc::sampling::dist::Dist;
    let n = 4000;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let uni = Uniform::new(0.0, 360.0).unwrap();
    let std = Normal::new(0.0, 1.0).unwrap();
    let records: Vec<RunRecord> = (0..n)
        .map(|run| {
            let (t, x): (f64, f64) = (uni.sample(&mut rng), std.sample(&mut rng));
            RunRecord {
                run,
                drawn: vec![t, x],
                outcome: Ok(RunSeries {
                    metrics: vec![],
                    summary: vec![t.to_radians().cos() + 0.3 * x],
                }),
            }
        })
        .collect();
    let view = StudyView {
        metrics: vec![],
        summaries: vec![MetricId::new("y_s", Unit::S, Role::Scalar)],
        times_s: vec![],
        output_times_s: vec![],
        settling_window_s: 0.0,
        inputs: vec![("current.set_deg".into(), 0), ("log.bias_kn".into(), 1)],
        verdicts: Vec::new(),
    };
    let sy = 0.59_f64.sqrt();
    let data = gyromc::analysis::StudyData::from_records(&view, &records);
    let rows = sensitivity_table(&view, &data, &["current.set_deg".to_string()]);
    let get = |i: &str| rows.iter().find(|r| r.input == i).unwrap();
    eprintln!("{rows:?}");
    assert_eq!(rows.len(), 3);
    assert_eq!(get("cos(current.set_deg)").rank, 1);
    assert_eq!(get("cos(current.set_deg)").transform, Some("cos"));
    assert_eq!(get("sin(current.set_deg)").parameter, "current.set_deg");
    assert!((get("cos(current.set_deg)").src - 0.5_f64.sqrt() / sy).abs() < 0.01);
    assert!((get("log.bias_kn").src - 0.3 / sy).abs() < 0.01);
    assert!(get("sin(current.set_deg)").src.abs() < 0.02);
    assert!((rows[0].r2 - 1.0).abs() < 1e-9);
    let linear = sensitivity_table(&view, &data, &[]);
    assert_eq!(linear[0].input, "log.bias_kn");
    assert!(
        (linear[0].r2 - 0.09 / 0.59).abs() < 0.03,
        "{}",
        linear[0].r2
    );
    // The rule: degrees (path suffix `_deg`) and a span of at least 90°.
    let u = |low, high| Dist::Uniform { low, high };
    assert!(is_periodic_input("current.set_deg", &u(0.0, 360.0)));
    assert!(is_periodic_input(
        "vessel.legs[0].course_deg",
        &u(0.0, 90.0)
    ));
    assert!(!is_periodic_input(
        "vessel.legs[0].course_deg",
        &u(40.0, 50.0)
    ));
    assert!(!is_periodic_input(
        "compass.drift_tilt.bias_deg_h",
        &u(0.0, 360.0)
    ));
    assert!(!is_periodic_input(
        "vessel.legs[0].speed_kn",
        &u(0.0, 360.0)
    ));
    let normal = |std| Dist::Normal { mean: 0.0, std };
    assert!(!is_periodic_input("compass.alpha0_deg", &normal(10.0)));
    assert!(is_periodic_input("compass.alpha0_deg", &normal(15.0)));
}
