//! The scripted `human` pilot beneath `noisy` and `laggy` (beyond the SPEC): the published
//! shared-autonomy work's impaired pilots. The study's participants are in [`super::population`].

use super::Checker;
use serde::{Deserialize, Serialize};

/// A human-like pilot on top of the expert: reaction delay, gain errors, motor noise, lapses,
/// and practice. The simulated participants of `mbsc study` are these with drawn parameters.
///
/// The defaults (the `human` pilot, under `noisy` and `laggy`) have no gain error, lapses or
/// learning, and are the smallest of a scan (delay 0, 3, 5, 6, 7, 8, 9, 10, 12 ticks; noise 0,
/// 0.1, 0.2, 0.3) at which neither `noisy` nor `laggy` lands more than half of 100 User Only
/// trials (`mbsc simulate --pilot noisy|laggy --trials 100 --seed 3`). On today's rigid lander
/// the plain expert lands 100 and 75; with 9 ticks of delay `noisy` still lands 53-54; with 10
/// ticks (0.2 s, a typical human reaction time) and noise 0.1 it lands 8 and `laggy` 0. (The
/// scan was made on the jointed lander: 100 and 82, 57-58, 16 and 0.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanParams {
    /// The pilot acts on the state this many ticks old (one tick = 1/50 s of simulated time).
    pub delay_ticks: usize,
    /// Scale of the expert's controller gains (1: the expert's).
    pub gain: f64,
    /// Standard deviation of Gaussian noise added to each stick axis (then clipped to [-1, 1]),
    /// at the first trial.
    pub motor_noise: f64,
    /// Probability that a tick's input is a uniform random one, at the first trial.
    pub lapse: f64,
    /// Fractional improvement of `motor_noise` and `lapse` per trial flown.
    pub learning_rate: f64,
}

impl Default for HumanParams {
    fn default() -> Self {
        Self {
            delay_ticks: 10,
            gain: 1.0,
            motor_noise: 0.1,
            lapse: 0.0,
            learning_rate: 0.0,
        }
    }
}

/// Probability that `noisy` replaces a tick's input.
pub const NOISY_P: f64 = 0.3;
/// Probability that `laggy` repeats the previous input.
pub const LAGGY_P: f64 = 0.8;

/// The scene's `pilots` section: the `human` pilot beneath `noisy` and `laggy`, and the two
/// corruption rates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PilotsConfig {
    /// The `human` pilot (and the one `noisy` and `laggy` wrap).
    pub human: HumanParams,
    /// `noisy`: probability that a tick's input is replaced by a uniform random one (0.3).
    pub noisy_probability: f64,
    /// `laggy`: probability that the previous tick's input is repeated (0.8).
    pub laggy_probability: f64,
}

impl Default for PilotsConfig {
    fn default() -> Self {
        Self {
            human: HumanParams::default(),
            noisy_probability: NOISY_P,
            laggy_probability: LAGGY_P,
        }
    }
}

impl PilotsConfig {
    /// Range checks of the `pilots` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let pi = self;
        c.human("pilots.human", &pi.human);
        c.fraction("pilots.noisy_probability", pi.noisy_probability);
        c.fraction("pilots.laggy_probability", pi.laggy_probability);
    }
}
