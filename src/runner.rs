//! Runs a study's Monte Carlo samples in parallel with rayon. Each run is independent and
//! seeded from (study seed, run index), and records are returned in run order, so the result
//! does not depend on the thread count or on how rayon splits the work. Progress is reported
//! through a callback: the runner knows nothing of terminals.

use crate::record::{failures_by_kind, FailureKind, RunRecord};
use crate::sampling::Sampler;
use crate::study::Study;
use rayon::prelude::*;
use std::time::Instant;

/// Runs one Monte Carlo sample: draw its inputs from the run's streams, let the system
/// integrate, keep the record (drawn values, series and summaries, or why it failed). Never
/// panics on bad physics.
pub fn simulate_run(study: &Study, run: usize) -> RunRecord {
    let mut drawn = vec![f64::NAN; study.params.len()];
    let mut sampler = Sampler::with_plan(study.seed, run as u64, &mut drawn, &study.sampling);
    let outcome = study.system.simulate(&study.grid, &mut sampler);
    RunRecord {
        run,
        drawn,
        outcome,
    }
}

/// Runs handed to a thread at a time: large enough to amortise scheduling, small enough to
/// balance 2 cores on a short smoke study (the least runs a chunk file holds, defined beside
/// the chunk files' layout).
pub const CHUNK_RUNS: usize = crate::analysis::data::BASE_CHUNK_RUNS;

/// The runs `runs` of a study as one block of records, in run order: the unit of work the
/// runner hands to a thread, and the shape in which records leave the kernel (a batched
/// kernel may step the block's runs together; sharding and resume store and reload blocks).
/// Every record is the same as `simulate_run` gives for its index; runs the study keeps
/// ([`Study::kept_runs`]: the automatic step's pilot) are taken, not simulated again.
pub fn simulate_chunk(study: &Study, runs: std::ops::Range<usize>) -> Vec<RunRecord> {
    let kept = study
        .kept_runs
        .as_ref()
        .map_or(&[][..], |k| k.prefix_of(&runs, study.grid.step_s));
    if kept.is_empty() {
        return simulate_fresh(study, runs);
    }
    let mut records = kept.to_vec();
    let rest = runs.start + kept.len()..runs.end;
    if !rest.is_empty() {
        records.extend(simulate_fresh(study, rest));
    }
    records
}

/// [`simulate_chunk`] without the kept runs.
fn simulate_fresh(study: &Study, runs: std::ops::Range<usize>) -> Vec<RunRecord> {
    let mut drawn: Vec<Vec<f64>> = runs
        .clone()
        .map(|_| vec![f64::NAN; study.params.len()])
        .collect();
    let outcomes = {
        let mut samplers: Vec<Sampler> = drawn
            .iter_mut()
            .zip(runs.clone())
            .map(|(d, i)| Sampler::with_plan(study.seed, i as u64, d, &study.sampling))
            .collect();
        study.system.simulate_block(&study.grid, &mut samplers)
    };
    runs.zip(drawn)
        .zip(outcomes)
        .map(|((run, drawn), outcome)| RunRecord {
            run,
            drawn,
            outcome,
        })
        .collect()
}

/// `range` cut into consecutive chunks of `chunk` runs (the last may be shorter).
pub fn chunks(range: std::ops::Range<usize>, chunk: usize) -> Vec<std::ops::Range<usize>> {
    let chunk = chunk.max(1);
    (range.start..range.end)
        .step_by(chunk)
        .map(|a| a..(a + chunk).min(range.end))
        .collect()
}

pub struct StudyRun {
    pub records: Vec<RunRecord>,
    pub threads: usize,
    pub wall_s: f64,
}

impl StudyRun {
    pub fn failed(&self) -> usize {
        self.records.iter().filter(|r| r.outcome.is_err()).count()
    }

    /// Failed runs counted by kind (kinds with none left out).
    pub fn failures_by_kind(&self) -> Vec<(FailureKind, usize)> {
        failures_by_kind(self.records.iter().filter_map(|r| r.outcome.as_ref().err()))
    }
}

/// Runs `runs` (a sub-range of the study's run indices; the whole study is `0..study.runs`)
/// on `threads` threads (0 = all cores), calling `on_run_done` once per finished run.
pub fn run_study(
    study: &Study,
    runs: std::ops::Range<usize>,
    threads: usize,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<StudyRun, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let start = Instant::now();
    let records = pool.install(|| {
        chunks(runs, CHUNK_RUNS)
            .into_par_iter()
            .flat_map_iter(|c| {
                let n = c.len();
                let block = simulate_chunk(study, c);
                (0..n).for_each(|_| on_run_done());
                block
            })
            .collect::<Vec<_>>()
    });
    Ok(StudyRun {
        records,
        threads: pool.current_num_threads(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// What [`run_chunk_list`] did.
pub struct ChunkRun {
    /// Chunks simulated and handed to `on_chunk` (and accepted by it).
    pub done: usize,
    /// `stop` was set (or `on_chunk` refused a chunk) before every chunk was started.
    pub stopped: bool,
    pub threads: usize,
    pub wall_s: f64,
}

/// Simulates each chunk of `chunks` (`simulate_chunk`) on `threads` threads (0 = all cores)
/// and hands its block of records to `on_chunk` (which stores it; false = stop). A chunk is
/// not started once `stop` is set, so a stop request ends the work at a chunk boundary: every
/// chunk is either handed over whole or not run. `on_run_done` is called once per run.
pub fn run_chunk_list(
    study: &Study,
    chunks: &[std::ops::Range<usize>],
    threads: usize,
    stop: &std::sync::atomic::AtomicBool,
    on_chunk: &(dyn Fn(std::ops::Range<usize>, Vec<RunRecord>) -> bool + Sync),
    on_run_done: &(dyn Fn() + Sync),
) -> Result<ChunkRun, rayon::ThreadPoolBuildError> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let start = Instant::now();
    let done = AtomicUsize::new(0);
    let refused = AtomicBool::new(false);
    pool.install(|| {
        chunks.par_iter().with_max_len(1).for_each(|c| {
            if stop.load(Ordering::SeqCst) || refused.load(Ordering::SeqCst) {
                return;
            }
            let n = c.len();
            let block = simulate_chunk(study, c.clone());
            (0..n).for_each(|_| on_run_done());
            if on_chunk(c.clone(), block) {
                done.fetch_add(1, Ordering::SeqCst);
            } else {
                refused.store(true, Ordering::SeqCst);
            }
        })
    });
    let done = done.into_inner();
    Ok(ChunkRun {
        done,
        stopped: done < chunks.len(),
        threads: pool.current_num_threads(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}
