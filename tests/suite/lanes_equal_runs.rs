//! The batched kernel (runs stepped side by side in lanes through `runner::simulate_chunk`)
//! against its oracle, the same runs one by one (`runner::simulate_run`, the one-run kernel):
//! every record equal bit for bit (drawn values, every metric at every output time, every
//! summary, every failure), for blocks of any size and start (full blocks, a short last block
//! padded with copies, blocks that do not start at a multiple of the lane width), and for 1 and
//! 2 threads through `runner::run_study`.

use crate::common::study;
use gyromc::record::RunRecord;
use gyromc::runner::{run_study, simulate_chunk, simulate_run};
use gyromc::study::{Overrides, Study};

/// A run's outcome as bits: metric series and summaries, or the failure's kind and detail.
type OutcomeBits = Result<(Vec<Vec<u64>>, Vec<u64>), String>;

/// A record's numbers as bits (NaN == NaN, −0 ≠ +0), and its failure.
fn bits(r: &RunRecord) -> (usize, Vec<u64>, OutcomeBits) {
    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (
        r.run,
        b(&r.drawn),
        match &r.outcome {
            Ok(s) => Ok((s.metrics.iter().map(|m| b(m)).collect(), b(&s.summary))),
            Err(e) => Err(format!("{:?}: {}", e.kind, e.detail)),
        },
    )
}

fn assert_block_equals_one_by_one(s: &Study, runs: std::ops::Range<usize>, what: &str) {
    let block = simulate_chunk(s, runs.clone());
    assert_eq!(block.len(), runs.len(), "{what}");
    for (r, i) in block.iter().zip(runs) {
        assert_eq!(bits(r), bits(&simulate_run(s, i)), "{what}: run {i}");
    }
}

fn shipped(cfg: &str) -> Study {
    crate::common::shipped_study(cfg, &Overrides::default())
}

#[test]
fn blocks_of_any_size_equal_their_runs_one_by_one_for_every_marine_law() {
    // Between them: the three damping variants and the electric one, speed-error correction
    // with and without its lag, acceleration compensation, the damping cut-out, random
    // voyages with manoeuvres, gyro random walk and log noise, a seaway with element swing.
    for cfg in [
        "configs/bench_linear.toml",
        "configs/tolerance_study.toml",
        "configs/smoke.toml",
        "configs/compliance_a821_turn.toml#liquid_damped_cutout",
        "configs/compliance_iso22090_speed_change_20kn.toml#hsc_electric",
        "configs/compliance_a821_speed_change.toml#electric_uncompensated",
        "configs/compliance_a424_settling.toml",
        "configs/reference.toml",
    ] {
        let s = shipped(cfg);
        // 11 runs: full blocks of lanes and a short one; then blocks starting mid-way.
        assert_block_equals_one_by_one(&s, 0..11, cfg);
        assert_block_equals_one_by_one(&s, 5..7, cfg);
        assert_block_equals_one_by_one(&s, 13..14, cfg);
    }
}

#[test]
fn a_seaway_block_equals_its_runs_one_by_one() {
    // The sea-state kernel is the slowest: a shorter study of the same kind.
    let mut s = shipped("configs/bench_sea.toml");
    s.grid.duration_s = 600.0;
    assert_block_equals_one_by_one(&s, 0..10, "bench_sea, 10 min");
}

/// Runs that fail before integrating (impossible draws, a step too long for the sampled
/// period) and while integrating (the spin axis tilted past 80°) beside runs that do not.
const FAILING: &str = r#"
[study]
name = "failing_lanes"
runs = 40
seed = 3
duration_h = 0.5
step_s = 5.0
output_interval_s = 60.0
max_failed_fraction = 1.0

[compass]
variant = "undamped"
initial_state = "absolute"
spin_momentum_n_m_s = { dist = "normal", mean = 5.0, std = 3.0 }
pendulosity_n_m = { dist = "uniform", low = 0.1, high = 80.0 }

[compass.drift_tilt]
bias_deg_h = { dist = "uniform", low = -400.0, high = 400.0 }

[vessel]
start_latitude_deg = 45.0
[[vessel.legs]]
course_deg = 0.0
speed_kn = 10.0
duration_h = 1.0
"#;

#[test]
fn failed_runs_in_a_block_fail_as_they_do_alone_and_leave_the_others_untouched() {
    let s = study(FAILING);
    let records: Vec<RunRecord> = simulate_chunk(&s, 0..40);
    let failed = records.iter().filter(|r| r.outcome.is_err()).count();
    assert!(
        (5..=35).contains(&failed),
        "{failed} of 40 failed: not a mixed block {:?}",
        records
            .iter()
            .map(|r| r.outcome.as_ref().err().map(|e| e.detail.clone()))
            .collect::<Vec<_>>()
    );
    let during = records
        .iter()
        .filter(|r| matches!(&r.outcome, Err(e) if e.detail.contains("toppled")))
        .count();
    assert!(
        during >= 1,
        "no run failed while integrating: {:?}",
        records
            .iter()
            .map(|r| r.outcome.as_ref().err().map(|e| e.detail.clone()))
            .collect::<Vec<_>>()
    );
    assert_block_equals_one_by_one(&s, 0..40, "failing");
}

#[test]
fn one_and_two_threads_give_the_same_records() {
    let s = shipped("configs/tolerance_study.toml");
    let a = run_study(&s, 0..19, 1, &|| {}).unwrap();
    let b = run_study(&s, 0..19, 2, &|| {}).unwrap();
    let (a, b): (Vec<_>, Vec<_>) = (
        a.records.iter().map(bits).collect(),
        b.records.iter().map(bits).collect(),
    );
    assert_eq!(a, b);
}
