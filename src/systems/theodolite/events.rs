//! What the observer sees of the swing: turning (reversal) points of α(t) and passages
//! through the scale zero, located inside an integration step by cubic Hermite interpolation
//! of α from its values and rates at the step's ends (error O(h⁴), like RK4 itself).

/// α on one step [t0, t0 + h]: values and rates at both ends.
#[derive(Debug, Clone, Copy)]
pub struct StepSpan {
    pub t0_s: f64,
    pub h_s: f64,
    pub y0: f64,
    pub d0: f64,
    pub y1: f64,
    pub d1: f64,
}

impl StepSpan {
    /// Power-form coefficients of the Hermite cubic in s = (t − t0)/h ∈ [0, 1].
    #[inline]
    fn cubic(&self) -> [f64; 4] {
        let (m0, m1) = (self.h_s * self.d0, self.h_s * self.d1);
        let dy = self.y1 - self.y0;
        [self.y0, m0, 3.0 * dy - 2.0 * m0 - m1, -2.0 * dy + m0 + m1]
    }

    fn value(c: &[f64; 4], s: f64) -> f64 {
        c[0] + s * (c[1] + s * (c[2] + s * c[3]))
    }

    fn slope(c: &[f64; 4], s: f64) -> f64 {
        c[1] + s * (2.0 * c[2] + s * 3.0 * c[3])
    }

    /// Root in [0, 1] of `f`, which changes sign there (bisection to rounding).
    fn bisect(f: impl Fn(f64) -> f64) -> f64 {
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        let f_lo = f(lo);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) < 0.0) == (f_lo < 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// A turning point (α̇ changes sign strictly inside the step): (time, α there).
    pub fn turning_point(&self) -> Option<(f64, f64)> {
        if self.d0 * self.d1 >= 0.0 {
            return None;
        }
        let c = self.cubic();
        let s = Self::bisect(|s| Self::slope(&c, s));
        Some((self.t0_s + s * self.h_s, Self::value(&c, s)))
    }

    /// A passage through `level` (α − level changes sign in the step): (time, rising?).
    pub fn crossing(&self, level: f64) -> Option<(f64, bool)> {
        let (a, b) = (self.y0 - level, self.y1 - level);
        if !((a < 0.0 && b >= 0.0) || (a >= 0.0 && b < 0.0)) {
            return None;
        }
        let c = self.cubic();
        let s = Self::bisect(|s| Self::value(&c, s) - level);
        Some((self.t0_s + s * self.h_s, b > a))
    }
}

/// A turning point of the swing: when, and the true azimuth there (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurningPoint {
    pub t_s: f64,
    pub alpha_rad: f64,
}

/// A passage through the scale zero: when, and whether α was increasing (moving east).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transit {
    pub t_s: f64,
    pub rising: bool,
}

/// Time after the release during which the observer reads no turning point (the element is
/// being unclamped; a swing released at rest turns at t = 0 with a rate that is rounding).
pub const UNCLAMP_S: f64 = 10.0;

/// Collects the events an observation needs, in time order, into buffers allocated once
/// before the integration (nothing is allocated per step).
pub struct EventLog {
    /// Scale zero whose passages are timed (transit method), or None (reversal method).
    scale_zero_rad: Option<f64>,
    /// How many turning points (reversal) or transits (transit) the observation needs.
    needed: usize,
    pub turning: Vec<TurningPoint>,
    pub transits: Vec<Transit>,
    /// Turning points between the first and the last needed transit, beyond one per pair
    /// (the swing turned without crossing the zero: the observation is invalid).
    pub extra_turns: usize,
}

impl EventLog {
    pub fn reversal(turning_points: usize) -> Self {
        EventLog {
            scale_zero_rad: None,
            needed: turning_points,
            turning: Vec::with_capacity(turning_points),
            transits: Vec::new(),
            extra_turns: 0,
        }
    }

    pub fn transit(scale_zero_rad: f64, transits: usize) -> Self {
        EventLog {
            scale_zero_rad: Some(scale_zero_rad),
            needed: transits,
            turning: Vec::with_capacity(transits),
            transits: Vec::with_capacity(transits),
            extra_turns: 0,
        }
    }

    pub fn complete(&self) -> bool {
        match self.scale_zero_rad {
            None => self.turning.len() >= self.needed,
            Some(_) => self.transits.len() >= self.needed,
        }
    }

    /// Looks at one integration step. A swing released at rest starts at a turning point
    /// whose α̇(0) is zero to rounding (its sign is noise), and the observer cannot read the
    /// mark while the element is being unclamped: turning points in the first
    /// [`UNCLAMP_S`] seconds after the release are not read. A time, not "the first step":
    /// the turning points read are then the same at any step.
    #[inline]
    pub fn observe(&mut self, span: &StepSpan) {
        if self.complete() {
            return;
        }
        let turn = span.turning_point().filter(|&(t_s, _)| t_s >= UNCLAMP_S);
        match self.scale_zero_rad {
            None => {
                if let Some((t_s, alpha_rad)) = turn {
                    self.turning.push(TurningPoint { t_s, alpha_rad });
                }
            }
            Some(zero) => {
                // A turning point and a transit can share a step; keep them in time order.
                let cross = span.crossing(zero);
                let turn_first = match (turn, cross) {
                    (Some((tt, _)), Some((tc, _))) => tt < tc,
                    _ => true,
                };
                if turn_first {
                    self.push_turn(turn);
                    self.push_transit(cross);
                } else {
                    self.push_transit(cross);
                    self.push_turn(turn);
                }
            }
        }
    }

    fn push_transit(&mut self, cross: Option<(f64, bool)>) {
        if let Some((t_s, rising)) = cross {
            if self.transits.len() < self.needed {
                self.transits.push(Transit { t_s, rising });
            }
        }
    }

    /// Transit method: only the turning points between timed transits are read, one per pair.
    fn push_turn(&mut self, turn: Option<(f64, f64)>) {
        let Some((t_s, alpha_rad)) = turn else { return };
        let n = self.transits.len();
        if n == 0 || n >= self.needed {
            return;
        }
        if self.turning.len() < n {
            self.turning.push(TurningPoint { t_s, alpha_rad });
        } else {
            self.extra_turns += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_locates_the_extreme_and_crossing_of_a_sinusoid() {
        // α = cos t on the step [3.1, 3.2] contains the minimum at π. Hermite bounds for
        // h = 0.1: value error ≤ h⁴/384 ≈ 2.6e-7, slope error ~h³/72 ≈ 1.4e-5.
        let span = |t0: f64, h: f64| StepSpan {
            t0_s: t0,
            h_s: h,
            y0: t0.cos(),
            d0: -t0.sin(),
            y1: (t0 + h).cos(),
            d1: -(t0 + h).sin(),
        };
        let (t, v) = span(3.1, 0.1).turning_point().unwrap();
        assert!(
            (t - std::f64::consts::PI).abs() < 1e-4 && (v + 1.0).abs() < 1e-6,
            "{t} {v}"
        );
        let (t, rising) = span(1.5, 0.1).crossing(0.0).unwrap();
        assert!(
            (t - std::f64::consts::FRAC_PI_2).abs() < 1e-6 && !rising,
            "{t}"
        );
        assert!(span(0.5, 0.1).turning_point().is_none());
    }
}
