//! Pure numerics on samples (no knowledge of studies or records): summaries, order statistics
//! and their intervals, circular statistics, bivariate-normal position statistics, KS, comparisons of proportions and multiplicity adjustment, SRC and
//! Spearman sensitivities, Sobol indices. Percentiles interpolate linearly between order statistics (Hyndman–Fan type 7, the default
//! of NumPy and of polars' `quantile(…, "linear")`).

pub mod binomial;
pub mod circular;
pub mod estimate;
pub mod ks;
pub mod merged;
pub mod multiplicity;
pub mod normal;
pub mod order;
pub mod position;
pub mod proportions;
pub mod sensitivity;
pub mod sobol;

/// Sorts `values` in the order of `f64::total_cmp` (−NaN, −∞ … −0, +0 … +∞, NaN), the same
/// result bit for bit, several times as fast on the per-time samples: each value is mapped to
/// the integer whose order is total_cmp's (the transform total_cmp applies per comparison),
/// the integers are sorted, and mapped back.
pub fn sort_total(values: &mut [f64]) {
    if values.len() < RADIX_FROM {
        let mut keys: Vec<i64> = values.iter().map(|x| total_key(*x)).collect();
        keys.sort_unstable();
        for (v, k) in values.iter_mut().zip(keys) {
            *v = total_value(k);
        }
        return;
    }
    // The per-time pass sorts thousands of samples of the same size on each thread: the
    // buffers (keys, their copy, the digit counts) are kept per thread rather than allocated
    // and zeroed per sort, which took as long as the sort itself.
    thread_local! {
        static SCRATCH: std::cell::RefCell<RadixScratch> = Default::default();
    }
    SCRATCH.with(|s| radix_sort_total(values, &mut s.borrow_mut()));
}

/// The integer whose signed order is `f64::total_cmp`'s order of `x`.
pub(crate) fn total_key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ ((((b >> 63) as u64) >> 1) as i64)
}

/// The inverse of [`total_key`] (the transform is its own inverse: it leaves the sign bit alone).
fn total_value(k: i64) -> f64 {
    f64::from_bits((k ^ ((((k >> 63) as u64) >> 1) as i64)) as u64)
}

/// From this many values [`sort_total`] sorts by radix (fewer passes over memory than
/// comparisons; below it a comparison sort is as fast).
const RADIX_FROM: usize = 256;

/// Digit width of the radix sort: two passes of 11 bits order the keys by a 22-bit bucket
/// (see [`radix_sort_total`]).
const RADIX_BITS: usize = 11;
const RADIX_BUCKETS: usize = 1 << RADIX_BITS;
const RADIX_MASK: u64 = RADIX_BUCKETS as u64 - 1;

#[derive(Default)]
struct RadixScratch {
    from: Vec<u64>,
    to: Vec<u64>,
    /// The count of each digit of the two passes, then the next slot of each digit.
    counts: Vec<u32>,
}

/// Radix sort of the keys with the sign bit flipped (so unsigned order is signed order), in
/// two steps. First a least-significant-digit radix sort (two passes of 11 bits) by a bucket
/// of each key: its offset above the sample's smallest key, shifted right until the largest
/// offset fits in 22 bits, a monotone map of the keys. Then an insertion sort orders the keys
/// within each bucket. A study's metric at one time spreads its thousands of values over
/// millions of buckets, so few share one; the sort makes a third of the passes over memory
/// of a radix sort of all 64 bits, and the bucket counts stay small enough to clear and sum
/// in a fraction of a pass.
fn radix_sort_total(values: &mut [f64], s: &mut RadixScratch) {
    let n = values.len();
    let RadixScratch { from, to, counts } = s;
    from.clear();
    from.extend(values.iter().map(|x| (total_key(*x) as u64) ^ (1 << 63)));
    let (lo, hi) = from
        .iter()
        .fold((u64::MAX, 0), |(lo, hi), &u| (lo.min(u), hi.max(u)));
    let span_bits = 64 - (hi - lo).leading_zeros() as usize;
    let shift = span_bits.saturating_sub(2 * RADIX_BITS);
    to.clear();
    to.resize(n, 0);
    counts.clear();
    counts.resize(2 * RADIX_BUCKETS, 0);
    // Fixed-size halves, so the masked digits index them without bounds checks.
    let (low, high) = counts.split_at_mut(RADIX_BUCKETS);
    let low: &mut [u32; RADIX_BUCKETS] = low.try_into().expect("RADIX_BUCKETS counts");
    let high: &mut [u32; RADIX_BUCKETS] = high.try_into().expect("RADIX_BUCKETS counts");
    for &u in from.iter() {
        let b = (u - lo) >> shift;
        low[(b & RADIX_MASK) as usize] += 1;
        high[((b >> RADIX_BITS) & RADIX_MASK) as usize] += 1;
    }
    for (c, digit_shift) in [(low, 0), (high, RADIX_BITS)] {
        let digit = |u: u64| ((((u - lo) >> shift) >> digit_shift) & RADIX_MASK) as usize;
        // Every key has the first key's digit: nothing to move.
        if c[digit(from[0])] as usize == n {
            continue;
        }
        let mut sum = 0;
        for x in c.iter_mut() {
            (*x, sum) = (sum, sum + *x);
        }
        for &u in from.iter() {
            let slot = &mut c[digit(u)];
            to[*slot as usize] = u;
            *slot += 1;
        }
        std::mem::swap(from, to);
    }
    // Keys of one bucket may be out of order: an insertion sort, which moves each key past
    // the larger keys of its own bucket only (a few, mostly none). Should a sample put many
    // keys in one bucket (values clustered within a four-millionth of the sample's span of
    // keys), a comparison sort of the nearly sorted keys finishes instead.
    let mut moves = 0;
    for i in 1..n {
        let u = from[i];
        if from[i - 1] > u {
            let mut j = i;
            while j > 0 && from[j - 1] > u {
                from[j] = from[j - 1];
                j -= 1;
            }
            from[j] = u;
            moves += i - j;
            if moves > 8 * n {
                from.sort_unstable();
                break;
            }
        }
    }
    for (v, u) in values.iter_mut().zip(from.iter()) {
        *v = total_value((u ^ (1 << 63)) as i64);
    }
}

/// Partial sums of [`sum_by`]: this many independent chains of additions.
const SUM_LANES: usize = 8;

/// Σ f(x) over `values`, in eight interleaved partial sums (value i into lane i mod 8) added
/// pairwise at the end. A single running sum is one chain of dependent additions, each
/// waiting for the last; eight chains overlap, and the rounding error grows more slowly with n. The order depends on the
/// values' order only, so a sample gives the same bits on any thread count or shard.
#[inline(always)]
pub fn sum_by(values: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut acc = [0.0; SUM_LANES];
    let mut chunks = values.chunks_exact(SUM_LANES);
    for chunk in &mut chunks {
        for (a, x) in acc.iter_mut().zip(chunk) {
            *a += f(*x);
        }
    }
    for (a, x) in acc.iter_mut().zip(chunks.remainder()) {
        *a += f(*x);
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

/// [`sum_by`] over pairs of two slices of one length.
#[inline(always)]
pub fn sum_by_pairs(a: &[f64], b: &[f64], f: impl Fn(f64, f64) -> f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut acc = [0.0; SUM_LANES];
    let (mut ca, mut cb) = (a.chunks_exact(SUM_LANES), b.chunks_exact(SUM_LANES));
    for (xa, xb) in (&mut ca).zip(&mut cb) {
        for ((s, x), y) in acc.iter_mut().zip(xa).zip(xb) {
            *s += f(*x, *y);
        }
    }
    for ((s, x), y) in acc.iter_mut().zip(ca.remainder()).zip(cb.remainder()) {
        *s += f(*x, *y);
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

/// Statistic columns of `stats.parquet`, in order.
pub const STAT_COLUMNS: [&str; 11] = [
    "n", "mean", "std", "rms", "min", "max", "p01", "p05", "p50", "p95", "p99",
];

/// Summary of one sample. `std` is the sample standard deviation (n − 1); NaN where undefined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleStats {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub rms: f64,
    pub min: f64,
    pub max: f64,
    pub p01: f64,
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
}

impl SampleStats {
    /// Sorts `values` in place and summarises them.
    pub fn of(values: &mut [f64]) -> SampleStats {
        Self::of_with_squares(values).0
    }

    /// [`SampleStats::of`] with the sum of squared deviations from the mean that `std` comes
    /// from (NaN when empty), for the intervals of the same sample.
    pub fn of_with_squares(values: &mut [f64]) -> (SampleStats, f64) {
        sort_total(values);
        let n = values.len();
        if n == 0 {
            let nan = f64::NAN;
            return (
                SampleStats {
                    n,
                    mean: nan,
                    std: nan,
                    rms: nan,
                    min: nan,
                    max: nan,
                    p01: nan,
                    p05: nan,
                    p50: nan,
                    p95: nan,
                    p99: nan,
                },
                nan,
            );
        }
        let nf = n as f64;
        let mean = sum_by(values, |v| v) / nf;
        let squares = sum_by(values, |v| v * v);
        let ss = sum_by(values, |v| (v - mean).powi(2));
        let stats = SampleStats {
            n,
            mean,
            std: if n > 1 {
                (ss / (nf - 1.0)).sqrt()
            } else {
                f64::NAN
            },
            rms: (squares / nf).sqrt(),
            min: values[0],
            max: values[n - 1],
            p01: percentile_sorted(values, 0.01),
            p05: percentile_sorted(values, 0.05),
            p50: percentile_sorted(values, 0.50),
            p95: percentile_sorted(values, 0.95),
            p99: percentile_sorted(values, 0.99),
        };
        (stats, ss)
    }

    pub fn values(&self) -> [f64; 10] {
        [
            self.mean, self.std, self.rms, self.min, self.max, self.p01, self.p05, self.p50,
            self.p95, self.p99,
        ]
    }
}

/// Type-7 percentile of sorted data: position p (n − 1), linear between neighbours.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    percentile_at(sorted.len(), p, |i| sorted[i])
}

/// [`percentile_sorted`] of n sorted values read through `at` (0-based), for a sorted
/// sequence that is not held as a slice (e.g. a [`merged::Merged`] one).
pub fn percentile_at(n: usize, p: f64, at: impl Fn(usize) -> f64) -> f64 {
    let pos = p * (n - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let frac = pos - lo as f64;
    let (a, b) = (at(lo), at(hi));
    a + frac * (b - a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_like_numpy_linear() {
        let v = [1.0, 2.0, 3.0, 4.0, 10.0];
        // numpy.percentile([1,2,3,4,10], [5, 50, 95, 99]) = [1.2, 3.0, 8.8, 9.76]
        assert!((percentile_sorted(&v, 0.05) - 1.2).abs() < 1e-12);
        assert!((percentile_sorted(&v, 0.50) - 3.0).abs() < 1e-12);
        assert!((percentile_sorted(&v, 0.95) - 8.8).abs() < 1e-12);
        assert!((percentile_sorted(&v, 0.99) - 9.76).abs() < 1e-12);
    }

    #[test]
    fn sort_total_equals_total_cmp_bit_for_bit() {
        // Oracle: slice::sort_by(f64::total_cmp), on signed zeros, infinities, subnormals and
        // NaNs of both signs with payloads.
        let mut v = vec![
            3.5,
            -0.0,
            0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff8_dead_beef_0001),
            5e-324,
            -5e-324,
            -1e300,
            1e-300,
            2.0,
            -2.0,
        ];
        let mut s: u64 = 7;
        for _ in 0..3000 {
            v.push(f64::from_bits(crate::test_points::lcg_next(&mut s)));
        }
        let mut want = v.clone();
        want.sort_by(f64::total_cmp);
        sort_total(&mut v);
        let bits = |x: &[f64]| x.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&v), bits(&want));
        // Radix path on a sample of close values (high digits shared, passes skipped) and the
        // comparison path below RADIX_FROM.
        for n in [RADIX_FROM - 1, RADIX_FROM, 2000] {
            let mut v: Vec<f64> = (0..n)
                .map(|i| 1.0 + ((i * 7919) % n) as f64 * 1e-12 - 0.5e-9)
                .collect();
            v.push(-0.0);
            v.push(0.0);
            let mut want = v.clone();
            want.sort_by(f64::total_cmp);
            sort_total(&mut v);
            assert_eq!(bits(&v), bits(&want), "n = {n}");
        }
        // Many clusters of near-equal values (10⁻¹¹ wide, around values of both signs) in
        // shuffled order: keys sharing a bucket, put in order by the insertion pass.
        let mut v: Vec<f64> = (0..3000)
            .map(|i| {
                let cluster = ((i * 7919) % 37) as f64 - 18.0;
                cluster * 0.37 + ((i * 104729) % 101) as f64 * 1e-13
            })
            .collect();
        let mut want = v.clone();
        want.sort_by(f64::total_cmp);
        sort_total(&mut v);
        assert_eq!(bits(&v), bits(&want), "clusters");
        // One far value and the rest within 1e-9 of each other: almost every key in one
        // bucket, the comparison sort's path.
        let mut v: Vec<f64> = (0..2000)
            .map(|i| 1.0 + ((i * 7919) % 2000) as f64 * 1e-12)
            .collect();
        v.push(1e300);
        let mut want = v.clone();
        want.sort_by(f64::total_cmp);
        sort_total(&mut v);
        assert_eq!(bits(&v), bits(&want), "one bucket");
    }
}
