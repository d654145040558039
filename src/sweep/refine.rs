//! Allocation to a resolution: along one line of cells (one numeric variable varying, the
//! others fixed), the largest level at which the specification's pass probability meets the
//! requirement with 95 % confidence, bracketed within `resolution`. Two stages on disjoint
//! runs, so that the search may be as adaptive as it likes and the statement stays valid:
//!
//! 1. **Search** (runs 0…n of the line; common random numbers — every level the same run
//!    indices, so neighbouring levels differ by the design, not by sampling). It looks for x̂,
//!    where the pass fraction crosses the threshold t that the confirmation's bound needs:
//!    t = k/m for the smallest k whose one-sided 95 % Clopper–Pearson bound of k in m reaches
//!    the required probability. Starting from the grid's bracket (the last level at or above t,
//!    the first below), it evaluates the secant of the pass fraction on t (kept inside the
//!    middle 80 % of the bracket) until the bracket is one resolution wide or narrower than the
//!    estimate's own noise; then it doubles the runs of the bracket's two ends — the levels it
//!    cannot tell apart yet — and goes on, while its share of the budget lasts.
//! 2. **Confirmation** (fresh runs f…f+m of the line, f one past the last index the search
//!    used, the same m runs at every level): levels on a lattice of step `resolution` anchored
//!    at a grid level, from a start Δ below x̂ (Δ two standard errors of the two stages'
//!    estimates, through the grid's slope), tested in ascending order by the one-sided 95 %
//!    Clopper–Pearson bound ≥ required, stopping at the first that fails.
//!
//! **Why the statement is valid.** The confirmation's levels and their order are fixed by the
//! search before the confirmation's runs are drawn, and those runs are independent of the
//! search's. Testing in a fixed order and stopping at the first non-rejection is
//! fixed-sequence testing (Maurer, Hothorn & Lehmacher 1995; Westfall & Krishen 2001): a false
//! claim needs the first tested level whose true pass probability is below the requirement to
//! pass its own test, which happens with probability ≤ 5 %. So every level claimed meets the
//! requirement, together, with ≥ 95 % confidence — however the search went, and however the
//! levels' runs are correlated. Nothing the search computes is a statement.
//!
//! Reported: L, the last level that passed; the bracket [L, L + resolution] (L + resolution
//! failed on the same runs); the runs of both stages; and the confirmation's counts.

use crate::stats::binomial::clopper_pearson_lower;
use std::ops::Range;

/// Confidence of the confirmation's statement (one-sided).
pub const CONFIDENCE: f64 = 0.95;

/// How many confirmation levels the search leaves budget for when it decides how far to go.
const CONFIRMATION_LEVELS_RESERVED: usize = 8;

/// Standard errors between the search's estimate x̂ and the confirmation's first level.
const START_STANDARD_ERRORS: f64 = 1.5;

/// A line's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Required pass probability.
    pub required: f64,
    /// Width of the bracket asked for, in the variable's unit.
    pub resolution: f64,
    /// Runs this line may spend beyond the grid's (both stages).
    pub budget_runs: usize,
    /// Runs per confirmation level, m.
    pub confirmation_runs: usize,
}

/// Which stage a look belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Grid,
    Search,
    Confirmation,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Grid => "grid",
            Stage::Search => "search",
            Stage::Confirmation => "confirmation",
        }
    }
}

/// One evaluation of a level: runs `first_run..first_run + runs`, `passed` of them passing.
#[derive(Debug, Clone, PartialEq)]
pub struct Look {
    pub level: f64,
    pub stage: Stage,
    pub first_run: usize,
    pub runs: usize,
    pub passed: usize,
    /// One-sided 95 % Clopper–Pearson lower bound of these runs alone (a statement only for
    /// a confirmation look that passed, in the order of the sequence).
    pub lower: f64,
    /// Confirmation: the bound reaches the requirement. Search: the pass fraction reaches t.
    pub meets: bool,
}

/// What the refinement of one line found.
#[derive(Debug, Clone, PartialEq)]
pub struct LineRefinement {
    /// `refined` (L passed, L + resolution failed), `budget_spent` (the budget ended before a
    /// level failed, or before any was confirmed), `not_confirmed` (the first confirmation
    /// level failed: no claim), `all_levels_meet` / `no_level_meets` (every grid level's pass
    /// fraction reaches t / none does: nothing to bracket between the levels).
    pub status: &'static str,
    /// L: the largest level confirmed (NaN when none is).
    pub level: f64,
    /// The bracket: L and the level above it that failed (NaN where unknown).
    pub bracket: [f64; 2],
    /// The search's estimate x̂ of where the pass fraction crosses t.
    pub estimate: f64,
    /// The confirmation's pass threshold t (pass fraction).
    pub threshold: f64,
    pub runs_search: usize,
    pub runs_confirmation: usize,
    /// The confirmation's runs (the same at every confirmation level).
    pub confirmation_range: Range<usize>,
    pub looks: Vec<Look>,
}

/// The smallest pass fraction k/m whose one-sided bound reaches `required`.
pub fn threshold(required: f64, m: usize) -> f64 {
    let bound = |k: usize| clopper_pearson_lower(k as u64, m as u64, 1.0 - CONFIDENCE);
    if bound(m) < required {
        return f64::INFINITY;
    }
    let (mut lo, mut hi) = (0usize, m); // bound(lo) < required ≤ bound(hi)
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if bound(mid) >= required {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi as f64 / m as f64
}

/// A level evaluated by the search: its pass flags for runs 0..len.
struct Eval {
    x: f64,
    flags: Vec<bool>,
}

impl Eval {
    fn fraction(&self) -> f64 {
        self.flags.iter().filter(|f| **f).count() as f64 / self.flags.len().max(1) as f64
    }
}

/// The pass flags of `runs` at a level: the caller runs them (the same run indices are the
/// same random inputs at every level).
pub type PassSource<'a, E> = dyn FnMut(f64, Range<usize>) -> Result<Vec<bool>, E> + 'a;

/// Refines one line. `grid` holds the line's levels in ascending order with the grid's pass
/// flags (runs 0..N at every level).
pub fn refine_line<E>(
    grid: &[(f64, Vec<bool>)],
    s: &Settings,
    passes: &mut PassSource<E>,
) -> Result<LineRefinement, E> {
    let m = s.confirmation_runs.max(1);
    let t = threshold(s.required, m);
    let mut evals: Vec<Eval> = grid
        .iter()
        .map(|(x, f)| Eval {
            x: *x,
            flags: f.clone(),
        })
        .collect();
    let mut looks: Vec<Look> = evals
        .iter()
        .map(|e| look(e.x, Stage::Grid, 0, &e.flags, t))
        .collect();
    let n0 = evals.iter().map(|e| e.flags.len()).min().unwrap_or(0);
    let mut out = LineRefinement {
        status: "",
        level: f64::NAN,
        bracket: [f64::NAN; 2],
        estimate: f64::NAN,
        threshold: t,
        runs_search: 0,
        runs_confirmation: 0,
        confirmation_range: 0..0,
        looks: Vec::new(),
    };
    // The grid's bracket on t.
    let first_below = evals.iter().position(|e| e.fraction() < t);
    let (mut a, mut b) = match first_below {
        None | Some(0) if n0 == 0 => unreachable!("a line has levels with runs"),
        None => {
            out.status = "all_levels_meet";
            out.looks = looks;
            return Ok(out);
        }
        Some(0) => {
            out.status = "no_level_meets";
            out.looks = looks;
            return Ok(out);
        }
        Some(f) => (f - 1, f),
    };
    let anchor = evals[a].x;
    let grid_slope = (evals[a].fraction() - evals[b].fraction()) / (evals[b].x - evals[a].x);
    let search_budget = s
        .budget_runs
        .saturating_sub(CONFIRMATION_LEVELS_RESERVED * m);
    let mut spent = 0usize;
    let mut n = n0;
    // Standard error of a pass fraction near t from `runs` runs.
    let se = |runs: usize| (t.min(1.0) * (1.0 - t.min(1.0)) / runs.max(1) as f64).sqrt();
    'search: loop {
        // Bisect (secant-guided) at n runs until the bracket is narrow enough for this n.
        loop {
            let (xa, xb) = (evals[a].x, evals[b].x);
            let width = xb - xa;
            let noise = se(n) / grid_slope.max(f64::MIN_POSITIVE);
            if width <= s.resolution || width <= noise {
                break;
            }
            if spent + n > search_budget {
                break 'search;
            }
            let (fa, fb) = (evals[a].fraction(), evals[b].fraction());
            let secant = if fa > fb {
                xa + width * (fa - t) / (fa - fb)
            } else {
                0.5 * (xa + xb)
            };
            let x = secant.clamp(xa + 0.1 * width, xb - 0.1 * width);
            let flags = passes(x, 0..n)?;
            spent += n;
            let e = Eval { x, flags };
            looks.push(look(x, Stage::Search, 0, &e.flags, t));
            let below = e.fraction() < t;
            let i = insert_sorted(&mut evals, e);
            // Indices at and after i moved up by one.
            if a >= i {
                a += 1;
            }
            if b >= i {
                b += 1;
            }
            if below {
                b = i;
            } else {
                a = i;
            }
        }
        // Twice the runs at the bracket's ends, if the budget leaves room for the round.
        let next = 2 * n;
        if next > m || spent + 4 * n > search_budget {
            break;
        }
        n = next;
        top_up(passes, &mut evals, &mut looks, a, n, t, &mut spent)?;
        top_up(passes, &mut evals, &mut looks, b, n, t, &mut spent)?;
        // The ends may have swapped sides of t at n runs: move the bracket to evaluated
        // levels that straddle t again (each topped up to n).
        while evals[a].fraction() < t && a > 0 {
            b = a;
            a -= 1;
            top_up(passes, &mut evals, &mut looks, a, n, t, &mut spent)?;
        }
        while evals[b].fraction() >= t && b + 1 < evals.len() {
            a = b;
            b += 1;
            top_up(passes, &mut evals, &mut looks, b, n, t, &mut spent)?;
        }
        if evals[a].fraction() < t || evals[b].fraction() >= t {
            break; // t lies outside the evaluated levels at n runs: keep the last estimate
        }
    }
    // x̂: the pass fraction interpolated to t between the bracket's ends.
    let (ea, eb) = (&evals[a], &evals[b]);
    let (fa, fb) = (ea.fraction(), eb.fraction());
    let estimate = if fa > fb && fa >= t && fb < t {
        ea.x + (eb.x - ea.x) * (fa - t) / (fa - fb)
    } else {
        0.5 * (ea.x + eb.x)
    };
    let n_est = ea.flags.len().min(eb.flags.len());
    let delta = START_STANDARD_ERRORS * (se(n_est).powi(2) + se(m).powi(2)).sqrt()
        / grid_slope.max(f64::MIN_POSITIVE);
    let lowest = evals[0].x;
    let steps_down = ((anchor - (estimate - delta)) / s.resolution).ceil();
    let start = (anchor - steps_down * s.resolution).max(lowest);
    // Confirmation on fresh runs: one past the last index the search used.
    let first = evals.iter().map(|e| e.flags.len()).max().unwrap_or(0);
    let fresh = first..first + m;
    out.estimate = estimate;
    out.runs_search = spent;
    out.confirmation_range = fresh.clone();
    let mut confirmed: Option<f64> = None;
    let mut failed_at: Option<f64> = None;
    for j in 0.. {
        if spent + m > s.budget_runs {
            break;
        }
        let x = tidy(start + j as f64 * s.resolution, s.resolution);
        let flags = passes(x, fresh.clone())?;
        spent += m;
        out.runs_confirmation += m;
        let l = confirmation_look(x, fresh.start, &flags, s.required);
        let meets = l.meets;
        looks.push(l);
        if meets {
            confirmed = Some(x);
        } else {
            failed_at = Some(x);
            break;
        }
    }
    out.level = confirmed.unwrap_or(f64::NAN);
    out.bracket = [out.level, failed_at.unwrap_or(f64::NAN)];
    out.status = match (confirmed, failed_at) {
        (Some(_), Some(_)) => "refined",
        (None, Some(_)) => "not_confirmed",
        (_, None) => "budget_spent",
    };
    out.looks = looks;
    Ok(out)
}

/// Continues the confirmation of a line whose budget ended before a level failed
/// (`budget_spent` with levels tested) with `extra_runs` more: the same lattice upwards from
/// the next untested level, on the same fresh runs, stopping at the first that fails. The
/// sequence was fixed before the confirmation's runs were drawn, and a false claim still needs
/// the first level below the requirement in it to pass its own test; where the sequence is cut
/// (here, later) only removes or adds claims after it, so the statement stays valid. The runs
/// it spent.
pub fn extend_confirmation<E>(
    r: &mut LineRefinement,
    s: &Settings,
    extra_runs: usize,
    passes: &mut PassSource<E>,
) -> Result<usize, E> {
    let tested: Vec<f64> = r
        .looks
        .iter()
        .filter(|l| l.stage == Stage::Confirmation)
        .map(|l| l.level)
        .collect();
    if r.status != "budget_spent" || tested.is_empty() {
        return Ok(0);
    }
    let m = r.confirmation_range.len();
    let start = tested[0];
    let mut spent = 0usize;
    for j in tested.len().. {
        if spent + m > extra_runs {
            break;
        }
        let x = tidy(start + j as f64 * s.resolution, s.resolution);
        let flags = passes(x, r.confirmation_range.clone())?;
        spent += m;
        let l = confirmation_look(x, r.confirmation_range.start, &flags, s.required);
        let meets = l.meets;
        r.looks.push(l);
        if meets {
            r.level = x;
            r.bracket[0] = x;
        } else {
            r.bracket[1] = x;
            r.status = "refined";
            break;
        }
    }
    r.runs_confirmation += spent;
    Ok(spent)
}

/// A lattice level without the rounding of its sum (10 + 3 · 0.1 is 10.3, not
/// 10.300000000000001): rounded to a millionth of the step.
fn tidy(x: f64, step: f64) -> f64 {
    let q = step * 1e-6;
    let y = (x / q).round() * q;
    // Printed with the shortest digits that read back: strip the product's own rounding.
    format!("{:.12e}", y).parse().unwrap_or(y)
}

/// Tops evaluation `i` up to `runs` runs (the same indices as every other level's).
fn top_up<E>(
    passes: &mut PassSource<E>,
    evals: &mut [Eval],
    looks: &mut Vec<Look>,
    i: usize,
    runs: usize,
    t: f64,
    spent: &mut usize,
) -> Result<(), E> {
    let have = evals[i].flags.len();
    if have < runs {
        let more = passes(evals[i].x, have..runs)?;
        *spent += runs - have;
        evals[i].flags.extend(more);
        looks.push(look(evals[i].x, Stage::Search, 0, &evals[i].flags, t));
    }
    Ok(())
}

/// Inserts `e` in level order; its index.
fn insert_sorted(evals: &mut Vec<Eval>, e: Eval) -> usize {
    let i = evals.partition_point(|o| o.x < e.x);
    evals.insert(i, e);
    i
}

fn look(level: f64, stage: Stage, first_run: usize, flags: &[bool], t: f64) -> Look {
    let passed = flags.iter().filter(|f| **f).count();
    let runs = flags.len();
    Look {
        level,
        stage,
        first_run,
        runs,
        passed,
        lower: clopper_pearson_lower(passed as u64, runs.max(1) as u64, 1.0 - CONFIDENCE),
        meets: passed as f64 >= t * runs as f64,
    }
}

fn confirmation_look(level: f64, first_run: usize, flags: &[bool], required: f64) -> Look {
    let mut l = look(level, Stage::Confirmation, first_run, flags, 0.0);
    l.meets = l.lower >= required;
    l
}

/// Why a line has no bracket (None when it has one): every grid level's pass fraction reaches
/// the confirmation threshold (the largest allowed lies above the grid), or none does (below
/// it) — either way there are no two levels to bracket between, and nothing is run.
pub fn no_bracket_reason(status: &str) -> Option<&'static str> {
    match status {
        "all_levels_meet" => Some("every level meets the requirement"),
        "no_level_meets" => Some("no level meets the requirement"),
        _ => None,
    }
}

/// The sentence that states a line's result (what the table's `statement` column holds).
pub fn statement(r: &LineRefinement, required: f64, resolution: f64) -> String {
    let m = r.confirmation_range.len();
    let runs = format!(
        "runs {}..{} (never used by the search)",
        r.confirmation_range.start, r.confirmation_range.end
    );
    match r.status {
        "refined" | "budget_spent" if r.level.is_finite() => format!(
            "P ≥ {required} at every level up to {} with {:.0} % confidence: one-sided Clopper–Pearson bound on {m} fresh {runs}, levels {} apart tested upwards on the same runs, stopping at the first that fails (fixed-sequence testing){}",
            r.level,
            100.0 * CONFIDENCE,
            resolution,
            match r.status {
                "refined" => format!("; {} failed", r.bracket[1]),
                _ => "; the budget ended before a level failed".into(),
            }
        ),
        "not_confirmed" => format!(
            "no level confirmed: the first tested, {}, failed on {m} fresh {runs}",
            r.bracket[1]
        ),
        "budget_spent" => "no level confirmed: the budget ended before the confirmation".into(),
        "all_levels_meet" => format!(
            "every level's pass fraction reaches the confirmation threshold {:.4}: the largest allowed lies above the largest level",
            r.threshold
        ),
        _ => format!(
            "no level's pass fraction reaches the confirmation threshold {:.4}",
            r.threshold
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A synthetic line with a closed-form pass probability p(x): run i passes at level x when
    /// its uniform u_i < p(x) — one uniform per run at every level, the common random numbers
    /// a sweep's cells share (a run that passes at a larger tolerance passes at a smaller one).
    struct Bernoulli {
        u: Vec<f64>,
        p: fn(f64) -> f64,
        rng: ChaCha8Rng,
    }

    impl Bernoulli {
        fn new(seed: u64, p: fn(f64) -> f64) -> Bernoulli {
            Bernoulli {
                u: Vec::new(),
                p,
                rng: ChaCha8Rng::seed_from_u64(seed),
            }
        }
        fn passes(&mut self, x: f64, runs: Range<usize>) -> Vec<bool> {
            while self.u.len() < runs.end {
                self.u.push(self.rng.random::<f64>());
            }
            let p = (self.p)(x);
            self.u[runs].iter().map(|u| *u < p).collect()
        }
    }

    /// p(x) = 1 − 0.005 x: the requirement 0.95 is met up to x* = 10.
    fn linear(x: f64) -> f64 {
        (1.0 - 0.005 * x).clamp(0.0, 1.0)
    }

    /// 0.99 up to x* = 10, then 0.9499: just below the requirement, where a false claim is
    /// as likely as a test at 95 % allows (the hardest case for the statement's coverage).
    fn step(x: f64) -> f64 {
        if x <= 10.0 {
            0.99
        } else {
            0.9499
        }
    }

    fn run_one(seed: u64, p: fn(f64) -> f64, grid: &[f64], s: &Settings) -> LineRefinement {
        let mut model = Bernoulli::new(seed, p);
        let grid: Vec<(f64, Vec<bool>)> = grid
            .iter()
            .map(|x| (*x, model.passes(*x, 0..1000)))
            .collect();
        let mut source = |x: f64, r: Range<usize>| Ok::<_, ()>(model.passes(x, r));
        refine_line(&grid, s, &mut source).unwrap()
    }

    fn settings() -> Settings {
        Settings {
            required: 0.95,
            resolution: 0.25,
            budget_runs: 27_000,
            confirmation_runs: 2000,
        }
    }

    #[test]
    fn threshold_is_the_smallest_fraction_whose_one_sided_bound_meets_the_requirement() {
        let t = threshold(0.95, 4000);
        let k = (t * 4000.0).round() as u64;
        assert!(clopper_pearson_lower(k, 4000, 0.05) >= 0.95);
        assert!(clopper_pearson_lower(k - 1, 4000, 0.05) < 0.95);
        // Normal approximation: 0.95 + 1.645 √(0.95·0.05/4000) = 0.9557.
        assert!((t - 0.9557).abs() < 0.001, "{t}");
        assert_eq!(threshold(0.999, 100), f64::INFINITY);
    }

    #[test]
    fn refinement_brackets_the_linear_case_within_the_resolution_and_reuses_the_runs() {
        let s = settings();
        let r = run_one(7, linear, &[5.0, 20.0, 40.0], &s);
        assert_eq!(r.status, "refined", "{r:?}");
        assert!((r.bracket[1] - r.bracket[0] - s.resolution).abs() < 1e-9);
        // Confirmed on m = 2000 runs, the level needs p ≳ t = 0.9585 (x ≤ 8.3): below
        // x* = 10, and within two and a half points of it.
        assert!(r.level < 10.0 && r.level > 7.5, "{}", r.level);
        assert!(r.runs_search + r.runs_confirmation <= s.budget_runs);
        // Common random numbers: every search look reads runs from 0, the confirmation looks
        // the m runs just past them.
        let last_search = r
            .looks
            .iter()
            .filter(|l| l.stage != Stage::Confirmation)
            .map(|l| l.first_run + l.runs)
            .max()
            .unwrap();
        assert_eq!(r.confirmation_range.start, last_search);
        assert!(r
            .looks
            .iter()
            .filter(|l| l.stage == Stage::Confirmation)
            .all(|l| l.first_run == last_search && l.runs == s.confirmation_runs));
    }

    /// P(X ≥ k) for X ~ Binomial(n, p), summed exactly (pmf by its ratio recursion from
    /// pmf(n) = pⁿ down, in log space): the oracle of the coverage studies.
    fn upper_tail_exact(k: usize, n: usize, p: f64) -> f64 {
        let mut ln_pmf = n as f64 * p.ln();
        let mut sum = 0.0;
        for j in (k..=n).rev() {
            sum += ln_pmf.exp();
            // pmf(j − 1) = pmf(j) · j / (n − j + 1) · (1 − p)/p
            ln_pmf += (j as f64).ln() - ((n - j + 1) as f64).ln() + (1.0 - p).ln() - p.ln();
        }
        sum
    }

    /// A coverage study: `reps` repetitions of the whole procedure (grid, search, confirmation)
    /// on the closed form `p`; the fraction whose claim is true (no claim is true), and the
    /// fraction that tested a level beyond x* in confirmation.
    fn coverage(
        p: fn(f64) -> f64,
        x_star: f64,
        grid: &[f64],
        s: &Settings,
        reps: u64,
    ) -> (f64, f64) {
        let (mut covered, mut beyond) = (0usize, 0usize);
        for rep in 0..reps {
            let r = run_one(1000 + rep, p, grid, s);
            covered += usize::from(r.level.is_nan() || r.level <= x_star);
            beyond += usize::from(
                r.looks
                    .iter()
                    .any(|l| l.stage == Stage::Confirmation && l.level > x_star),
            );
        }
        (covered as f64 / reps as f64, beyond as f64 / reps as f64)
    }

    #[test]
    fn refined_allocation_coverage_matches_the_exact_binomial_tail_and_is_at_least_95_percent_on_a_step(
    ) {
        // Closed form `step`: p = 0.99 up to x* = 10, 0.9499 beyond, so the statement
        // "p(L) ≥ 0.95" is true exactly when L ≤ 10. The lattice (step 1 from the grid level
        // 5) tests 11 as its first level beyond x* in most repetitions; with common random
        // numbers every level beyond has the same m confirmation flags, so a false claim
        // happens exactly when that first test passes: probability q = P(X ≥ k_t), X ~
        // Binomial(m, 0.9499), k_t = t·m (the levels up to 10, at 0.99, pass with probability
        // 1 − 1e-20). The expected coverage is 1 − q × (fraction testing beyond x*), since
        // whether it tests beyond is decided by the search on other runs. 1000 repetitions: the
        // simulated coverage within 3 standard errors of that, and at least 0.95.
        let s = Settings {
            required: 0.95,
            resolution: 1.0,
            budget_runs: 15_000,
            confirmation_runs: 1000,
        };
        let reps = 1000;
        let (cov, beyond) = coverage(step, 10.0, &[5.0, 12.0, 20.0], &s, reps);
        let k_t = (threshold(0.95, 1000) * 1000.0).round() as usize;
        let q = upper_tail_exact(k_t, 1000, 0.9499);
        let expected = 1.0 - q * beyond;
        let se = (expected * (1.0 - expected) / reps as f64).sqrt();
        eprintln!(
            "step: coverage {cov}, expected {expected:.4} (q {q:.4}, tested beyond x* {beyond})"
        );
        // Sharp: most repetitions reach a level where a false claim can happen, and there
        // the false-claim probability is near the 5 % the test allows.
        assert!(beyond >= 0.5, "tested beyond x* in {beyond}");
        assert!(q > 0.02 && q <= 0.05, "q {q}");
        assert!(
            (cov - expected).abs() <= 3.0 * se,
            "coverage {cov} vs exact {expected} ± {se}"
        );
        assert!(cov >= 0.95, "coverage {cov}");
    }

    #[test]
    fn refined_allocation_covers_the_linear_closed_form_in_at_least_95_percent_of_500_repetitions()
    {
        // Closed form `linear`: p(x) = 1 − 0.005 x meets 0.95 up to x* = 10 exactly. At the
        // resolution 0.25 the lattice holds 10 and 10.25 (p = 0.94875): a false claim needs
        // 10.25's bound to reach 0.95 on m = 2000 fresh runs, at most P(X ≥ k_t), X ~
        // Binomial(2000, 0.94875) (larger levels are less likely still). The procedure
        // as the engine runs it on the shipped sweep: resolution 0.25, a line's share 27 000,
        // m = 2000.
        let s = settings();
        let reps = 500;
        let (cov, beyond) = coverage(linear, 10.0, &[5.0, 20.0, 40.0], &s, reps);
        let m = s.confirmation_runs;
        let k_t = (threshold(0.95, m) * m as f64).round() as usize;
        let bound = 1.0 - upper_tail_exact(k_t, m, linear(10.25));
        eprintln!("linear: coverage {cov}, tested beyond x* {beyond}, exact bound {bound:.4}");
        // Smooth and conservative: the confirmation's threshold t ≈ 0.9585 sits above 0.95,
        // so few repetitions test beyond x* at all; the coverage is near 1.
        assert!(bound >= 0.95, "{bound}");
        assert!(cov >= 0.95, "coverage {cov}");
    }

    #[test]
    fn extended_confirmation_continues_the_same_lattice_on_the_same_runs_to_the_bracket() {
        // A line cut short (budget for the search and three confirmation levels), then given
        // the runs to go on: the levels continue the lattice one resolution apart on the same
        // fresh runs, and end bracketed within the resolution, as one run with the whole
        // budget does when its search goes the same way.
        let short = Settings {
            budget_runs: 6000 + 3 * 2000,
            ..settings()
        };
        let mut model = Bernoulli::new(7, linear);
        let grid: Vec<(f64, Vec<bool>)> = [5.0, 20.0, 40.0]
            .iter()
            .map(|x| (*x, model.passes(*x, 0..1000)))
            .collect();
        let mut source = |x: f64, r: Range<usize>| Ok::<_, ()>(model.passes(x, r));
        let mut r = refine_line(&grid, &short, &mut source).unwrap();
        assert_eq!(r.status, "budget_spent", "{r:?}");
        let before = r.looks.len();
        let spent = extend_confirmation(&mut r, &short, 40_000, &mut source).unwrap();
        assert_eq!(r.status, "refined", "{r:?}");
        assert!((r.bracket[1] - r.bracket[0] - short.resolution).abs() < 1e-9);
        let conf: Vec<&Look> = r
            .looks
            .iter()
            .filter(|l| l.stage == Stage::Confirmation)
            .collect();
        for (k, l) in conf.iter().enumerate() {
            assert!((l.level - (conf[0].level + k as f64 * short.resolution)).abs() < 1e-9);
            assert_eq!((l.first_run, l.runs), (r.confirmation_range.start, 2000));
            // Every level before the last passed; the last failed.
            assert_eq!(l.meets, k + 1 < conf.len());
        }
        assert_eq!(spent, (r.looks.len() - before) * 2000);
        // Nothing more to do on a bracketed line.
        assert_eq!(
            extend_confirmation(&mut r, &short, 40_000, &mut source),
            Ok(0)
        );
    }

    #[test]
    fn refinement_says_when_every_level_or_no_level_reaches_the_threshold() {
        let s = settings();
        let all = run_one(3, |_| 0.999, &[5.0, 20.0, 40.0], &s);
        assert_eq!((all.status, all.runs_search), ("all_levels_meet", 0));
        let none = run_one(3, |_| 0.5, &[5.0, 20.0, 40.0], &s);
        assert_eq!((none.status, none.runs_confirmation), ("no_level_meets", 0));
        assert!(none.level.is_nan());
    }
}
