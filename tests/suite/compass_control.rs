//! The compass's manoeuvre control laws (src/models/gyrocompass.rs, "Manoeuvre control laws")
//! against closed forms: acceleration compensation, damping cut-out, a log scale error under
//! compensation; the cut-out's switch; the reference designs and the configs that use them.

use crate::common::*;
use gyromc::models::gyrocompass::{cutout_excess, CutoutParams, CutoutPhase, CutoutSwitch};
use gyromc::runner::simulate_run;
use gyromc::study::{load_study, parse_study, Overrides};
use std::f64::consts::PI;
use std::path::Path;

const LAT: f64 = 45.0;
const KN: f64 = 1852.0 / 3600.0;

/// R Ω cos φ (m/s).
fn r_omega_cos(lat_rad: f64) -> f64 {
    let e = earth();
    e.radius_m * e.rate_rad_s * lat_rad.cos()
}

/// An electric, Schuler-tuned compass (K_h from the exact latitude input) with K_v for
/// damping ratio ζ (2ζω_n = K_v/H, exact for this variant's linear model), settled at t = 0.
fn electric(zeta: f64, extra: &str) -> String {
    let kv = 2.0 * zeta * omega_n(LAT, schuler_k(LAT)) * H;
    format!(
        "[compass]\nvariant = \"electric\"\nspin_momentum_n_m_s = {H}\nvertical_gain_n_m = {kv}\ninitial_state = \"settled\"\n{extra}\n"
    )
}

/// At rest heading north for `rest_h`, then 0 → `speed_kn` at `accel` m/s², heading north.
fn speed_change(rest_h: f64, speed_kn: f64, accel: f64, after_h: f64) -> String {
    format!(
        "[vessel]\nstart_latitude_deg = {LAT}\nacceleration_m_s2 = {accel}\n\
         [[vessel.legs]]\ncourse_deg = 0.0\nspeed_kn = 0.0\nduration_h = {rest_h}\n\
         [[vessel.legs]]\ncourse_deg = 0.0\nspeed_kn = {speed_kn}\nduration_h = {after_h}\n"
    )
}

/// Latitude (rad) at time t of [`speed_change`]: distance run north over R.
fn latitude_at(t_s: f64, t0_s: f64, v: f64, accel: f64) -> f64 {
    let t_acc = v / accel;
    let tau = (t_s - t0_s).max(0.0);
    let north_m = if tau < t_acc {
        0.5 * accel * tau * tau
    } else {
        0.5 * v * t_acc + v * (tau - t_acc)
    };
    LAT.to_radians() + north_m / earth().radius_m
}

/// Heading error series (°) of one run.
fn heading_error(text: &str) -> Vec<f64> {
    run0(&study(text)).metrics[0].clone()
}

#[test]
fn acceleration_compensation_leaves_only_the_filter_lag_a_tau_over_r_omega_cos_phi_in_a_speed_change(
) {
    // 0 → 70 kn at 0.5 m/s² (the A.821 speed change) at t = 360 s, exact log and latitude.
    // Oracle: s_c = s − d̂/g with d̂ the first-order-filtered derivative of V̂_N. With an exact
    // log the compensation is exact but for the filter lag: while the acceleration a lasts,
    // a − d̂ = a e^(−t'/τ). Through K_h/H = g/(R Ω cos φ) (first kind) it deflects the compass
    // by P = a τ/(R Ω cos φ), reading high; through K_v (second kind) it moves β by
    // −(K_v/H) a τ/g, which turns α back at the rate P K_v/H. So for t' ≫ τ during the ramp
    //   error(t') = P (1 − (K_v/H)(t' − τ)),
    // and when the acceleration ends the deflection comes back, leaving the second-kind part
    // P (K_v/H) T_a (T_a the ramp's length): 0.008° for τ = 1 s, against the 6.3° the
    // uncompensated compass's K_h torque makes of the same speed change.
    let (accel, v, tau, t0, h) = (0.5, 70.0 * KN, 1.0, 360.0, 0.05);
    let t_acc = v / accel;
    let t_end = t0 + t_acc;
    let dt = 1.0;
    let zeta = 0.5;
    let kv_over_h = 2.0 * zeta * omega_n(LAT, schuler_k(LAT));
    let text = |comp: &str| {
        format!(
            "{}{}{}",
            study_section(1.1, h, dt),
            electric(zeta, comp),
            speed_change(0.1, 70.0, accel, 1.0)
        )
    };
    let on = heading_error(&text(&format!(
        "[compass.acceleration_compensation]\nfilter_tau_s = {tau}"
    )));
    let p = (accel * tau / r_omega_cos(latitude_at(t0 + t_acc / 2.0, t0, v, accel))).to_degrees();
    // During the ramp, from 10 τ on: within 2 % of P (what the integrator adds where the
    // acceleration jumps, (K_h/H)(a/g) h/6 = 0.0007° at h = 0.05 s, is 0.8 % of P).
    let mut worst_ramp: f64 = 0.0;
    for (i, e) in on.iter().enumerate() {
        let t = i as f64 * dt;
        if t >= t0 + 10.0 * tau && t <= t_end - 1.0 {
            let closed = p * (1.0 - kv_over_h * (t - t0 - tau));
            worst_ramp = worst_ramp.max((e / closed - 1.0).abs());
        }
    }
    assert!(
        worst_ramp < 0.02,
        "during the ramp: off P (1 − (K_v/H)(t' − τ)), P = {p:.4}°, by {:.2} %",
        100.0 * worst_ramp
    );
    // From 20 τ after the ramp to the end (1 h): no ballistic error of either kind beyond the
    // lag's second-kind part P (K_v/H) T_a (+ 0.002° for the integrator at the two jumps).
    let bound = p * kv_over_h * t_acc + 0.002;
    let after: f64 = on
        .iter()
        .enumerate()
        .filter(|(i, _)| *i as f64 * dt >= t_end + 20.0 * tau)
        .fold(0.0, |m, (_, e)| m.max(e.abs()));
    assert!(
        after < bound,
        "after the speed change {after:.5}° > P (K_v/H) T_a + 0.002° = {bound:.5}°"
    );
    // The same compass without compensation: its K_h torque's first-kind deflection
    // ΔV/(R Ω cos φ) = 6.3°, reduced by its damping, is what the compensation removed.
    let off = heading_error(&text(""));
    let off_max = off.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
    let first_kind = (v / r_omega_cos(LAT.to_radians())).to_degrees();
    assert!(
        off_max > 0.8 * first_kind && off_max < first_kind * 1.02,
        "uncompensated {off_max:.3}° vs first-kind deflection {first_kind:.3}°"
    );
}

#[test]
fn cutout_leaves_the_undamped_first_kind_swing_then_redamps_at_decrement_exp_pi_zeta_over_sqrt_one_minus_zeta_sq(
) {
    // An electric compass without compensation, ζ = 0.3, 0 → 20 kn north at 0.5 m/s² at t = 1 h.
    // The cut-out (0.05 m/s² on a 0.5-s log differentiator, 0.1-s steps) switches K_v off from
    // the third step of the ramp until `hold` after the last exceedance, which is τ ln(a/a_th)
    // after the ramp ends. (The damping that acts until the detector fires, 0.1–0.2 s, moves β
    // by (K_v/H)(a/g)·0.15 s ≈ 1 % of the swing's β amplitude: inside the tolerance.) Oracle while cut out: the undamped Schuler-tuned compass, whose K_h torque answers
    // the ramp with the first-kind swing
    //   error(t) = ΔV/(R Ω cos φ) · sinc(ω_n T_a/2) · cos(ω_n (t − t_c)),
    // t_c the ramp's middle, T_a its length, ω_n² = Ω cos φ (Ω cos φ + K_h/H). Oracle after:
    // successive opposite-side extremes in the ratio exp(πζ/√(1 − ζ²)).
    let (accel, v, zeta, hold, tau_c, a_th) = (0.5, 20.0 * KN, 0.3, 3600.0, 0.5, 0.05);
    let (t0, dt) = (3600.0, 10.0);
    let t_acc = v / accel;
    let t_end = t0 + t_acc;
    let t_on = t_end + tau_c * (accel / a_th).ln() + hold;
    let cutout = format!(
        "[compass.damping_cutout]\nacceleration_threshold_m_s2 = {a_th}\nturn_rate_threshold_deg_s = 2.0\nhold_s = {hold}\nfilter_tau_s = {tau_c}"
    );
    let text = |extra: &str| {
        format!(
            "{}{}{}",
            study_section(7.0, 0.1, dt),
            electric(zeta, extra),
            speed_change(1.0, 20.0, accel, 6.0)
        )
    };
    let cut = heading_error(&text(&cutout));
    let damped = heading_error(&text(""));
    let lat = LAT.to_radians();
    let u_n = earth().rate_rad_s * lat.cos();
    let w = (u_n * (u_n + earth().gravity_m_s2 / r_omega_cos(lat))).sqrt();
    let amp = (v / r_omega_cos(lat)).to_degrees() * (w * t_acc / 2.0).sin() / (w * t_acc / 2.0);
    let t_c = t0 + t_acc / 2.0;
    let deviation = |e: &[f64]| -> f64 {
        e.iter()
            .enumerate()
            .map(|(i, x)| (i as f64 * dt, x))
            .filter(|(t, _)| *t >= t_end + 60.0 && *t <= t_on - 60.0)
            .fold(0.0_f64, |m, (t, x)| {
                m.max((x - amp * (w * (t - t_c)).cos()).abs())
            })
    };
    // While cut out: within 2 % of the amplitude (the latitude changes by 0.3° in the hour).
    let dev_cut = deviation(&cut);
    assert!(
        dev_cut < 0.02 * amp,
        "cut out: off the undamped swing {amp:.3}° cos ω_n(t − t_c) by {dev_cut:.4}°"
    );
    // Without the cut-out the damper answers: far from the undamped swing.
    let dev_damped = deviation(&damped);
    assert!(
        dev_damped > 10.0 * 0.02 * amp,
        "damped compass only {dev_damped:.4}° off the undamped swing"
    );
    // After t_on: the design decrement within 2 %, over three ratios.
    let first = (t_on / dt).ceil() as usize + 1;
    let ext = extremes(&cut[first..], dt);
    let closed = f64::exp(PI * zeta / (1.0 - zeta * zeta).sqrt());
    assert!(ext.len() >= 4, "too few swings after re-damping: {ext:?}");
    for pair in ext.windows(2).take(3) {
        let r = (pair[0].1 / pair[1].1).abs();
        assert!(
            (r / closed - 1.0).abs() < 0.02,
            "decrement {r:.4} after re-damping vs exp(πζ/√(1−ζ²)) = {closed:.4}"
        );
    }
}

#[test]
fn log_scale_error_under_compensation_and_cutout_adds_the_settle_point_minus_asin_k_v_over_r_omega_cos_phi_without_transient(
) {
    // A log reading (1 + k) V: the compensation subtracts (1 + k) a/g, leaving −k a/g in s_c.
    // Through K_h (first kind) it deflects α by k ΔV/(R Ω cos φ), which for a Schuler-tuned
    // electric compass is exactly its new settle point sin α* = k V_N/(R Ω cos φ) (its V̂_N
    // torquer reads k V_N too much; docs/models.md, electric). Through K_v
    // (second kind) it would move β by (K_v/H) k ΔV/g and set off a Schuler swing; the cut-out
    // keeps K_v off during the change. Oracle: from the end of the speed change on, the run with
    // scale error k minus the same run with an exact log (which holds what the filter lag and
    // the integrator leave, ≈ 0.003° here, independent of k) is the settle-point residual
    // −asin(k V/(R Ω cos φ)), within 2 %, with no swing about it. Without the cut-out the
    // same difference is > 20 % off.
    let (accel, v, tau, t0, dt, h) = (0.5, 70.0 * KN, 0.2, 360.0, 10.0, 0.05);
    let t_end = t0 + v / accel;
    let comp = format!("[compass.acceleration_compensation]\nfilter_tau_s = {tau}\n");
    let cutout = format!("[compass.damping_cutout]\nacceleration_threshold_m_s2 = 0.05\nturn_rate_threshold_deg_s = 2.0\nhold_s = 600.0\nfilter_tau_s = {}\n", 2.0 * h);
    let run = |k_pct: f64, laws: &str| {
        heading_error(&format!(
            "{}{}{}[log]\nscale_factor_pct = {k_pct}\n",
            study_section(2.1, h, dt),
            electric(0.5, laws),
            speed_change(0.1, 70.0, accel, 2.0)
        ))
    };
    let worst = |k_pct: f64, laws: &str| -> f64 {
        let (with_k, exact) = (run(k_pct, laws), run(0.0, laws));
        let k = k_pct / 100.0;
        let mut worst: f64 = 0.0;
        for (i, (x, x0)) in with_k.iter().zip(&exact).enumerate() {
            let t = i as f64 * dt;
            if t < t_end + 20.0 * tau {
                continue;
            }
            let lat = latitude_at(t, t0, v, accel);
            let closed = -(k * v / r_omega_cos(lat)).asin().to_degrees();
            worst = worst.max(((x - x0) / closed - 1.0).abs());
        }
        worst
    };
    let laws = format!("{comp}{cutout}");
    for k_pct in [3.0_f64, -5.0] {
        let w = worst(k_pct, &laws);
        assert!(
            w < 0.02,
            "k = {k_pct} %: off the settle-point residual by {:.2} %",
            100.0 * w
        );
    }
    let w = worst(3.0, &comp);
    assert!(
        w > 0.2,
        "without the cut-out the K_v torque's answer should swing the compass: only {:.2} % off",
        100.0 * w
    );
}

#[test]
fn cutout_switch_cuts_on_either_threshold_and_restores_exactly_the_hold_time_after_the_last_exceedance(
) {
    // Oracle: the switching rule as documented, in continuous time (strict thresholds; off at
    // the instant one is exceeded, on again exactly `hold` after the last instant one was).
    let p = CutoutParams {
        acceleration_threshold_m_s2: 0.05,
        turn_rate_threshold_rad_s: 0.02,
        hold_s: 5.0,
        filter_tau_s: 1.0,
    };
    let excess = |a: f64, r: f64| cutout_excess(&p, a, r);
    assert_eq!(excess(0.05, 0.0), 0.0, "at a threshold is not over it");
    assert!((excess(0.06, 0.01) - 0.2).abs() < 1e-12);
    assert!((excess(0.0, -0.03) - 0.5).abs() < 1e-12);
    let mut s = CutoutSwitch::default();
    assert!(s.observe(0.0, excess(0.0, 0.0), p.hold_s));
    // A jump over the acceleration threshold at a step's start: off from there.
    assert!(!s.observe(2.0, excess(0.06, 0.0), p.hold_s));
    // Under both at 3 s: held off until 8 s.
    assert!(!s.observe(3.0, excess(0.0, 0.0), p.hold_s));
    assert_eq!(s.release_s(), Some(8.0));
    assert!(!s.observe(7.999, excess(0.0, 0.0), p.hold_s));
    assert!(s.observe(8.0, excess(0.0, 0.0), p.hold_s));
    // A crossing inside a step, located at 10.25 s: off; under both again at 11.5 s: held
    // until 16.5 s; over a threshold again while holding: exceeding, nothing to locate.
    assert!(s.crossing_inside(excess(0.0, -0.03)));
    s.crossed(10.25, p.hold_s);
    assert_eq!(s.phase, CutoutPhase::Exceeding);
    assert!(
        !s.crossing_inside(excess(0.07, 0.0)),
        "still exceeding: no crossing"
    );
    assert!(s.crossing_inside(excess(0.0, 0.0)));
    s.crossed(11.5, p.hold_s);
    assert_eq!(s.phase, CutoutPhase::Holding { release_s: 16.5 });
    assert!(!s.crossing_inside(excess(0.06, 0.0)));
    assert_eq!(s.phase, CutoutPhase::Exceeding);
    assert!(!s.damping_on());
}

/// The `[compass]` table of a TOML file.
fn compass_table(path: &Path) -> Option<toml::Value> {
    let text = std::fs::read_to_string(path).unwrap();
    let root: toml::Table = text.parse().unwrap();
    root.get("compass").cloned()
}

const DESIGNS: [&str; 4] = [
    "liquid_damped",
    "liquid_damped_cutout",
    "electric_uncompensated",
    "hsc_electric",
];

/// The manoeuvre scenarios, each one file sweeping the designs.
const SCENARIOS: [&str; 3] = [
    "configs/compliance_a821_speed_change.toml",
    "configs/compliance_a821_turn.toml",
    "configs/compliance_iso22090_speed_change_20kn.toml",
];

#[test]
fn every_design_is_a_study_no_config_copies_a_designs_compass_table_and_each_scenario_sweeps_all_four(
) {
    let mut designs = Vec::new();
    for entry in std::fs::read_dir("configs/designs").unwrap() {
        let path = entry.unwrap().path();
        load_study(&path, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        designs.push((path.clone(), compass_table(&path).unwrap()));
    }
    assert_eq!(designs.len(), DESIGNS.len());
    // Oracle: a design is named, never copied (its [compass] table written out again).
    for entry in std::fs::read_dir("configs").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let Some(compass) = compass_table(&path) else {
            continue;
        };
        for (design, table) in &designs {
            assert_ne!(
                &compass,
                table,
                "{} copies the [compass] table of {}: name it (`design = …`) instead",
                path.display(),
                design.display()
            );
        }
    }
    for scenario in SCENARIOS {
        let cells: Vec<String> =
            match gyromc::sweep::load(Path::new(scenario), &Overrides::default())
                .unwrap_or_else(|e| panic!("{e}"))
            {
                gyromc::sweep::Loaded::Sweep(d) => {
                    // Every cell is its design's [compass] table, resolved: the design's text is
                    // recorded with it.
                    for (c, s) in d.cells.iter().zip(&d.studies) {
                        assert_eq!(s.designs.len(), 1, "{scenario} cell {}", c.cell);
                        assert!(s.designs[0].content.contains("[compass]"));
                    }
                    d.cells.iter().map(|c| d.describe_cell(c)).collect()
                }
                _ => panic!("{scenario}: expected a sweep over the designs"),
            };
        let want: Vec<String> = DESIGNS
            .iter()
            .map(|d| format!("compass.design = {d}"))
            .collect();
        assert_eq!(cells, want, "{scenario}");
    }
}

/// pass_all of the first `runs` runs of a design's cell of a shipped scenario.
fn pass_count(scenario: &str, design: &str, runs: usize) -> usize {
    let s = design_cell(Path::new(scenario), design, &Overrides::default());
    (0..runs)
        .filter(|&r| {
            let series = simulate_run(&s, r).outcome.unwrap();
            *series.summary.last().unwrap() == 1.0
        })
        .count()
}

#[test]
fn hsc_design_passes_the_a821_manoeuvres_that_the_liquid_damped_and_uncompensated_designs_fail() {
    // Oracle: the A.821 limits (±2° speed change, ±3° turn) as the configs' pass_all applies
    // them; 12 runs each (the full 200-run numbers are in docs/models.md's compliance table).
    for scenario in &SCENARIOS[..2] {
        let pass = |design: &str| pass_count(scenario, design, 12);
        assert_eq!(pass("hsc_electric"), 12, "{scenario}: HSC design");
        assert_eq!(pass("liquid_damped"), 0, "{scenario}: liquid-damped design");
        assert_eq!(
            pass("electric_uncompensated"),
            0,
            "{scenario}: uncompensated design"
        );
    }
}

#[test]
fn control_law_config_errors_name_the_key_and_the_expected_value() {
    let base = |compass: &str| {
        format!(
            "{}{}{}",
            study_section(1.0, 1.0, 60.0),
            compass,
            vessel_one_leg(LAT, 0.0, 10.0)
        )
    };
    let horizontal = "[compass]\nvariant = \"horizontal_damping\"\nspin_momentum_n_m_s = 5.0\npendulosity_n_m = 0.15\nhorizontal_damping_n_m_s = 96.0\n";
    let undamped =
        "[compass]\nvariant = \"undamped\"\nspin_momentum_n_m_s = 5.0\npendulosity_n_m = 0.15\n";
    let cases: [(String, &str, &str); 5] = [
        (
            format!("{horizontal}[compass.acceleration_compensation]\nfilter_tau_s = 2.0\n"),
            "compass.acceleration_compensation",
            "variant \"electric\"",
        ),
        (
            format!("{undamped}[compass.damping_cutout]\nacceleration_threshold_m_s2 = 0.05\nturn_rate_threshold_deg_s = 2.0\nhold_s = 600.0\n"),
            "compass.damping_cutout",
            "a damped variant",
        ),
        (
            format!("{horizontal}speed_error_correction_lag_s = 10.0\n"),
            "compass.speed_error_correction_lag_s",
            "speed_error_correction = true",
        ),
        (
            electric(0.5, "[compass.acceleration_compensation]\nfilter_tau_s = 0.5"),
            "compass.acceleration_compensation.filter_tau_s",
            "≥ study.step_s = 1 s",
        ),
        (
            electric(0.5, "[compass.damping_cutout]\nacceleration_threshold_m_s2 = 0.05\nhold_s = 600.0"),
            "compass.damping_cutout.turn_rate_threshold_deg_s",
            "missing",
        ),
    ];
    for (compass, key, words) in cases {
        let err = parse_study(
            &base(&compass),
            Path::new("bad.toml"),
            &Overrides::default(),
        )
        .err()
        .unwrap_or_else(|| panic!("accepted:\n{compass}"))
        .to_string();
        assert!(
            err.contains("bad.toml") && err.contains(&format!("`{key}`")) && err.contains(words),
            "{err}"
        );
    }
}
