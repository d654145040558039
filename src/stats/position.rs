//! Horizontal position-error statistics from north and east errors: the empirical radial
//! distribution and the fitted bivariate normal, which differ when errors are not circular
//! (a long, thin cloud along the track) or carry a bias.
//!
//! Definitions (e.g. Kaplan & Hegarty, *Understanding GPS*, §7.2): CEP is the radius of the
//! circle about the true position holding 50 % of the fixes, R95 the one holding 95 %,
//! DRMS = √(mean r²), 2DRMS = 2 DRMS. For a circular normal with σ per axis and no bias,
//! CEP = σ√(2 ln 2) = 1.1774σ, R95 = σ√(−2 ln 0.05) = 2.4477σ, DRMS = √2 σ.

use super::normal;
use super::order::percentile_ci_sorted;
use super::{percentile_sorted, sum_by, sum_by_pairs};
use std::sync::OnceLock;

/// Error ellipse of the fitted normal: 1σ semi-axes and the azimuth of the major axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    pub major_1sigma: f64,
    pub minor_1sigma: f64,
    /// Azimuth of the major axis from north towards east, degrees in [0, 180).
    pub orientation_deg: f64,
}

/// Scale of the 1σ ellipse that holds probability p of a bivariate normal: √(−2 ln(1 − p))
/// (the χ² quantile with 2 degrees of freedom); 2.4477 for 95 %.
pub fn ellipse_scale(p: f64) -> f64 {
    (-2.0 * (1.0 - p).ln()).sqrt()
}

/// A bivariate normal N(μ, Σ) in north/east coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BivariateNormal {
    pub mean_north: f64,
    pub mean_east: f64,
    pub var_north: f64,
    pub var_east: f64,
    pub cov_north_east: f64,
}

impl BivariateNormal {
    /// Sample mean and (n − 1) covariance.
    pub fn fit(north: &[f64], east: &[f64]) -> BivariateNormal {
        let n = north.len() as f64;
        let mn = sum_by(north, |x| x) / n;
        let me = sum_by(east, |y| y) / n;
        let d = (n - 1.0).max(1.0);
        let vn = sum_by(north, |x| (x - mn) * (x - mn));
        let ve = sum_by(east, |y| (y - me) * (y - me));
        let c = sum_by_pairs(north, east, |x, y| (x - mn) * (y - me));
        BivariateNormal {
            mean_north: mn,
            mean_east: me,
            var_north: vn / d,
            var_east: ve / d,
            cov_north_east: c / d,
        }
    }

    /// Eigen-decomposition of the 2×2 covariance in closed form.
    pub fn ellipse(&self) -> Ellipse {
        let (a, b, c) = (self.var_north, self.var_east, self.cov_north_east);
        let mid = 0.5 * (a + b);
        let half = (0.25 * (a - b) * (a - b) + c * c).sqrt();
        // Major axis angle from the north axis towards east: tan 2θ = 2c/(a − b).
        let theta = 0.5 * (2.0 * c).atan2(a - b);
        Ellipse {
            major_1sigma: (mid + half).max(0.0).sqrt(),
            minor_1sigma: (mid - half).max(0.0).sqrt(),
            orientation_deg: theta.to_degrees().rem_euclid(180.0),
        }
    }

    /// DRMS of the fitted distribution about the truth: √(σ_N² + σ_E² + |μ|²).
    pub fn drms(&self) -> f64 {
        (self.var_north + self.var_east + self.mean_north.powi(2) + self.mean_east.powi(2)).sqrt()
    }

    /// P(|x| ≤ r): in principal axes (u, v) ~ independent N(a, σ₁²), N(b, σ₂²),
    /// P = ∫ over u of φ_u(u) [Φ((√(r² − u²) − b)/σ₂) − Φ((−√(r² − u²) − b)/σ₂)] du, with
    /// u = r sin t to remove the square-root end points; composite Simpson in t.
    pub fn radial_cdf(&self, r: f64) -> f64 {
        self.principal().radial_cdf(r)
    }

    /// The mean and spreads in principal axes, which every radial CDF of this fit uses.
    fn principal(&self) -> Principal {
        let e = self.ellipse();
        let th = e.orientation_deg.to_radians();
        let (s, c) = th.sin_cos();
        // Unit vectors: major axis (c, s) in (north, east), minor (−s, c).
        Principal {
            a: self.mean_north * c + self.mean_east * s,
            b: -self.mean_north * s + self.mean_east * c,
            s1: e.major_1sigma,
            s2: e.minor_1sigma,
        }
    }

    /// Radius holding probability p: secant iterations from `guess` (e.g. the empirical
    /// percentile; ≤ 0 for none), falling back to bisection on [0, |μ| + 12σ₁].
    pub fn radial_quantile_near(&self, p: f64, guess: f64) -> f64 {
        let e = self.ellipse();
        let top = self.mean_north.hypot(self.mean_east) + 12.0 * e.major_1sigma;
        if top <= 0.0 {
            return 0.0;
        }
        // The principal axes once, not at each of the iterations' CDFs.
        let axes = self.principal();
        let g = |r: f64| axes.radial_cdf(r) - p;
        let tol = 1e-9 * top;
        let mut x0 = if guess > 0.0 && guess < top {
            guess
        } else {
            0.5 * top
        };
        let mut x1 = 1.02 * x0;
        let (mut g0, mut g1) = (g(x0), g(x1));
        for _ in 0..20 {
            if g1 == g0 {
                break;
            }
            let x2 = x1 - g1 * (x1 - x0) / (g1 - g0);
            if !(x2 > 0.0 && x2 < top) {
                break;
            }
            (x0, g0) = (x1, g1);
            x1 = x2;
            g1 = g(x1);
            if (x1 - x0).abs() < tol || g1.abs() < 1e-12 {
                return x1;
            }
        }
        let (mut lo, mut hi) = (0.0, top);
        while hi - lo > tol {
            let mid = 0.5 * (lo + hi);
            if g(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    pub fn radial_quantile(&self, p: f64) -> f64 {
        self.radial_quantile_near(p, 0.0)
    }
}

/// A fit in its principal axes: mean (a, b) along the major and minor axes, 1σ spreads.
struct Principal {
    a: f64,
    b: f64,
    s1: f64,
    s2: f64,
}

impl Principal {
    /// [`BivariateNormal::radial_cdf`].
    fn radial_cdf(&self, r: f64) -> f64 {
        if r <= 0.0 {
            return 0.0;
        }
        let (a, b, s1) = (self.a, self.b, self.s1);
        if s1 <= 0.0 {
            return if a.hypot(b) <= r { 1.0 } else { 0.0 };
        }
        let s2 = self.s2.max(1e-12 * s1);
        // Gauss–Legendre on t ∈ [−π/2, π/2]; the nodes crowd towards the ends, where a
        // large bias puts the integrand's peak. Their sin and cos are computed once.
        let mut terms = [0.0; GL_NODES];
        integrand_terms(&mut terms, gauss_legendre_angles(), self, r, s2);
        // Summed in node order.
        let sum: f64 = terms.iter().sum();
        let half = 0.5 * std::f64::consts::PI;
        (sum * half).clamp(0.0, 1.0)
    }
}

/// The radial CDF's integrand times each node's weight: at angle t the density of the
/// major-axis coordinate u = r sin t times the probability that the minor-axis coordinate lies
/// within the chord ±w, w = r cos t (the substitution u = r sin t makes du = w dt). The
/// exponentials are [`normal::exp_poly`]'s, so the loop over the nodes vectorises (compiled per
/// kernel path, the same bits on each): the root-finding of CEP and R95 calls
/// this some 6 times per quantile, two quantiles per time and position.
fn integrand_terms(out: &mut [f64; GL_NODES], g: &GlAngles, p: &Principal, r: f64, s2: f64) {
    crate::simd::dispatch(IntegrandTerms { out, g, p, r, s2 });
}

/// [`integrand_terms`]'s loop, compiled per kernel path (on `f64` whatever the path's block
/// type).
struct IntegrandTerms<'a> {
    out: &'a mut [f64; GL_NODES],
    g: &'a GlAngles,
    p: &'a Principal,
    r: f64,
    s2: f64,
}

impl crate::simd::PerPath for IntegrandTerms<'_> {
    type Output = ();
    #[inline(always)]
    fn run<T: crate::simd::Real>(self) {
        integrand_terms_in(self.out, self.g, self.p, self.r, self.s2);
    }
}

#[inline(always)]
fn integrand_terms_in(out: &mut [f64; GL_NODES], g: &GlAngles, p: &Principal, r: f64, s2: f64) {
    let (a, b, s1) = (p.a, p.b, p.s1);
    let nodes = g.weight.iter().zip(&g.sin).zip(&g.cos);
    for (term, ((weight, sin_t), cos_t)) in out.iter_mut().zip(nodes) {
        let u = r * sin_t;
        let w = r * cos_t.max(0.0);
        let pu = normal::pdf_poly((u - a) / s1) / s1;
        *term =
            weight * (pu * (normal::cdf_poly((w - b) / s2) - normal::cdf_poly((-w - b) / s2)) * w);
    }
}

/// Nodes of the radial CDF's quadrature.
const GL_NODES: usize = 64;

/// 64-point Gauss–Legendre nodes and weights on [−1, 1]: Newton on P₆₄ from the Chebyshev
/// estimate cos(π(i − ¼)/(n + ½)) (Press et al., *Numerical Recipes*, §4.5 `gauleg`).
fn gauss_legendre() -> &'static [(f64, f64)] {
    static NODES: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    NODES.get_or_init(|| {
        const N: usize = GL_NODES;
        let mut out = Vec::with_capacity(N);
        for i in 1..=N {
            let mut x = (std::f64::consts::PI * (i as f64 - 0.25) / (N as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=N {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = N as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
        }
        out
    })
}

/// The Gauss–Legendre nodes mapped to angles t = (π/2)·x on [−π/2, π/2], so the radial CDF,
/// evaluated many times per output time, takes no sin/cos.
struct GlAngles {
    weight: [f64; GL_NODES],
    sin: [f64; GL_NODES],
    cos: [f64; GL_NODES],
}

fn gauss_legendre_angles() -> &'static GlAngles {
    static ANGLES: OnceLock<GlAngles> = OnceLock::new();
    ANGLES.get_or_init(|| {
        let half = 0.5 * std::f64::consts::PI;
        let nodes = gauss_legendre();
        assert_eq!(nodes.len(), GL_NODES);
        GlAngles {
            weight: std::array::from_fn(|i| nodes[i].1),
            sin: std::array::from_fn(|i| (half * nodes[i].0).sin()),
            cos: std::array::from_fn(|i| (half * nodes[i].0).cos()),
        }
    })
}

/// A value with its 95 % interval (NaN where not defined).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub value: f64,
    pub lo: f64,
    pub hi: f64,
}

/// Every position statistic of one sample of (north, east) errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionStats {
    pub n: usize,
    /// Empirical (type-7 percentiles of r = √(N² + E²); intervals from order statistics).
    pub cep: Interval,
    pub r95: Interval,
    /// √(mean r²); interval by the delta method on mean r².
    pub drms: Interval,
    /// From the fitted bivariate normal.
    pub fit: BivariateNormal,
    pub cep_normal: f64,
    pub r95_normal: f64,
    pub drms_normal: f64,
    pub ellipse: Ellipse,
}

pub fn position_stats(north: &[f64], east: &[f64], level: f64) -> Option<PositionStats> {
    let mut r = radial(north, east);
    crate::stats::sort_total(&mut r);
    position_stats_sorted(north, east, &r, level)
}

/// r = √(N² + E²) of each sample (`f64::hypot`), in sample order.
pub fn radial(north: &[f64], east: &[f64]) -> Vec<f64> {
    north.iter().zip(east).map(|(x, y)| x.hypot(*y)).collect()
}

/// [`position_stats`] given the radial errors ([`radial`]) already sorted by `f64::total_cmp`.
pub fn position_stats_sorted(
    north: &[f64],
    east: &[f64],
    r: &[f64],
    level: f64,
) -> Option<PositionStats> {
    let n = north.len();
    if n < 2 {
        return None;
    }
    let pct = |p: f64| {
        let (lo, hi) = percentile_ci_sorted(r, p, level);
        Interval {
            value: percentile_sorted(r, p),
            lo,
            hi,
        }
    };
    // Mean of r² and its standard error, as `order::mean_ci` gives them, without the r² sample.
    let nf = n as f64;
    let m2 = sum_by(r, |x| x * x) / nf;
    let se2 = (sum_by(r, |x| (x * x - m2).powi(2)) / (nf - 1.0) / nf).sqrt();
    let drms = m2.sqrt();
    // d√m/dm = 1/(2√m).
    let z = normal::two_sided_z(level);
    let se = if drms > 0.0 { se2 / (2.0 * drms) } else { 0.0 };
    let fit = BivariateNormal::fit(north, east);
    Some(PositionStats {
        n,
        cep: pct(0.5),
        r95: pct(0.95),
        drms: Interval {
            value: drms,
            lo: drms - z * se,
            hi: drms + z * se,
        },
        fit,
        cep_normal: fit.radial_quantile_near(0.5, percentile_sorted(r, 0.5)),
        r95_normal: fit.radial_quantile_near(0.95, percentile_sorted(r, 0.95)),
        drms_normal: fit.drms(),
        ellipse: fit.ellipse(),
    })
}

/// Least-squares slope of y against t (per unit of t), e.g. a run's radial error in nmi
/// against hours: its error growth rate in nmi/h.
pub fn growth_rate(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    if t.len() < 2 {
        return f64::NAN;
    }
    let mt = t.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        sxy += (a - mt) * (b - my);
        sxx += (a - mt) * (a - mt);
    }
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_circular_normal_has_the_textbook_radii() {
        let f = BivariateNormal {
            mean_north: 0.0,
            mean_east: 0.0,
            var_north: 4.0,
            var_east: 4.0,
            cov_north_east: 0.0,
        };
        assert!((f.radial_quantile(0.5) / 2.0 - 1.177_41).abs() < 1e-4);
        assert!((f.radial_quantile(0.95) / 2.0 - 2.447_75).abs() < 1e-4);
        assert!((f.drms() / 2.0 - 2.0_f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn gauss_legendre_cdf_matches_fine_simpson_for_biased_and_thin_clouds() {
        for (mn, me, vn, ve, c) in [
            (0.0, 0.0, 1.0, 1.0, 0.0),
            (3.0, -1.0, 1.0, 0.25, 0.2),
            (20.0, 5.0, 1.0, 4.0, -1.0),
            (0.0, 0.0, 1.0, 0.0004, 0.0),
        ] {
            let f = BivariateNormal {
                mean_north: mn,
                mean_east: me,
                var_north: vn,
                var_east: ve,
                cov_north_east: c,
            };
            let r = f.radial_quantile(0.5);
            // Reference: composite Simpson with 20 000 panels in the same substitution.
            let e = f.ellipse();
            let th = e.orientation_deg.to_radians();
            let (s, co) = th.sin_cos();
            let a = mn * co + me * s;
            let b = -mn * s + me * co;
            let (s1, s2) = (e.major_1sigma, e.minor_1sigma.max(1e-12));
            let g = |t: f64| {
                let (st, ct) = t.sin_cos();
                let w = r * ct.max(0.0);
                normal::pdf((r * st - a) / s1) / s1
                    * (normal::cdf((w - b) / s2) - normal::cdf((-w - b) / s2))
                    * w
            };
            let m = 20_000;
            let h = std::f64::consts::PI / m as f64;
            let t0 = -0.5 * std::f64::consts::PI;
            let mut sum = g(t0) + g(-t0);
            for i in 1..m {
                sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(t0 + i as f64 * h);
            }
            let reference = sum * h / 3.0;
            assert!(
                (reference - 0.5).abs() < 2e-4,
                "{mn} {me} {vn} {ve}: {reference}"
            );
        }
    }

    #[test]
    fn ellipse_of_a_rotated_covariance() {
        // σ₁ = 2 along azimuth 30°, σ₂ = 1: Σ = R diag(4, 1) Rᵀ with (north, east) axes.
        let th = 30f64.to_radians();
        let (s, c) = th.sin_cos();
        let f = BivariateNormal {
            mean_north: 0.0,
            mean_east: 0.0,
            var_north: 4.0 * c * c + s * s,
            var_east: 4.0 * s * s + c * c,
            cov_north_east: 3.0 * s * c,
        };
        let e = f.ellipse();
        assert!((e.major_1sigma - 2.0).abs() < 1e-12 && (e.minor_1sigma - 1.0).abs() < 1e-12);
        assert!((e.orientation_deg - 30.0).abs() < 1e-9);
    }
}
