//! Ship motion in a seaway: roll, pitch and yaw of the hull as sums of harmonics (regular, or an
//! irregular sea of random phases over a spectrum), and the linear acceleration they give a
//! compass mounted at a lever arm from the rotation centre.
//!
//! Axes are the ship's FRD frame (x forward, y starboard, z down). The hull's attitude relative
//! to the level course frame is R = R_z(yaw) R_y(pitch) R_x(roll) (roll positive starboard
//! down, pitch bow up, yaw to starboard), the construction of Guo 1985 §1-3's gimbal rotation
//! matrices. A point at body position r moves as R(t) r, so its acceleration is R̈ r: the
//! Euler (angular acceleration) and centripetal terms together, computed exactly from the
//! analytic angle, rate and acceleration of each axis.

use crate::simd::fast_trig;
use crate::simd::lanes::{Angle, Real};
use nalgebra::Vector3;

/// One harmonic of an attitude angle: amplitude sin(ω t + phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    pub amplitude_rad: f64,
    pub omega_rad_s: f64,
    pub phase_rad: f64,
}

/// Angle, rate and acceleration of one axis: a sum of harmonics.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AxisMotion {
    pub harmonics: Vec<Harmonic>,
}

impl AxisMotion {
    #[inline]
    fn at(&self, t_s: f64) -> AxisAt<f64> {
        axis_at(
            self.harmonics
                .iter()
                .map(|h| (h.amplitude_rad, h.omega_rad_s, h.phase_rad)),
            t_s,
        )
    }

    /// Shortest period of the axis's harmonics (s), for choosing the integration step.
    pub fn shortest_period_s(&self) -> Option<f64> {
        self.harmonics
            .iter()
            .filter(|h| h.amplitude_rad != 0.0)
            .map(|h| 2.0 * std::f64::consts::PI / h.omega_rad_s)
            .min_by(f64::total_cmp)
    }
}

/// Angle, rate and acceleration of one axis at one instant (one per run of a block).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisAt<T> {
    pub angle_rad: T,
    pub rate_rad_s: T,
    pub acc_rad_s2: T,
}

/// Σ a sin(ω t + φ) over the harmonics (a, ω, φ), with its first two time derivatives. sin and
/// cos by [`fast_trig::sin_cos`] (the polynomial in vector registers for a block; libm beyond
/// its range), so a block of runs and one run compute the same bits.
#[inline(always)]
pub fn axis_at<T: Real>(harmonics: impl Iterator<Item = (T, T, T)>, t_s: T) -> AxisAt<T> {
    let zero = T::splat(0.0);
    let (mut a, mut r, mut acc) = (zero, zero, zero);
    for (amplitude, omega, phase) in harmonics {
        let sc = fast_trig::sin_cos(omega * t_s + phase);
        let amp_omega = amplitude * omega;
        a = a + amplitude * sc.sin;
        r = r + amp_omega * sc.cos;
        acc = acc - amp_omega * omega * sc.sin;
    }
    AxisAt {
        angle_rad: a,
        rate_rad_s: r,
        acc_rad_s2: acc,
    }
}

/// The seaway's effect at the compass at one instant (one per run of a block).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SeaMotion<T = f64> {
    /// Yaw of the hull about its course (adds to the ship's head), as its sine and cosine.
    pub yaw: Angle<T>,
    /// Its rate.
    pub yaw_rate_rad_s: T,
    /// Acceleration of the compass in the level course frame (forward, starboard, down).
    pub accel_forward_m_s2: T,
    pub accel_starboard_m_s2: T,
    pub accel_down_m_s2: T,
}

/// An elementary rotation by θ about one FRD axis, which turns the plane of the other two
/// components (p, q) as (p, q) → (p cos θ − q sin θ, p sin θ + q cos θ): about x (p, q) =
/// (y, z), about y (z, x), about z (x, y) (the matrices of Guo 1985 §1-3), with the angle's
/// rate θ̇ and acceleration θ̈. It applies R, Ṙ = θ̇ R′ and R̈ = θ̈ R′ + θ̇² R″ to a vector, where
/// R′ turns the plane by θ + 90° and R″ = −R on it (both zero on the axis).
#[derive(Clone, Copy)]
struct AxisTurn<T> {
    angle: Angle<T>,
    rate: T,
    acc: T,
    p: usize,
    q: usize,
}

impl<T: Real> AxisTurn<T> {
    #[inline(always)]
    fn new(at: &AxisAt<T>, p: usize, q: usize) -> Self {
        AxisTurn {
            angle: fast_trig::sin_cos(at.angle_rad),
            rate: at.rate_rad_s,
            acc: at.acc_rad_s2,
            p,
            q,
        }
    }

    /// (R v on the plane, R′ v on the plane).
    #[inline(always)]
    fn plane(&self, v: &[T; 3]) -> ([T; 2], [T; 2]) {
        let (s, c) = (self.angle.sin, self.angle.cos);
        let (vp, vq) = (v[self.p], v[self.q]);
        let turned = [c * vp - s * vq, s * vp + c * vq];
        ([turned[0], turned[1]], [-turned[1], turned[0]])
    }

    /// R v.
    #[inline(always)]
    fn rotate(&self, v: &[T; 3]) -> [T; 3] {
        let (turned, _) = self.plane(v);
        let mut out = *v;
        out[self.p] = turned[0];
        out[self.q] = turned[1];
        out
    }

    /// Ṙ v.
    #[inline(always)]
    fn rate_of(&self, v: &[T; 3]) -> [T; 3] {
        let (_, d) = self.plane(v);
        let mut out = [T::splat(0.0); 3];
        out[self.p] = d[0] * self.rate;
        out[self.q] = d[1] * self.rate;
        out
    }

    /// R̈ v.
    #[inline(always)]
    fn acc_of(&self, v: &[T; 3]) -> [T; 3] {
        let (turned, d) = self.plane(v);
        let rate2 = self.rate * self.rate;
        let mut out = [T::splat(0.0); 3];
        out[self.p] = d[0] * self.acc - turned[0] * rate2;
        out[self.q] = d[1] * self.acc - turned[1] * rate2;
        out
    }
}

#[inline(always)]
fn add3<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn twice3<T: Real>(a: [T; 3]) -> [T; 3] {
    [a[0] * 2.0, a[1] * 2.0, a[2] * 2.0]
}

/// The seaway's motion at the compass from the three axes' angles, rates and accelerations and
/// the lever arm r (FRD, m): the hull's attitude R = Z Y X (yaw, pitch, roll) moves the compass
/// to R r, so its acceleration is R̈ r, by the product rule
/// R̈ r = Z̈ (Y X r) + Z (Ÿ X r + Y Ẍ r + 2 Ẏ Ẋ r) + 2 Ż (Ẏ X r + Y Ẋ r),
/// each term an elementary rotation (or its derivative) applied to a vector, right to left.
/// `yaw` None: a seaway without yaw.
#[inline(always)]
pub fn sea_motion_at<T: Real>(
    roll: &AxisAt<T>,
    pitch: &AxisAt<T>,
    yaw: Option<&AxisAt<T>>,
    lever_arm_frd_m: &[T; 3],
) -> SeaMotion<T> {
    let x = AxisTurn::new(roll, 1, 2);
    let y = AxisTurn::new(pitch, 2, 0);
    let r = lever_arm_frd_m;
    let (xr, xr_dot, xr_ddot) = (x.rotate(r), x.rate_of(r), x.acc_of(r));
    let yxr = y.rotate(&xr);
    let second = add3(
        add3(y.acc_of(&xr), y.rotate(&xr_ddot)),
        twice3(y.rate_of(&xr_dot)),
    );
    // Without yaw (Z = I, Ż = Z̈ = 0) the sum is its middle term: the same values as the
    // rotation by sin 0 = 0, cos 0 = 1 gives, without its sine and cosine.
    let (a, yaw_angle) = match yaw {
        None => (
            second,
            Angle {
                sin: T::splat(0.0),
                cos: T::splat(1.0),
            },
        ),
        Some(yaw) => {
            let z = AxisTurn::new(yaw, 0, 1);
            let first = add3(y.rate_of(&xr), y.rotate(&xr_dot));
            let a = add3(
                add3(z.acc_of(&yxr), z.rotate(&second)),
                twice3(z.rate_of(&first)),
            );
            (a, z.angle)
        }
    };
    SeaMotion {
        yaw: yaw_angle,
        yaw_rate_rad_s: yaw.map_or(T::splat(0.0), |y| y.rate_rad_s),
        accel_forward_m_s2: a[0],
        accel_starboard_m_s2: a[1],
        accel_down_m_s2: a[2],
    }
}

/// Roll, pitch and yaw with the compass's lever arm.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaState {
    pub roll: AxisMotion,
    pub pitch: AxisMotion,
    pub yaw: AxisMotion,
    /// Compass position from the rotation centre in FRD (m): forward, starboard, down.
    pub lever_arm_frd_m: Vector3<f64>,
}

impl SeaState {
    pub fn at(&self, t_s: f64) -> SeaMotion {
        let r = &self.lever_arm_frd_m;
        sea_motion_at(
            &self.roll.at(t_s),
            &self.pitch.at(t_s),
            (!self.yaw.harmonics.is_empty())
                .then(|| self.yaw.at(t_s))
                .as_ref(),
            &[r[0], r[1], r[2]],
        )
    }

    /// Shortest period of any harmonic (s).
    pub fn shortest_period_s(&self) -> Option<f64> {
        [&self.roll, &self.pitch, &self.yaw]
            .iter()
            .filter_map(|a| a.shortest_period_s())
            .min_by(f64::total_cmp)
    }
}

/// Harmonics of an irregular sea for one axis: `n` components equally spaced over
/// [0.5, 3] ω_p of a Pierson–Moskowitz-shaped spectrum S(ω) ∝ ω⁻⁵ exp(−1.25 (ω_p/ω)⁴), scaled so
/// that the significant amplitude (2σ of the angle) is `significant_rad`, with the given
/// random phases.
pub fn irregular_axis(significant_rad: f64, peak_period_s: f64, phases_rad: &[f64]) -> AxisMotion {
    let n = phases_rad.len();
    let wp = 2.0 * std::f64::consts::PI / peak_period_s;
    let (lo, hi) = (0.5 * wp, 3.0 * wp);
    let dw = (hi - lo) / n as f64;
    let omegas: Vec<f64> = (0..n).map(|i| lo + (i as f64 + 0.5) * dw).collect();
    let spectrum: Vec<f64> = omegas
        .iter()
        .map(|&w| w.powi(-5) * (-1.25 * (wp / w).powi(4)).exp())
        .collect();
    // σ² = Σ a_i²/2 with a_i ∝ √S_i: scale to σ = significant/2.
    let total: f64 = spectrum.iter().sum::<f64>() * 0.5;
    let sigma = 0.5 * significant_rad;
    let scale = sigma / total.sqrt();
    AxisMotion {
        harmonics: omegas
            .iter()
            .zip(&spectrum)
            .zip(phases_rad)
            .map(|((&w, &s), &phase_rad)| Harmonic {
                amplitude_rad: scale * s.sqrt(),
                omega_rad_s: w,
                phase_rad,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regular(amplitude_rad: f64, period_s: f64) -> AxisMotion {
        AxisMotion {
            harmonics: vec![Harmonic {
                amplitude_rad,
                omega_rad_s: 2.0 * std::f64::consts::PI / period_s,
                phase_rad: 0.0,
            }],
        }
    }

    #[test]
    fn lever_arm_acceleration_matches_finite_differences_of_the_rotated_position() {
        let sea = SeaState {
            roll: regular(0.3, 8.0),
            pitch: regular(0.1, 6.0),
            yaw: regular(0.05, 15.0),
            lever_arm_frd_m: Vector3::new(5.0, -2.0, -12.0),
        };
        let pos = |t: f64| {
            // nalgebra's rotations (right-handed about each axis) as the independent oracle.
            let about = |axis: Vector3<f64>, a: f64| {
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), a)
            };
            let r = about(Vector3::z(), sea.yaw.at(t).angle_rad)
                * about(Vector3::y(), sea.pitch.at(t).angle_rad)
                * about(Vector3::x(), sea.roll.at(t).angle_rad);
            r * sea.lever_arm_frd_m
        };
        for t in [0.3, 2.0, 7.7] {
            let h = 1e-3;
            let fd = (pos(t + h) - pos(t) * 2.0 + pos(t - h)) / (h * h);
            let m = sea.at(t);
            let a = Vector3::new(
                m.accel_forward_m_s2,
                m.accel_starboard_m_s2,
                m.accel_down_m_s2,
            );
            assert!((a - fd).norm() < 1e-4 * fd.norm().max(1.0), "{a} vs {fd}");
            let yaw = sea.yaw.at(t).angle_rad;
            assert!((m.yaw.sin - yaw.sin()).abs() < 1e-15 && (m.yaw.cos - yaw.cos()).abs() < 1e-15);
        }
    }

    #[test]
    fn small_roll_gives_lateral_acceleration_minus_h_roll_acc() {
        // Compass h above the roll axis (z = −h): R_x(φ)(0, 0, −h) = (0, h sin φ, −h cos φ), so
        // for small roll (starboard down positive) the compass moves to starboard: ÿ ≈ h φ̈.
        let (amp, period, h) = (0.01, 10.0, 15.0);
        let sea = SeaState {
            roll: regular(amp, period),
            pitch: Default::default(),
            yaw: Default::default(),
            lever_arm_frd_m: Vector3::new(0.0, 0.0, -h),
        };
        let w = 2.0 * std::f64::consts::PI / period;
        let t = 1.3;
        let roll_acc = -amp * w * w * (w * t).sin();
        assert!((sea.at(t).accel_starboard_m_s2 - h * roll_acc).abs() < 1e-3 * (h * amp * w * w));
    }

    #[test]
    fn irregular_sea_has_the_requested_significant_amplitude() {
        let phases: Vec<f64> = (0..40).map(|i| i as f64 * 2.39996).collect();
        let axis = irregular_axis(0.2, 9.0, &phases);
        let var: f64 = axis
            .harmonics
            .iter()
            .map(|h| h.amplitude_rad.powi(2) / 2.0)
            .sum();
        assert!((2.0 * var.sqrt() - 0.2).abs() < 1e-12);
    }
}
