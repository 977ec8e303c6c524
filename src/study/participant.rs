//! Simulated participants: a human-like pilot whose parameters a researcher can read, and a
//! seeded population of them.
//!
//! The pilot is [`Human`]: the scripted expert seen through a reaction delay, with gain errors
//! (its controller gains scaled), motor noise on each stick axis, and lapses (a tick's input
//! replaced by a random one, as the `noisy` pilot does). With practice, lapses and motor noise
//! shrink by `learning_rate` per trial flown.

use crate::config::SceneConfig;
pub use crate::config::pilots::{NOVICE, ParticipantParams, PopulationConfig};
use crate::input::impaired::Human;
use crate::seed;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The simulated participant as a pilot.
pub type Participant = Human;

/// Participant `index`'s pilot (its own random stream, named `participant-XX`).
pub fn participant_pilot(
    cfg: &SceneConfig,
    params: ParticipantParams,
    index: usize,
) -> Participant {
    Human::named(
        cfg,
        params,
        &format!("participant-{index:02}"),
        seed::PARTICIPANT_STREAM,
    )
}

/// `participant-K`: the simulated participant `K` of the scene's population as drawn with `seed`
/// (the same person as participant `K` of `mbsc study --seed S`, starting unpractised). `None`
/// when `name` is not of that form.
pub fn population_pilot(name: &str, cfg: &SceneConfig, seed: u64) -> Option<Participant> {
    let index = participant_index(name)?;
    Some(participant_pilot(
        cfg,
        cfg.population.participant(seed, index),
        index,
    ))
}

/// `K` of a pilot name `participant-K`.
pub fn participant_index(name: &str) -> Option<usize> {
    name.strip_prefix(PARTICIPANT_PILOT_PREFIX)?.parse().ok()
}

/// What names a population pilot: `participant-` and an index.
pub const PARTICIPANT_PILOT_PREFIX: &str = "participant-";

impl PopulationConfig {
    /// Participant `index` of a population seeded with `seed`: always the same draw.
    pub fn participant(&self, seed: u64, index: usize) -> ParticipantParams {
        let mut rng = seed::stream(
            seed::trial_seed(seed, index as u32),
            seed::POPULATION_STREAM,
        );
        let n = |sd: f64, rng: &mut ChaCha8Rng| {
            Normal::new(0.0, sd.max(0.0))
                .expect("finite sd")
                .sample(rng)
        };
        let c = self.centre;
        ParticipantParams {
            delay_ticks: (c.delay_ticks as f64 + n(self.delay_sd, &mut rng))
                .round()
                .clamp(0.0, 60.0) as usize,
            gain: (c.gain + n(self.gain_sd, &mut rng)).clamp(0.3, 2.0),
            motor_noise: (c.motor_noise * n(self.log_sd, &mut rng).exp()).clamp(0.0, 1.0),
            lapse: (c.lapse * n(self.log_sd, &mut rng).exp()).clamp(0.0, 1.0),
            learning_rate: if self.learning_spread {
                rng.random_range(0.0..=2.0 * c.learning_rate)
            } else {
                c.learning_rate
            },
        }
    }
}

/// A scripted pilot or `participant-K` (drawn with the run's `seed`).
pub fn named_pilot(
    name: &str,
    scene: &SceneConfig,
    seed: u64,
) -> Result<Box<dyn crate::input::pilot::Pilot>, String> {
    match population_pilot(name, scene, seed) {
        Some(p) => Ok(Box::new(p)),
        None => crate::input::roster::scripted_pilot(name, scene),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn participant_k_is_the_populations_draw() {
        let cfg = SceneConfig::default();
        let p = population_pilot("participant-7", &cfg, 4).unwrap();
        assert_eq!(p.params, cfg.population.participant(4, 7));
        assert_eq!(crate::input::pilot::Pilot::name(&p), "participant-07");
        for bad in ["participant-", "participant-x", "expert", "participant-1.5"] {
            assert!(population_pilot(bad, &cfg, 4).is_none(), "{bad}");
        }
    }
    use crate::input::pilot::Pilot;

    #[test]
    fn the_population_is_seeded_and_centred() {
        let pop = PopulationConfig::default();
        assert_eq!(pop.participant(4, 2), pop.participant(4, 2));
        assert_ne!(pop.participant(4, 2), pop.participant(4, 3));
        let ps: Vec<_> = (0..400).map(|i| pop.participant(1, i)).collect();
        let mean_delay = ps.iter().map(|p| p.delay_ticks as f64).sum::<f64>() / 400.0;
        assert!((mean_delay - 10.0).abs() < 0.3, "{mean_delay}");
        let mut lapses: Vec<f64> = ps.iter().map(|p| p.lapse).collect();
        lapses.sort_by(f64::total_cmp);
        assert!(
            (lapses[200] - NOVICE.lapse).abs() < 0.03,
            "median lapse {}",
            lapses[200]
        );
    }

    #[test]
    fn practice_lowers_noise_and_lapses() {
        let mut p = participant_pilot(
            &SceneConfig::default(),
            ParticipantParams {
                learning_rate: 0.1,
                ..NOVICE
            },
            0,
        );
        p.reset(1);
        let first = p.current();
        for s in 2..12 {
            p.reset(s);
        }
        let later = p.current();
        assert!(
            later.0 < first.0 && later.1 < first.1,
            "{first:?} -> {later:?}"
        );
    }
}
