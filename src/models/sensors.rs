//! Stochastic sensor errors: gyro drift rates and the speed log. Each process is drawn on its own
//! grid of knots, one every noise interval (`study.noise_interval_s`), from its own random
//! stream, and held constant between knots: its path is a function of (seed, stream, time) and
//! not of the integration step, so halving the step changes only the integration error. The
//! integrators end a step at every knot (a held value is then smooth within each step).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// A first-order Gauss–Markov process with stationary std σ and correlation time τ, sampled
/// exactly at knots Δ apart: x_{k+1} = e^{−Δ/τ} x_k + σ √(1 − e^{−2Δ/τ}) w_k.
#[derive(Debug, Clone)]
pub struct GaussMarkov {
    pub value: f64,
    decay: f64,
    drive: f64,
}

impl GaussMarkov {
    /// Starts from the stationary distribution, so the process has no switch-on transient.
    pub fn new(std: f64, tau_s: f64, interval_s: f64, rng: &mut ChaCha8Rng) -> Self {
        let decay = (-interval_s / tau_s).exp();
        let drive = std * (1.0 - decay * decay).sqrt();
        let value = if std > 0.0 {
            std * rng.sample::<f64, _>(StandardNormal)
        } else {
            0.0
        };
        GaussMarkov {
            value,
            decay,
            drive,
        }
    }

    /// True when [`GaussMarkov::step`] leaves the value as it is (no drive: σ = 0).
    pub fn is_steady(&self) -> bool {
        self.drive <= 0.0
    }

    #[inline]
    pub fn step(&mut self, rng: &mut ChaCha8Rng) {
        if self.drive > 0.0 {
            self.value =
                self.decay * self.value + self.drive * rng.sample::<f64, _>(StandardNormal);
        }
    }
}

/// A gyro drift rate: bias + random walk + Gauss–Markov (rad/s).
#[derive(Debug, Clone)]
pub struct DriftProcess {
    bias_rad_s: f64,
    walk_rad_s: f64,
    walk_step_rad_s: f64,
    markov: GaussMarkov,
    rng: ChaCha8Rng,
}

impl DriftProcess {
    /// `walk_intensity` in rad/s/√s: after time t the walk's std is intensity·√t (exactly at
    /// the knots, `interval_s` apart).
    pub fn new(
        bias_rad_s: f64,
        walk_intensity: f64,
        markov_std_rad_s: f64,
        markov_tau_s: f64,
        interval_s: f64,
        mut rng: ChaCha8Rng,
    ) -> Self {
        let markov = GaussMarkov::new(markov_std_rad_s, markov_tau_s, interval_s, &mut rng);
        DriftProcess {
            bias_rad_s,
            walk_rad_s: 0.0,
            walk_step_rad_s: walk_intensity * interval_s.sqrt(),
            markov,
            rng,
        }
    }

    #[inline]
    pub fn value_rad_s(&self) -> f64 {
        self.bias_rad_s + self.walk_rad_s + self.markov.value
    }

    pub fn bias_rad_s(&self) -> f64 {
        self.bias_rad_s
    }

    /// True when [`DriftProcess::step`] neither draws nor changes the value (no random walk,
    /// no Gauss–Markov drive): the drift is its bias at every step.
    pub fn is_steady(&self) -> bool {
        self.walk_step_rad_s <= 0.0 && self.markov.is_steady()
    }

    /// To the next knot.
    #[inline]
    pub fn step(&mut self) {
        if self.walk_step_rad_s > 0.0 {
            self.walk_rad_s += self.walk_step_rad_s * self.rng.sample::<f64, _>(StandardNormal);
        }
        self.markov.step(&mut self.rng);
    }
}

/// Speed log: reading = (1 + k) V_water + bias + Gauss–Markov noise.
#[derive(Debug, Clone)]
pub struct SpeedLog {
    scale_factor: f64,
    bias_m_s: f64,
    noise: GaussMarkov,
    rng: ChaCha8Rng,
}

impl SpeedLog {
    pub fn new(
        scale_factor: f64,
        bias_m_s: f64,
        noise_std_m_s: f64,
        noise_tau_s: f64,
        interval_s: f64,
        mut rng: ChaCha8Rng,
    ) -> Self {
        let noise = GaussMarkov::new(noise_std_m_s, noise_tau_s, interval_s, &mut rng);
        SpeedLog {
            scale_factor,
            bias_m_s,
            noise,
            rng,
        }
    }

    /// 1 + k: the reading is `gain() · V + bias_m_s() + noise_m_s()`, in that order.
    #[inline]
    pub fn gain(&self) -> f64 {
        1.0 + self.scale_factor
    }

    #[inline]
    pub fn bias_m_s(&self) -> f64 {
        self.bias_m_s
    }

    /// True when [`SpeedLog::step`] leaves the reading's noise as it is (no noise drive).
    pub fn is_steady(&self) -> bool {
        self.noise.is_steady()
    }

    /// The noise's value until the next knot.
    #[inline]
    pub fn noise_m_s(&self) -> f64 {
        self.noise.value
    }

    /// To the next knot.
    #[inline]
    pub fn step(&mut self) {
        self.noise.step(&mut self.rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stream_rng;

    #[test]
    fn gauss_markov_keeps_its_stationary_std_and_correlation() {
        let (std, tau, dt) = (2.0, 50.0, 5.0);
        let mut rng = stream_rng(3, "gm", 0);
        let mut gm = GaussMarkov::new(std, tau, dt, &mut rng);
        let n = 400_000;
        let (mut s2, mut lag1) = (0.0, 0.0);
        let mut prev = gm.value;
        for _ in 0..n {
            gm.step(&mut rng);
            s2 += gm.value * gm.value;
            lag1 += gm.value * prev;
            prev = gm.value;
        }
        let var = s2 / n as f64;
        assert!((var.sqrt() - std).abs() < 0.03 * std, "{}", var.sqrt());
        assert!((lag1 / n as f64 / var - (-dt / tau).exp()).abs() < 0.01);
    }

    #[test]
    fn random_walk_std_grows_as_sqrt_time() {
        let (q, dt, steps) = (1e-3, 10.0, 100);
        let runs = 4000;
        let mut s2 = 0.0;
        for r in 0..runs {
            let mut d = DriftProcess::new(0.0, q, 0.0, 1.0, dt, stream_rng(5, "rw", r));
            for _ in 0..steps {
                d.step();
            }
            s2 += d.value_rad_s().powi(2);
        }
        let std = (s2 / runs as f64).sqrt();
        let expected = q * (dt * steps as f64).sqrt();
        assert!(
            (std - expected).abs() < 0.05 * expected,
            "{std} vs {expected}"
        );
    }
}
