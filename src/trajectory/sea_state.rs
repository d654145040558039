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

use nalgebra::{Matrix3, Vector3};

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
    fn at(&self, t_s: f64) -> (f64, f64, f64) {
        let (mut a, mut r, mut acc) = (0.0, 0.0, 0.0);
        for h in &self.harmonics {
            let (s, c) = (h.omega_rad_s * t_s + h.phase_rad).sin_cos();
            a += h.amplitude_rad * s;
            r += h.amplitude_rad * h.omega_rad_s * c;
            acc -= h.amplitude_rad * h.omega_rad_s * h.omega_rad_s * s;
        }
        (a, r, acc)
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

/// The seaway's effect at the compass at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SeaMotion {
    /// Yaw of the hull about its course (adds to the ship's head).
    pub yaw_rad: f64,
    /// Its rate.
    pub yaw_rate_rad_s: f64,
    /// Acceleration of the compass in the level course frame (forward, starboard, down).
    pub accel_forward_m_s2: f64,
    pub accel_starboard_m_s2: f64,
    pub accel_down_m_s2: f64,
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

/// R(θ) about one axis, dR/dθ and d²R/dθ² for an elementary rotation.
fn rotation_x(a: f64) -> [Matrix3<f64>; 3] {
    let (s, c) = a.sin_cos();
    [
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Matrix3::new(0.0, 0.0, 0.0, 0.0, -s, -c, 0.0, c, -s),
        Matrix3::new(0.0, 0.0, 0.0, 0.0, -c, s, 0.0, -s, -c),
    ]
}

fn rotation_y(a: f64) -> [Matrix3<f64>; 3] {
    let (s, c) = a.sin_cos();
    [
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Matrix3::new(-s, 0.0, c, 0.0, 0.0, 0.0, -c, 0.0, -s),
        Matrix3::new(-c, 0.0, -s, 0.0, 0.0, 0.0, s, 0.0, -c),
    ]
}

fn rotation_z(a: f64) -> [Matrix3<f64>; 3] {
    let (s, c) = a.sin_cos();
    [
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0),
        Matrix3::new(-c, s, 0.0, -s, -c, 0.0, 0.0, 0.0, 0.0),
    ]
}

/// (R, Ṙ, R̈) of one axis from the elementary matrices and the angle's rate and acceleration.
fn with_rates(m: [Matrix3<f64>; 3], rate: f64, acc: f64) -> [Matrix3<f64>; 3] {
    [m[0], m[1] * rate, m[2] * (rate * rate) + m[1] * acc]
}

impl SeaState {
    pub fn at(&self, t_s: f64) -> SeaMotion {
        let (roll, roll_rate, roll_acc) = self.roll.at(t_s);
        let (pitch, pitch_rate, pitch_acc) = self.pitch.at(t_s);
        let (yaw, yaw_rate, yaw_acc) = self.yaw.at(t_s);
        let x = with_rates(rotation_x(roll), roll_rate, roll_acc);
        let y = with_rates(rotation_y(pitch), pitch_rate, pitch_acc);
        let z = with_rates(rotation_z(yaw), yaw_rate, yaw_acc);
        // R̈ of R = Z Y X by the product rule.
        let r_ddot = z[2] * y[0] * x[0]
            + z[0] * y[2] * x[0]
            + z[0] * y[0] * x[2]
            + (z[1] * y[1] * x[0] + z[1] * y[0] * x[1] + z[0] * y[1] * x[1]) * 2.0;
        let a = r_ddot * self.lever_arm_frd_m;
        SeaMotion {
            yaw_rad: yaw,
            yaw_rate_rad_s: yaw_rate,
            accel_forward_m_s2: a[0],
            accel_starboard_m_s2: a[1],
            accel_down_m_s2: a[2],
        }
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
            let r = rotation_z(sea.yaw.at(t).0)[0]
                * rotation_y(sea.pitch.at(t).0)[0]
                * rotation_x(sea.roll.at(t).0)[0];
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
