//! One run's voyage from the config: sampled start, manoeuvre limits, legs, random legs and
//! current. Every system that sails the vessel draws it here, so all of them see the same
//! voyage in the same run (the draws are keyed by parameter path, not by order).

use super::config::{CurrentConfig, HarmonicConfig, SeaConfig, VesselConfig};
use super::random_voyage::extend_with_random_legs;
use super::{Leg, VoyageProfile};
use crate::sampling::ImpossibleDraw;
use crate::sampling::{stream_rng, Sampler};

/// A run's voyage in SI.
#[derive(Debug, Clone)]
pub struct Voyage {
    pub profile: VoyageProfile,
    pub start_latitude_rad: f64,
    pub start_longitude_rad: f64,
    pub current_north_m_s: f64,
    pub current_east_m_s: f64,
}

pub fn draw_voyage(
    vessel: &VesselConfig,
    current: &CurrentConfig,
    duration_s: f64,
    sampler: &mut Sampler,
) -> Result<Voyage, ImpossibleDraw> {
    let set_rad = sampler.draw(&current.set_deg)?;
    let drift_m_s = sampler.draw(&current.drift_kn)?;
    let start_latitude_rad = sampler.draw(&vessel.start_latitude_deg)?;
    let start_longitude_rad = sampler.draw(&vessel.start_longitude_deg)?;
    let turn_rate = sampler.draw(&vessel.turn_rate_deg_s)?;
    let accel = sampler.draw(&vessel.acceleration_m_s2)?;
    let mut legs = Vec::with_capacity(vessel.legs.len() + 8);
    let mut start_s = 0.0;
    for leg in &vessel.legs {
        let course_rad = sampler.draw(&leg.course_deg)?;
        let speed_m_s = sampler.draw(&leg.speed_kn)?;
        let duration_s = sampler.draw(&leg.duration_h)?;
        legs.push(Leg {
            start_s,
            course_rad,
            speed_m_s,
            turn: leg.turn,
        });
        start_s += duration_s;
    }
    if let Some(rv) = &vessel.random_voyage {
        let mut rng = stream_rng(sampler.study_seed(), "vessel.random_voyage", sampler.run());
        extend_with_random_legs(&mut legs, start_s, rv, duration_s, &mut rng);
    }
    Ok(Voyage {
        profile: VoyageProfile::new(&legs, turn_rate, accel),
        start_latitude_rad,
        start_longitude_rad,
        current_north_m_s: drift_m_s * set_rad.cos(),
        current_east_m_s: drift_m_s * set_rad.sin(),
    })
}

/// One run's seaway from the config: each harmonic's amplitude, period and phase, the irregular
/// sea's components with phases from the run's stream `sea.irregular`, and the lever arm.
pub fn draw_sea(
    cfg: &SeaConfig,
    sampler: &mut Sampler,
) -> Result<super::sea_state::SeaState, ImpossibleDraw> {
    use super::sea_state::{irregular_axis, AxisMotion, Harmonic};
    use rand::Rng;
    let axis =
        |harmonics: &[HarmonicConfig], s: &mut Sampler| -> Result<AxisMotion, ImpossibleDraw> {
            let mut out = Vec::with_capacity(harmonics.len());
            for h in harmonics {
                let period_s = s.draw(&h.period_s)?;
                out.push(Harmonic {
                    amplitude_rad: s.draw(&h.amplitude_deg)?,
                    omega_rad_s: std::f64::consts::TAU / period_s,
                    phase_rad: s.draw(&h.phase_deg)?,
                });
            }
            Ok(AxisMotion { harmonics: out })
        };
    let mut roll = axis(&cfg.roll, sampler)?;
    let mut pitch = axis(&cfg.pitch, sampler)?;
    let yaw = axis(&cfg.yaw, sampler)?;
    if let Some(irr) = &cfg.irregular {
        let mut rng = stream_rng(sampler.study_seed(), "sea.irregular", sampler.run());
        let mut phases = |n: usize| -> Vec<f64> {
            (0..n)
                .map(|_| rng.random::<f64>() * std::f64::consts::TAU)
                .collect()
        };
        let (roll_phases, pitch_phases) = (phases(irr.components), phases(irr.components));
        let peak_period_s = sampler.draw(&irr.peak_period_s)?;
        let roll_sig = sampler.draw(&irr.roll_significant_amplitude_deg)?;
        let pitch_sig = sampler.draw(&irr.pitch_significant_amplitude_deg)?;
        roll.harmonics
            .extend(irregular_axis(roll_sig, peak_period_s, &roll_phases).harmonics);
        pitch
            .harmonics
            .extend(irregular_axis(pitch_sig, peak_period_s, &pitch_phases).harmonics);
    }
    // FRD: up is −z.
    let lever_arm_frd_m = nalgebra::Vector3::new(
        sampler.draw(&cfg.lever_arm_forward_m)?,
        sampler.draw(&cfg.lever_arm_starboard_m)?,
        -sampler.draw(&cfg.lever_arm_up_m)?,
    );
    Ok(super::sea_state::SeaState {
        roll,
        pitch,
        yaw,
        lever_arm_frd_m,
    })
}
