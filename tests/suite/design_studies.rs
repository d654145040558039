//! Design studies: sweeps with common random numbers, correlated tolerances, Latin hypercube
//! and Sobol designs, and their config errors.

use crate::common::{gyromc, read_parquet, short_marine_study, tmp};
use gyromc::sampling::Sampler;
use gyromc::stats::normal;
use gyromc::study::{parse_study, Overrides, Study};
use polars::prelude::*;
use std::path::Path;

/// A short marine study with two tolerance parameters (uniform) and a normal drift.
fn base() -> String {
    short_marine_study("design_base", 40, 11)
}

fn study(extra: &str, runs: usize, seed: u64) -> Study {
    let text = format!("{}\n{extra}", base());
    parse_study(
        &text,
        Path::new("design.toml"),
        &Overrides {
            runs: Some(runs),
            seed: Some(seed),
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The drawn values (config units) of parameter `path` in runs 0..runs under the study's plan.
fn draws(s: &Study, path: &str) -> Vec<f64> {
    let p = s.params.iter().find(|p| p.path == path).unwrap();
    (0..s.runs as u64)
        .map(|i| {
            let mut drawn = vec![f64::NAN; s.params.len()];
            let mut sampler = Sampler::with_plan(s.seed, i, &mut drawn, &s.sampling);
            sampler.draw(p).unwrap() / p.to_si
        })
        .collect()
}

/// Position of x in a uniform tolerance nominal ± tol_pct %, as a fraction in (0, 1).
fn unit(x: f64, nominal: f64, tol_pct: f64) -> f64 {
    let half = nominal * tol_pct / 100.0;
    (x - (nominal - half)) / (2.0 * half)
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

const CORRELATED: &str = r#"
[[sampling.correlation]]
parameters = ["compass.pendulosity_n_m", "compass.horizontal_damping_n_m_s"]
matrix = [[1.0, 0.6], [0.6, 1.0]]
"#;

#[test]
fn correlated_tolerances_have_the_requested_normal_score_correlation_and_keep_uniform_marginals() {
    let s = study(CORRELATED, 4000, 5);
    let k: Vec<f64> = draws(&s, "compass.pendulosity_n_m")
        .iter()
        .map(|x| unit(*x, 0.1493, 2.0))
        .collect();
    let c: Vec<f64> = draws(&s, "compass.horizontal_damping_n_m_s")
        .iter()
        .map(|x| unit(*x, 96.0, 10.0))
        .collect();
    // Marginals stay uniform on the tolerance band: inside (0, 1), mean 1/2 (σ/√n = 0.0046),
    // a quarter below 1/4.
    for u in [&k, &c] {
        assert!(u.iter().all(|x| *x > 0.0 && *x < 1.0));
        let mean = u.iter().sum::<f64>() / u.len() as f64;
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
        let q = u.iter().filter(|x| **x < 0.25).count() as f64 / u.len() as f64;
        assert!((q - 0.25).abs() < 0.03, "P(u < 1/4) = {q}");
    }
    // Gaussian copula: the normal scores have correlation ρ = 0.6 (standard error
    // (1 − ρ²)/√n = 0.010; tolerance 4σ), and the uniforms Pearson (6/π) asin(ρ/2) = 0.5823.
    let zk: Vec<f64> = k.iter().map(|u| normal::quantile(*u)).collect();
    let zc: Vec<f64> = c.iter().map(|u| normal::quantile(*u)).collect();
    let rho = pearson(&zk, &zc);
    assert!((rho - 0.6).abs() < 0.04, "normal-score correlation {rho}");
    let r_u = pearson(&k, &c);
    let expected = 6.0 / std::f64::consts::PI * (0.3f64).asin();
    assert!(
        (r_u - expected).abs() < 0.04,
        "uniform correlation {r_u} vs {expected}"
    );
    // Without the correlation block they are independent (|r| < 4/√n = 0.063).
    let i = study("", 4000, 5);
    let r0 = pearson(
        &draws(&i, "compass.pendulosity_n_m"),
        &draws(&i, "compass.horizontal_damping_n_m_s"),
    );
    assert!(r0.abs() < 0.063, "independent r = {r0}");
}

#[test]
fn latin_hypercube_puts_exactly_one_run_in_each_stratum_of_each_parameter() {
    let n = 97;
    let s = study("[sampling]\nmethod = \"latin_hypercube\"\n", n, 3);
    for (path, nominal, tol) in [
        ("compass.pendulosity_n_m", 0.1493, 2.0),
        ("compass.horizontal_damping_n_m_s", 96.0, 10.0),
    ] {
        let mut strata: Vec<usize> = draws(&s, path)
            .iter()
            .map(|x| (unit(*x, nominal, tol) * n as f64).floor() as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "{path}");
    }
    // The normal parameter too: one run per probability stratum of N(0, 0.5°).
    let mut strata: Vec<usize> = draws(&s, "compass.alpha0_deg")
        .iter()
        .map(|x| (normal::cdf(x / 0.5) * n as f64).floor() as usize)
        .collect();
    strata.sort_unstable();
    assert_eq!(strata, (0..n).collect::<Vec<_>>());
}

/// Warnock's L2-star discrepancy of points in the unit square.
fn l2_star_discrepancy(p: &[(f64, f64)]) -> f64 {
    let n = p.len() as f64;
    let a: f64 = p
        .iter()
        .map(|(x, y)| (1.0 - x * x) * (1.0 - y * y))
        .sum::<f64>()
        * (2.0 / 4.0)
        / n;
    let mut b = 0.0;
    for (x1, y1) in p {
        for (x2, y2) in p {
            b += (1.0 - x1.max(*x2)) * (1.0 - y1.max(*y2));
        }
    }
    (1.0 / 9.0 - a + b / (n * n)).sqrt()
}

fn unit_points(s: &Study) -> Vec<(f64, f64)> {
    let k = draws(s, "compass.pendulosity_n_m");
    let c = draws(s, "compass.horizontal_damping_n_m_s");
    k.iter()
        .zip(&c)
        .map(|(a, b)| (unit(*a, 0.1493, 2.0), unit(*b, 96.0, 10.0)))
        .collect()
}

#[test]
fn sobol_points_have_lower_l2_star_discrepancy_than_plain_random() {
    // For N random points E[D²] = (2⁻² − 3⁻²)/N ≈ 0.139/N... Sobol's is O(log N / N).
    let n = 256;
    let mut worse = 0;
    for seed in 0..5 {
        let d_mc = l2_star_discrepancy(&unit_points(&study("", n, seed)));
        let d_sobol = l2_star_discrepancy(&unit_points(&study(
            "[sampling]\nmethod = \"sobol\"\n",
            n,
            seed,
        )));
        assert!(
            d_sobol < 0.5 * d_mc || d_sobol < 0.004,
            "seed {seed}: sobol {d_sobol}, mc {d_mc}"
        );
        if d_sobol >= d_mc {
            worse += 1;
        }
    }
    assert_eq!(worse, 0);
}

#[test]
fn designed_sampling_estimates_a_smooth_mean_with_smaller_error_than_monte_carlo() {
    // f = u_K + u_C² of the two tolerance positions has mean 1/2 + 1/3. Same budget (64 runs),
    // 24 seeds: the RMS error of the sample mean with LHS and Sobol is below half of plain
    // Monte Carlo's (MC: σ_f/√64 ≈ 0.048; stratified designs reach ~0.005).
    let truth = 0.5 + 1.0 / 3.0;
    let rms = |method: &str| {
        let mut ss = 0.0;
        for seed in 0..24 {
            let extra = if method.is_empty() {
                String::new()
            } else {
                format!("[sampling]\nmethod = \"{method}\"\n")
            };
            let pts = unit_points(&study(&extra, 64, 100 + seed));
            let m = pts.iter().map(|(a, b)| a + b * b).sum::<f64>() / pts.len() as f64;
            ss += (m - truth).powi(2);
        }
        (ss / 24.0).sqrt()
    };
    let (mc, lhs, sobol) = (rms(""), rms("latin_hypercube"), rms("sobol"));
    assert!(mc > 0.02 && mc < 0.08, "MC RMS error {mc}");
    assert!(lhs < 0.5 * mc, "LHS {lhs} vs MC {mc}");
    assert!(sobol < 0.5 * mc, "Sobol {sobol} vs MC {mc}");
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// A cell gives the rows of the study as written with its level (the same draws: common
/// random numbers). Repeating a level in the sweep to show it is a config error
/// (two identical cells, differences of exactly 0), so the repeat is a study of its own.
#[test]
fn a_cell_gives_the_rows_of_the_study_with_its_settings_common_random_numbers() {
    let dir = tmp("design_crn");
    let cfg = write(
        &dir,
        "crn.toml",
        &format!(
            "{}\n[sweep]\n[[sweep.variable]]\npath = \"compass.horizontal_damping_n_m_s.tol_pct\"\nlevels = [10.0, 20.0]\n",
            base()
        ),
    );
    let plain = write(&dir, "plain.toml", &base());
    let out = dir.join("out");
    let single = dir.join("single");
    for (cfg, out) in [(&cfg, &out), (&plain, &single)] {
        let o = gyromc(&[
            "run",
            cfg,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--runs",
            "12",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let runs = read_parquet(&out.join("runs.parquet"));
    assert_eq!(runs.height(), 24);
    let cell = |c: u32| {
        let mask = runs.column("cell").unwrap().u32().unwrap().equal(c);
        runs.filter(&mask)
            .unwrap()
            .drop_many(["cell", "compass.horizontal_damping_n_m_s.tol_pct"])
    };
    let (a, b) = (cell(0), cell(1));
    let c = read_parquet(&single.join("runs.parquet"));
    assert_eq!(a.get_column_names(), c.get_column_names());
    assert!(
        a.equals_missing(&c),
        "cell 0 and the study with its settings differ"
    );
    assert!(
        !a.equals_missing(&b),
        "cells 0 and 1 (10 % vs 20 %) are equal"
    );
    // CRN: the 20 % cell's damping draws are the 10 % cell's scaled about the nominal.
    let d = |f: &DataFrame| -> Vec<f64> {
        f.column("compass.horizontal_damping_n_m_s")
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect()
    };
    for (x10, x20) in d(&a).iter().zip(d(&b)) {
        assert!(
            ((x20 - 96.0) - 2.0 * (x10 - 96.0)).abs() < 1e-9,
            "{x10} {x20}"
        );
    }
    // Every table carries the cell; cells.parquet has one row per cell.
    for t in ["stats.parquet", "summary.parquet", "sensitivity.parquet"] {
        assert!(read_parquet(&out.join(t)).column("cell").is_ok(), "{t}");
    }
    let cells = read_parquet(&out.join("cells.parquet"));
    assert_eq!(cells.height(), 2);
    assert!(cells.column("heading_error_final_deg.mean_lo").is_ok());
    // Paired differences between neighbouring levels (10 → 20 from cells 0 and 1).
    let diffs = read_parquet(&out.join("cell_differences.parquet"));
    assert!(diffs.height() > 0);
}

#[test]
fn sweep_and_sampling_config_errors_name_file_key_and_expectation() {
    let dir = tmp("design_errors");
    let cases = [
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compass.no_such_key\"\nlevels = [1.0]\n",
            "`sweep.variable[0].path`",
            "no key",
        ),
        // Typos get the key the file writes, as every other config key does.
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compass.pendulosty_n_m.tol_pct\"\nlevels = [1.0]\n",
            "`sweep.variable[0].path`",
            "did you mean \"compass.pendulosity_n_m\"?",
        ),
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compass.pendulosity_n_m.tol_pcct\"\nlevels = [1.0]\n",
            "`sweep.variable[0].path`",
            "did you mean \"compass.pendulosity_n_m.tol_pct\"?",
        ),
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compas.variant\"\nlevels = [\"horizontal_damping\"]\n",
            "`sweep.variable[0].path`",
            "did you mean \"compass\"?",
        ),
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compass.pendulosity_n_m.tol_pct\"\nlevels = [1.0]\n[sweep.specification]\nquantity = \"heading_error_max_abs_dg\"\nbelow = 3.0\nrequired_probability = 0.9\n",
            "`sweep.specification.quantity`",
            "did you mean \"heading_error_max_abs_deg\"?",
        ),
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compass.pendulosity_n_m.tol_pct\"\nlevels = []\n",
            "`sweep.variable[0].levels`",
            "empty list",
        ),
        (
            "[sweep]\n[[sweep.variable]]\npath = \"compass.pendulosity_n_m.tol_pct\"\nlevels = [1.0, -3.0]\n",
            "compass.pendulosity_n_m",
            "in sweep cell 1",
        ),
        (
            "[[sampling.correlation]]\nparameters = [\"compass.pendulosity_n_m\", \"compass.horizontal_damping_n_m_s\"]\nmatrix = [[1.0, 1.2], [1.2, 1.0]]\n",
            "`sampling.correlation[0].matrix`",
            "[−1, 1]",
        ),
        (
            "[[sampling.correlation]]\nparameters = [\"compass.pendulosity_n_m\", \"compass.horizontal_damping_n_m_s\", \"compass.alpha0_deg\"]\nmatrix = [[1.0, 0.9, 0.9], [0.9, 1.0, -0.9], [0.9, -0.9, 1.0]]\n",
            "`sampling.correlation[0].matrix`",
            "positive-definite",
        ),
        (
            "[[sampling.correlation]]\nparameters = [\"compass.pendulosity_n_m\", \"compass.spin_momentum_n_m_s\"]\nmatrix = [[1.0, 0.5], [0.5, 1.0]]\n",
            "`sampling.correlation[0].parameters`",
            "fixed",
        ),
    ];
    for (i, (extra, key, reason)) in cases.iter().enumerate() {
        let cfg = write(
            &dir,
            &format!("bad{i}.toml"),
            &format!("{}\n{extra}", base()),
        );
        let o = gyromc(&["check", &cfg]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(&format!("bad{i}.toml")), "case {i}: {err}");
        assert!(err.contains(key) && err.contains(reason), "case {i}: {err}");
    }
}

mod saltelli {
    //! A two-input linear test system y = a + 2b, a, b ~ U(−1, 1): Var = 1/3 + 4/3, so the
    //! Sobol indices are S_a = ST_a = 0.2 and S_b = ST_b = 0.8.
    use gyromc::config::{ConfigError, Section};
    use gyromc::grid::StudyGrid;
    use gyromc::record::{MetricId, Role, RunFailure, RunSeries, Unit};
    use gyromc::sampling::{Domain, Param, Sampler};
    use gyromc::systems::{System, SystemKind, REGISTRY};
    use std::path::Path;

    #[derive(Debug)]
    struct Linear {
        a: Param,
        b: Param,
    }

    fn read(root: &Section, _: &StudyGrid) -> Result<Box<dyn System>, ConfigError> {
        let s = root.required_section("linear")?;
        let a = s.param("a_deg", None, 1.0, Domain::ANY)?;
        let b = s.param("b_deg", None, 1.0, Domain::ANY)?;
        s.finish()?;
        Ok(Box::new(Linear { a, b }))
    }

    impl System for Linear {
        fn name(&self) -> &'static str {
            "linear"
        }
        fn metrics(&self) -> Vec<MetricId> {
            vec![MetricId::new("y_deg", Unit::Deg, Role::Angle)]
        }
        fn summaries(&self) -> Vec<MetricId> {
            vec![MetricId::new("y_final_deg", Unit::Deg, Role::Angle)]
        }
        fn initial_conditions(&self) -> Vec<&Param> {
            vec![]
        }
        fn steps_per_run(&self, _: &StudyGrid) -> usize {
            1
        }
        fn simulate(&self, grid: &StudyGrid, s: &mut Sampler) -> Result<RunSeries, RunFailure> {
            let y = s.draw(&self.a)? + 2.0 * s.draw(&self.b)?;
            Ok(RunSeries {
                metrics: vec![vec![y; grid.output_count()]],
                summary: vec![y],
            })
        }
        fn config_json(&self) -> serde_json::Value {
            serde_json::json!({ "system": "linear" })
        }
        fn as_any(&self) -> &dyn std::any::Any {
            self
        }
    }

    #[test]
    fn saltelli_design_recovers_the_sobol_indices_of_a_linear_model() {
        let text = r#"
[study]
name = "linear"
system = "linear"
runs = 1024
seed = 9
duration_h = 1.0
step_s = 600.0
output_interval_s = 3600.0
[linear]
a_deg = { dist = "uniform", low = -1.0, high = 1.0 }
b_deg = { dist = "uniform", low = -1.0, high = 1.0 }
[sampling]
method = "saltelli"
"#;
        let mut registry = REGISTRY.to_vec();
        registry.push(SystemKind {
            name: "linear",
            description: "y = a + 2b",
            read,
        });
        let study = gyromc::study::parse_study_with(
            text,
            Path::new("linear.toml"),
            &Default::default(),
            &registry,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        // runs = N is Saltelli's base: N (d + 2) = 1024 · 4 runs.
        assert_eq!(study.runs, 4096);
        let run = gyromc::runner::run_study(&study, 0..study.runs, 2, &|| {}).unwrap();
        let data = gyromc::analysis::StudyData::from_records(&study.view(), &run.records);
        let rows = gyromc::analysis::sobol_table(&study.view(), &data, 1024);
        let get = |input: &str| rows.iter().find(|r| r.input == input).unwrap();
        let (a, b) = (get("linear.a_deg"), get("linear.b_deg"));
        // Scrambled-Sobol estimates at N = 1024 are within ±0.03 of the exact indices.
        for (r, exact) in [(a, 0.2), (b, 0.8)] {
            assert!((r.first_order - exact).abs() < 0.03, "{r:?}");
            assert!((r.total - exact).abs() < 0.03, "{r:?}");
        }
    }
}

#[test]
fn the_shipped_sweep_runs_reports_and_allocates_every_line_of_cells() {
    let out = tmp("design_shipped_sweep");
    let o = gyromc(&[
        "run",
        "configs/pendulosity_damping_sweep.toml",
        "--runs",
        "60",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("12 cells × 60 runs"), "{stdout}");
    let cells = read_parquet(&out.join("cells.parquet"));
    assert_eq!(cells.height(), 12);
    // Allocation: 3 lines for the pendulosity tolerance (one per damping level), 4 for damping.
    let a = read_parquet(&out.join("allocation.parquet"));
    assert_eq!(a.height(), 7);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["runs"].as_u64(), Some(720));
    assert_eq!(m["sweep"]["cells"].as_array().unwrap().len(), 12);
    let r = gyromc(&["report", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in [
        "## Design cells",
        "## Tolerance allocation",
        "paired differences",
    ] {
        assert!(md.contains(section), "{section} missing");
    }
    assert!(out.join("plots/sweep_pass_probability.png").exists());
    // Two swept variables: a heat map too.
    assert!(out.join("plots/sweep_heat_map.png").exists());
}

/// A `[sweep.specification]` with a limit is judged in every cell as a `[[specification]]`
/// is: each cell's rows of runs.parquet carry `pass_<name>`, true exactly when the run's
/// quantity meets the limit, and its count is the cell's verdict in cells.parquet.
#[test]
fn sweep_specification_is_each_cells_pass_column_matching_its_limit_run_by_run() {
    let dir = tmp("design_sweep_spec_column");
    let cfg = write(
        &dir,
        "spec.toml",
        &format!(
            "{}\n[sweep]\n[[sweep.variable]]\npath = \"compass.horizontal_damping_n_m_s.tol_pct\"\nlevels = [10.0, 40.0]\n[sweep.specification]\nname = \"tight\"\nquantity = \"heading_error_max_abs_deg\"\nbelow = 1.0\nrequired_probability = 0.9\n",
            base()
        ),
    );
    let out = dir.join("out");
    let o = gyromc(&[
        "run",
        &cfg,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--runs",
        "16",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = read_parquet(&out.join("runs.parquet"));
    let flags = runs.column("pass_tight").unwrap().bool().unwrap().clone();
    let pass: Vec<bool> = (0..flags.len()).map(|i| flags.get(i).unwrap()).collect();
    let q: Vec<f64> = runs
        .column("heading_error_max_abs_deg")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    let cell: Vec<u32> = runs
        .column("cell")
        .unwrap()
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert_eq!(pass.len(), 32);
    for (p, v) in pass.iter().zip(&q) {
        assert_eq!(*p, *v <= 1.0, "{v}");
    }
    let cells = read_parquet(&out.join("cells.parquet"));
    let passed: Vec<u32> = cells
        .column("spec.heading_error_max_abs_deg.passed")
        .unwrap()
        .u32()
        .unwrap()
        .into_no_null_iter()
        .collect();
    for (c, n) in passed.iter().enumerate() {
        let k = pass
            .iter()
            .zip(&cell)
            .filter(|(p, cc)| **p && **cc == c as u32)
            .count();
        assert_eq!(*n as usize, k, "cell {c}");
    }
    // Without a name the column is pass_specification.
    let plain = write(
        &dir,
        "plain.toml",
        &format!(
            "{}\n[sweep]\n[[sweep.variable]]\npath = \"compass.horizontal_damping_n_m_s.tol_pct\"\nlevels = [10.0, 40.0]\n[sweep.specification]\nquantity = \"heading_error_max_abs_deg\"\nbelow = 1.0\nrequired_probability = 0.9\n",
            base()
        ),
    );
    let out2 = dir.join("out2");
    let o = gyromc(&[
        "run",
        &plain,
        "--out",
        out2.to_str().unwrap(),
        "--quiet",
        "--runs",
        "4",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = read_parquet(&out2.join("runs.parquet"));
    assert!(runs.column("pass_specification").is_ok());
}

/// Every table of two results directories of a sweep, compared frame by frame.
fn same_tables(a: &Path, b: &Path) {
    for t in [
        "runs.parquet",
        "stats.parquet",
        "summary.parquet",
        "cells.parquet",
        "cell_differences.parquet",
        "allocation.parquet",
        "frontier.parquet",
    ] {
        let (x, y) = (read_parquet(&a.join(t)), read_parquet(&b.join(t)));
        assert!(
            x.equals_missing(&y),
            "{t} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn a_sweep_in_shards_merges_to_and_a_killed_sweep_resumes_to_the_whole_run() {
    let dir = tmp("design_shards_resume");
    let cfg = "configs/pendulosity_damping_sweep.toml";
    let whole = dir.join("whole");
    let o = gyromc(&[
        "run",
        cfg,
        "--runs",
        "100",
        "--out",
        whole.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !whole.join("cells").exists(),
        "checkpoint left after the tables"
    );
    // Three shards, run in reverse order, then merged.
    let sharded = dir.join("sharded");
    for i in [2, 0, 1] {
        let o = gyromc(&[
            "run",
            cfg,
            "--runs",
            "100",
            "--out",
            sharded.to_str().unwrap(),
            "--quiet",
            "--shard",
            &format!("{i}/3"),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(
        !sharded.join("manifest.json").exists(),
        "shards alone must not look complete"
    );
    let o = gyromc(&["merge", sharded.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same_tables(&whole, &sharded);
    // SIGKILL at three moments, then --resume: the same tables.
    let bin = env!("CARGO_BIN_EXE_gyromc");
    for (trial, ms) in [120u64, 300, 500].into_iter().enumerate() {
        let killed = dir.join(format!("killed{trial}"));
        let mut child = std::process::Command::new(bin)
            .args(["run", cfg, "--runs", "100", "--quiet", "--out"])
            .arg(&killed)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(ms));
        let _ = child.kill();
        let _ = child.wait();
        let o = gyromc(&[
            "run",
            cfg,
            "--runs",
            "100",
            "--out",
            killed.to_str().unwrap(),
            "--quiet",
            "--resume",
        ]);
        assert!(
            o.status.success(),
            "trial {trial}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        same_tables(&whole, &killed);
    }
}
