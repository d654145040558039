//! Order statistics of the merge of two sorted sequences, without merging them: the k-th
//! value is found by bisecting how many of the first k come from each side, O(log n) per
//! value instead of O(n) to build the merge. The per-time tables use it for |x| of a sorted
//! sample (the negative part reversed is one sorted side, the rest the other) when they only
//! need a few of its order statistics.

/// Two ascending sequences `a(0..na)` and `b(0..nb)` seen as their stable merge: on equal
/// values the one from `a` comes first (the merge takes `a` while `a(i) <= b(j)`).
pub struct Merged<A, B> {
    na: usize,
    nb: usize,
    a: A,
    b: B,
}

impl<A: Fn(usize) -> f64, B: Fn(usize) -> f64> Merged<A, B> {
    pub fn new(na: usize, a: A, nb: usize, b: B) -> Self {
        Merged { na, nb, a, b }
    }

    pub fn len(&self) -> usize {
        self.na + self.nb
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value at 0-based position `k` of the merge (`k < len()`).
    pub fn at(&self, k: usize) -> f64 {
        assert!(k < self.len(), "position {k} of a merge of {}", self.len());
        // The first r values of the merge are a(..i) and b(..r − i) for the smallest i from
        // which the merge would no longer take a(i) before b(r − i − 1).
        let r = k + 1;
        let takes_more_a = |i: usize| i < self.na && r > i && (self.a)(i) <= (self.b)(r - i - 1);
        let (mut lo, mut hi) = (r.saturating_sub(self.nb), r.min(self.na));
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if takes_more_a(mid) {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let i = lo;
        if i == 0 {
            return (self.b)(r - 1);
        }
        if r == i {
            return (self.a)(i - 1);
        }
        // The later of the two last taken: b's when a's was taken first (a ≤ b).
        let (x, y) = ((self.a)(i - 1), (self.b)(r - i - 1));
        if x <= y {
            y
        } else {
            x
        }
    }
}

/// |x| of a sample sorted by `f64::total_cmp` with no NaN, as [`Merged`]: the negative values
/// reversed and negated, then the rest (−0 included, as it is), merged as `a` before `b` on
/// equal values.
pub fn abs_of_sorted(
    sorted: &[f64],
) -> Merged<impl Fn(usize) -> f64 + '_, impl Fn(usize) -> f64 + '_> {
    let split = sorted.partition_point(|x| *x < 0.0);
    Merged::new(
        split,
        move |i| -sorted[split - 1 - i],
        sorted.len() - split,
        move |j| sorted[split + j],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn merge(a: &[f64], b: &[f64]) -> Vec<f64> {
        let (mut i, mut j, mut out) = (0, 0, Vec::new());
        while i < a.len() || j < b.len() {
            if j == b.len() || (i < a.len() && a[i] <= b[j]) {
                out.push(a[i]);
                i += 1;
            } else {
                out.push(b[j]);
                j += 1;
            }
        }
        out
    }

    #[test]
    fn every_position_equals_the_built_merge_bit_for_bit() {
        let mut s: u64 = 11;
        let mut next = || (crate::test_points::lcg_next(&mut s) >> 40) as f64 / 1024.0 - 4096.0;
        for (na, nb) in [
            (0, 0),
            (0, 5),
            (5, 0),
            (1, 1),
            (7, 300),
            (300, 7),
            (256, 257),
        ] {
            // Coarse values: many ties within and across the sides.
            let mut a: Vec<f64> = (0..na).map(|_| (next() / 512.0).round()).collect();
            let mut b: Vec<f64> = (0..nb).map(|_| (next() / 512.0).round()).collect();
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            let want = merge(&a, &b);
            let m = Merged::new(na, |i| a[i], nb, |j| b[j]);
            assert_eq!(m.len(), want.len());
            for (k, w) in want.iter().enumerate() {
                assert_eq!(m.at(k).to_bits(), w.to_bits(), "na {na} nb {nb} k {k}");
            }
        }
    }

    #[test]
    fn abs_of_a_sorted_sample_keeps_negative_zero_where_the_merge_puts_it() {
        let v = [-3.0, -1.0, -0.5, -0.0, 0.0, 0.5, 0.7, 2.0];
        let m = abs_of_sorted(&v);
        let got: Vec<u64> = (0..m.len()).map(|k| m.at(k).to_bits()).collect();
        let want: Vec<u64> = [-0.0, 0.0, 0.5, 0.5, 0.7, 1.0, 2.0, 3.0]
            .iter()
            .map(|x: &f64| x.to_bits())
            .collect();
        assert_eq!(got, want);
    }
}
