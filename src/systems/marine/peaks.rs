//! The largest |heading error| over a run's solution (`heading_error_max_abs_deg`), tracked as
//! 1 − cos(error) from the step starts of the kernel, with each peak between two step starts
//! refined by the polynomial through its neighbours (to RK4's fourth order).
//!
//! The indicated heading is piecewise smooth: it has corners at the voyage's breakpoints (the
//! kernel's split steps, whose sub-step starts are samples of their own) and, where the
//! speed-error corrector reads the log without a lag, a jump at every noise knot, because the
//! correction δ(V̂) follows the log's held noise at once (~1e-3° a knot for the tolerance
//! study's log). The largest |error| of such a function is the largest over its pieces, each
//! piece closed: both one-sided limits at a knot are samples ([`PeakTracker::step_start`]'s
//! `left`), and a peak is refined per piece from the reading under that piece's noise at the
//! neighbouring step starts ([`ReadingParts`]), never by a polynomial across a jump.

use crate::earth::Earth;
use crate::models::gyrocompass::speed_corrected_heading;
use crate::simd::lanes::{Angle, Real, LANES};
use crate::units::RAD_PER_DEG;

/// What the indicated heading at one time is made of besides the log's noise: with these the
/// reading under any held noise value takes a few operations ([`versine_under`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct ReadingParts<T> {
    /// ψ − α, the heading before the speed-error correction.
    pub heading_raw: Angle<T>,
    pub true_heading: Angle<T>,
    /// The log's reading less its noise: gain·V + bias (m/s).
    pub log_speed_less_noise_m_s: T,
    pub cos_lat_input: T,
    /// The log noise the step from this time holds (m/s).
    pub log_noise_m_s: T,
}

impl ReadingParts<f64> {
    const ZERO: ReadingParts<f64> = ReadingParts {
        heading_raw: Angle { sin: 0.0, cos: 0.0 },
        true_heading: Angle { sin: 0.0, cos: 0.0 },
        log_speed_less_noise_m_s: 0.0,
        cos_lat_input: 0.0,
        log_noise_m_s: 0.0,
    };
}

impl<T: Real> ReadingParts<T> {
    pub fn zero() -> Self {
        let zero = T::splat(0.0);
        let angle = Angle {
            sin: zero,
            cos: zero,
        };
        ReadingParts {
            heading_raw: angle,
            true_heading: angle,
            log_speed_less_noise_m_s: zero,
            cos_lat_input: zero,
            log_noise_m_s: zero,
        }
    }

    pub fn lane(&self, i: usize) -> ReadingParts<f64> {
        let angle = |a: &Angle<T>| Angle {
            sin: a.sin.lane(i),
            cos: a.cos.lane(i),
        };
        ReadingParts {
            heading_raw: angle(&self.heading_raw),
            true_heading: angle(&self.true_heading),
            log_speed_less_noise_m_s: self.log_speed_less_noise_m_s.lane(i),
            cos_lat_input: self.cos_lat_input.lane(i),
            log_noise_m_s: self.log_noise_m_s.lane(i),
        }
    }
}

/// 1 − cos of the heading error the instantaneous speed-error corrector indicates at `p`'s time
/// with the log's noise at `log_noise_m_s`: the same operations as the kernel's reading, so at
/// the parts' own noise it is the kernel's sample to the bit.
#[inline(always)]
pub(super) fn versine_under<T: Real>(earth: &Earth, p: &ReadingParts<T>, log_noise_m_s: T) -> T {
    let log_speed_m_s = p.log_speed_less_noise_m_s + log_noise_m_s;
    let ind = speed_corrected_heading(earth, log_speed_m_s, p.heading_raw, p.cos_lat_input);
    versine_of(ind, p.true_heading)
}

/// 1 − cos(indicated − true), from their sin/cos.
#[inline(always)]
pub(super) fn versine_of<T: Real>(ind: Angle<T>, tru: Angle<T>) -> T {
    let cos_error = ind.cos.mul_add(tru.cos, ind.sin * tru.sin);
    T::splat(1.0) - cos_error
}

/// Each lane's largest 1 − cos(heading error) over the solution. Every step start is a sample,
/// and where a noise knot makes the reading jump, so is its left-hand limit. A sample above its
/// neighbours on either side (the reading rising into it along the piece before it, falling
/// out of it along the piece after it) is refined to the largest value of the cubic through
/// it, its two predecessors and its successor (four step starts h apart, none of the three
/// steps split): a smooth peak between two steps is found to O(h⁴), RK4's own order, instead
/// of the O(h²) of its nearest sample. Where only the step before the peak's is split, the
/// parabola through the three (O(h³)) refines it. Sub-step starts (breakpoints, where the error
/// has a corner) are samples, and a peak beside one is refined from the samples on its own
/// side ([`PeakTracker::before_corner`], [`PeakTracker::after_corner`]), or, between two
/// breakpoints too close for either, from all the samples between them
/// ([`PeakTracker::between_corners`]). Where the reading
/// jumps at knots, each piece's polynomial is through the reading under that piece's noise,
/// recomputed at the four step starts from their [`ReadingParts`], and its largest value is
/// taken on that piece only.
pub(super) struct PeakTracker<T> {
    pub largest: T,
    /// Whether the reading jumps at the noise knots (an instantaneous corrector reading a
    /// noisy log): then the refinement is per piece.
    jumps: bool,
    /// The last three step starts' samples (oldest first), the left-hand limit at the newest,
    /// and whether the step from each began was split (then no polynomial spans it).
    oldest: T,
    older: T,
    newer: T,
    newer_left: T,
    oldest_split: [bool; LANES],
    older_split: [bool; LANES],
    newer_split: [bool; LANES],
    /// The last three step starts' reading parts (kept only where the reading jumps).
    parts: [ReadingParts<T>; 3],
    /// Step starts seen so far (a parabola needs three, a cubic four).
    seen: usize,
    /// Each lane's last corner whose peak after it waits for the step starts after it
    /// ([`PeakTracker::after_corner`]), and whether any lane has one.
    corners: [Option<Corner>; LANES],
    any_corner: bool,
    /// Each lane's samples since its last corner while they are too few for the refinements
    /// beside a corner ([`PeakTracker::between_corners`]), and whether any lane has some.
    pieces: [Piece; LANES],
    any_piece: bool,
}

/// The start of a piece between two corners: the corner and at most one step start after it,
/// at their positions on the tracker's count of step starts (in steps).
#[derive(Debug, Clone, Copy)]
struct Piece {
    at_steps: [f64; 2],
    versine: [f64; 2],
    parts: [ReadingParts<f64>; 2],
    /// Samples held; 0: no piece (before the first corner, past a non-corner sub-step start,
    /// or long enough for the other refinements).
    len: usize,
}

impl Piece {
    const NONE: Piece = Piece {
        at_steps: [0.0; 2],
        versine: [0.0; 2],
        parts: [ReadingParts::ZERO; 2],
        len: 0,
    };

    fn push(&mut self, at_steps: f64, versine: f64, parts: ReadingParts<f64>) {
        self.at_steps[self.len] = at_steps;
        self.versine[self.len] = versine;
        self.parts[self.len] = parts;
        self.len += 1;
    }
}

/// A voyage's breakpoint inside a step, the last sub-step start of its step: a peak after it
/// is refined by the cubic through it and the next three step starts.
#[derive(Debug, Clone, Copy)]
pub(super) struct Corner {
    /// (step end − corner)/h, in (0, 1].
    before_step_end: f64,
    versine: f64,
    parts: ReadingParts<f64>,
    /// Step starts still to come before the cubic can be taken.
    starts_to_come: u8,
}

impl<T: Real> PeakTracker<T> {
    pub fn new(jumps: bool) -> Self {
        PeakTracker {
            largest: T::splat(0.0),
            jumps,
            oldest: T::splat(0.0),
            older: T::splat(0.0),
            newer: T::splat(0.0),
            newer_left: T::splat(0.0),
            oldest_split: [true; LANES],
            older_split: [true; LANES],
            newer_split: [true; LANES],
            parts: [ReadingParts::zero(); 3],
            seen: 0,
            corners: [None; LANES],
            any_corner: false,
            pieces: [Piece::NONE; LANES],
            any_piece: false,
        }
    }

    /// Lane `i`'s step (already given to [`PeakTracker::step_start`]) had its last sub-step
    /// start at a voyage's breakpoint, a corner of the error, `before_step_end`·h before the
    /// step's end, with sample `versine` and `parts`: a peak in [corner, step end + h] is
    /// refined, once the next three step starts are in and the two steps between them were not
    /// split, by the cubic through the corner and those three (per piece where the reading
    /// jumps). Without this, a peak just after a turn's end would be found only to O(h²).
    pub fn after_corner(
        &mut self,
        i: usize,
        before_step_end: f64,
        versine: f64,
        parts: ReadingParts<f64>,
    ) {
        if before_step_end > 0.0 {
            self.corners[i] = Some(Corner {
                before_step_end,
                versine,
                parts,
                starts_to_come: 3,
            });
            self.any_corner = true;
        }
        // The corner is `before_step_end` steps before the step start to come (number `seen`).
        self.pieces[i] = Piece::NONE;
        if before_step_end > 0.0 {
            self.pieces[i].push(self.seen as f64 - before_step_end, versine, parts);
            self.any_piece = true;
        }
    }

    /// Lane `i`'s sample inside a step that is not at a voyage's breakpoint (a knot off the
    /// step grid, a cut-out's switching): no polynomial of [`PeakTracker::between_corners`]
    /// spans it.
    pub fn inside_piece(&mut self, i: usize) {
        self.pieces[i].len = 0;
    }

    /// The step start `c` (`parts` its parts) is a sample of each lane's open piece; a piece
    /// with a step start already is long enough for the refinements beside its corners.
    fn extend_pieces(&mut self, c: &T, parts: &ReadingParts<T>) {
        let mut any = false;
        for (i, piece) in self.pieces.iter_mut().enumerate().take(T::N) {
            match piece.len {
                0 => continue,
                1 => piece.push(self.seen as f64, c.lane(i), parts.lane(i)),
                _ => piece.len = 0,
            }
            any |= piece.len > 0;
        }
        self.any_piece = any;
    }

    /// Lane `i`'s step from `start` (not yet given to [`PeakTracker::step_start`]) is split at
    /// its first voyage breakpoint `corner`, s·h after `start`, less than three step starts after
    /// the lane's previous corner. Neither refinement beside a corner has the samples for a peak
    /// on the piece between the two, so it is refined by the polynomial through all of them:
    /// the previous corner, the one or two step starts, and this corner (a parabola, O(h³), or a
    /// cubic, O(h⁴)), per piece of held noise where the reading jumps. A turn's end followed
    /// within seconds by the next manoeuvre's start otherwise leaves a peak found to O(h²).
    pub fn between_corners(
        &mut self,
        earth: &Earth,
        i: usize,
        start: (f64, &ReadingParts<f64>),
        s: f64,
        corner: (f64, &ReadingParts<f64>),
    ) {
        let piece = std::mem::replace(&mut self.pieces[i], Piece::NONE);
        if piece.len == 0 || s <= 0.0 {
            return;
        }
        let m = piece.len + 2;
        let mut at = [0.0; 4];
        let mut versine = [0.0; 4];
        let mut parts = [ReadingParts::ZERO; 4];
        at[..piece.len].copy_from_slice(&piece.at_steps[..piece.len]);
        versine[..piece.len].copy_from_slice(&piece.versine[..piece.len]);
        parts[..piece.len].copy_from_slice(&piece.parts[..piece.len]);
        let here = self.seen as f64;
        (at[m - 2], versine[m - 2], parts[m - 2]) = (here, start.0, *start.1);
        (at[m - 1], versine[m - 1], parts[m - 1]) = (here + s, corner.0, *corner.1);
        let mut best = f64::MIN;
        for k in 0..m - 1 {
            // The reading on [at_k, at_k+1] is under the noise held from at_k.
            let values = if self.jumps {
                let noise = parts[k].log_noise_m_s;
                parts.map(|p| versine_under(earth, &p, noise))
            } else {
                versine
            };
            let from_k = at.map(|x| x - at[k]);
            let c = poly_through(&from_k[..m], &values[..m]);
            best = best.max(cubic_max_on(c[0], c[1], c[2], c[3], 0.0, from_k[k + 1]));
        }
        self.sample(i, best);
    }

    /// The peaks after the corners whose third step start after them is `c` (`parts` its
    /// parts), called before the samples shift.
    fn peaks_after_corners(&mut self, earth: &Earth, c: &T, parts: &ReadingParts<T>) {
        let mut any = false;
        for i in 0..T::N {
            let Some(mut corner) = self.corners[i] else {
                continue;
            };
            corner.starts_to_come -= 1;
            if corner.starts_to_come > 0 {
                self.corners[i] = Some(corner);
                any = true;
                continue;
            }
            self.corners[i] = None;
            // The steps from the first and the second step start after the corner.
            if self.older_split[i] || self.newer_split[i] {
                continue;
            }
            // Reflected in time about the first step start after the corner: the corner is at
            // +σ, the later step starts at −1 and −2, so the peak is the one before a corner.
            let sigma = corner.before_step_end;
            let peak = if self.jumps {
                let at = [
                    parts.lane(i),
                    self.parts[2].lane(i),
                    self.parts[1].lane(i),
                    corner.parts,
                ];
                // [first, second start] holds the first's noise; [corner, first] the corner's.
                let noises = (at[2].log_noise_m_s, corner.parts.log_noise_m_s);
                largest_over_pieces(earth, &at, noises, -1.0, sigma, |v, lo, hi| {
                    cubic_peak_before_corner_on(v[0], v[1], v[2], sigma, v[3], lo, hi)
                })
            } else {
                let (a0, a, b) = (c.lane(i), self.newer.lane(i), self.older.lane(i));
                cubic_peak_before_corner(a0, a, b, sigma, corner.versine, -1.0)
            };
            self.sample(i, peak);
        }
        self.any_corner = any;
    }

    /// A sample inside a step (a sub-step's start, or the left-hand limit there).
    #[inline]
    pub fn sample(&mut self, lane: usize, v: f64) {
        let best = self.largest.lane(lane).max(v);
        self.largest.set_lane(lane, best);
    }

    /// The sample `c` at a step's start, the left-hand limit `left` there (`c` itself where the
    /// reading does not jump), the reading's parts there (used only where it jumps), and which
    /// lanes split the step that starts there. Vector operations per step; lane by lane only
    /// where the previous sample is a peak (a few times per run).
    #[inline(always)]
    pub fn step_start(
        &mut self,
        earth: &Earth,
        c: &T,
        left: &T,
        parts: &ReadingParts<T>,
        split: &[bool; LANES],
    ) {
        let (a, b, b_left) = (self.older, self.newer, self.newer_left);
        self.largest = self.largest.max(*c).max(*left);
        if self.any_corner {
            self.peaks_after_corners(earth, c, parts);
        }
        if self.any_piece {
            self.extend_pieces(c, parts);
        }
        // min(b_left − a, b − left) ≥ 0 where the piece before b rises into it and the piece
        // after it falls out of it (without jumps: b above both neighbours).
        let rise = (b_left - a).abs() - (b_left - a);
        let fall = (b - *left).abs() - (b - *left);
        if self.seen >= 2 && !(rise + fall).all(|v| v > 0.0) {
            for i in 0..T::N {
                let rises = b_left.lane(i) >= a.lane(i);
                let falls = b.lane(i) >= left.lane(i);
                if self.older_split[i] || self.newer_split[i] || !rises || !falls {
                    continue;
                }
                let cubic = self.seen >= 3 && !self.oldest_split[i];
                let peak = if self.jumps {
                    self.piecewise_peak(earth, i, cubic, parts)
                } else {
                    let (a0, a, b, c) = (self.oldest.lane(i), a.lane(i), b.lane(i), c.lane(i));
                    if cubic {
                        cubic_peak(a0, a, b, c)
                    } else {
                        parabola_peak_on(a, b, c, -1.0, 1.0)
                    }
                };
                self.sample(i, peak);
            }
        }
        self.oldest = a;
        self.older = b;
        self.newer = *c;
        self.newer_left = *left;
        self.oldest_split = self.older_split;
        self.older_split = self.newer_split;
        self.newer_split = *split;
        if self.jumps {
            self.parts = [self.parts[1], self.parts[2], *parts];
        }
        self.seen += 1;
    }

    /// Lane `i`'s step from `start` (its sample and parts, not yet given to
    /// [`PeakTracker::step_start`]) is split at a voyage's breakpoint, a corner of the error,
    /// at s·h (0 < s ≤ 1), whose sample and parts are `corner`'s: a peak in [−h, s·h] before
    /// it is refined by the cubic through the two step starts before `start`, `start` and the
    /// corner (per piece where the reading jumps), where the two steps before were not split.
    /// Without this, a peak just before a turn's end (where a turn's error often peaks) would
    /// be found only to O(h²) by its nearest sample.
    pub fn before_corner(
        &mut self,
        earth: &Earth,
        i: usize,
        start: (f64, &ReadingParts<f64>),
        s: f64,
        corner: (f64, &ReadingParts<f64>),
    ) {
        if self.seen < 2 || self.older_split[i] || self.newer_split[i] || s <= 0.0 {
            return;
        }
        let peak = if self.jumps {
            let at = [
                self.parts[1].lane(i),
                self.parts[2].lane(i),
                *start.1,
                *corner.1,
            ];
            let noises = (at[1].log_noise_m_s, at[2].log_noise_m_s);
            largest_over_pieces(earth, &at, noises, -1.0, s, |v, lo, hi| {
                cubic_peak_before_corner_on(v[0], v[1], v[2], s, v[3], lo, hi)
            })
        } else {
            let (a0, a) = (self.older.lane(i), self.newer.lane(i));
            cubic_peak_before_corner(a0, a, start.0, s, corner.0, -1.0)
        };
        self.sample(i, peak);
    }

    /// Lane `i`'s largest reading on [−h, h] about the newest step start: on [−h, 0] the
    /// polynomial of the reading under the noise of the step before it, on [0, h] under the
    /// noise of the step from it (one polynomial on both where the noise is the same).
    fn piecewise_peak(&self, earth: &Earth, i: usize, cubic: bool, next: &ReadingParts<T>) -> f64 {
        let at = [
            self.parts[0].lane(i),
            self.parts[1].lane(i),
            self.parts[2].lane(i),
            next.lane(i),
        ];
        let noises = (at[1].log_noise_m_s, at[2].log_noise_m_s);
        largest_over_pieces(earth, &at, noises, -1.0, 1.0, |v, lo, hi| {
            if cubic {
                cubic_peak_on(v[0], v[1], v[2], v[3], lo, hi)
            } else {
                parabola_peak_on(v[1], v[2], v[3], lo, hi)
            }
        })
    }
}

/// The largest reading on [lo·h, hi·h] (lo ≤ 0 ≤ hi) by `peak(values, lo, hi)` of the readings
/// at the four samples `at` under one held noise, per piece: noise `noises.0` on [lo·h, 0] and
/// `noises.1` on [0, hi·h] (a knot at 0), or one piece where they are the same.
fn largest_over_pieces(
    earth: &Earth,
    at: &[ReadingParts<f64>; 4],
    noises: (f64, f64),
    lo: f64,
    hi: f64,
    peak: impl Fn(&[f64; 4], f64, f64) -> f64,
) -> f64 {
    let under = |noise: f64| at.map(|p| versine_under(earth, &p, noise));
    if noises.0 == noises.1 {
        peak(&under(noises.1), lo, hi)
    } else {
        peak(&under(noises.0), lo, 0.0).max(peak(&under(noises.1), 0.0, hi))
    }
}

/// The coefficients c₀ … c₃ (about 0) of the polynomial of degree < m through the m ≤ 4
/// points (x_k, y_k): Newton's divided differences, expanded.
fn poly_through(x: &[f64], y: &[f64]) -> [f64; 4] {
    let m = x.len();
    let mut d = [0.0; 4];
    d[..m].copy_from_slice(y);
    for j in 1..m {
        for k in (j..m).rev() {
            d[k] = (d[k] - d[k - 1]) / (x[k] - x[k - j]);
        }
    }
    // d₀ + (x − x₀)(d₁ + (x − x₁)(d₂ + (x − x₂)d₃)), from the inside out.
    let mut c = [0.0; 4];
    c[0] = d[m - 1];
    for k in (0..m - 1).rev() {
        for j in (1..4).rev() {
            c[j] = c[j - 1] - x[k] * c[j];
        }
        c[0] = d[k] - x[k] * c[0];
    }
    c
}

/// The largest value on [−h, h] of the cubic through (−2h, a0), (−h, a), (0, b), (h, c), with
/// b ≥ a and b ≥ c (a peak at or beside b).
pub(super) fn cubic_peak(a0: f64, a: f64, b: f64, c: f64) -> f64 {
    cubic_peak_on(a0, a, b, c, -1.0, 1.0)
}

/// The largest of b and the cubic's maxima on [lo·h, hi·h] (−1 ≤ lo ≤ 0 ≤ hi ≤ 1), the cubic
/// through (−2h, a0), (−h, a), (0, b), (h, c).
fn cubic_peak_on(a0: f64, a: f64, b: f64, c: f64, lo: f64, hi: f64) -> f64 {
    let c2 = 0.5 * (a + c) - b;
    let c3 = (b - a0 + 4.0 * c2 - c + a) / 6.0;
    let c1 = 0.5 * (c - a) - c3;
    cubic_max_on(b, c1, c2, c3, lo, hi)
}

/// The largest of b and the maxima on [lo·h, s·h] (−1 ≤ lo ≤ 0 < s ≤ 1) of the cubic through
/// (−2h, a0), (−h, a), (0, b) and (s·h, d): a peak before a corner at s·h (a voyage's
/// breakpoint inside the step from 0), from the three step starts before it and the corner.
fn cubic_peak_before_corner(a0: f64, a: f64, b: f64, s: f64, d: f64, lo: f64) -> f64 {
    cubic_peak_before_corner_on(a0, a, b, s, d, lo, s)
}

/// [`cubic_peak_before_corner`]'s maxima taken on [lo·h, hi·h] only (hi ≤ s).
fn cubic_peak_before_corner_on(a0: f64, a: f64, b: f64, s: f64, d: f64, lo: f64, hi: f64) -> f64 {
    // b + c₁x + c₂x² + c₃x³ through the four points: at x = −1 and −2,
    // c₂ − c₁ − c₃ = a − b and 4c₂ − 2c₁ − 8c₃ = a0 − b give c₁ = c₂ − c₃ − (a − b) and
    // c₂ = (a0 − b − 2(a − b))/2 + 3c₃; then x = s fixes c₃.
    let (da, da0, dd) = (a - b, a0 - b, d - b);
    let k = 0.5 * (da0 - 2.0 * da);
    // c₂ = k + 3c₃, c₁ = k + 2c₃ − da; s c₁ + s² c₂ + s³ c₃ = dd.
    let c3 = (dd - s * (k - da) - s * s * k) / (s * (2.0 + 3.0 * s + s * s));
    let c2 = k + 3.0 * c3;
    let c1 = k + 2.0 * c3 - da;
    cubic_max_on(b, c1, c2, c3, lo, hi)
}

/// The largest of b and the maxima on [lo, hi] of b + c₁x + c₂x² + c₃x³: its stationary points
/// from 3c₃x² + 2c₂x + c₁ = 0 (the root formula without cancellation), each taken where it
/// lies in [lo, hi] and is a maximum.
fn cubic_max_on(b: f64, c1: f64, c2: f64, c3: f64, lo: f64, hi: f64) -> f64 {
    let p = |s: f64| b + s * (c1 + s * (c2 + s * c3));
    let mut best = b;
    let mut consider = |s: f64| {
        if s.is_finite() && (lo..=hi).contains(&s) && c2 + 3.0 * c3 * s < 0.0 {
            best = best.max(p(s));
        }
    };
    let disc = c2 * c2 - 3.0 * c1 * c3;
    if disc >= 0.0 {
        let q = -(c2 + disc.sqrt().copysign(c2));
        if q != 0.0 {
            consider(c1 / q);
        }
        if c3 != 0.0 {
            consider(q / (3.0 * c3));
        }
    }
    best
}

/// The largest of b and the vertex of the parabola through (−h, a), (0, b), (h, c) where it
/// is a maximum inside [lo·h, hi·h].
fn parabola_peak_on(a: f64, b: f64, c: f64, lo: f64, hi: f64) -> f64 {
    let curvature = 2.0 * b - a - c;
    if curvature > 0.0 {
        let s = (c - a) / (2.0 * curvature);
        if (lo..=hi).contains(&s) {
            return b + (c - a) * (c - a) / (8.0 * curvature);
        }
    }
    b
}

/// |angle| in degrees from 1 − cos(angle), to ~1e-16/|angle| rad.
pub(super) fn versine_to_deg(v: f64) -> f64 {
    2.0 * (0.5 * v.clamp(0.0, 2.0)).sqrt().asin() / RAD_PER_DEG
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_peak_is_exact_for_a_cubic() {
        // f(s) = 1 − (s − 0.3)² + 0.2 (s − 0.3)³: its maximum on [−1, 1] is 1 at s = 0.3.
        let f = |s: f64| 1.0 - (s - 0.3).powi(2) + 0.2 * (s - 0.3).powi(3);
        let peak = cubic_peak(f(-2.0), f(-1.0), f(0.0), f(1.0));
        assert!((peak - 1.0).abs() < 1e-14, "{peak}");
        // On [−1, 0] only, the largest is at the sample itself.
        assert_eq!(
            cubic_peak_on(f(-2.0), f(-1.0), f(0.0), f(1.0), -1.0, 0.0),
            f(0.0)
        );
        // A parabola's vertex, and a peak at the sample itself.
        let g = |s: f64| 2.0 - (s + 0.4).powi(2);
        assert!((cubic_peak(g(-2.0), g(-1.0), g(0.0), g(1.0)) - 2.0).abs() < 1e-14);
        assert!((parabola_peak_on(g(-1.0), g(0.0), g(1.0), -1.0, 0.0) - 2.0).abs() < 1e-14);
        assert_eq!(parabola_peak_on(g(-1.0), g(0.0), g(1.0), 0.0, 1.0), g(0.0));
        let k = |s: f64| -s * s;
        assert_eq!(cubic_peak(k(-2.0), k(-1.0), k(0.0), k(1.0)), 0.0);
    }

    #[test]
    fn cubic_before_a_corner_is_exact_for_a_cubic_at_any_corner_position() {
        // f(x) = 1 − (x − 0.2)² + 0.3 (x − 0.2)³, its maximum 1 at x = 0.2; a corner at s.
        let f = |x: f64| 1.0 - (x - 0.2).powi(2) + 0.3 * (x - 0.2).powi(3);
        for s in [0.25, 0.5, 0.9, 1.0] {
            let peak = cubic_peak_before_corner(f(-2.0), f(-1.0), f(0.0), s, f(s), -1.0);
            assert!((peak - 1.0).abs() < 1e-14, "s = {s}: {peak}");
        }
        // A corner before the peak: the cubic's maximum beyond it does not count.
        let peak = cubic_peak_before_corner(f(-2.0), f(-1.0), f(0.0), 0.1, f(0.1), -1.0);
        assert_eq!(peak, f(0.0));
        // At s = 1 it is the step starts' cubic.
        let g = |x: f64| 0.5 + 0.7 * x - 0.9 * x * x - 0.2 * x.powi(3);
        let (u, n) = (
            cubic_peak_before_corner(g(-2.0), g(-1.0), g(0.0), 1.0, g(1.0), -1.0),
            cubic_peak(g(-2.0), g(-1.0), g(0.0), g(1.0)),
        );
        assert!((u - n).abs() < 1e-14, "{u} vs {n}");
    }

    #[test]
    fn cubic_peak_of_a_sampled_sinusoid_converges_at_fourth_order() {
        // The peak of cos t sampled h apart, the peak 0.3 h after the sample b: the error
        // should fall ~16× per halving of h (RK4's order), against ~8× for a parabola.
        let error = |h: f64| {
            let f = |j: f64| ((j - 0.3) * h).cos();
            (1.0 - cubic_peak(f(-2.0), f(-1.0), f(0.0), f(1.0))).abs()
        };
        for h in [0.4, 0.2, 0.1] {
            let ratio = error(h) / error(h / 2.0);
            assert!(
                ratio > 12.0,
                "h = {h}: error {} → {}, ratio {ratio}",
                error(h),
                error(h / 2.0)
            );
        }
    }

    /// The tracker fed as the kernel feeds it over a reading with corners at `corners_s`
    /// (ascending): step starts h apart, a step holding corners split there, each corner a
    /// sub-step sample.
    fn tracked_with_corners(f: impl Fn(f64) -> f64, corners_s: &[f64], h: f64, end_s: f64) -> f64 {
        let earth = Earth::default();
        let zero = ReadingParts::<f64>::zero();
        let mut tracker = PeakTracker::<f64>::new(false);
        let steps = (end_s / h).round() as usize;
        for j in 0..=steps {
            let t = j as f64 * h;
            let inside: Vec<f64> = corners_s
                .iter()
                .copied()
                .filter(|&c| t < c && c < t + h)
                .collect();
            let mut split_lanes = [false; LANES];
            split_lanes[0] = !inside.is_empty();
            for (k, &corner) in inside.iter().enumerate() {
                tracker.sample(0, f(corner));
                if k == 0 {
                    let s = (corner - t) / h;
                    let (start, at) = ((f(t), &zero), (f(corner), &zero));
                    tracker.before_corner(&earth, 0, start, s, at);
                    tracker.between_corners(&earth, 0, start, s, at);
                }
            }
            tracker.step_start(&earth, &f(t), &f(t), &zero, &split_lanes);
            if let Some(&last) = inside.last() {
                tracker.after_corner(0, (t + h - last) / h, f(last), zero);
            }
        }
        tracker.largest
    }

    #[test]
    fn peaks_beside_a_corner_converge_from_the_samples_on_their_own_side() {
        // A turn's end at 101.7 s: the error peaks 1.1 s after it (then falls smoothly), or
        // 0.9 s before it (then falls steeply). Oracle: the peak's value, 1.
        let omega = std::f64::consts::TAU / 120.0;
        let corner = 101.7;
        let after = |t: f64| {
            if t < corner {
                (omega * (corner - 1.1 - corner)).cos() + 0.02 * (t - corner)
            } else {
                (omega * (t - corner - 1.1)).cos()
            }
        };
        let before = |t: f64| {
            if t < corner {
                (omega * (t - corner + 0.9)).cos()
            } else {
                (omega * 0.9).cos() - 0.03 * (t - corner)
            }
        };
        for (name, f) in [
            ("after", &after as &dyn Fn(f64) -> f64),
            ("before", &before),
        ] {
            let errors: Vec<f64> = [4.0, 2.0, 1.0]
                .iter()
                .map(|&h| 1.0 - tracked_with_corners(f, &[corner], h, 200.0))
                .collect();
            // The nearest sample alone is ~(ω·1 s)²/2 ≈ 1.4e-3 low; the cubic through the
            // corner and three samples on its side: ≲ (ωh)⁴/24 ≈ 1e-5 at h = 4 s.
            assert!(errors[0].abs() < 3e-5, "{name}: {errors:?}");
            assert!(
                errors[2].abs() < errors[0].abs() / 11.0 || errors[2].abs() < 1e-12,
                "{name}: {errors:?}"
            );
        }
    }

    #[test]
    fn peak_between_two_close_corners_converges_from_the_samples_between_them() {
        // A turn's end at 101.7 s and the next manoeuvre's start 6.2 s later; the error peaks
        // 1.1 s after the first corner, rising into it before and falling after the second.
        // At h = 4 s (one step start between them) and 3 s (two) neither refinement beside
        // a corner applies. Oracle: the peak's value, 1.
        let omega = std::f64::consts::TAU / 120.0;
        let (c1, c2) = (101.7, 107.9);
        let f = |t: f64| {
            if t < c1 {
                (omega * 1.1).cos() + 0.02 * (t - c1)
            } else if t <= c2 {
                (omega * (t - c1 - 1.1)).cos()
            } else {
                (omega * (c2 - c1 - 1.1)).cos() - 0.03 * (t - c2)
            }
        };
        let errors: Vec<f64> = [4.0, 3.0]
            .iter()
            .map(|&h| 1.0 - tracked_with_corners(f, &[c1, c2], h, 200.0))
            .collect();
        // Measured: 1.1e-5 (the parabola, h = 4 s) and 3.1e-6 (the cubic, h = 3 s); without
        // this refinement 1.7e-3 and 8.8e-4, the nearest samples' 1 − cos(ω·Δt).
        for e in &errors {
            assert!(e.abs() < 2e-5, "{errors:?}");
        }
    }

    /// A reading made of a smooth raw heading error e(t) = A cos(ω(t − t_p)) (a peak at t_p)
    /// and the corrector's δ(V̂) with V̂ = V + n(t), n held over knots Δ apart and jumping
    /// there: the sup over [0, T] of the indicated error, against the tracker fed the step
    /// starts of steps h = Δ/m (every m-th a knot) with both limits at the knots.
    struct JumpyReading {
        earth: Earth,
        amplitude_rad: f64,
        omega_rad_s: f64,
        peak_s: f64,
        knot_s: f64,
    }

    impl JumpyReading {
        fn noise_m_s(&self, knot: i64) -> f64 {
            // A fixed, irregular sequence of jumps up to ±0.002 m/s (up to ~5e-4° in δ).
            0.002 * ((knot as f64) * 1.7).sin()
        }

        fn parts(&self, t: f64, knot: i64) -> ReadingParts<f64> {
            let psi = 0.3 + 1e-3 * t;
            let alpha = self.amplitude_rad * (self.omega_rad_s * (t - self.peak_s)).cos();
            let raw = psi - alpha;
            ReadingParts {
                heading_raw: Angle {
                    sin: raw.sin(),
                    cos: raw.cos(),
                },
                true_heading: Angle {
                    sin: psi.sin(),
                    cos: psi.cos(),
                },
                log_speed_less_noise_m_s: 8.0,
                cos_lat_input: 0.5,
                log_noise_m_s: self.noise_m_s(knot),
            }
        }

        /// The exact sup: each piece densely sampled, both ends included.
        fn sup(&self, end_s: f64) -> f64 {
            let pieces = (end_s / self.knot_s).round() as i64;
            let mut best = 0.0_f64;
            for k in 0..pieces {
                let n = 20_000;
                for j in 0..=n {
                    let t = (k as f64 + j as f64 / n as f64) * self.knot_s;
                    let p = self.parts(t, k);
                    best = best.max(versine_under(&self.earth, &p, p.log_noise_m_s));
                }
            }
            best
        }

        /// The tracker's largest, per piece (`jumps`) or with the polynomials across the jumps.
        fn tracked(&self, end_s: f64, m: usize, jumps: bool) -> f64 {
            let h = self.knot_s / m as f64;
            let steps = (end_s / h).round() as usize;
            let mut tracker = PeakTracker::<f64>::new(jumps);
            let mut noise_before = self.noise_m_s(0);
            for j in 0..=steps {
                let t = j as f64 * h;
                let knot = (j / m) as i64;
                let p = self.parts(t, knot);
                let c = versine_under(&self.earth, &p, p.log_noise_m_s);
                let left = versine_under(&self.earth, &p, noise_before);
                tracker.step_start(&self.earth, &c, &left, &p, &[false; LANES]);
                noise_before = p.log_noise_m_s;
            }
            tracker.largest
        }
    }

    #[test]
    fn largest_reading_across_noise_jumps_converges_to_the_dense_sup_and_bridging_them_does_not() {
        // Peaks of 2° with a 5-min period, 1.3 s after a knot of a 5-s grid (the error's
        // curvature moves it by ~0.01° over a step); the jumps are up to ~5e-4°. Oracle: the
        // sup of the piecewise function, each piece sampled 20 000 times.
        let reading = JumpyReading {
            earth: Earth::default(),
            amplitude_rad: 2.0 * RAD_PER_DEG,
            omega_rad_s: std::f64::consts::TAU / 300.0,
            peak_s: 151.3,
            knot_s: 5.0,
        };
        let end_s = 600.0;
        let sup = versine_to_deg(reading.sup(end_s));
        let error =
            |m: usize, jumps: bool| (versine_to_deg(reading.tracked(end_s, m, jumps)) - sup).abs();
        let per_piece: Vec<f64> = [1, 2, 4, 8].iter().map(|&m| error(m, true)).collect();
        let bridged: Vec<f64> = [1, 2, 4, 8].iter().map(|&m| error(m, false)).collect();
        // Measured: 4.4e-6°, 5.6e-7°, 6.9e-8°, 3.3e-9° per piece (the peak's offset from the
        // samples changes with h, hence ratios of 8–21); bridged 5.6e-5° … 1.5e-4°, not falling.
        assert!(per_piece[0] < 1e-5, "{per_piece:?}");
        for k in 0..3 {
            assert!(per_piece[k + 1] < per_piece[k] / 6.0, "{per_piece:?}");
        }
        for k in 0..4 {
            assert!(
                bridged[k] > 10.0 * per_piece[k],
                "{per_piece:?} vs {bridged:?}"
            );
        }
        assert!(bridged[3] > 1e-5, "{bridged:?}");
    }
}
