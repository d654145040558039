//! Converged answers: the shipped studies, noise on, at h, h/2, h/4 with the same seeds. The
//! oracle is RK4's order: where every discontinuity of the inputs is a step end and the noise
//! paths do not change with the step, the per-run difference between h and h/2 is 2⁴ = 16× the
//! one between h/2 and h/4 (≥ 11×, order ≥ 3.5, is asked), and the difference at the shipped
//! step is within the accuracy (1e-3° of heading, 1e-3 nmi of position).

use gyromc::study::{Overrides, Study};
use gyromc::verify::{verify_step, StepVerification};
use std::path::Path;

fn shipped(config: &str, runs: usize) -> Study {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(config);
    crate::common::shipped_study(
        path.to_str().unwrap(),
        &Overrides {
            runs: Some(runs),
            ..Overrides::default()
        },
    )
}

fn quantity<'a>(v: &'a StepVerification, name: &str) -> &'a gyromc::verify::QuantityStepError {
    v.quantities
        .iter()
        .find(|q| q.name == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// Below this a difference is rounding, not truncation: the latitudes are states of ~0.8 rad
/// rounded by ~1e-16 rad = 3e-13 nmi per step, so 10⁴–10⁵ steps carry ~1e-8 nmi (and the
/// heading ~1e-9°) whatever the step.
const ROUNDING_LEVEL: f64 = 1e-7;

/// Fourth order: the difference falls ≥ 11× per halving, unless both are at rounding level.
fn assert_fourth_order(v: &StepVerification, name: &str, rounding: f64) {
    let q = quantity(v, name);
    let (a, b) = (q.max_abs_h_vs_half, q.max_abs_half_vs_quarter);
    assert!(
        a <= rounding || a >= 11.0 * b,
        "{name}: max|h − h/2| = {a:.3e}, max|h/2 − h/4| = {b:.3e}: ratio {:.1}, expected ≥ 11 (RK4: 16)",
        a / b
    );
}

fn assert_within(v: &StepVerification, name: &str, tolerance: f64) {
    let q = quantity(v, name);
    assert!(
        q.max_abs_h_vs_half <= tolerance,
        "{name}: max per-run |q(h) − q(h/2)| = {:.3e} at step_s = {} s, expected ≤ {tolerance:e}",
        q.max_abs_h_vs_half,
        v.step_s
    );
}

#[test]
fn smoke_study_with_noise_is_fourth_order_rk4_ratio_16_and_within_1e_3_deg_at_its_step() {
    let mut s = shipped("smoke.toml", 16);
    let v = verify_step(&mut s, 16);
    assert_eq!(v.runs_failed, 0);
    for name in [
        "heading_error_final_deg",
        "heading_error_max_abs_deg",
        "position_error_final_nmi",
    ] {
        assert_fourth_order(&v, name, ROUNDING_LEVEL);
        assert_within(&v, name, 1e-3);
    }
}

#[test]
fn tolerance_study_with_noise_is_fourth_order_rk4_ratio_16_and_within_1e_3_deg_at_its_step_max_within_the_knot_steps(
) {
    let mut s = shipped("tolerance_study.toml", 16);
    let v = verify_step(&mut s, 16);
    for name in ["heading_error_final_deg", "position_error_final_nmi"] {
        assert_fourth_order(&v, name, ROUNDING_LEVEL);
        assert_within(&v, name, 1e-3);
    }
    // The study's speed-error corrector reads the noisy log directly, so the indicated heading
    // steps by ~1e-3° at every noise knot (the held log noise changes there): the largest
    // |error| is defined to that level and does not converge further with the step (its order
    // is ~0 here); it is still within the accuracy asked.
    assert_within(&v, "heading_error_max_abs_deg", 1e-3);
}

/// The damping cut-out switches at located instants (threshold crossings found inside the step,
/// the hold's end a breakpoint): its studies converge like the others. The oracle for the
/// switching rule itself is `compass_control::cutout_*`; here it is RK4's order where the switch
/// is the only state-dependent event.
#[test]
fn damping_cutout_studies_switch_at_located_instants_and_are_within_1e_3_deg_at_their_step() {
    for (config, runs) in [
        ("compliance_a821_speed_change.toml#liquid_damped_cutout", 12),
        ("compliance_a821_turn.toml#liquid_damped_cutout", 4),
        ("compliance_a821_speed_change.toml#hsc_electric", 12),
    ] {
        let mut s = shipped(config, runs);
        let v = verify_step(&mut s, runs);
        assert_eq!(v.runs_failed, 0, "{config}");
        for name in [
            "heading_error_final_deg",
            "heading_error_max_abs_deg",
            "dynamic_error_max_deg",
            "settle_point_error_deg",
        ] {
            assert_within(&v, name, 1e-4);
        }
        assert_within(&v, "position_error_final_nmi", 1e-4);
        // The switching instants are located to 1e-7 s; above that level the dynamic error
        // (an extremum: the parabola's third order, ≥ 7×) falls as RK4's does.
        let q = quantity(&v, "dynamic_error_max_deg");
        assert!(
            q.max_abs_h_vs_half <= 1e-6 || q.max_abs_h_vs_half >= 7.0 * q.max_abs_half_vs_quarter,
            "{config}: dynamic_error_max_deg {:.3e} then {:.3e}",
            q.max_abs_h_vs_half,
            q.max_abs_half_vs_quarter
        );
    }
}

#[test]
fn ishlinsky_navigator_with_noise_is_within_1e_3_nmi_at_its_step() {
    let mut s = shipped("ishlinsky.toml", 8);
    let v = verify_step(&mut s, 8);
    assert_within(&v, "ishlinsky_position_error_final_nmi", 1e-3);
}

/// The extremum is taken over every step, not over output times: a study recording every
/// minute and the same study recording every step give the same heading_error_max_abs_deg.
#[test]
fn heading_error_max_abs_does_not_depend_on_the_output_interval() {
    let at = |output_interval_s: f64| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/smoke.toml");
        let text = std::fs::read_to_string(&path).unwrap().replace(
            "output_interval_s = 60.0",
            &format!("output_interval_s = {output_interval_s}"),
        );
        let s = gyromc::study::parse_study(
            &text,
            &path,
            &Overrides {
                runs: Some(8),
                ..Overrides::default()
            },
        )
        .unwrap();
        let col = s
            .system
            .summaries()
            .iter()
            .position(|m| m.name == "heading_error_max_abs_deg")
            .unwrap();
        (0..8)
            .map(|i| {
                gyromc::runner::simulate_run(&s, i)
                    .outcome
                    .expect("run")
                    .summary[col]
            })
            .collect::<Vec<f64>>()
    };
    let (coarse, fine) = (at(600.0), at(5.0));
    for (c, f) in coarse.iter().zip(&fine) {
        assert!(
            (c - f).abs() < 1e-9,
            "max |heading error| {c} at 600-s outputs, {f} at 5-s outputs"
        );
    }
}

/// The gyro-theodolite's turning points are read from a fixed time after the release, not from
/// "the second step": the same sequence at any step, so the azimuth converges at RK4's order
/// (within 0.01″ at the shipped 1 s) and no reversal jumps between steps.
#[test]
fn gyro_theodolite_reads_the_same_turning_points_at_any_step_azimuth_within_0_01_arcsec() {
    let mut s = shipped("gyrotheodolite.toml", 48);
    let v = verify_step(&mut s, 48);
    assert_eq!(v.runs_failed, 0);
    assert_within(&v, "azimuth_error_arcsec", 0.01);
    for k in 1..=5 {
        // 0.06′ = 1e-3°: a different turning point would move a reversal by tens of arcmin.
        assert_within(&v, &format!("reversal_{k}_arcmin"), 0.06);
        let q = quantity(&v, &format!("reversal_{k}_arcmin"));
        assert!(q.max_abs_half_vs_quarter <= 0.06, "reversal_{k}: {q:?}");
    }
    assert_fourth_order(&v, "azimuth_error_arcsec", ROUNDING_LEVEL);
}

/// `run --verify-step`: the numerical error beside the statistical one, printed and recorded in
/// the manifest. Oracle: the smoke study's own verification (converged at 5 s, so every
/// quantity is negligible against its 95 % intervals).
#[test]
fn run_verify_step_records_the_numerical_error_beside_the_intervals_in_the_manifest() {
    use crate::common::{gyromc, tmp};
    let out = tmp("run_verify_step").join("results");
    let o = gyromc(&[
        "run",
        "configs/smoke.toml",
        "--runs",
        "24",
        "--threads",
        "2",
        "--verify-step",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stdout}{stderr}");
    assert!(
        stdout.contains(
            "numerical error (runs 0..4 again at step_s/2 and /4): every quantity within a tenth"
        ),
        "{stdout}"
    );
    assert!(!stderr.contains("warning"), "{stderr}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let ne = &m["numerical_error"];
    assert_eq!(ne["step_s"], 5.0);
    assert_eq!(ne["runs_sampled"], 4);
    let q = ne["quantities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["name"] == "heading_error_max_abs_deg")
        .expect("heading_error_max_abs_deg verified");
    assert!(q["max_abs_h_vs_half"].as_f64().unwrap() < 1e-5, "{q}");
    assert!(
        q["narrowest_ci95_half_width"].as_f64().unwrap() > 1e-3,
        "{q}"
    );
    assert_eq!(q["negligible"], true);
    // The manifest is still a whole gyromc manifest (the report reads it).
    let r = gyromc(&["report", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // Not for a sweep or a shard: a clear refusal, nothing run.
    let sweep = gyromc(&[
        "run",
        "configs/pendulosity_damping_sweep.toml",
        "--verify-step",
        "4",
        "--out",
        tmp("run_verify_step_sweep").to_str().unwrap(),
    ]);
    assert_eq!(sweep.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&sweep.stderr).contains("verifies a study, not a sweep"));
}

/// The warning rule: a numerical error above a tenth of the narrowest 95 % half-width of the
/// quantity's statistics warns; a pass flag's error is the fraction of sampled runs that flip.
#[test]
fn verify_step_warns_when_the_numerical_error_exceeds_a_tenth_of_the_narrowest_interval() {
    use gyromc::record::Unit;
    use gyromc::verify::{beside_lines, beside_statistics, Interval, QuantityStepError};
    let q = |name: &str, unit: Unit, a: f64| QuantityStepError {
        name: name.into(),
        unit,
        max_abs_h_vs_half: a,
        max_abs_half_vs_quarter: a / 16.0,
        p95_shift: 0.0,
        tolerance: gyromc::verify::tolerance(unit),
    };
    let v = StepVerification {
        step_s: 5.0,
        runs: 10,
        runs_failed: 0,
        quantities: vec![
            q("a_deg", Unit::Deg, 0.004),
            q("b_deg", Unit::Deg, 0.006),
            q("pass_x", Unit::Flag, 1.0),
        ],
    };
    let intervals = [
        Interval {
            quantity: "a_deg",
            statistic: "mean",
            lo: 1.0,
            hi: 1.2,
        },
        Interval {
            quantity: "a_deg",
            statistic: "p95",
            lo: 1.5,
            hi: 1.58,
        },
        Interval {
            quantity: "b_deg",
            statistic: "p95",
            lo: 1.5,
            hi: 1.58,
        },
        Interval {
            quantity: "pass_x",
            statistic: "pass_probability",
            lo: 0.8,
            hi: 0.9,
        },
    ];
    let b = beside_statistics(&v, &intervals);
    // a: 0.004 ≤ 0.1 × 0.04 (the p95's half-width, narrower than the mean's 0.1).
    let (w, stat) = b[0].narrowest_half_width.clone().unwrap();
    assert!((w - 0.04).abs() < 1e-12 && stat == "p95", "{w} {stat}");
    assert!(b[0].negligible());
    assert!(!b[1].negligible(), "0.006 > 0.004");
    // One flip in 10 runs: 0.1 > 0.1 × 0.05.
    assert!((b[2].numerical - 0.1).abs() < 1e-15);
    assert!(!b[2].negligible());
    let (out, warnings) = beside_lines(&v, &b);
    assert!(
        out[0].contains("2 of 3 quantities above a tenth"),
        "{out:?}"
    );
    assert_eq!(warnings.len(), 2);
    assert!(
        warnings[0].starts_with("warning: b_deg: numerical error 6.00e-3 deg"),
        "{}",
        warnings[0]
    );
}
