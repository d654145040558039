//! Statistics over runs against a small hand-computed case, and their Parquet round trip.

use gyromc::analysis::{per_time_tables, StatsRow, StudyData, StudyView};
use gyromc::output::tables::stats_frame;
use gyromc::record::RunFailure;
use gyromc::record::{RunRecord, RunSeries};

/// `stats.parquet`'s rows of `records` on the marine system's metrics at output times `times_s`.
fn stats_over_runs(records: &[RunRecord], times_s: &[f64]) -> Vec<StatsRow> {
    let view = StudyView {
        metrics: gyromc::systems::marine::metrics(),
        summaries: vec![],
        times_s: times_s.to_vec(),
        output_times_s: times_s.to_vec(),
        settling_window_s: 0.0,
        inputs: vec![],
        verdicts: Vec::new(),
    };
    let data = StudyData::from_records(&view, records);
    per_time_tables(&view, &data.series, &[]).unwrap().stats
}
use polars::prelude::*;

fn record(run: usize, heading: [f64; 2]) -> RunRecord {
    RunRecord {
        run,
        drawn: vec![],
        outcome: Ok(RunSeries {
            metrics: vec![
                heading.to_vec(),
                vec![0.0; 2],
                vec![0.0; 2],
                vec![run as f64; 2],
            ],
            summary: vec![0.0; 8],
        }),
    }
}

#[test]
fn stats_match_hand_computed_mean_std_rms_and_type7_percentiles() {
    // Heading error at t = 0 over five good runs: 1, 2, 3, 4, 10; a failed run is left out.
    let mut records: Vec<RunRecord> = [1.0, 2.0, 3.0, 4.0, 10.0]
        .iter()
        .enumerate()
        .map(|(i, &h)| record(i, [h, -h]))
        .collect();
    records.push(RunRecord {
        run: 5,
        drawn: vec![],
        outcome: Err(RunFailure::non_finite("diverged")),
    });
    let rows = stats_over_runs(&records, &[0.0, 60.0]);
    assert_eq!(rows.len(), 8);
    let r = &rows[0];
    assert_eq!(
        (r.t_s, r.metric.as_str(), r.stats.n),
        (0.0, "heading_error_deg", 5)
    );
    let s = r.stats;
    // mean 20/5 = 4; sample variance (9+4+1+0+36)/4 = 12.5; rms √(130/5) = √26
    assert!((s.mean - 4.0).abs() < 1e-12);
    assert!((s.std - 12.5_f64.sqrt()).abs() < 1e-12);
    assert!((s.rms - 26.0_f64.sqrt()).abs() < 1e-12);
    assert_eq!((s.min, s.max), (1.0, 10.0));
    // type 7: position p(n − 1): p05 → 0.2 → 1.2; p95 → 3.8 → 4 + 0.8·6 = 8.8; p99 → 3.96 → 9.76
    assert!((s.p05 - 1.2).abs() < 1e-12 && (s.p50 - 3.0).abs() < 1e-12);
    assert!((s.p95 - 8.8).abs() < 1e-12 && (s.p99 - 9.76).abs() < 1e-12);
    // Second time: the negated values mirror the percentiles.
    let s60 = rows[4].stats;
    assert_eq!(rows[4].t_s, 60.0);
    assert!(
        (s60.mean + 4.0).abs() < 1e-12
            && (s60.p05 + 8.8).abs() < 1e-12
            && (s60.p95 + 1.2).abs() < 1e-12
    );

    // Round trip through Parquet: the table holds the same numbers.
    let mut df = stats_frame(&rows).unwrap();
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf).finish(&mut df).unwrap();
    let back = ParquetReader::new(std::io::Cursor::new(buf))
        .finish()
        .unwrap();
    assert!(back.equals_missing(&df));
    let p95 = back.column("p95").unwrap().f64().unwrap().get(0).unwrap();
    assert!((p95 - 8.8).abs() < 1e-12);
}

#[test]
fn stats_of_no_good_runs_are_nulls_not_numbers() {
    let records = vec![RunRecord {
        run: 0,
        drawn: vec![],
        outcome: Err(RunFailure::non_finite("x")),
    }];
    let rows = stats_over_runs(&records, &[0.0]);
    let df = stats_frame(&rows).unwrap();
    assert_eq!(df.column("n").unwrap().u32().unwrap().get(0), Some(0));
    assert_eq!(df.column("mean").unwrap().null_count(), 4);
}
