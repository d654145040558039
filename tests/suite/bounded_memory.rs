//! Bounded-memory statistics: the series spilled to a file and read a window of output times
//! at a time give the same tables, value for value, as the series held in memory; the spill
//! file goes away with the tables.

use gyromc::analysis::{
    per_time_tables_windowed, PerTimeTables, StudyData, StudyDataBuilder, StudyView,
};
use gyromc::record::{MetricId, Role, RunFailure, RunRecord, RunSeries, Unit};
use rand::{Rng, SeedableRng};

const TIMES: usize = 37;

fn view() -> StudyView {
    let north = Role::PositionNorth {
        position: "position_error_nmi".into(),
    };
    let east = Role::PositionEast {
        position: "position_error_nmi".into(),
    };
    StudyView {
        metrics: vec![
            MetricId::new("heading_error_deg", Unit::Deg, Role::AngleError),
            MetricId::new("position_north_nmi", Unit::Nmi, north),
            MetricId::new("position_east_nmi", Unit::Nmi, east),
        ],
        summaries: vec![MetricId::new("final_deg", Unit::Deg, Role::Angle)],
        times_s: (0..TIMES).map(|k| 60.0 * k as f64).collect(),
        output_times_s: (0..TIMES).map(|k| 60.0 * k as f64).collect(),
        settling_window_s: 600.0,
        inputs: vec![],
        verdicts: Vec::new(),
    }
}

/// `runs` records with random series; every 7th run failed, one value per run NaN.
fn records(runs: usize) -> Vec<RunRecord> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    (0..runs)
        .map(|run| {
            let outcome = if run % 7 == 3 {
                Err(RunFailure::non_finite("diverged"))
            } else {
                let mut metrics: Vec<Vec<f64>> = (0..3)
                    .map(|_| {
                        (0..TIMES)
                            .map(|_| rng.random_range(-200.0..200.0))
                            .collect()
                    })
                    .collect();
                metrics[run % 3][run % TIMES] = f64::NAN;
                Ok(RunSeries {
                    summary: vec![metrics[0][TIMES - 1]],
                    metrics,
                })
            };
            RunRecord {
                run,
                drawn: vec![],
                outcome,
            }
        })
        .collect()
}

fn tables(data: &StudyData, window_bytes: usize) -> PerTimeTables {
    per_time_tables_windowed(&view(), &data.series, &[0, 5, TIMES - 1], window_bytes).unwrap()
}

fn assert_same(a: &PerTimeTables, b: &PerTimeTables, what: &str) {
    // Debug formatting compares floats bit for bit (NaN included, unlike ==).
    assert_eq!(
        format!("{:?}", a.stats),
        format!("{:?}", b.stats),
        "{what}: stats"
    );
    assert_eq!(format!("{:?}", a.ci), format!("{:?}", b.ci), "{what}: ci");
    assert_eq!(
        format!("{:?}", a.position),
        format!("{:?}", b.position),
        "{what}: position"
    );
    assert_eq!(
        format!("{:?}", a.heading),
        format!("{:?}", b.heading),
        "{what}: heading"
    );
    for k in [0, 5, TIMES - 1] {
        for m in 0..3 {
            assert_eq!(
                format!("{:?}", a.slices.at(m, k)),
                format!("{:?}", b.slices.at(m, k)),
                "{what}: slice m {m} k {k}"
            );
        }
    }
}

#[test]
fn spilled_series_in_small_windows_equal_series_in_memory_value_for_value() {
    // 1000 runs: 4 groups of 256 runs (the last partial); windows of 1, 3 and all times.
    let recs = records(1000);
    let memory = StudyData::from_records(&view(), &recs);
    assert!(!memory.series.spilled());
    let reference = tables(&memory, usize::MAX);
    let dir = crate::common::tmp("bounded_memory_spill");
    let spill = dir.join("series.spill");
    let mut b = StudyDataBuilder::new(&view(), Some(spill.clone())).spill_above(0);
    for r in recs.clone() {
        b.push(r).unwrap();
    }
    let spilled = b.finish().unwrap();
    assert!(spilled.series.spilled() && spill.exists());
    assert_eq!(spilled.series.runs(), 1000 - 143);
    assert_eq!(format!("{:?}", spilled.rows), format!("{:?}", memory.rows));
    // One time is 3 metrics × 857 runs × 8 B = 20 568 B.
    for window_bytes in [1, 3 * 20_568, usize::MAX] {
        assert_same(
            &reference,
            &tables(&spilled, window_bytes),
            &format!("window {window_bytes} B"),
        );
        assert_same(
            &reference,
            &tables(&memory, window_bytes),
            &format!("memory, window {window_bytes} B"),
        );
    }
    drop(spilled);
    assert!(!spill.exists(), "the spill file is removed with the store");
}

#[test]
fn windowed_stats_equal_the_sample_statistics_of_each_full_column() {
    // Oracle: stats::SampleStats of every good run's value at (time, metric), computed here
    // straight from the records.
    let recs = records(600);
    let data = StudyData::from_records(&view(), &recs);
    let t = tables(&data, 1);
    for (i, row) in t.stats.iter().enumerate() {
        let (k, m) = (i / 3, i % 3);
        let mut v: Vec<f64> = recs
            .iter()
            .filter_map(|r| r.outcome.as_ref().ok())
            .map(|s| s.metrics[m][k])
            .collect();
        let want = gyromc::stats::SampleStats::of(&mut v);
        assert_eq!(
            format!("{:?}", row.stats),
            format!("{want:?}"),
            "k {k} m {m}"
        );
        assert_eq!(row.t_s, 60.0 * k as f64);
    }
    assert_eq!(t.stats.len(), TIMES * 3);
    assert_eq!(t.position.len(), TIMES);
    assert_eq!(t.heading.len(), TIMES);
}

/// Records whose fourth metric is `north.hypot(east)` of the second and third, as a system
/// writes its radial position error; `off` makes one value of run 2 at time 1 (before the
/// settling window) larger by 10⁻¹² of itself: no longer the radial error there.
fn radial_records(runs: usize, off: bool) -> Vec<RunRecord> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    (0..runs)
        .map(|run| {
            let mut metrics: Vec<Vec<f64>> = (0..3)
                .map(|_| (0..TIMES).map(|_| rng.random_range(-5.0..5.0)).collect())
                .collect();
            let mut radial: Vec<f64> = (0..TIMES)
                .map(|k| metrics[1][k].hypot(metrics[2][k]))
                .collect();
            if off && run == 2 {
                radial[1] *= 1.0 + 1e-12;
            }
            metrics.push(radial);
            RunRecord {
                run,
                drawn: vec![],
                outcome: Ok(RunSeries {
                    summary: vec![metrics[0][TIMES - 1]],
                    metrics,
                }),
            }
        })
        .collect()
}

fn radial_view() -> StudyView {
    let mut v = view();
    v.metrics.push(MetricId::new(
        "position_error_nmi",
        Unit::Nmi,
        Role::Distance,
    ));
    v
}

#[test]
fn radial_metric_found_from_the_records_gives_the_position_rows_of_sorted_hypot() {
    // Oracle: stats::position::position_stats, which sorts N.hypot(E) itself, at every time.
    let runs = 300;
    let v = radial_view();
    for off in [false, true] {
        let records = radial_records(runs, off);
        let data = StudyData::from_records(&v, &records);
        assert_eq!(
            data.series.radial_metric(1, 2),
            (!off).then_some(3),
            "slightly off: {off}"
        );
        let t = per_time_tables_windowed(&v, &data.series, &[], 1 << 20).unwrap();
        assert_eq!(t.position.len(), TIMES);
        for (k, row) in t.position.iter().enumerate() {
            let column = |m: usize| -> Vec<f64> {
                records
                    .iter()
                    .map(|r| r.outcome.as_ref().unwrap().metrics[m][k])
                    .collect()
            };
            let want = gyromc::stats::position::position_stats(&column(1), &column(2), 0.95);
            assert_eq!(
                format!("{:?}", row.stats),
                format!("{want:?}"),
                "time {k}, slightly off: {off}"
            );
        }
    }
}

#[test]
fn example_runs_are_the_first_good_runs_values_and_hold_no_more_than_them() {
    // Oracle: the records' own values. A study keeps its example runs to the end, one entry
    // per example time: each must hold EXAMPLE_RUNS values, not a whole column's capacity
    // (that grew memory by 4.6 kB a run at 10⁵ runs of the 24-h tolerance study).
    use gyromc::analysis::per_time::{example_stride, EXAMPLE_RUNS};
    let recs = records(1000);
    let good: Vec<&RunSeries> = recs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let dir = crate::common::tmp("bounded_memory_examples");
    let mut b = StudyDataBuilder::new(&view(), Some(dir.join("series.spill"))).spill_above(0);
    for r in recs.clone() {
        b.push(r).unwrap();
    }
    let spilled = b.finish().unwrap();
    for window_bytes in [1, usize::MAX] {
        let t = tables(&spilled, window_bytes);
        let stride = example_stride(TIMES);
        let want_times: Vec<usize> = (0..TIMES)
            .filter(|k| k % stride == 0 || k + 1 == TIMES)
            .collect();
        let got_times: Vec<usize> = t.examples.iter().map(|(k, _)| *k).collect();
        assert_eq!(got_times, want_times);
        for (k, per_metric) in &t.examples {
            for (m, values) in per_metric.iter().enumerate() {
                let want: Vec<u64> = good[..EXAMPLE_RUNS]
                    .iter()
                    .map(|s| s.metrics[m][*k].to_bits())
                    .collect();
                let have: Vec<u64> = values.iter().map(|x| x.to_bits()).collect();
                assert_eq!(have, want, "time {k} metric {m}");
                assert!(
                    values.capacity() <= EXAMPLE_RUNS,
                    "time {k} metric {m}: capacity {} for {EXAMPLE_RUNS} values",
                    values.capacity()
                );
            }
        }
    }
}
