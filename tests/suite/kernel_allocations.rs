//! The integration loop does not allocate: a counting global allocator (this test
//! binary's allocator; it counts per thread, so parallel tests do not disturb it) sees the same
//! number of allocations for a run at a study's step and at a 10× smaller step, i.e. for 10×
//! as many RK4 steps with the same output grid, for one run and for a block of runs stepped
//! together in lanes (`runner::simulate_chunk`). The benchmark (`cargo bench`) measures speed;
//! no timing is asserted here.

use gyromc::bench::with_finer_step;
use gyromc::runner::{simulate_chunk, simulate_run};
use gyromc::study::{load_study, Overrides};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is passed on unchanged to the system allocator, which upholds the
// contract; counting touches only a thread-local cell and never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's guarantees for `layout` are the ones `System.alloc` needs.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with `layout` (every allocation here is System's).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: as for `dealloc`; `new_size` is the caller's, valid for `layout`'s alignment.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations_of(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

#[test]
fn ten_times_the_steps_allocate_nothing_more() {
    for cfg in [
        "configs/bench_linear.toml",
        "configs/tolerance_study.toml",
        "configs/bench_sea.toml",
        "configs/compliance_a821_turn.toml#liquid_damped_cutout",
        "configs/gyrotheodolite.toml",
        "configs/ishlinsky.toml",
    ] {
        // `with_finer_step` re-reads the study from its file: a sweep's cell as a file.
        let file = crate::common::shipped_study_file(cfg);
        let study = load_study(&file, &Overrides::default()).unwrap();
        let fine = with_finer_step(&study, 10.0).unwrap();
        let steps = (
            study.system.steps_per_run(&study.grid),
            fine.system.steps_per_run(&fine.grid),
        );
        assert_eq!(steps.1, 10 * steps.0, "{cfg}");
        let coarse_n = allocations_of(|| {
            let r = simulate_run(&study, 0);
            assert!(r.outcome.is_ok(), "{cfg}: {:?}", r.outcome.err());
        });
        let fine_n = allocations_of(|| {
            let r = simulate_run(&fine, 0);
            assert!(r.outcome.is_ok(), "{cfg}: {:?}", r.outcome.err());
        });
        assert_eq!(
            coarse_n, fine_n,
            "{cfg}: {} steps allocate {coarse_n} times, {} steps {fine_n} times",
            steps.0, steps.1
        );
        // The batched kernel: a block of 11 runs (full blocks of lanes and a padded one).
        let block = |s: &gyromc::study::Study| {
            allocations_of(|| {
                let rs = simulate_chunk(s, 0..11);
                assert!(rs.iter().all(|r| r.outcome.is_ok()), "{cfg}");
            })
        };
        let (coarse_b, fine_b) = (block(&study), block(&fine));
        assert_eq!(
            coarse_b, fine_b,
            "{cfg}: a block of 11 runs allocates {coarse_b} times at {} steps, {fine_b} at {}",
            steps.0, steps.1
        );
    }
}

#[test]
fn a_block_of_runs_is_its_runs_one_by_one() {
    let study = load_study(
        Path::new("configs/tolerance_study.toml"),
        &Overrides::default(),
    )
    .unwrap();
    let block = simulate_chunk(&study, 3..8);
    for (k, r) in block.iter().enumerate() {
        let one = simulate_run(&study, 3 + k);
        assert_eq!(r.run, 3 + k);
        assert_eq!(
            r.outcome.as_ref().unwrap().metrics,
            one.outcome.as_ref().unwrap().metrics
        );
    }
}

/// The flop count `cargo bench` reports (`bench::kernel_flops`) is the kernel's own
/// arithmetic: a run stepped on the counting number type gives the bits of the run itself;
/// the count is per step (10× the steps on the same output grid: the same count per step to
/// within the amortised per-output records); and it sees the structure of the right-hand
/// side: the speed-error corrector takes one square root per RK4 stage (4 per step, plus the
/// records' evaluations at output times), and one more per step from the settling window on
/// where it reads the noisy log (the reading's left-hand limit at each noise knot: 14 of the
/// tolerance study's 24 h, 0.58 a step); a study without it none.
#[test]
fn flop_count_is_the_kernels_arithmetic_per_step() {
    use gyromc::sampling::Sampler;
    let per_step = |study: &gyromc::study::Study| {
        let m = gyromc::systems::marine_config(&*study.system).unwrap();
        let mut drawn = vec![f64::NAN; study.params.len()];
        let mut sampler = Sampler::with_plan(study.seed, 0, &mut drawn, &study.sampling);
        let (counts, run) = gyromc::systems::marine::count_flops(&study.grid, m, &mut sampler)
            .expect("run 0 reaches the kernel");
        (counts.per(study.total_steps() as f64), run)
    };
    for (cfg, sqrt_per_step) in [
        ("configs/bench_linear.toml", 0.0..=0.0),
        ("configs/tolerance_study.toml", 4.55..=4.75),
    ] {
        let study = load_study(Path::new(cfg), &Overrides::default()).unwrap();
        let (coarse, run) = per_step(&study);
        assert_eq!(
            run.unwrap().metrics,
            simulate_run(&study, 0).outcome.unwrap().metrics,
            "{cfg}: counted run differs from the run"
        );
        assert!(
            sqrt_per_step.contains(&coarse.sqrt),
            "{cfg}: {} square roots per step, expected {sqrt_per_step:?}",
            coarse.sqrt
        );
        let (fine, _) = per_step(&with_finer_step(&study, 10.0).unwrap());
        let rel = (fine.flops - coarse.flops).abs() / coarse.flops;
        assert!(
            coarse.flops > 100.0 && rel < 0.05,
            "{cfg}: {} flops per step at the study's step, {} at a tenth of it",
            coarse.flops,
            fine.flops
        );
    }
}
