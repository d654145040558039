//! Figures of merit of a marine gyrocompass at rest at one latitude, from its nominal
//! parameters (docs/models.md, marine pendulous gyrocompass): the undamped
//! period, the damping ratio and decrement, and how far K is from Schuler tuning. What a
//! reader checks first when a study says which compass it simulates.

use crate::earth::Earth;

/// Undamped natural period 2π/√(u_N(u_N + K/H)) at rest at latitude φ, u_N = Ω cos φ (s).
pub fn undamped_period_s(
    earth: &Earth,
    spin_momentum_n_m_s: f64,
    pendulosity_n_m: f64,
    latitude_rad: f64,
) -> f64 {
    let u_n = earth.rate_rad_s * latitude_rad.cos();
    std::f64::consts::TAU / (u_n * (u_n + pendulosity_n_m / spin_momentum_n_m_s)).sqrt()
}

/// The damping torque a variant applies, as the config gives it (N·m·s or N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    None,
    /// Horizontal-axis damping C (N·m·s): 2ζω_n = C u_N / H.
    Horizontal(f64),
    /// Vertical-axis damping D, or an electric compass's K_v (N·m): 2ζω_n ≈ D / H.
    Vertical(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompassFigures {
    pub period_s: f64,
    /// Damping ratio ζ (0 undamped).
    pub zeta: f64,
    /// Ratio of successive opposite-side swing amplitudes, exp(πζ/√(1 − ζ²)); None when ζ ≥ 1.
    pub decrement: Option<f64>,
    /// K = H g / (R Ω cos φ): the pendulosity that Schuler-tunes this H at φ (N·m).
    pub schuler_pendulosity_n_m: f64,
    /// K / K_Schuler − 1.
    pub schuler_offset: f64,
}

/// A K this far from Schuler tuning is flagged: course and speed changes then leave ballistic
/// transients of the first kind (the deflection no longer equals the change of speed error).
pub const SCHULER_FLAG_FRACTION: f64 = 0.05;

impl CompassFigures {
    pub fn at(
        earth: &Earth,
        spin_momentum_n_m_s: f64,
        pendulosity_n_m: f64,
        damping: Damping,
        latitude_rad: f64,
    ) -> CompassFigures {
        let h = spin_momentum_n_m_s;
        let period_s = undamped_period_s(earth, h, pendulosity_n_m, latitude_rad);
        let omega_n = std::f64::consts::TAU / period_s;
        let u_n = earth.rate_rad_s * latitude_rad.cos();
        let zeta = match damping {
            Damping::None => 0.0,
            Damping::Horizontal(c) => c * u_n / (2.0 * h * omega_n),
            Damping::Vertical(d) => d / (2.0 * h * omega_n),
        };
        let decrement =
            (zeta < 1.0).then(|| (std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp());
        let schuler = earth.schuler_pendulosity_n_m(h, latitude_rad);
        CompassFigures {
            period_s,
            zeta,
            decrement,
            schuler_pendulosity_n_m: schuler,
            schuler_offset: pendulosity_n_m / schuler - 1.0,
        }
    }

    /// Whether K is more than [`SCHULER_FLAG_FRACTION`] off Schuler tuning.
    pub fn off_tuning(&self) -> bool {
        self.schuler_offset.abs() > SCHULER_FLAG_FRACTION
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schuler_tuned_compass_has_the_84_4_min_period_and_horizontal_damping_gives_its_zeta() {
        // Oracle: PHYSICS closed forms. K = H g/(RΩ cos φ) makes T = 2π√(R/g) (84.4 min,
        // to the u_N² term); 2ζω_n = C u_N/H.
        let e = Earth::default();
        let lat = 60f64.to_radians();
        let h = 5.0;
        let k = e.schuler_pendulosity_n_m(h, lat);
        let f = CompassFigures::at(&e, h, k, Damping::Horizontal(136.0), lat);
        assert!(
            (f.period_s / 60.0 - 84.4).abs() < 0.1,
            "{}",
            f.period_s / 60.0
        );
        let u_n = e.rate_rad_s * lat.cos();
        let omega = std::f64::consts::TAU / f.period_s;
        assert!((2.0 * f.zeta * omega - 136.0 * u_n / h).abs() < 1e-12);
        assert!(f.schuler_offset.abs() < 1e-12 && !f.off_tuning());
        let decrement = (std::f64::consts::PI * f.zeta / (1.0 - f.zeta.powi(2)).sqrt()).exp();
        assert_eq!(f.decrement, Some(decrement));
    }

    #[test]
    fn a_pendulosity_tuned_for_45_degrees_is_flagged_at_60() {
        let e = Earth::default();
        let k45 = e.schuler_pendulosity_n_m(5.0, 45f64.to_radians());
        let f = CompassFigures::at(&e, 5.0, k45, Damping::None, 60f64.to_radians());
        // cos 60° / cos 45° − 1 = −29 %.
        assert!((f.schuler_offset - (0.5 / 45f64.to_radians().cos() - 1.0)).abs() < 1e-12);
        assert!(f.off_tuning());
        assert_eq!((f.zeta, f.decrement), (0.0, Some(1.0)));
    }
}
