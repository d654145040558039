//! Ishlinsky's spatial (two-gyro) gyrocompass, its sensing element and its small oscillations
//! about the Darboux trihedron (Ishlinsky 1958, eq. (1) and section 9°).
//!
//! The element carries two gyros of angular momentum B each, their spin axes at ±σ from the
//! element's y axis; mass m, centre of gravity a below the suspension point. Ideally
//! 2B cos σ = m a v (Ishlinsky 1958, eq. (1)), v the speed of the suspension point relative to the
//! non-rotating sphere S, so σ measures v.
//!
//! Non-ideal initial conditions (9°): the element oscillates about the Darboux trihedron. In
//! the precessional approximation (constant v, g − v²/R ≈ g) the element's small rotations
//! relative to Darboux, θ₁, θ₂ (tilts about x, y), θ₃ (about z, the radius), and the speed
//! ratio χ = tan σ₀ δσ = −δv_ind/v obey, with p = θ₁ + iθ₂, q = θ₃ + iχ and Ω = ω_z:
//!
//! ```text
//!   ṗ = −iΩ p − (v/R) q,     q̇ = (g/v) p − iΩ q
//! ```
//!
//! whose modes are e^{−iΩt} e^{±iω_s t}: frequencies ω_s ∓ Ω, ω_s = √(g/R), Ω = U sin φ at rest
//! (Ishlinsky 1958, 9°). θ₃ enters the azimuth fed to the integrator fully; χ changes the indicated
//! speed to v (1 − χ). Tilts barely affect the azimuth (second order), as Ishlinsky notes.

/// Sensing-element constants: B (N·m·s), m (kg), a (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingElement {
    pub gyro_momentum_n_m_s: f64,
    pub mass_kg: f64,
    pub arm_m: f64,
}

impl SensingElement {
    /// cos σ = m a v / (2B) (Ishlinsky 1958, eq. (1)); `None` when v is beyond the element's range.
    #[inline]
    pub fn cos_sigma(&self, speed_m_s: f64) -> Option<f64> {
        let c = self.mass_kg * self.arm_m * speed_m_s / (2.0 * self.gyro_momentum_n_m_s);
        (c.abs() < 1.0).then_some(c)
    }

    /// The speed an instrument built to these constants infers from σ: v = 2B cos σ/(m a).
    #[inline]
    pub fn speed_from_cos_sigma(&self, cos_sigma: f64) -> f64 {
        2.0 * self.gyro_momentum_n_m_s * cos_sigma / (self.mass_kg * self.arm_m)
    }
}

/// Rates of (θ₁, θ₂, θ₃, χ) for the element's oscillation about the Darboux trihedron:
/// θ̇₁ = Ωθ₂ − (v/R)θ₃, θ̇₂ = −Ωθ₁ − (v/R)χ, θ̇₃ = (g/v)θ₁ + Ωχ, χ̇ = (g/v)θ₂ − Ωθ₃
/// (the real and imaginary parts of ṗ = −iΩp − (v/R)q, q̇ = (g/v)p − iΩq).
#[inline]
pub fn oscillation_rates(
    theta: [f64; 4],
    omega_z_rad_s: f64,
    v_over_r: f64,
    g_over_v: f64,
) -> [f64; 4] {
    let [t1, t2, t3, chi] = theta;
    [
        omega_z_rad_s * t2 - v_over_r * t3,
        -omega_z_rad_s * t1 - v_over_r * chi,
        g_over_v * t1 + omega_z_rad_s * chi,
        g_over_v * t2 - omega_z_rad_s * t3,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigma_and_speed_invert_each_other() {
        let e = SensingElement {
            gyro_momentum_n_m_s: 7.0,
            mass_kg: 5.0,
            arm_m: 0.005,
        };
        let c = e.cos_sigma(330.0).unwrap();
        assert!((e.speed_from_cos_sigma(c) - 330.0).abs() < 1e-12);
        assert!(e.cos_sigma(3000.0).is_none());
    }

    #[test]
    fn oscillation_conserves_the_mode_invariant_when_v_and_omega_are_constant() {
        // |p|²(g/v) + |q|²(v/R) is conserved by ṗ = −iΩp − (v/R)q, q̇ = (g/v)p − iΩq.
        let (om, vr, gv) = (5e-5, 5e-5, 0.03);
        let inv = |x: [f64; 4]| gv * (x[0] * x[0] + x[1] * x[1]) + vr * (x[2] * x[2] + x[3] * x[3]);
        let mut x = [1e-3, -2e-4, 5e-4, 1e-5];
        let i0 = inv(x);
        for k in 0..20_000 {
            crate::integrate::rk4_step(&mut x, k as f64, 1.0, &mut |_, s| {
                oscillation_rates(*s, om, vr, gv)
            });
        }
        assert!((inv(x) / i0 - 1.0).abs() < 1e-9);
    }
}
