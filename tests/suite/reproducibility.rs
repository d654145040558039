//! Same config and seed → same tables, for any thread count and any sharding of the runs.

use gyromc::analysis::{per_time_tables, StudyData};
use gyromc::output::tables::{runs_frame, stats_frame};
use gyromc::record::RunRecord;
use gyromc::runner::run_study;
use gyromc::study::{load_study, Overrides};
use std::path::Path;

fn data(study: &gyromc::study::Study, records: &[RunRecord]) -> StudyData {
    StudyData::from_records(&study.view(), records)
}

fn smoke_study() -> gyromc::study::Study {
    load_study(
        Path::new("configs/smoke.toml"),
        &Overrides {
            runs: Some(24),
            seed: None,
        },
    )
    .unwrap()
}

#[test]
fn tables_are_identical_for_one_and_two_threads() {
    let study = smoke_study();
    let one = run_study(&study, 0..study.runs, 1, &|| {}).unwrap();
    let two = run_study(&study, 0..study.runs, 2, &|| {}).unwrap();
    let (d1, d2) = (data(&study, &one.records), data(&study, &two.records));
    assert!(runs_frame(&study, &d1)
        .unwrap()
        .equals_missing(&runs_frame(&study, &d2).unwrap()));
    let view = study.view();
    let (s1, s2) = (
        per_time_tables(&view, &d1.series, &[]).unwrap().stats,
        per_time_tables(&view, &d2.series, &[]).unwrap().stats,
    );
    assert!(stats_frame(&s1)
        .unwrap()
        .equals_missing(&stats_frame(&s2).unwrap()));
    // The runs really differ from each other (the test would pass trivially otherwise).
    let r = runs_frame(&study, &d1).unwrap();
    let k = r.column("compass.pendulosity_n_m").unwrap().f64().unwrap();
    assert_ne!(k.get(0), k.get(1));
}

#[test]
fn shards_concatenated_equal_the_whole_study() {
    let study = smoke_study();
    let whole = run_study(&study, 0..24, 2, &|| {}).unwrap();
    let mut sharded = run_study(&study, 0..7, 1, &|| {}).unwrap().records;
    sharded.extend(run_study(&study, 7..24, 2, &|| {}).unwrap().records);
    assert!(runs_frame(&study, &data(&study, &whole.records))
        .unwrap()
        .equals_missing(&runs_frame(&study, &data(&study, &sharded)).unwrap()));
}

#[test]
fn a_different_seed_gives_different_draws() {
    let a = smoke_study();
    let b = load_study(
        Path::new("configs/smoke.toml"),
        &Overrides {
            runs: Some(4),
            seed: Some(1),
        },
    )
    .unwrap();
    let ra = run_study(&a, 0..4, 1, &|| {}).unwrap();
    let rb = run_study(&b, 0..4, 1, &|| {}).unwrap();
    assert_ne!(ra.records[0].drawn, rb.records[0].drawn);
}
