//! Converged answers: the shipped studies, noise on, at h, h/2, h/4 with the same seeds. The
//! oracle is RK4's order: where every discontinuity of the inputs is a step end and the noise
//! paths do not change with the step, the per-run difference between h and h/2 is 2⁴ = 16× the
//! one between h/2 and h/4 (≥ 11×, order ≥ 3.5, is asked), and the difference at the shipped
//! step is within the accuracy (1e-3° of heading, 1e-3 nmi of position).

use gyromc::study::{load_study, Overrides, Study};
use gyromc::verify::{verify_step, StepVerification};
use std::path::Path;

fn shipped(config: &str, runs: usize) -> Study {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(config);
    load_study(
        &path,
        &Overrides {
            runs: Some(runs),
            ..Overrides::default()
        },
    )
    .unwrap_or_else(|e| panic!("{config}: {e}"))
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
