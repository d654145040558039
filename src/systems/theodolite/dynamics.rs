//! Precession equations of the tape-suspended pendulous gyro (Wang 1986) in the engine frame,
//! and the closed forms of their linearisation.
//!
//! # Frames and the sign mapping
//!
//! Wang's oriented frame is ξ₀ east, η₀ north, ζ₀ up; its Résal frame Oxyz follows from
//! a rotation α about ζ₀ and then β about x, so the spin axis is
//! y = (−sin α cos β, cos α cos β, sin β): Wang's **α > 0 turns the north end WEST**, and
//! β > 0 raises it. The engine (like the marine compass; docs/models.md)
//! measures azimuth **positive EAST**, so everywhere here
//!
//! ```text
//! α_engine = −α_Wang,   β_engine = β_Wang,   A₀_engine = −A₀_Wang.
//! ```
//!
//! Wang's labels in (2.7) are swapped (Ω × H y = −HΩ_z x + HΩ_x z, so HΩ_x balances the
//! z torque and −HΩ_z the x torque); its equations (2.6), (3.1) and (4.3) pair them correctly,
//! and those are what is implemented.
//!
//! # Equations
//!
//! Seed eq. (4.3) (gravity + tape torsion + air damping; (2.6) is n = D_B = 0, (3.1) is
//! n = 0), with the tape zero A₀ off north (torsion torque −D_B(α − A₀)), mapped to the
//! engine frame:
//!
//! ```text
//! H β̇ − n α̇          = H ωc sin α + D_B (α − A₀)                     (x: HΩ_x = M_z)
//! H cos β α̇ + n β̇    = H ωs cos β − (H ωc cos α + P·a) sin β          (z: −HΩ_z = M_x)
//! ```
//!
//! with ωc = Ω cos φ, ωs = Ω sin φ. Both equations are linear in the rates, so they are solved
//! for α̇, β̇ exactly (determinant n² + H² cos β). The linearised form is Wang's eq. (4.4)
//! (sin α → α, cos α → 1, sin β → β, cos β → 1), solved the same way.

use serde::Serialize;

/// Which form of Wang's equations to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Equations {
    /// Seed eq. (4.3) with its sin/cos terms (valid for release offsets of tens of degrees).
    Full,
    /// Seed eq. (4.4): the small-angle linearisation.
    Linear,
}

/// The instrument at its site for one run, SI and engine frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyro {
    /// H, spin angular momentum (N·m·s).
    pub h_n_m_s: f64,
    /// P·a, weight × distance of the centre of gravity below the suspension point (N·m).
    pub pa_n_m: f64,
    /// D_B, tape torsion coefficient (N·m/rad).
    pub d_n_m_rad: f64,
    /// n, air damping coefficient (N·m·s/rad).
    pub n_n_m_s_rad: f64,
    /// A₀, azimuth of the tape's zero (untwisted) position, east of north (rad).
    pub tape_zero_rad: f64,
    /// ωc = Ω cos φ (rad/s).
    pub wc_rad_s: f64,
    /// ωs = Ω sin φ (rad/s).
    pub ws_rad_s: f64,
}

impl Gyro {
    pub fn new(
        h_n_m_s: f64,
        pa_n_m: f64,
        d_n_m_rad: f64,
        n_n_m_s_rad: f64,
        tape_zero_rad: f64,
        earth_rate_rad_s: f64,
        latitude_rad: f64,
    ) -> Gyro {
        let (s, c) = latitude_rad.sin_cos();
        Gyro {
            h_n_m_s,
            pa_n_m,
            d_n_m_rad,
            n_n_m_s_rad,
            tape_zero_rad,
            wc_rad_s: earth_rate_rad_s * c,
            ws_rad_s: earth_rate_rad_s * s,
        }
    }

    /// (α̇, β̇) of Wang's eq. (4.3) (`Full`) or (4.4) (`Linear`), engine frame; see the module doc.
    #[inline]
    pub fn rates(&self, eq: Equations, alpha: f64, beta: f64) -> [f64; 2] {
        let (sa, ca, sb, cb) = match eq {
            Equations::Full => {
                let (sa, ca) = alpha.sin_cos();
                let (sb, cb) = beta.sin_cos();
                (sa, ca, sb, cb)
            }
            Equations::Linear => (alpha, 1.0, beta, 1.0),
        };
        let (h, n) = (self.h_n_m_s, self.n_n_m_s_rad);
        // Right-hand sides of the x and z equations (Wang (4.3), engine frame).
        let r1 = h * self.wc_rad_s * sa + self.d_n_m_rad * (alpha - self.tape_zero_rad);
        let r2 = h * self.ws_rad_s * cb - (h * self.wc_rad_s * ca + self.pa_n_m) * sb;
        // [−n  H; H cos β  n] (α̇, β̇)ᵀ = (r1, r2)ᵀ
        let inv_det = 1.0 / (n * n + h * h * cb);
        [
            (h * r2 - n * r1) * inv_det,
            (n * r2 + h * cb * r1) * inv_det,
        ]
    }

    /// λ = D_B / (H Ω cos φ): the torsion-to-directive torque ratio of the torsion correction.
    pub fn lambda(&self) -> f64 {
        self.d_n_m_rad / (self.h_n_m_s * self.wc_rad_s)
    }

    /// The linear swing's closed forms (Wang (2.9), (3.3), (4.4) eliminated exactly).
    pub fn linear_swing(&self) -> LinearSwing {
        let h = self.h_n_m_s;
        let a = self.wc_rad_s + self.d_n_m_rad / h; // ωc + D_B/H
        let p = self.wc_rad_s + self.pa_n_m / h; // ωc + Pa/H
        let nu = self.n_n_m_s_rad / h; // n/H
                                       // Seed, unnumbered equation after (4.8): exact elimination of (4.4),
                                       // (1 + n²/H²) α̈ + (n/H)(2ωc + D_B/H + Pa/H) α̇ + (ωc + D_B/H)(ωc + Pa/H) α = 0.
        let k1_sq = a * p; // Wang (3.3)
        let omega0_sq = k1_sq / (1.0 + nu * nu);
        let mu = nu * (a + p) / (2.0 * (1.0 + nu * nu));
        let damped_sq = omega0_sq - mu * mu;
        LinearSwing {
            k1_rad_s: k1_sq.sqrt(),
            mu_per_s: mu,
            wang_mu_per_s: nu * self.wc_rad_s, // Wang (4.9): μ = (n/H) Ω cos φ
            damped_rad_s: if damped_sq > 0.0 {
                damped_sq.sqrt()
            } else {
                f64::NAN
            },
            beta_star_rad: self.ws_rad_s / p, // Wang (2.9)
            alpha_star_rad: self.d_n_m_rad * self.tape_zero_rad / (h * a), // (Hωc + D_B)α* = D_B A₀
            ellipse_ratio: (a / p).sqrt(),
        }
    }

    /// Exact equilibrium (α*, β*) of the chosen equations: Newton on the two rate equations
    /// (the linear closed form is the first guess; two or three iterations suffice).
    pub fn equilibrium(&self, eq: Equations) -> [f64; 2] {
        let s = self.linear_swing();
        let mut x = [s.alpha_star_rad, s.beta_star_rad];
        if eq == Equations::Linear {
            return x;
        }
        let h = self.h_n_m_s;
        for _ in 0..8 {
            // r1(α) = 0 and r2(α, β) = 0 of the module doc.
            let (sa, ca) = x[0].sin_cos();
            let f1 = h * self.wc_rad_s * sa + self.d_n_m_rad * (x[0] - self.tape_zero_rad);
            let df1 = h * self.wc_rad_s * ca + self.d_n_m_rad;
            x[0] -= f1 / df1;
            let ca = x[0].cos();
            x[1] = (h * self.ws_rad_s).atan2(h * self.wc_rad_s * ca + self.pa_n_m);
        }
        x
    }
}

/// Closed forms of the linearised swing (Wang (4.4) eliminated exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSwing {
    /// k₁ = √((ωc + D_B/H)(ωc + Pa/H)), Wang (3.3); k of (2.8) when D_B = 0.
    pub k1_rad_s: f64,
    /// Exact decay rate of the eliminated equation: μ = (n/H)(2ωc + D_B/H + Pa/H)/(2(1 + n²/H²)).
    pub mu_per_s: f64,
    /// Wang's simplified μ = (n/H) Ω cos φ of (4.9), kept for comparison only: it drops the
    /// dominant (n/H)(Pa/H) term and is ~(Pa/H)/(2ωc) ≈ 10⁴ times too small.
    pub wang_mu_per_s: f64,
    /// Damped frequency √(k₁²/(1 + n²/H²) − μ²) (the exact form of (4.11)); NaN if overdamped.
    pub damped_rad_s: f64,
    /// Equilibrium tilt β* = ωs/(ωc + Pa/H), Wang (2.9).
    pub beta_star_rad: f64,
    /// Centre of swing with the tape zero off north: α* = D_B A₀/(Hωc + D_B).
    pub alpha_star_rad: f64,
    /// Ellipse axis ratio b/c = √((ωc + D_B/H)/(ωc + Pa/H)); = ωc/k of (2.9) when D_B = 0.
    /// (Wang's j₁ = ωc/k₁ of (3.4) is wrong with torsion: β̇ = (ωc + D_B/H)α.)
    pub ellipse_ratio: f64,
}

impl LinearSwing {
    /// Swing period 2π/ω_d (Wang (2.10), (3.5), (4.11) with their exact frequencies).
    pub fn period_s(&self) -> f64 {
        std::f64::consts::TAU / self.damped_rad_s
    }

    /// Free amplitude of the linear swing released at (α₀, β₀): √(x₀² + (ẋ₀/ω)²) with
    /// x₀ = α₀ − α*, ẋ₀ from (4.4) at the release (damping's phase term neglected).
    pub fn release_amplitude_rad(&self, g: &Gyro, alpha0_rad: f64, beta0_rad: f64) -> f64 {
        let x0 = alpha0_rad - self.alpha_star_rad;
        let v0 = g.rates(Equations::Linear, alpha0_rad, beta0_rad)[0];
        (x0 * x0 + (v0 / self.damped_rad_s).powi(2)).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gyro(d: f64, n: f64, a0: f64) -> Gyro {
        Gyro::new(0.3, 0.9, d, n, a0, 7.292115e-5, 40f64.to_radians())
    }

    #[test]
    fn full_and_linear_rates_agree_for_small_angles_and_vanish_at_equilibrium() {
        let g = gyro(4e-7, 2e-5, 0.01);
        for eq in [Equations::Full, Equations::Linear] {
            let e = g.equilibrium(eq);
            let r = g.rates(eq, e[0], e[1]);
            assert!(r[0].abs() < 1e-17 && r[1].abs() < 1e-17, "{eq:?}: {r:?}");
        }
        let (a, b) = (1e-4, 2e-6);
        let f = g.rates(Equations::Full, a, b);
        let l = g.rates(Equations::Linear, a, b);
        assert!((f[0] - l[0]).abs() < 1e-9 * l[0].abs().max(1e-12));
        assert!((f[1] - l[1]).abs() < 1e-7 * l[1].abs());
    }

    #[test]
    fn engine_rates_are_wangs_with_alpha_mirrored() {
        // Wang's (4.3) in Wang's own frame (α west +), solved for its rates:
        //   H β̇ + n α̇ = −D_B(α − A₀) − H ωc sin α
        //   H cos β α̇ − n β̇ = (H ωc cos α + P·a) sin β − H ωs cos β
        let g = gyro(4e-7, 2e-5, 0.01);
        let (h, n) = (g.h_n_m_s, g.n_n_m_s_rad);
        let wang = |al: f64, be: f64, a0: f64| {
            let q1 = -g.d_n_m_rad * (al - a0) - h * g.wc_rad_s * al.sin();
            let q2 = (h * g.wc_rad_s * al.cos() + g.pa_n_m) * be.sin() - h * g.ws_rad_s * be.cos();
            let det = n * n + h * h * be.cos();
            [(n * q1 + h * q2) / det, (h * be.cos() * q1 - n * q2) / det]
        };
        for (al, be) in [(0.3, 0.002), (-0.05, -1e-4), (1.2, 0.01)] {
            let e = g.rates(Equations::Full, al, be);
            let s = wang(-al, be, -g.tape_zero_rad);
            assert!(
                (e[0] + s[0]).abs() < 1e-15 && (e[1] - s[1]).abs() < 1e-15,
                "{e:?} {s:?}"
            );
        }
        // East + : an axis east of north rises (β̇ = ωc α), a raised one precesses west.
        let up = g.rates(Equations::Full, 0.01, g.linear_swing().beta_star_rad);
        let west = g.rates(Equations::Full, 0.0, 1e-4);
        assert!(up[1] > 0.0 && west[0] < 0.0);
    }

    #[test]
    fn rates_solve_both_of_wangs_equations() {
        // Put the solved rates back into (4.3), engine frame.
        let g = gyro(4e-7, 2e-5, 0.01);
        let (al, be) = (0.3_f64, 0.002_f64);
        let [ad, bd] = g.rates(Equations::Full, al, be);
        let (h, n) = (g.h_n_m_s, g.n_n_m_s_rad);
        let e1 = h * bd - n * ad - h * g.wc_rad_s * al.sin() - g.d_n_m_rad * (al - g.tape_zero_rad);
        let e2 = h * be.cos() * ad + n * bd - h * g.ws_rad_s * be.cos()
            + (h * g.wc_rad_s * al.cos() + g.pa_n_m) * be.sin();
        assert!(e1.abs() < 1e-18 && e2.abs() < 1e-15, "{e1} {e2}");
    }
}
