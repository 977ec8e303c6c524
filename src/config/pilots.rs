//! The simulated people (beyond the SPEC): the scripted `human` pilot beneath `noisy` and
//! `laggy`, and the population of simulated study participants.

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

/// One participant's parameters: a [`HumanParams`] human.
pub type ParticipantParams = HumanParams;

/// The population's centre: a novice who lands alone about 1 trial in 10. Measured with
/// `mbsc study --participants 8 --variant nonlinear --seed 2`: User Only blocks 1.4 of 10 on
/// average, 2% of the training and data-collection trials; with a 11-tick delay it was 0.25 of
/// 10, with lapses of 0.35 and noise 0.15 it was 2.1.
pub const NOVICE: ParticipantParams = ParticipantParams {
    delay_ticks: 10,
    gain: 1.0,
    motor_noise: 0.2,
    lapse: 0.4,
    learning_rate: 0.005,
};

/// Spread of the population around [`NOVICE`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PopulationConfig {
    pub centre: ParticipantParams,
    /// Standard deviation of the delay, ticks.
    pub delay_sd: f64,
    /// Standard deviation of the gain scale.
    pub gain_sd: f64,
    /// Motor noise and lapse vary by this factor (log-normal, sd of the log).
    pub log_sd: f64,
    /// Learning rates are drawn from U[0, 2 x centre].
    pub learning_spread: bool,
}

impl Default for PopulationConfig {
    fn default() -> Self {
        Self {
            centre: NOVICE,
            delay_sd: 1.0,
            gain_sd: 0.1,
            log_sd: 0.2,
            learning_spread: true,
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

impl PopulationConfig {
    /// Range checks of the `population` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        c.human("population.centre", &self.centre);
        c.non_negative("population.delay_sd", self.delay_sd);
        c.non_negative("population.gain_sd", self.gain_sd);
        c.non_negative("population.log_sd", self.log_sd);
    }
}
