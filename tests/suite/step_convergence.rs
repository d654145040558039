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
    let (a, b) = (q.max_abs_h_vs_half, q.max_abs_other_pair);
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
        ] {
            assert_within(&v, name, 1e-4);
        }
        assert_within(&v, "position_error_final_nmi", 1e-4);
        // The switching instants are located to 1e-7 s; above that level the dynamic error
        // (an extremum: the parabola's third order, ≥ 7×) falls as RK4's does.
        let q = quantity(&v, "dynamic_error_max_deg");
        assert!(
            q.max_abs_h_vs_half <= 1e-6 || q.max_abs_h_vs_half >= 7.0 * q.max_abs_other_pair,
            "{config}: dynamic_error_max_deg {:.3e} then {:.3e}",
            q.max_abs_h_vs_half,
            q.max_abs_other_pair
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
        assert!(q.max_abs_other_pair <= 0.06, "reversal_{k}: {q:?}");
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
            "numerical error (runs 0..4 at step_s, step_s/2 and step_s/4): every quantity within a tenth"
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
        max_abs_other_pair: a / 16.0,
        order_from: gyromc::verify::OrderFrom::HalfVsQuarter,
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
    assert!(warnings[0].ends_with("lower step_s (gyromc verify-step shows the order)"));
    // A difference that grows at h/2 against h/4 (the tolerance study's knot-limited
    // heading_error_max_abs_deg): a smaller step is not the advice.
    let mut v = v;
    v.quantities[1].max_abs_other_pair = 0.0121;
    let (_, warnings) = beside_lines(&v, &b);
    assert!(
        warnings[0].contains("does not fall with the step (observed order -1.0)")
            && !warnings[0].contains("lower step_s"),
        "{}",
        warnings[0]
    );
}

/// The smoke study's text with `step_s = "auto"` and the given `[study]` keys added.
fn smoke_auto_text(extra: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/smoke.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let given = text
        .lines()
        .find(|l| l.starts_with("step_s = "))
        .expect("smoke.toml gives step_s")
        .to_string();
    text.replace(&given, &format!("step_s = \"auto\"\n{extra}"))
}

fn smoke_auto(extra: &str, runs: usize) -> Study {
    gyromc::study::parse_study(
        &smoke_auto_text(extra),
        Path::new("smoke_auto.toml"),
        &Overrides {
            runs: Some(runs),
            ..Overrides::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// `step_s = "auto"`: the longest step of the ladder whose pilot agrees with half of it. The
/// oracle is Richardson's: for RK4 |q(h) − q(0)| ≈ 16/15 |q(h) − q(h/2)|, so the chosen step's
/// error against a step 16× shorter (same inputs and noise paths) is within the tolerance
/// (1e-3° of heading, 1e-3 nmi of position; × 1.2 for the third-order extremum), and the step
/// twice as long, which the ladder rejected, is not.
#[test]
fn auto_step_is_the_longest_step_within_tolerance_of_half_of_it_and_of_a_16x_shorter_step_richardson(
) {
    use gyromc::record::Unit;
    use gyromc::verify::auto_step::choose_step;
    use gyromc::verify::{compare_steps, simulate_at, OrderFrom};
    // Noise drawn every minute (the log noise's 60-s correlation time and the 60-s damping lag
    // make a minute's step too long): the ladder starts at 60 s.
    let mut s = smoke_auto("noise_interval_s = 60.0\nauto_step_runs = 8", 8);
    let plan = s.auto_step.expect("auto step plan");
    assert_eq!(plan.largest_s, 60.0);
    let c = choose_step(&mut s).expect("a choice");
    assert!(c.converged, "{:?}", c.tried);
    assert_eq!(s.grid.step_s, c.chosen_s);
    assert!(c.chosen_s < 60.0, "60 s accepted: {:?}", c.tried);
    let (last, rejected) = c.tried.split_last().unwrap();
    assert!(last.accepted && last.step_s == c.chosen_s);
    for t in rejected {
        let w = t.worst.as_ref().unwrap();
        assert!(!t.accepted && (w.2 > w.3 || t.failures_differ > 0), "{t:?}");
    }
    let h = c.chosen_s;
    let at = |s: &mut Study, step: f64| simulate_at(s, 8, step);
    let (coarse, chosen, half, fine) = (
        at(&mut s, 2.0 * h),
        at(&mut s, h),
        at(&mut s, h / 2.0),
        at(&mut s, h / 16.0),
    );
    // Against a step 16× shorter: the chosen step's true error is within tolerance.
    let truth = compare_steps(&s, h, [&chosen, &fine, &fine]);
    for q in truth.quantities.iter().filter(|q| q.unit != Unit::Flag) {
        assert!(
            q.max_abs_h_vs_half <= 1.2 * q.tolerance,
            "{}: |q({h} s) − q({} s)| = {:.3e}, tolerance {:.0e}",
            q.name,
            h / 16.0,
            q.max_abs_h_vs_half,
            q.tolerance
        );
    }
    // The step twice as long is not within tolerance of the chosen one.
    let longer = compare_steps(&s, 2.0 * h, [&coarse, &chosen, &half]);
    assert!(
        longer
            .quantities
            .iter()
            .any(|q| q.unit != Unit::Flag && q.max_abs_h_vs_half > q.tolerance),
        "{:?}",
        longer.quantities
    );
    // The recorded verification is the pilot's h and h/2, its order from the rejected 2h:
    // the same runs as `longer` above, so the same differences bit for bit.
    assert_eq!(c.verification.step_s, h);
    assert_eq!(c.verification.order_from(), OrderFrom::DoubleVsH);
    for (q, l) in c.verification.quantities.iter().zip(&longer.quantities) {
        assert_eq!(q.max_abs_other_pair, l.max_abs_h_vs_half, "{}", q.name);
        assert_eq!(q.max_abs_h_vs_half, l.max_abs_other_pair, "{}", q.name);
    }
    assert!(
        c.verification.converged()
            || c.verification
                .quantities
                .iter()
                .all(|q| q.unit == Unit::Flag || q.converged())
    );
}

/// The observed order of an accepted first step: from runs at 2h made for it where 2h is a
/// step of its own (no longer than the noise interval), else from runs at h/4 (a 5-s step at a
/// 5-s noise interval: 10 s would be split at the knots into the 5-s steps). The oracle is
/// the same runs compared directly, bit for bit.
#[test]
fn auto_step_first_step_accepted_takes_its_order_from_2h_when_2h_is_a_step_else_from_h_over_4() {
    use gyromc::verify::auto_step::choose_step;
    use gyromc::verify::{compare_steps, simulate_at, OrderFrom};
    let mut s = smoke_auto(
        "noise_interval_s = 60.0\nauto_step_largest_s = 5.0\nauto_step_runs = 4",
        4,
    );
    let c = choose_step(&mut s).expect("a choice");
    assert_eq!((c.chosen_s, c.tried.len()), (5.0, 1), "{:?}", c.tried);
    assert_eq!(c.verification.order_from(), OrderFrom::DoubleVsH);
    let (double, h, half) = (
        simulate_at(&mut s, 4, 10.0),
        simulate_at(&mut s, 4, 5.0),
        simulate_at(&mut s, 4, 2.5),
    );
    let direct = compare_steps(&s, 10.0, [&double, &h, &half]);
    for (q, d) in c.verification.quantities.iter().zip(&direct.quantities) {
        assert_eq!(q.max_abs_other_pair, d.max_abs_h_vs_half, "{}", q.name);
        assert_eq!(q.max_abs_h_vs_half, d.max_abs_other_pair, "{}", q.name);
    }
    assert_eq!(
        c.at_chosen_step, h,
        "the pilot's runs at the chosen step are kept"
    );

    let mut at_knots = smoke_auto("auto_step_runs = 4", 4);
    let c = choose_step(&mut at_knots).expect("a choice");
    assert_eq!(c.chosen_s, 5.0);
    assert_eq!(c.verification.order_from(), OrderFrom::HalfVsQuarter);
}

/// The rolling scenario's first step is the longest its 3.6-s swing admits at 8 steps per
/// period, so the ladder starts there: the order's runs at 2h (5.8 steps per period, inside
/// RK4's stability limit of 2.2) are made under the order probe's rule (4 steps per period)
/// and none of them fails, so every pilot run is compared.
#[test]
fn auto_step_rolling_pilot_takes_its_order_from_2h_with_every_run_compared() {
    use gyromc::verify::auto_step::choose_step;
    use gyromc::verify::OrderFrom;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/compliance_a821_rolling.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("duration_h = 12.0", "duration_h = 1.0")
        .replace(
            "dynamic_window_start_h = 6.0",
            "dynamic_window_start_h = 0.5",
        )
        .replace("step_s = \"auto\"", "step_s = \"auto\"\nauto_step_runs = 4");
    let mut s =
        gyromc::study::parse_study(&text, Path::new("rolling_1h.toml"), &Overrides::default())
            .unwrap_or_else(|e| panic!("{e}"));
    let c = choose_step(&mut s).expect("a choice");
    assert_eq!((c.chosen_s, c.tried.len()), (0.3125, 1), "{:?}", c.tried);
    assert_eq!(c.verification.order_from(), OrderFrom::DoubleVsH);
    assert_eq!((c.verification.runs, c.verification.runs_failed), (4, 0));
    let q = c
        .verification
        .quantities
        .iter()
        .find(|q| q.name == "heading_error_final_deg")
        .unwrap();
    assert!(
        q.max_abs_h_vs_half > 0.0 && q.max_abs_other_pair > q.max_abs_h_vs_half,
        "{q:?}"
    );
    // The study's own rule is back: a given 2h would still fail its period check.
    assert_eq!(s.grid.step_rule, gyromc::grid::StepRule::ByAccuracy);
}

/// `run` takes the pilot's runs at the chosen step as the study's first runs: a chunk over
/// them gives the records simulating them gives (bit for bit), and the kept records are what
/// it returns (a marked record comes back marked).
#[test]
fn kept_pilot_runs_are_the_study_runs_bit_for_bit_and_are_taken_not_simulated_again() {
    use gyromc::runner::simulate_chunk;
    use gyromc::verify::auto_step::{choose_step, keep_pilot_runs};
    let mut s = smoke_auto("auto_step_runs = 4", 12);
    let mut c = choose_step(&mut s).expect("a choice");
    let fresh = simulate_chunk(&s, 2..10);
    let pilot = c.at_chosen_step.clone();
    keep_pilot_runs(&mut s, &mut c);
    assert!(c.at_chosen_step.is_empty(), "moved, not copied");
    assert_eq!(simulate_chunk(&s, 2..10), fresh);
    assert_eq!(simulate_chunk(&s, 0..3), pilot[..3].to_vec());
    let kept = s.kept_runs.as_mut().unwrap();
    kept.records[1].drawn[0] = -12345.0;
    assert_eq!(simulate_chunk(&s, 0..8)[1].drawn[0], -12345.0);
    // At another step nothing is taken.
    s.grid.step_s = 2.5;
    assert_ne!(simulate_chunk(&s, 0..8)[1].drawn[0], -12345.0);
}

/// The ladder starts at the longest step the system's reader admits. A step given in seconds
/// must give every sea and swing period 40 steps; a step chosen by accuracy a fifth of that (the
/// pilot measures the error; 8 steps keep RK4 far inside its stability limit of 2.2). The
/// element's 4-s swing (±10 %: 3.6 s) admits 0.45 s, so a ladder from 0.6 s starts at 0.3 s,
/// where a given 0.3-s step is refused.
#[test]
fn auto_step_starts_at_the_longest_step_the_swing_and_sea_periods_admit_at_8_steps_per_period() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/compliance_a821_rolling.toml");
    let shipped = std::fs::read_to_string(path).unwrap();
    let with_step = |step: &str| {
        shipped.replace(
            "step_s = \"auto\"",
            &format!("step_s = {step}\nnoise_interval_s = 0.6"),
        )
    };
    let s = gyromc::study::parse_study(
        &with_step("\"auto\"\nauto_step_largest_s = 0.6"),
        Path::new("rolling_auto.toml"),
        &Overrides::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let plan = s.auto_step.unwrap();
    assert_eq!(plan.largest_s, 0.3, "{plan:?}");
    assert_eq!(s.grid.step_s, 0.3);
    // The parameters were read once (a rejected reading's are forgotten).
    let paths: Vec<&str> = s.params.iter().map(|p| p.path.as_str()).collect();
    let mut unique = paths.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), paths.len(), "{paths:?}");
    let given = gyromc::study::parse_study(
        &with_step("0.3"),
        Path::new("rolling_0.3.toml"),
        &Overrides::default(),
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(
        given.contains("element_swing.period_s") && given.contains("40 steps per period"),
        "{given}"
    );
}

/// A config error names the key and what was expected.
#[test]
fn auto_step_options_are_refused_with_the_key_and_the_expected_value() {
    let parse = |text: &str| {
        gyromc::study::parse_study(text, Path::new("bad.toml"), &Overrides::default())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let word = parse(&smoke_auto_text("").replace("step_s = \"auto\"", "step_s = \"fast\""));
    assert!(
        word.contains("study.step_s") && word.contains("\"auto\""),
        "{word}"
    );
    let given = parse(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/smoke.toml"))
            .unwrap()
            .replace("[study]\n", "[study]\nauto_step_runs = 4\n"),
    );
    assert!(
        given.contains("study.auto_step_runs") && given.contains("only with step_s = \"auto\""),
        "{given}"
    );
    let zero = parse(&smoke_auto_text("auto_step_runs = 0"));
    assert!(zero.contains("study.auto_step_runs"), "{zero}");
    let inverted = parse(&smoke_auto_text("auto_step_smallest_s = 10.0"));
    assert!(
        inverted.contains("study.auto_step_smallest_s") && inverted.contains("at most"),
        "{inverted}"
    );
}

/// `gyromc run` with an automatic step: the choice printed and recorded in the manifest (the
/// resolved config's step is the chosen one, with the pilot's numerical error), and the same
/// tables from two shards and a merge (each shard's pilot chooses the same step).
#[test]
fn run_with_auto_step_records_the_choice_and_shards_merge_to_the_same_tables() {
    use crate::common::{gyromc, read_parquet, tmp};
    let dir = tmp("run_auto_step");
    let config = dir.join("smoke_auto.toml");
    std::fs::write(&config, smoke_auto_text("auto_step_runs = 4")).unwrap();
    let whole = dir.join("whole");
    let args = |out: &std::path::Path, extra: &[&str]| {
        let mut a: Vec<String> = [
            "run",
            config.to_str().unwrap(),
            "--runs",
            "12",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = gyromc(&a);
        assert!(
            o.status.success(),
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let stdout = run(args(&whole, &[]));
    assert!(
        stdout.contains("step_s = auto → 5 s, from runs 0..4"),
        "{stdout}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        m["resolved_config"]["step_s"], 5.0,
        "{}",
        m["resolved_config"]
    );
    assert_eq!(m["resolved_config"]["auto_step"]["largest_s"], 5.0);
    assert_eq!(m["step_choice"]["step_s"], 5.0);
    assert_eq!(m["step_choice"]["converged"], true);
    assert_eq!(m["numerical_error"]["step_s"], 5.0);
    assert_eq!(m["numerical_error"]["runs_sampled"], 4);
    let sharded = dir.join("sharded");
    run(args(&sharded, &["--shard", "0/2"]));
    run(args(&sharded, &["--shard", "1/2"]));
    let merged = gyromc(&["merge", sharded.to_str().unwrap()]);
    assert!(
        merged.status.success(),
        "{}",
        String::from_utf8_lossy(&merged.stderr)
    );
    for table in [
        "runs.parquet",
        "summary.parquet",
        "stats.parquet",
        "position_stats.parquet",
    ] {
        assert_eq!(
            read_parquet(&whole.join(table)),
            read_parquet(&sharded.join(table)),
            "{table}: merged shards differ from the whole run"
        );
    }
}
