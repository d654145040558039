//! Helpers of the gyro-theodolite tests: study text, runs, and Wang's closed forms written
//! out independently of the engine (Wang 1986; docs/models.md, "Gyro-theodolite").
#![allow(dead_code)]

// The shared helpers (study parsing, single runs) live in the suite's `common` module.
pub use crate::common::{run0, study};

use gyromc::record::{RunRecord, RunSeries};
use gyromc::study::Study;
use std::f64::consts::PI;

/// Earth rate Ω (the engine's default).
pub const OMEGA: f64 = 7.292115e-5;
/// The test instrument: H (N·m·s) and P·a (N·m), an 8-min swing at 40°.
pub const H: f64 = 0.30;
pub const PA: f64 = 0.90;
pub const ARCSEC: f64 = PI / 180.0 / 3600.0;
pub const ARCMIN: f64 = PI / 180.0 / 60.0;

pub fn wc(lat_deg: f64) -> f64 {
    OMEGA * lat_deg.to_radians().cos()
}

pub fn ws(lat_deg: f64) -> f64 {
    OMEGA * lat_deg.to_radians().sin()
}

/// Tape torsion D_B giving the torsion ratio λ = D_B/(H Ω cos φ) at `lat_deg`.
pub fn torsion_for_lambda(lambda: f64, lat_deg: f64) -> f64 {
    lambda * H * wc(lat_deg)
}

/// Wang's (2.8): k = √((ωc + aP/H) ωc).
pub fn k_gravity(lat_deg: f64) -> f64 {
    ((wc(lat_deg) + PA / H) * wc(lat_deg)).sqrt()
}

/// Wang's (3.3): k₁ = √((ωc + D_B/H)(ωc + aP/H)).
pub fn k1_torsion(lat_deg: f64, d: f64) -> f64 {
    ((wc(lat_deg) + d / H) * (wc(lat_deg) + PA / H)).sqrt()
}

/// Exact damped frequency and decay rate of Wang's eliminated linear equation
/// (1 + n²/H²) α̈ + (n/H)(2ωc + D_B/H + Pa/H) α̇ + (ωc + D_B/H)(ωc + Pa/H) α = 0.
pub fn damped(lat_deg: f64, d: f64, n: f64) -> (f64, f64) {
    let nu = n / H;
    let m = 1.0 + nu * nu;
    let c = nu * (2.0 * wc(lat_deg) + d / H + PA / H);
    let k = (wc(lat_deg) + d / H) * (wc(lat_deg) + PA / H);
    let mu = c / (2.0 * m);
    ((k / m - mu * mu).sqrt(), mu)
}

/// Wang's simplified μ of (4.9): (n/H) Ω cos φ.
pub fn wang_mu(lat_deg: f64, n: f64) -> f64 {
    n / H * wc(lat_deg)
}

/// Air damping n giving the opposite-side amplitude ratio f = exp(μT/2) (exact μ, to first
/// order in n: μ ≈ (n/H)(2ωc + D_B/H + Pa/H)/2).
pub fn damping_for_ratio(f: f64, lat_deg: f64, d: f64) -> f64 {
    let period = 2.0 * PI / k1_torsion(lat_deg, d);
    let mu = 2.0 * f.ln() / period;
    2.0 * mu * H / (2.0 * wc(lat_deg) + d / H + PA / H)
}

/// Wang's (2.9): β* = ωs/(ωc + aP/H).
pub fn beta_star(lat_deg: f64) -> f64 {
    ws(lat_deg) / (wc(lat_deg) + PA / H)
}

/// `[study]` of a gyro-theodolite study.
pub fn study_section(runs: usize, duration_h: f64, step_s: f64, output_interval_s: f64) -> String {
    format!(
        "[study]\nname = \"t\"\nsystem = \"gyro_theodolite\"\nruns = {runs}\nseed = 7\nduration_h = {duration_h}\nstep_s = {step_s}\noutput_interval_s = {output_interval_s}\n"
    )
}

/// `[theodolite]` with the test instrument; `extra` adds keys (model-specific ones, release).
pub fn theodolite(model: &str, equations: &str, lat_deg: f64, extra: &str) -> String {
    format!(
        "[theodolite]\nmodel = \"{model}\"\nequations = \"{equations}\"\nspin_momentum_n_m_s = {H}\npendulous_moment_n_m = {PA}\nlatitude_deg = {lat_deg}\n{extra}\n"
    )
}

/// The keys `model` needs: D_B with λ = 0.025, n with f = 1.02 (opposite side).
pub fn model_keys(model: &str, lat_deg: f64) -> String {
    let d = torsion_for_lambda(0.025, lat_deg);
    match model {
        "gravity" => String::new(),
        "torsion" => format!("tape_torsion_n_m_rad = {d:e}\n"),
        _ => format!(
            "tape_torsion_n_m_rad = {d:e}\nair_damping_n_m_s_rad = {:e}\n",
            damping_for_ratio(1.02, lat_deg, d)
        ),
    }
}

/// Every run of a study (all threads), panicking on a failed one.
pub fn run_all(study: &Study) -> Vec<RunSeries> {
    gyromc::runner::run_study(study, 0..study.runs, 0, &|| {})
        .unwrap()
        .records
        .into_iter()
        .map(|r: RunRecord| r.outcome.unwrap_or_else(|e| panic!("run {}: {e}", r.run)))
        .collect()
}

/// A named per-run summary.
pub fn summary(study: &Study, s: &RunSeries, name: &str) -> f64 {
    let names = study.system.summary_names();
    let i = names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no summary {name} in {names:?}"));
    s.summary[i]
}

/// The reversal readings (arcmin) of a run.
pub fn reversals_arcmin(study: &Study, s: &RunSeries) -> Vec<f64> {
    let names = study.system.summary_names();
    names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with("reversal_"))
        .map(|(i, _)| s.summary[i])
        .collect()
}

/// Times of the upward crossings of `level` by `y` sampled every `dt_s` (linear interpolation).
pub fn upward_crossings_s(y: &[f64], level: f64, dt_s: f64) -> Vec<f64> {
    y.windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < level && w[1] >= level)
        .map(|(i, w)| (i as f64 + (w[0] - level) / (w[0] - w[1])) * dt_s)
        .collect()
}

/// Mean period between the first and last upward crossing of `level`.
pub fn period_from_crossings_s(y: &[f64], level: f64, dt_s: f64) -> f64 {
    let c = upward_crossings_s(y, level, dt_s);
    assert!(c.len() >= 3, "too few swings: {} crossings", c.len());
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

/// Local extremes of `y`, refined by the parabola through three samples: (t, value).
pub fn extremes(y: &[f64], dt_s: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in 1..y.len() - 1 {
        let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
        if (b > a && b >= c) || (b < a && b <= c) {
            let denom = a - 2.0 * b + c;
            let off = if denom != 0.0 {
                0.5 * (a - c) / denom
            } else {
                0.0
            };
            out.push(((i as f64 + off) * dt_s, b - 0.25 * (a - c) * off));
        }
    }
    out
}

/// Sample standard deviation (n − 1).
pub fn std(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Complete elliptic integral of the first kind K(m), m = k², by the arithmetic-geometric mean.
pub fn elliptic_k(m: f64) -> f64 {
    let (mut a, mut b) = (1.0_f64, (1.0 - m).sqrt());
    for _ in 0..30 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    PI / (2.0 * a)
}
